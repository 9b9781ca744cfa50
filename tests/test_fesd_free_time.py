"""robocop.fesd with a free final time (issue 21): the lengths are fractions of the unit horizon τ ∈ [0, 1], t_f
scales them, and the results come out in physical time.

Two cases with closed forms, Coulomb friction (m = 1, F = 1), v̇ = u − sign(v):
* the block slides from v = 1 with u = 0 and sticks at t = 1 (p = t − t²/2 until then, 0.5 after); the cost
  (t_f − 1.5)² reads no state, so t_f = 1.5 and the stop lies at τ = 2/3, inside element 5 of the nominal grid
  (boundaries every 1/8);
* minimum time to p = 0.5 from p = 0, v = −1 with |u| ≤ 2: push with u = 2 all along (v̇ = 3 while the block
  still moves left, 1 after the friction has switched at t = 1/3, where p = −1/6), so
  t_f = 1/3 + √(2·(0.5 + 1/6)) = 1/3 + √(4/3) — the friction switch decides t_f.
Most end their δ loops at tol 1e-6 (the examples' tol); where a crossing lands on a boundary the pair of the
switching point is biactive (v = 0 there), and at the default tol the loop ends by polishing (the last test)."""

from __future__ import annotations

import numpy as np
import pyomo.environ as pe
import pytest
from pyomo.dae import ContinuousSet, DerivativeVar
from pyomo.mpec import Complementarity, complements

import pyomo_robocop as prc
from pyomo_robocop.testing import nonsmooth as ns
from pyomo_robocop.transform.fesd import FesdError, get_fesd

MIN_TIME = 1.0 / 3.0 + np.sqrt(4.0 / 3.0)


def friction(ocp: prc.OCP) -> None:
    ocp.set_der("p", lambda v: v.v)
    ocp.switched("friction", lambda v: [v.v], [[1], [-1]], {"v": [lambda v: v.u - 1.0, lambda v: v.u + 1.0]})


def sliding_block(T: int = 8) -> prc.OCP:
    ocp = prc.OCP(T=T, tf=(1.2, 3.0), tf_init=2.0)
    ocp.state("p", start=0.0)
    ocp.state("v", start=1.0)
    ocp.control("u", lb=0.0, ub=0.0)
    friction(ocp)
    ocp.add_objective(terminal=lambda v: (v.tf - 1.5) ** 2)
    return ocp


def minimum_time_push(T: int = 8, running: bool = False) -> prc.OCP:
    ocp = prc.OCP(T=T, tf=(0.5, 4.0), tf_init=2.0)
    ocp.state("p", start=0.0, end=0.5)
    ocp.state("v", start=-1.0)
    ocp.control("u", lb=-2.0, ub=2.0)
    friction(ocp)
    if running:  # ∫ 1 dt: the transcription's terms t_f·ĥ_e·w_k·1 read no point
        ocp.add_objective(running=lambda v: 1.0)
    else:
        ocp.add_objective(terminal=lambda v: v.tf)
    return ocp


def solve_fesd(ocp: prc.OCP, method: str = "direct", ncp: int = 2, **options):
    tr = ocp.transcribe("radau", ncp, method=method)
    pe.TransformationFactory("robocop.fesd").apply_to(tr.model, **options)
    res = prc.solve_ocp_mpcc(tr, tol=1e-6, progress=False)
    return res, get_fesd(tr.model)


def switch_times(res, fesd) -> list[float]:
    theta = res.algebraic.groupby("element")["friction_theta0"].mean().to_numpy()
    return ns.solution_switches(theta, fesd.boundaries)


@pytest.mark.parametrize("method", ["direct", "pyomo.dae"])
def test_the_sliding_block_stops_on_a_boundary_and_ends_at_tf(ipopt, method):
    res, fesd = solve_fesd(sliding_block(), method)
    tf = res.parameters["tf"]
    assert res.status == "optimal"
    assert tf == pytest.approx(1.5, abs=1e-6)  # the cost's own optimum: FESD does not pull t_f
    assert fesd.h.sum() == pytest.approx(1.0, abs=1e-10)  # fractions of the unit horizon
    assert fesd.boundaries[-1] == pytest.approx(tf, abs=1e-10)
    assert fesd.lengths.sum() == pytest.approx(tf, abs=1e-10)
    assert np.abs(fesd.boundaries - 1.0).min() < 1e-5  # the stop at t = 1 is a boundary (τ = 2/3)
    fesd.retime(res)
    states = res.states
    assert states.index[-1] == pytest.approx(tf, abs=1e-10) and states["tau"].iloc[-1] == pytest.approx(1.0)
    assert states["p"].iloc[-1] == pytest.approx(0.5, abs=1e-6) and abs(states["v"].iloc[-1]) < 1e-6
    sliding = states.index.to_numpy() <= 1.0 - 1e-3  # p(t) = t − t²/2 at the retimed points
    t = states.index.to_numpy()[sliding]
    assert np.abs(states["p"].to_numpy()[sliding] - (t - t**2 / 2)).max() < 1e-6
    rates = res.derivatives  # physical rates: v̇ = −1 while sliding (θ₊ within the loop's tol 1e-6 of 1, ×t_f)
    assert np.abs(rates["dv"].to_numpy()[rates.index.to_numpy() < 1.0 - 1e-3] + 1.0).max() < 1e-5


