"""Fixed mode sequences with unknown durations: user classes (transcribe_modes) and pyomo.dae models
(robocop.mode_sequence).  Numbers are checked against spec §6.10 / §6.8 and against exact optima."""

from __future__ import annotations

import numpy as np
import pyomo.environ as pe
import pytest
from pyomo.dae import ContinuousSet, DerivativeVar, Integral
from pyomo.mpec import Complementarity, complements

import pyomo_robocop as prc
import pyomo_robocop.transform.mode_sequence as ms  # registers robocop.mode_sequence
from pyomo_robocop.model.mode_sequence import Schedule, add_mode_sequence, add_rate_bounds, check_durations
from pyomo_robocop.model.modes import Mode, ModeError, transcribe_modes
from pyomo_robocop.solve import run_ipopt
from pyomo_robocop.testing.contacts import SLIP_UP, STICK, PlanarPusherSlipping

INF = np.inf
# Appendix A values are under tol 1e-6 and a nonconvex NLP; rel 1e-4 on J as the spec suggests
REL = 1e-4


@pytest.fixture(scope="module")
def pms(example_script):
    """examples/pushing_mode_sequence.py: its REFERENCE (spec §6.10) and the solves of its three formulations."""
    return example_script("pushing_mode_sequence")


def apply(m, **kwds):
    pe.TransformationFactory("robocop.mode_sequence").apply_to(m, **kwds)
    return ms.get_mode_sequence(m)


# -- spec §6.10: pushing, left face then top face, minimum time ------------------------------------------
def test_pushing_reference_pattern_and_machinery_agree(ipopt, pms):
    ref = pms.solve_reference_pattern()
    assert ref.status == "optimal"
    assert ref.parameters.to_numpy() == pytest.approx(pms.REFERENCE["durations"], rel=REL)
    assert ref.objective == pytest.approx(pms.REFERENCE["objective"], rel=REL)

    res = pms.solve_mode_sequence()
    assert res.status == "optimal"
    assert res.info["durations"] == pytest.approx(pms.REFERENCE["durations"], rel=REL)
    assert res.objective == pytest.approx(pms.REFERENCE["objective"], rel=REL)
    # same NLP up to the substitution dx/dτ = T_k·ẋ: the two formulations land on the same point
    assert res.info["durations"] == pytest.approx(ref.parameters.to_numpy(), rel=1e-6)
    assert list(res.parameters.index) == ["T0", "T1"]

    switches = res.info["switch_times"]
    assert switches == pytest.approx([0.0, *np.cumsum(res.info["durations"])], rel=1e-12)
    states = res.states
    assert {"tau", "mode"} <= set(states.columns)
    assert np.all(np.diff(states.index.to_numpy()) > 0)  # physical time increases
    assert states.index[-1] == pytest.approx(switches[-1], rel=1e-12)
    assert set(states["mode"]) == {0, 1}
    assert (states.loc[states["tau"] <= 1.0, "mode"] == 0).all()  # the switch point ends mode 0
    assert (states.loc[states["tau"] > 1.0 + 1e-9, "mode"] == 1).all()
    assert res.final_state == pytest.approx([0.0, 0.0, np.pi], abs=1e-8)


def test_pushing_plain_pyomo_dae_model(ipopt, pms):
    """The same problem hand-written as a pyomo.dae model, one dynamics Constraint per face (modes of kind b)."""
    m, seq, run = pms.solve_pyomo_model()
    assert run.status == "optimal"
    assert seq.durations() == pytest.approx(pms.REFERENCE["durations"], rel=REL)
    assert run.objective == pytest.approx(pms.REFERENCE["objective"], rel=REL)
    # each face's dynamics hold only in its own mode
    for (t, _i), data in m.ode_left.items():
        assert data.active == (seq.mode_of(t) == 0)
    for (t, _i), data in m.ode_top.items():
        assert data.active == (seq.mode_of(t) == 1)
    assert seq.switch_times() == pytest.approx([0.0, *np.cumsum(seq.durations())], rel=1e-12)
    frame = seq.frame(m.x)
    assert frame.index[-1] == pytest.approx(sum(seq.durations()), rel=1e-12)
    assert frame["x[2]"].iloc[-1] == pytest.approx(np.pi, abs=1e-9)


