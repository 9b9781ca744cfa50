"""robocop.fesd (issue 21): free element lengths, cross complementarity between neighbouring elements and step
equilibration move a switch of the active set onto an element boundary.

The test case: a block with Coulomb friction (m = 1, F = 1) sliding from v = 1 with u = 0 decelerates at 1 and
sticks at t = 1 exactly (p = t − t²/2 until then, 0.5 after).  On 8 elements over 2.2 s the nominal boundaries
are 0.275 apart, so t = 1 lies inside element 3; with FESD a boundary lands on it."""

from __future__ import annotations

import numpy as np
import pyomo.environ as pe
import pytest
from pyomo.dae import ContinuousSet, DerivativeVar
from pyomo.mpec import Complementarity, complements

import pyomo_robocop as prc
from pyomo_robocop._pyomo_compat import complementarity_arguments
from pyomo_robocop.transform.fesd import FesdError, get_fesd
from pyomo_robocop.transform.fesd_layout import side_value


def block_ocp(T: int = 8, tf: float = 2.2, form: str = "stewart") -> prc.OCP:
    ocp = prc.OCP(T=T, tf=tf)
    ocp.state("p", start=0.0)
    ocp.state("v", start=1.0)
    ocp.control("u", lb=0.0, ub=0.0)
    ocp.set_der("p", lambda v: v.v)
    ocp.switched("friction", lambda v: [v.v], [[1], [-1]], {"v": [lambda v: v.u - 1.0, lambda v: v.u + 1.0]}, form)
    ocp.add_objective(running=lambda v: v.u**2)
    return ocp


def stick_time(fesd, res, weight: str = "friction_theta0") -> float:
    """The boundary where the sliding mode (θ₊ = 1, or α = 1) ends."""
    theta = res.algebraic.groupby("element")[weight].mean().to_numpy()
    e = int(np.flatnonzero(theta < 0.99)[0])
    return float(fesd.boundaries[e])


@pytest.mark.parametrize("ncp", [1, 2])
def test_the_switch_lands_on_an_element_boundary(ipopt, ncp):
    tr = block_ocp().transcribe("radau", ncp)
    pe.TransformationFactory("robocop.fesd").apply_to(tr.model, step_equilibration="heuristic_mean")
    res = prc.solve_ocp_mpcc(tr, progress=False)
    fesd = get_fesd(tr.model)
    assert res.status == "optimal"
    assert fesd.lengths.sum() == pytest.approx(2.2, abs=1e-10)  # Σh is the horizon
    assert np.all(fesd.lengths >= 0.1 * 0.275 - 1e-9)  # γ = 0.9
    assert stick_time(fesd, res) == pytest.approx(1.0, abs=1e-6)  # the exact stop, not a nominal boundary
    fesd.retime(res)
    final = res.states.iloc[-1]
    assert abs(final["v"]) < 1e-8
    if ncp == 2:  # Radau IIA with two points integrates the quadratic p(t) exactly once the stop is a boundary
        assert final["p"] == pytest.approx(0.5, abs=1e-6)
        # without FESD the stop is smeared over the element that holds t = 1
        plain = block_ocp().solve("radau", ncp, progress=False)
        assert abs(plain.states["p"].iloc[-1] - 0.5) > 1e-3


def test_step_equilibration_keeps_equal_lengths_away_from_the_switch(ipopt):
    tr = block_ocp().transcribe("radau", 2)
    pe.TransformationFactory("robocop.fesd").apply_to(tr.model)  # l2_relaxed_scaled
    res = prc.solve_ocp_mpcc(tr, progress=False)
    fesd = get_fesd(tr.model)
    assert res.status == "optimal" and stick_time(fesd, res) == pytest.approx(1.0, abs=1e-5)
    h = fesd.lengths
    before = h[fesd.boundaries[1:] <= 1.0 + 1e-9]
    assert before.max() - before.min() < 1e-4  # equilibrated within the sliding phase


def friction_dae(nfe: int = 8, tf: float = 2.2) -> pe.ConcreteModel:
    """The same block written in pyomo.dae by hand (Stewart's form), discretised by prc.discretize."""
    m = pe.ConcreteModel()
    m.t = ContinuousSet(bounds=(0.0, tf))
    m.p, m.v, m.mu = pe.Var(m.t), pe.Var(m.t), pe.Var(m.t)
    m.theta = pe.Var(m.t, [0, 1], bounds=(0, 1))
    m.lam = pe.Var(m.t, [0, 1], bounds=(0, None))
    m.dp, m.dv = DerivativeVar(m.p), DerivativeVar(m.v)
    m.ode_p = pe.Constraint(m.t, rule=lambda m, t: m.dp[t] == m.v[t])
    m.ode_v = pe.Constraint(m.t, rule=lambda m, t: m.dv[t] == -m.theta[t, 0] + m.theta[t, 1])
    m.sum = pe.Constraint(m.t, rule=lambda m, t: m.theta[t, 0] + m.theta[t, 1] == 1)
    m.g = pe.Constraint(m.t, [0, 1], rule=lambda m, t, i: (-1) ** (i + 1) * m.v[t] - m.lam[t, i] - m.mu[t] == 0)
    m.cc = Complementarity(m.t, [0, 1], rule=lambda m, t, i: complements(m.theta[t, i] >= 0, m.lam[t, i] >= 0))
    m.p[0].fix(0.0)
    m.v[0].fix(1.0)
    m.obj = pe.Objective(expr=0.0 * m.p[tf])
    prc.discretize(m, "dae.collocation", nfe=nfe, ncp=1, scheme="LAGRANGE-RADAU")
    return m