def test_without_fesd_the_free_time_block_misses_the_stop(ipopt):
    """On the fixed grid the stop cannot lie inside an element: this run ends at t_f = 4/3, stopped at τ = 3/4."""
    res = sliding_block().solve("radau", 2, tol=1e-6, progress=False)
    assert abs(res.parameters["tf"] - 1.5) > 1e-2 or abs(res.states["p"].iloc[-1] - 0.5) > 1e-3


@pytest.mark.parametrize("cross", ["pairs", "sum"])
def test_minimum_time_through_a_friction_switch(ipopt, cross):
    res, fesd = solve_fesd(minimum_time_push(), cross_complementarity=cross)
    tf = res.parameters["tf"]
    assert res.status == "optimal"
    assert tf == pytest.approx(MIN_TIME, abs=1e-6)
    assert fesd.boundaries[-1] == pytest.approx(tf, abs=1e-10)
    # the re-simulation (solve_ivp, events on v = 0) of the pushes the solution found, over [0, t_f]
    u = res.controls["u"].to_numpy()
    # the last point's control moves no state the cost reads: Radau IIA's ∂p_end/∂u₂ ∝ ¾·(−1/12) + ¼·¼ = 0
    assert np.abs(u[:-1] - 2.0).max() < 1e-5
    sim = ns.resimulate(lambda x, u, s: [x[1], u - s], [0.0, -1.0], [0.0, tf], [2.0], 1, fesd.boundaries)
    assert ns.switch_error(switch_times(res, fesd), ns.sign_changes(sim)) < 1e-6  # both at t = 1/3
    assert sim.states[-1, 0] == pytest.approx(0.5, abs=1e-6)  # the re-simulated push reaches p = 0.5 at t_f
    states = ns.boundary_states(fesd.retime(res), ["p", "v"]).to_numpy()
    assert np.abs(states[:, 0] - sim.states[:, 0]).max() < 1e-6 and np.abs(states - sim.states)[:-1].max() < 1e-6


def test_minimum_time_as_a_running_cost(ipopt):
    """Terms that read no point stay as they are: Σ_e ĥ_e·t_f = t_f = Σ_e h_e·t_f."""
    res, fesd = solve_fesd(minimum_time_push(running=True))
    assert res.status == "optimal" and res.parameters["tf"] == pytest.approx(MIN_TIME, abs=1e-6)
    assert res.objective - fesd.equilibration_value() == pytest.approx(res.parameters["tf"], abs=1e-9)


def test_without_fesd_minimum_time_is_off(ipopt):
    """On the same nominal grid the switch at t = 1/3 falls inside element 1: t_f = 1.535 against 1.488."""
    plain = minimum_time_push().solve("radau", 2, tol=1e-6, progress=False)
    assert abs(plain.parameters["tf"] - MIN_TIME) > 1e-2


def free_time_dae(nfe: int = 8) -> pe.ConcreteModel:
    """The sliding block in pyomo.dae on τ ∈ [0, 1] by hand: dx/dτ = t_f·f, discretised by prc.discretize."""
    m = pe.ConcreteModel()
    m.t = ContinuousSet(bounds=(0.0, 1.0))
    m.tf = pe.Var(bounds=(1.2, 3.0), initialize=2.0)
    m.p, m.v, m.mu = pe.Var(m.t), pe.Var(m.t), pe.Var(m.t)
    m.theta = pe.Var(m.t, [0, 1], bounds=(0, 1))
    m.lam = pe.Var(m.t, [0, 1], bounds=(0, None))
    m.dp, m.dv = DerivativeVar(m.p), DerivativeVar(m.v)
    m.ode_p = pe.Constraint(m.t, rule=lambda m, t: m.dp[t] == m.tf * m.v[t])
    m.ode_v = pe.Constraint(m.t, rule=lambda m, t: m.dv[t] == m.tf * (-m.theta[t, 0] + m.theta[t, 1]))
    m.sum = pe.Constraint(m.t, rule=lambda m, t: m.theta[t, 0] + m.theta[t, 1] == 1)
    m.g = pe.Constraint(m.t, [0, 1], rule=lambda m, t, i: (-1) ** (i + 1) * m.v[t] - m.lam[t, i] - m.mu[t] == 0)
    m.cc = Complementarity(m.t, [0, 1], rule=lambda m, t, i: complements(m.theta[t, i] >= 0, m.lam[t, i] >= 0))
    m.p[0].fix(0.0)
    m.v[0].fix(1.0)
    m.obj = pe.Objective(expr=(m.tf - 1.5) ** 2)
    prc.discretize(m, "dae.collocation", nfe=nfe, ncp=1, scheme="LAGRANGE-RADAU")
    return m