# -- Radau and Legendre with free durations: exact optima -----------------------------------------------
class DoubleIntegrator:
    """ẍ = u, |u| ≤ 1, (0, 0) → (1, 0): minimum time 2, bang-bang with the switch at t = 1."""

    def __init__(self, T: int = 20):
        self.T = T

    def get_info(self):
        return 2, 0, 1, 0, 0, self.T, np.linspace(0.0, 1.0, self.T + 1), 0, 0

    def bounds(self, t):
        return np.array([-10, -10, -INF, -INF, -1.0]), np.array([10, 10, INF, INF, 1.0])

    def initialpoint(self, t):
        return np.zeros(2), np.zeros(2), np.zeros(0), np.zeros(1)

    def initialcondition(self):
        return np.zeros(2)

    def bounds_finaltime(self):
        return np.array([1.0, 0.0]), np.array([1.0, 0.0])

    def objective(self, t, x, xdot, y, u, params):
        return 0.0

    def constraint(self, c, t, x, xdot, y, u, params):
        c[0] = xdot[0] - x[1]
        c[1] = xdot[1] - u[0]


ACCELERATE = Mode(bounds=(np.array([-INF] * 4 + [0.0]), np.full(5, INF)), name="accelerate")
DECELERATE = Mode(bounds=(np.full(5, -INF), np.array([INF] * 4 + [0.0])), name="decelerate")

SCHEMES = [("radau", 1), ("radau", 2), ("radau", 3), ("legendre", 1), ("legendre", 2)]
EXACT_SCHEMES = [("radau", 2), ("legendre", 1), ("legendre", 2)]  # single phase: T = 2 is reproduced exactly


def two_modes_user(roots: str, ncolloc: int, n: int) -> np.ndarray:
    mtr = transcribe_modes(
        DoubleIntegrator(2 * n), [ACCELERATE, DECELERATE], scheme=roots, ncp=ncolloc, time_cost=1
    )
    res = prc.solve(mtr, options={"tol": 1e-10})
    assert res.status == "optimal"
    u = res.controls
    assert (u.loc[u["mode"] == 0, "u0"] > -1e-8).all() and (u.loc[u["mode"] == 1, "u0"] < 1e-8).all()
    return np.asarray(res.info["durations"])


def two_modes_pyomo(scheme: str, ncp: int, n: int) -> np.ndarray:
    m = double_integrator_model()
    seq = apply(
        m,
        modes=[Mode(bounds={"u": (0, None)}), Mode(bounds={m.u: (None, 0)})],
        nfe_per_mode=n,
        scheme=scheme,
        ncp=ncp,
        time_cost=1.0,
    )
    run = run_ipopt(m, {"tol": 1e-10})
    assert run.status == "optimal"
    assert pe.value(seq.block.time[1]) == pytest.approx(sum(seq.durations()), rel=1e-12)
    assert seq.elements == pytest.approx(np.linspace(0, 1, 2 * n + 1))  # n elements per mode, switch at 0.5
    return seq.durations()


@pytest.mark.parametrize("roots,ncolloc", SCHEMES)
def test_two_free_durations_radau_and_legendre(ipopt, roots, ncolloc):
    """Accelerate then decelerate (per-mode bounds on u): exact optimum T = (1, 1).

    The two paths (user class through the core, pyomo.dae model through the transformation) are separate
    code and must give the same discrete optimum.  Legendre reproduces T = (1, 1) exactly (u is constant
    per element there and v linear, which the midpoint/Gauss rules integrate exactly); Radau, whose last
    point sits on the switch, converges at first order in h — checked by the error ratio from 10 to 40
    elements per mode (4.0 measured, ≥ 3.5 required).
    """
    coarse = two_modes_user(roots, ncolloc, 10)
    assert two_modes_pyomo(roots, ncolloc, 10) == pytest.approx(coarse, rel=1e-7)
    if roots == "legendre":
        assert coarse == pytest.approx([1.0, 1.0], abs=1e-6)
    else:
        fine = two_modes_user(roots, ncolloc, 40)
        err_coarse, err_fine = np.abs(coarse - 1).max(), np.abs(fine - 1).max()
        assert err_coarse < 0.06
        assert err_coarse / err_fine >= 3.5