def test_the_package_pyomo_dae_layout(ipopt):
    tr = block_ocp().transcribe("radau", 1, method="pyomo.dae")
    pe.TransformationFactory("robocop.fesd").apply_to(tr.model, step_equilibration="heuristic_mean")
    res = prc.solve_ocp_mpcc(tr, progress=False)
    fesd = get_fesd(tr.model)
    assert res.status == "optimal" and fesd.lengths.sum() == pytest.approx(2.2, abs=1e-10)
    assert np.abs(fesd.boundaries - 1.0).min() < 1e-6


def test_fesd_on_the_step_form(ipopt):
    tr = block_ocp(form="step").transcribe("radau", 2)
    pe.TransformationFactory("robocop.fesd").apply_to(tr.model, step_equilibration="heuristic_mean")
    res = prc.solve_ocp_mpcc(tr, progress=False)
    fesd = get_fesd(tr.model)
    assert res.status == "optimal"
    assert stick_time(fesd, res, "friction_alpha0") == pytest.approx(1.0, abs=1e-6)
    assert fesd.retime(res).states["p"].iloc[-1] == pytest.approx(0.5, abs=1e-6)


def test_a_pyomo_dae_model_discretised_by_the_package(ipopt):
    m = friction_dae()
    pe.TransformationFactory("robocop.fesd").apply_to(m, step_equilibration="heuristic_mean")
    result = prc.solve_mpcc(m, progress=False)
    fesd = get_fesd(m)
    assert result.residual <= 1e-8
    boundaries = fesd.boundaries
    assert np.min(np.abs(boundaries - 1.0)) < 1e-6  # a boundary on the stop
    assert abs(pe.value(m.v[2.2])) < 1e-8
    # the same discretisation as the package's own (Radau, one point): the same final position
    tr = block_ocp().transcribe("radau", 1)
    pe.TransformationFactory("robocop.fesd").apply_to(tr.model, step_equilibration="heuristic_mean")
    res = prc.solve_ocp_mpcc(tr, progress=False)
    assert pe.value(m.p[2.2]) == pytest.approx(res.states["p"].iloc[-1], abs=1e-7)


@pytest.mark.parametrize(
    "options,match",
    [
        ({"gamma": 1.0}, "gamma"),
        ({"gamma": 0.0}, "gamma"),
        ({"step_equilibration": "magic"}, "step_equilibration"),
        ({"elements_per_group": 3}, "does not divide"),
        ({"cross_complementarity": "all"}, "cross_complementarity"),
    ],
)
def test_bad_options(options, match):
    tr = block_ocp().transcribe("radau", 1)
    with pytest.raises(FesdError, match=match):
        pe.TransformationFactory("robocop.fesd").apply_to(tr.model, **options)


def test_a_scheme_it_cannot_handle_and_a_model_without_pairs():
    with pytest.raises(FesdError, match="right end"):
        pe.TransformationFactory("robocop.fesd").apply_to(block_ocp().transcribe("legendre", 2).model)
    ocp = prc.OCP(T=4, tf=1.0)
    ocp.state("x", start=0.0)
    ocp.control("u")
    ocp.set_der("x", lambda v: v.u)
    ocp.add_objective(running=lambda v: v.u**2)
    with pytest.raises(FesdError, match="no complementarity pair"):
        pe.TransformationFactory("robocop.fesd").apply_to(ocp.transcribe().model)
    assert isinstance(FesdError("x"), prc.RobocopError)


@pytest.mark.parametrize("ncp", [1, 2])
def test_summed_cross_complementarity(ipopt, ncp):
    """cross_complementarity="sum": one pair G(e, j) ⊥ ΣH(e) per point replaces the per-point, inner and
    boundary pairs (n_s rows per pair and element); at the solution every original product is still 0 and the
    switch lands on the boundary as with the pairs form."""
    tr = block_ocp().transcribe("radau", ncp)
    pe.TransformationFactory("robocop.fesd").apply_to(tr.model, cross_complementarity="sum")
    blk = get_fesd(tr.model).block
    active = [c for c in tr.model.component_data_objects(Complementarity, active=True)]
    assert len(active) == len(blk.cross_sum) == 8 * ncp * 2  # elements × points × modes
    assert len(blk.nu) == 7  # one lifted ν per element boundary of the group (the horizon)
    cc = tr.block.cc
    res = prc.solve_ocp_mpcc(tr, progress=False)
    fesd = get_fesd(tr.model)
    assert res.status == "optimal"
    assert stick_time(fesd, res) == pytest.approx(1.0, abs=1e-5)
    for cdata in cc.values():  # the deactivated per-point pairs hold too, to the loop's tol (1e-8)
        assert not cdata.active
        G, H = (pe.value(side_value(a)) for a in complementarity_arguments(cdata))
        assert min(G, H) >= -1e-9 and G * H <= 1e-8  # compacted (default): 7.4e-9 after the polish, else ~1e-19