def test_a_time_scaled_pyomo_dae_model(ipopt):
    m = free_time_dae()
    pe.TransformationFactory("robocop.fesd").apply_to(m, time_scale="tf")
    result = prc.solve_mpcc(m, tol=1e-6, progress=False)
    fesd = get_fesd(m)
    assert result.residual <= 1e-6
    assert pe.value(m.tf) == pytest.approx(1.5, abs=1e-6)
    assert fesd.scale is m.tf and fesd.boundaries[-1] == pytest.approx(pe.value(m.tf), abs=1e-10)
    assert np.abs(fesd.boundaries - 1.0).min() < 1e-5  # the stop in physical time
    # the package's own transcription of the block on the same discretisation (Radau, one point)
    res, _ = solve_fesd(sliding_block(), ncp=1)
    assert pe.value(m.p[1.0]) == pytest.approx(res.states["p"].iloc[-1], abs=1e-6)


def test_retime_is_applied_once_and_reaches_the_deferred_frames(ipopt):
    """A fixed horizon: the retimed frames (made when first read) carry the FESD times, the stop at t = 1."""
    ocp = prc.OCP(T=8, tf=2.2)
    ocp.state("p", start=0.0)
    ocp.state("v", start=1.0)
    ocp.control("u", lb=0.0, ub=0.0)
    friction(ocp)
    res, fesd = solve_fesd(ocp)
    assert fesd.time_scale == 1.0 and fesd.scale is None
    fesd.retime(res)
    times = res.states.index.to_numpy()
    assert np.abs(times - 1.0).min() < 1e-5 and times[-1] == pytest.approx(2.2, abs=1e-10)
    np.testing.assert_allclose(res.controls.index.to_numpy(), fesd.time_of(*_nominal(ocp, res)), atol=1e-12)
    fesd.retime(res)  # a second call changes nothing
    np.testing.assert_array_equal(res.states.index.to_numpy(), times)


def _nominal(ocp: prc.OCP, res) -> tuple[np.ndarray, np.ndarray]:
    """The controls' nominal times (Radau 2 on the nominal grid) and elements."""
    grid, element = np.asarray(ocp.times), res.controls["element"].to_numpy()
    roots = np.tile([1.0 / 3.0, 1.0], len(grid) - 1)
    return grid[element] + roots * np.diff(grid)[element], element


def test_bad_time_scales():
    m = free_time_dae(4)
    with pytest.raises(FesdError, match="not a scalar Var"):
        pe.TransformationFactory("robocop.fesd").apply_to(m, time_scale="theta")
    m.tf.setlb(None)
    with pytest.raises(FesdError, match="positive lower bound"):
        pe.TransformationFactory("robocop.fesd").apply_to(m, time_scale=m.tf)
    m.tf.setlb(1.2)
    m.other = pe.Var(bounds=(1.0, 2.0))
    with pytest.raises(FesdError, match="none of the rows with a derivative"):
        pe.TransformationFactory("robocop.fesd").apply_to(m, time_scale=m.other)
    tr = sliding_block(4).transcribe("radau", 1)
    with pytest.raises(FesdError, match="already scaled by its free final time"):
        pe.TransformationFactory("robocop.fesd").apply_to(tr.model, time_scale=tr.block.u[0, 1, 0])


def test_a_crossing_on_a_boundary_is_confirmed_by_polishing(ipopt):
    """At the default tol (1e-8) the residual stalls at ~2e-8: the switching point's pair is biactive.  With
    λ(e, end) = 0 fixed once per pair that holds it (its own, the cross pairs, FESD's boundary pairs) Ipopt
    stopped with 'too few degrees of freedom'; the polish fixes a shared side once and its first solve
    confirms the point: residual 0."""
    tr = minimum_time_push().transcribe("radau", 2)
    pe.TransformationFactory("robocop.fesd").apply_to(tr.model)
    res = prc.solve_ocp_mpcc(tr, progress=False)
    assert res.status == "optimal" and res.info["residual"] <= 1e-12
    assert "a side shared by pairs fixed once" in res.info["certificate"].note
    assert res.parameters["tf"] == pytest.approx(MIN_TIME, abs=1e-7)
    polish = res.info["trace"].query("kind == 'polish'")["status"].tolist()
    assert polish == ["optimal"]  # each shared side fixed once: no solve of the repeated rows first