@pytest.mark.parametrize("roots,ncolloc", EXACT_SCHEMES)
@pytest.mark.parametrize("method", ["direct", "pyomo.dae"])
def test_user_class_free_final_time(ipopt, roots, ncolloc, method):
    """One empty mode is a free final time (the same machinery)."""
    mtr = transcribe_modes(DoubleIntegrator(), [Mode()], scheme=roots, ncp=ncolloc, time_cost=1, method=method)
    res = prc.solve(mtr, options={"tol": 1e-10})
    assert res.status == "optimal"
    assert res.info["durations"] == pytest.approx([2.0], abs=1e-6)


class NamedDoubleIntegrator(DoubleIntegrator):
    def get_names(self):
        return {"x": ["pos", "vel"], "u": ["force"]}


def test_names_and_physical_time_through_transcribe_modes(ipopt):
    """A class's get_names() reaches the columns of a mode-sequence result; the index is physical time."""
    mtr = transcribe_modes(NamedDoubleIntegrator(), [ACCELERATE, DECELERATE], nfe_per_mode=5, time_cost=1)
    res = prc.solve(mtr, options={"tol": 1e-10})
    assert res.status == "optimal"
    assert [c for c in res.states.columns if c not in ("tau", "element", "point", "mode")] == ["pos", "vel"]
    assert "force" in res.controls.columns and list(res.parameters.index) == ["T0", "T1"]
    assert res.states.index[-1] == pytest.approx(sum(res.info["durations"]), rel=1e-12)
    assert res.states["tau"].iloc[-1] == pytest.approx(2.0)  # two modes on τ ∈ [0, 2]
    assert res.final_state == pytest.approx([1.0, 0.0], abs=1e-8)


def double_integrator_model(with_cost: bool = False):
    m = pe.ConcreteModel()
    m.t = ContinuousSet(bounds=(0, 1))
    m.x, m.v = pe.Var(m.t), pe.Var(m.t)
    m.u = pe.Var(m.t, bounds=(-1, 1))
    m.dx, m.dv = DerivativeVar(m.x), DerivativeVar(m.v)
    m.ode_x = pe.Constraint(m.t, rule=lambda m, t: m.dx[t] == m.v[t])
    m.ode_v = pe.Constraint(m.t, rule=lambda m, t: m.dv[t] == m.u[t])
    m.x[0].fix(0)
    m.v[0].fix(0)
    m.x[1].fix(1)
    m.v[1].fix(0)
    if with_cost:  # ∫ 1 dt is the total time: the Lagrange term is weighted by T_k
        m.time = Integral(m.t, wrt=m.t, rule=lambda m, t: 1.0 + 0.0 * m.u[t])
        m.obj = pe.Objective(expr=m.time)
    return m


@pytest.mark.parametrize("scheme,ncp", EXACT_SCHEMES)
def test_pyomo_free_final_time_by_integral(ipopt, scheme, ncp):
    """Minimum time as a Lagrange term ∫1 dt, which the transformation weights by T."""
    m = double_integrator_model(with_cost=True)
    seq = apply(m, modes=[Mode()], nfe_per_mode=10, scheme=scheme, ncp=ncp)
    run = run_ipopt(m, {"tol": 1e-10})
    assert run.status == "optimal"
    assert seq.durations() == pytest.approx([2.0], abs=1e-6)
    assert run.objective == pytest.approx(2.0, abs=1e-6)


# -- case (a): modes as sides of complementarity pairs --------------------------------------------------
def sign_split_model():
    """ẋ = u⁺ - u⁻ with 0 ≤ u⁺ ⊥ u⁻ ≥ 0, u± ≤ 1: forward then backward."""
    m = pe.ConcreteModel()
    m.t = ContinuousSet(bounds=(0, 1))
    m.x = pe.Var(m.t)
    m.up = pe.Var(m.t, bounds=(0, 1))
    m.um = pe.Var(m.t, bounds=(0, 1))
    m.dx = DerivativeVar(m.x)
    m.ode = pe.Constraint(m.t, rule=lambda m, t: m.dx[t] == m.up[t] - m.um[t])
    m.cc = Complementarity(m.t, rule=lambda m, t: complements(m.up[t] >= 0, m.um[t] >= 0))
    m.x[0].fix(0)
    m.x[1].fix(0.5)
    return m


