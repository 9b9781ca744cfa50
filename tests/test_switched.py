"""Filippov dynamics in Stewart's form through OCP.switched (issue 21, the switched-system layer): a block
with Coulomb friction (m = 1, F = 1), its three behaviours exactly on the grid."""

from __future__ import annotations

import numpy as np
import pytest

import pyomo_robocop as prc

F = 1.0


def block(u: float, v0: float, tf: float = 2.0, T: int = 40, **switch) -> prc.OCP:
    ocp = prc.OCP(T=T, tf=tf)
    ocp.state("p", start=0.0)
    ocp.state("v", start=v0)
    ocp.control("u", lb=u, ub=u, init=u)
    ocp.set_der("p", lambda v: v.v)
    spec = {
        "switching": lambda v: [v.v],
        "signs": [[1], [-1]],
        "dynamics": {"v": [lambda v: v.u - F, lambda v: v.u + F]},
    }
    ocp.switched("friction", **{**spec, **switch})
    ocp.add_objective(running=lambda v: v.u**2)
    return ocp


def at(frame, column: str, t: float) -> float:
    return float(frame[column].to_numpy()[np.isclose(frame.index.to_numpy(), t)][0])


def test_static_friction_holds_the_block_in_a_sliding_mode(ipopt):
    res = block(0.5, 0.0).solve()  # |u| < F from rest: it never moves
    assert res.status == "optimal" and res.info["residual"] <= 1e-8
    assert np.abs(res.states["v"]).max() < 1e-9
    # Filippov's convex combination: θ₊(u − F) + θ₋(u + F) = 0 with θ₊ + θ₋ = 1 → θ₊ = 0.75
    assert res.algebraic["friction_theta0"].to_numpy() == pytest.approx(0.75, abs=1e-8)


def test_a_force_above_friction_accelerates_at_u_minus_f(ipopt):
    res = block(2.0, 0.0).solve()
    assert res.status == "optimal"
    assert at(res.states, "v", 1.5) == pytest.approx(1.5, abs=1e-8)  # v = (u − F) t, exact for implicit Euler
    assert res.algebraic["friction_theta0"].to_numpy() == pytest.approx(1.0, abs=1e-8)


def test_a_sliding_block_stops_and_then_sticks(ipopt):
    res = block(0.0, 1.0).solve()  # decelerates at F until t = 1, then held
    assert res.status == "optimal"
    assert at(res.states, "v", 0.5) == pytest.approx(0.5, abs=1e-8)
    assert np.abs(res.states["v"][res.states.index >= 1.0 + 1e-9]).max() < 1e-9
    theta = res.algebraic["friction_theta0"]
    assert theta[theta.index < 1.0 - 1e-9].to_numpy() == pytest.approx(1.0, abs=1e-8)
    assert theta[theta.index > 1.0 + 1e-9].to_numpy() == pytest.approx(0.5, abs=1e-8)  # u = 0: half and half


@pytest.mark.parametrize(
    "switch,match",
    [
        ({"signs": [[1]]}, "one row per mode"),
        ({"signs": [[2], [-1]]}, "-1/0/1"),
        ({"dynamics": {"v": [lambda v: v.u]}}, "must be 2 functions"),
        ({"switching": 3.0}, "switching must be a function"),
        ({"dynamics": {"w": [lambda v: 0.0, lambda v: 0.0]}}, "not a declared state"),
    ],
)
def test_bad_input(switch, match):
    with pytest.raises(prc.ProblemError, match=match):
        block(0.0, 0.0, **switch)


def test_a_refused_declaration_leaves_the_ocp_as_it_was():
    ocp = prc.OCP(T=4, tf=1.0)
    ocp.state("v", start=0.0)
    ocp.set_der("v", lambda v: 0.0 * v.v)
    with pytest.raises(prc.ProblemError, match="without a derivative"):
        ocp.switched("f", lambda v: [v.v], [[1], [-1]], {"v": [lambda v: 1.0, lambda v: -1.0]})
    assert ocp._algebraic == [] and ocp._pairs == []  # noqa: SLF001


@pytest.mark.parametrize("u,v0", [(0.5, 0.0), (2.0, 0.0), (0.0, 1.0)])
def test_the_step_form_gives_the_stewart_solution(ipopt, u, v0):
    # α = H(v) is θ₊ of Stewart's form: the three behaviours above, the same states and weights
    stewart, step = block(u, v0).solve(), block(u, v0, form="step").solve()
    assert step.status == "optimal" and step.info["residual"] <= 1e-8
    assert step.states["v"].to_numpy() == pytest.approx(stewart.states["v"].to_numpy(), abs=1e-8)
    alpha = step.algebraic["friction_alpha0"].to_numpy()
    assert alpha == pytest.approx(stewart.algebraic["friction_theta0"].to_numpy(), abs=1e-7)


def test_the_step_form_refuses_what_it_cannot_write():
    with pytest.raises(prc.ProblemError, match="distinct ±1 pattern"):
        block(0.0, 0.0, form="step", signs=[[1, 0], [-1, 0]], switching=lambda v: [v.v, v.p])
    with pytest.raises(prc.ProblemError, match="form='magic'"):
        block(0.0, 0.0, form="magic")


def test_the_balanced_start_is_stewarts_default_and_starts_the_loop_loose():
    """start="balanced" (the default): θ = 1/n, λ = n, μ = −n — every product θλ = 1, so the automatic δ0 is
    the top of its range (1), with Σθ = 1 and the indicator rows holding at v = 0."""
    from pyomo_robocop.testing import nonsmooth as ns

    tr = ns.motor_friction_ocp(2, 1).transcribe("radau", 1)
    values = {idx[-1]: tr.model.ocp.y[idx].value for idx in tr.model.ocp.y}
    assert values == {0: 0.5, 1: 0.5, 2: 2.0, 3: 2.0, 4: -2.0}  # θ₊, θ₋, λ₊, λ₋, μ
    res = prc.solve_ocp_mpcc(ns.motor_friction_ocp().transcribe("radau", 1), tol=1e-6, progress=False)
    assert res.status == "optimal" and res.info["trace"]["delta"].iloc[0] == 1.0
    assert res.objective == pytest.approx(1.15152, abs=5e-6)  # the local optimum of δ0 = 1, as from zero
    with pytest.raises(prc.ProblemError, match="step form"):
        prc.OCP(T=2, tf=1.0).switched("f", lambda v: [v.x], [[1], [-1]], {}, form="step", start="balanced")