@pytest.mark.parametrize("scheme,ncp", [("radau", 1), ("legendre", 1)])
def test_pyomo_sides_forward_then_backward(ipopt, scheme, ncp):
    m = sign_split_model()
    seq = apply(m, modes=[{"cc": 2}, {m.cc: 1}], nfe_per_mode=4, scheme=scheme, ncp=ncp, time_cost=1.0)
    assert not list(m.component_objects(Complementarity))  # no complementarity left
    m.x[0.5].fix(1.0)  # the model is plain Pyomo now: pin the state at the switch (0 → 1 → 0.5)
    run = run_ipopt(m, {"tol": 1e-10})
    assert run.status == "optimal"
    assert seq.durations() == pytest.approx([1.0, 0.5], abs=1e-6)
    assert max(seq.residual()) <= 1e-8
    for t in m.t:
        forced = m.um[t] if seq.mode_of(t) == 0 else m.up[t]
        assert forced.lb == forced.ub == 0.0


def test_pyomo_sides_per_index():
    """A Complementarity indexed by (t, j) with one side per j, and expression sides."""
    m = pe.ConcreteModel()
    m.t = ContinuousSet(bounds=(0, 2))
    m.a = pe.Var(m.t, [0, 1], bounds=(0, None))
    m.b = pe.Var(m.t, [0, 1])
    m.cc = Complementarity(m.t, [0, 1], rule=lambda m, t, j: complements(m.a[t, j] >= 0, 2 * m.b[t, j] - 1 >= 0))
    seq = apply(m, modes=[{"cc": {0: 1, 1: 2}}, {"cc": 2}], nfe_per_mode=2)
    for t in m.t:
        k = seq.mode_of(t)
        assert (m.a[t, 0].ub == 0.0) == (k == 0)  # side 1 of j = 0 in mode 0: a = 0 by its bounds
    forced = [c.body for c in seq.block.forced.values()]
    assert len(forced) == 3 + 2 * 2  # 2b - 1 = 0 as a row: j = 1 at the 3 mode-0 points, both j at the 2 others
    assert len(seq.pairs) == 2 * len(m.t)


def _pair_residual(res, problem) -> float:
    var1, flag1, var2, flag2 = problem.get_complementarity_info()
    lb, ub = problem.bounds(0)
    y = res.algebraic.filter(regex=r"^y\d+$").to_numpy()
    n = 2 * problem.n_d
    worst = 0.0
    for a, fa, b, fb in zip(var1, flag1, var2, flag2):
        G = ub[n + a] - y[:, a] if fa else y[:, a] - lb[n + a]
        H = ub[n + b] - y[:, b] if fb else y[:, b] - lb[n + b]
        worst = max(worst, float(np.max(np.abs(np.minimum(G, H)))))
    return worst


@pytest.fixture(scope="module")
def slipping_sequence(ipopt):
    """Stick → slip (f_t = μ f_n, ṗ⁺ ≥ 0) → stick on the §6.8 model, Σ T_k = 10 s as there."""
    problem = PlanarPusherSlipping()
    modes = [Mode(sides=STICK, name="stick"), Mode(sides=SLIP_UP, name="slip"), Mode(sides=[2, 2])]
    mtr = transcribe_modes(
        problem,
        modes,
        nfe_per_mode=[34, 33, 33],
        total_duration=10.0,
        duration_bounds=(0.01, 10.0),
        duration_init=10.0 / 3,
    )
    assert mtr.block.component("cc") is None  # the pairs became forced sides
    return problem, prc.solve(mtr, options={"tol": 1e-8})


SLIPPING_REFERENCE = 10.59652327  # spec §6.8 / Appendix A: the reference's complementarity optimum


def test_slipping_stick_slip_stick(slipping_sequence):
    problem, res = slipping_sequence
    assert res.status == "optimal"
    assert sum(res.info["durations"]) == pytest.approx(10.0, rel=1e-10)
    # the complementarity of the original model holds at every collocation point (up to Ipopt's tol 1e-8
    # and bound_relax_factor 1e-8)
    assert _pair_residual(res, problem) <= 1e-7
    # a fixed sequence is a restriction of the MPCC with the same end conditions, so it cannot do better than
    # the complementarity optimum (the grids differ — 100 elements each — so this is a consistency check,
    # with a wide margin here: J ≈ 23.0 against 10.6)
    assert res.objective >= SLIPPING_REFERENCE * (1 - 1e-3)
    # and the value itself (measured twice, identical; durations 8.7125, 1.2222, 0.0652 s)
    assert res.objective == pytest.approx(23.03214525, rel=1e-6)
    slip = res.algebraic[res.algebraic["mode"] == 1]
    assert (slip["y1"].abs() <= 1e-7).all()  # on the cone edge while slipping


def test_slipping_sequence_no_better_than_our_mpcc(slipping_sequence):
    from pyomo_robocop.solve import mpcc

    problem, res = slipping_sequence
    tr = prc.transcribe(PlanarPusherSlipping(), scheme="radau", ncp=1)
    cc = mpcc.solve_ocp_mpcc(tr, "scholtes_sum", rule="barrier", options={"tol": 1e-6}, progress=False)
    assert cc.status == "optimal"
    assert res.objective >= cc.objective * (1 - 1e-3)


# -- bad input ------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"modes": []}, "modes is empty"),
        ({"modes": [{5: 1}]}, "pair 5 does not exist"),
        ({"modes": [{0: 3, 1: 2}]}, "side 3"),
        ({"modes": [{0: 0, 1: 2}]}, "side 0"),
        ({"modes": [{0: 2}]}, r"leaves pair\(s\) \[1\]"),
        ({"modes": [STICK], "duration_bounds": (0.0, 5.0)}, "must be a finite number > 0"),
        ({"modes": [STICK], "duration_bounds": (-1.0, 5.0)}, "must be a finite number > 0"),
        ({"modes": [STICK], "duration_bounds": (6.0, 5.0)}, r"lower bound 6.0 > upper bound 5.0"),
        ({"modes": [STICK, STICK], "duration_bounds": [(1, 2)]}, "1 entries for 2 modes"),
        ({"modes": [STICK], "duration_init": 50.0, "duration_bounds": (1, 10)}, "outside its bounds"),
        ({"modes": [STICK], "nfe_per_mode": 0}, "expected an integer >= 1"),
        ({"modes": [Mode(sides=STICK, constraints=["x"])]}, "for a user class use 'residuals'"),
    ],
)
def test_user_class_bad_input(kwargs, message):
    with pytest.raises(ModeError, match=message):
        transcribe_modes(PlanarPusherSlipping(), **kwargs)


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"modes": []}, "modes is empty"),
        ({"modes": None}, "must be a list of modes"),
        ({"modes": [{"nope": 1}]}, "'nope' is not a Complementarity component"),
        ({"modes": [{"cc": 3}]}, "side 3"),
        ({"modes": [{}]}, "gives no side for cc"),
        ({"modes": [{"cc": 1}], "duration_bounds": (0, 1)}, "must be a finite number > 0"),
        ({"modes": [{"cc": 1}], "duration_bounds": (2, 1)}, "lower bound 2.0 > upper bound 1.0"),
        ({"modes": [Mode(sides={"cc": 1}, constraints=["missing"])]}, "'missing' is not a Constraint"),
        ({"modes": [Mode(sides={"cc": 1}, bounds={"x": (2, 1)})]}, "lower 2 > upper 1"),
    ],
)
def test_pyomo_bad_input(kwargs, message):
    with pytest.raises(ModeError, match=message):
        apply(sign_split_model(), **kwargs)


def test_pyomo_refuses_discretised_model():
    m = sign_split_model()
    m.del_component(m.cc)
    pe.TransformationFactory("dae.collocation").apply_to(m, nfe=4)
    with pytest.raises(ModeError, match="already discretised"):
        apply(m, modes=[Mode()])


# -- one core, two adapters: options, spelling, records -------------------------------------------------------
class SingleIntegrator:
    """ẋ = u with the physical rate bound |ẋ| ≤ 0.5, 0 → 1: minimum time exactly 2 on any grid."""

    def get_info(self):
        return 1, 0, 1, 0, 0, 10, np.linspace(0.0, 1.0, 11), 0, 0

    def bounds(self, t):
        return np.array([-5.0, -0.5, -INF]), np.array([5.0, 0.5, INF])

    def initialpoint(self, t):
        return np.zeros(1), np.zeros(1), np.zeros(0), np.zeros(1)

    def initialcondition(self):
        return np.zeros(1)

    def bounds_finaltime(self):
        return np.ones(1), np.ones(1)

    def objective(self, t, x, xdot, y, u, params):
        return 0.0

    def constraint(self, c, t, x, xdot, y, u, params):
        c[0] = xdot[0] - u[0]


def single_integrator_model(length: float):
    m = pe.ConcreteModel()
    m.t = ContinuousSet(bounds=(0, length))
    m.x, m.u = pe.Var(m.t), pe.Var(m.t)
    m.dx = DerivativeVar(m.x, bounds=(-0.5, 0.5))
    m.ode = pe.Constraint(m.t, rule=lambda m, t: m.dx[t] == m.u[t])
    m.x[0].fix(0)
    m.x[length].fix(1)
    return m


def test_physical_rate_bounds_on_both_paths(ipopt):
    """|ẋ| ≤ 0.5 over a distance 1 takes T = 2 exactly: for the class (rows lb·T ≤ dx/dτ ≤ ub·T, linear) and on a
    time set of length 4 (w = 4, where the scaled bound |dx/ds| ≤ 0.5 alone would not bind; rows on the rate)."""
    mtr = transcribe_modes(SingleIntegrator(), [Mode()], time_cost=1)
    res = prc.solve(mtr, options={"tol": 1e-10})
    assert res.status == "optimal"
    assert res.info["durations"] == pytest.approx([2.0], abs=1e-7)
    rows = mtr.sequence.block.rate_bounds
    assert len(rows) == 2 * 10  # lb and ub at each of the 10 collocation points
    assert all(r.body.polynomial_degree() == 1 for r in rows.values())

    m = single_integrator_model(4.0)
    seq = apply(m, modes=[Mode()], nfe_per_mode=10, time_cost=1.0)
    assert len(seq.block.rate_bounds) == 2 * len(m.t)  # the DerivativeVar's bounds, at every point
    assert m.dx[4.0].lb is None and m.dx[4.0].ub is None  # moved from dx/ds onto the physical rate
    assert run_ipopt(m, {"tol": 1e-10}).status == "optimal"
    assert seq.durations() == pytest.approx([2.0], abs=1e-7)


@pytest.mark.parametrize("linear", [True, False])
def test_core_rate_rows_bound_the_physical_rate(linear):
    """Both forms of add_rate_bounds hold exactly where |(w/T)·d| ≤ 0.5: w = 4, T = 2 gives |d| ≤ 0.25."""
    m = pe.ConcreteModel()
    m.d = pe.Var()
    durations = check_durations(1, None, 2.0)
    seq = add_mode_sequence(m, {0: (0.0, 0)}, Schedule(("only",), width=4.0), [Mode()], durations)
    add_rate_bounds(seq, [("d", 0, m.d, -0.5, 0.5, 1)], linear=linear)
    assert seq.rate_keys == [("d", "lb"), ("d", "ub")]

    def holds(d):
        m.d.set_value(d)
        return all(min(r.lslack(), r.uslack()) >= -1e-12 for r in seq.block.rate_bounds.values())

    assert holds(0.25) and holds(-0.25) and holds(0.0)
    assert not holds(0.2501) and not holds(-0.2501)
    assert all((r.body.polynomial_degree() == 1) == linear for r in seq.block.rate_bounds.values())


@pytest.mark.parametrize("scheme,ncp", EXACT_SCHEMES)
def test_running_cost_rule_is_the_integral_over_physical_time(ipopt, scheme, ncp):
    """running_cost=(m, t) -> 1 without any objective is minimum time, as the Integral ∫ 1 dt is."""
    m = double_integrator_model()
    seq = apply(m, modes=[Mode()], nfe_per_mode=10, scheme=scheme, ncp=ncp, running_cost=lambda m, t: 1.0)
    assert seq.block.objective.expr is not None  # the model had no objective: the running cost is it
    run = run_ipopt(m, {"tol": 1e-10})
    assert run.status == "optimal"
    assert seq.durations() == pytest.approx([2.0], abs=1e-6)
    assert pe.value(seq.block.running_cost) == pytest.approx(sum(seq.durations()), rel=1e-10)  # ∫ 1 dt = Σ T_k


def test_transcribe_spelling_of_the_scheme_is_accepted():
    m = double_integrator_model()
    apply(m, modes=[Mode()], nfe_per_mode=3, roots="legendre", ncolloc=2)
    info = m.t.get_discretization_info()
    assert info["scheme"] == "LAGRANGE-LEGENDRE" and info["ncp"] == 2
    with pytest.raises(ModeError, match="name one option"):
        apply(double_integrator_model(), modes=[Mode()], roots="legendre", scheme="radau")


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"nfe_per_mode": 0}, "nfe_per_mode"),
        ({"nfe_per_mode": [2, 1.5]}, "integers >= 1"),
        ({"rate_bounds": "both"}, "rate_bounds"),
        ({"time_cost": -1.0}, "time_cost"),
        ({"total_duration": 0.0}, "total_duration"),
        ({"duration_bounds": [1, 2, 3]}, r"list of \(lb, ub\)"),
        ({"running_cost": 1.0}, "running_cost"),
        ({"ncp": 7}, "ncp"),
        ({"no_such_option": 1}, "no_such_option"),
    ],
)
def test_pyomo_options_are_checked_at_the_call(kwargs, message):
    """Every option has a domain: a bad value fails in apply_to, as a ModeError naming the option."""
    with pytest.raises(ModeError, match=message):
        apply(double_integrator_model(), **{"modes": [Mode()], **kwargs})


def test_elements_per_mode_is_the_deprecated_spelling_of_nfe_per_mode():
    with pytest.warns(DeprecationWarning, match="use nfe_per_mode"):
        old = transcribe_modes(DoubleIntegrator(), [ACCELERATE, DECELERATE], elements_per_mode=[3, 5])
    new = transcribe_modes(DoubleIntegrator(), [ACCELERATE, DECELERATE], nfe_per_mode=[3, 5])
    assert old.sizes.T == new.sizes.T == 8
    assert list(old.element_mode) == list(new.element_mode) == [0] * 3 + [1] * 5
    with pytest.raises(ModeError, match="give nfe_per_mode only"):
        transcribe_modes(DoubleIntegrator(), [Mode()], nfe_per_mode=2, elements_per_mode=2)


def test_records_live_in_the_blocks_private_data():
    m = sign_split_model()
    seq = apply(m, modes=[{"cc": 2}, {"cc": 1}], nfe_per_mode=2)
    assert ms.get_mode_sequence(m) is seq and seq.block is m._robocop_modes
    assert not hasattr(m, "_robocop_mode_sequence")
    assert seq.removed == ["cc"] and seq.time_set is m.t
    with pytest.raises(ModeError, match="already transformed"):
        apply(m, modes=[{"cc": 2}])

    mtr = transcribe_modes(DoubleIntegrator(), [Mode()], time_cost=1)
    assert ms.get_mode_sequence(mtr.block) is mtr.sequence  # the class adapter's record, same core
    assert mtr.durations == [mtr.block.p[0]]
    assert set(mtr.sequence.points.values()) >= {(0.0, 0), (1.0, 0)}


def test_transcribe_modes_refuses_a_class_with_objects():
    class WithObjects(DoubleIntegrator):
        def get_objects_info(self):
            return 1, [True], [1]

    with pytest.raises(ModeError, match="get_objects_info"):
        transcribe_modes(WithObjects(4), [ACCELERATE, DECELERATE])
