"""A live re-solve's request guessed and checked while ipopt solves (pyomo_robocop/solve/live_guess.py).

Each case runs two resolvers through the same changes, one guessing (the default) and one checking first
(``speculate = False``): their answers must be the same numbers, bit for bit, also when the guess was wrong —
a bound set behind the resolver's back, a start suffix set by hand, a variable fixed — and each wrong guess is
counted as ``missed`` (its reply dropped, the request sent again).
"""

from __future__ import annotations

import numpy as np
import pyomo.environ as pe
import pytest
from test_persistent import fresh, server  # noqa: F401  (the fixture)

from pyomo_robocop.problem import ProblemError
from pyomo_robocop.solve.executable import find_ipopt
from pyomo_robocop.solve.initial_guess import variable_points
from pyomo_robocop.solve.server import IpoptServer
from pyomo_robocop.testing.ocps import pendulum_ocp, vbp_ocp


def _twins():
    """Two resolvers of one 16-element pendulum: ``guessing`` (the default) and ``checking``."""
    guessing, checking = (pendulum_ocp(T=16, tf=2.0).solver(options=fresh(find_ipopt())) for _ in range(2))
    checking._cache.speculate = False
    return guessing, checking


def _same(a, b) -> None:
    assert (a.status, a.iterations, a.objective) == (b.status, b.iterations, b.objective)
    np.testing.assert_array_equal(a.states.to_numpy(), b.states.to_numpy())
    np.testing.assert_array_equal(a.controls.to_numpy(), b.controls.to_numpy())


def _both(solvers, change=None):
    for s in solvers:
        if change is not None:
            change(s)
    return [s.solve() for s in solvers]


def test_guessed_resolves_are_the_checked_ones_bit_for_bit(server):  # noqa: F811
    solvers = _twins()
    for k, theta0 in enumerate((0.0, 0.3, -0.2, 0.1, 0.25)):
        a, b = _both(solvers, lambda s, t=theta0: s.set_initial_state([t, 0.0]))
        _same(a, b)
        assert a.status == "optimal" and a.info["nl_write"] == ("full" if k == 0 else "live")
    a, b = _both(solvers, lambda s: s.set_bounds("tau", -4.0, 4.0))  # noted by the resolver: still guessed
    _same(a, b)
    assert a.controls["tau"].abs().max() <= 4.0 + 1e-8
    guessing, checking = solvers
    # the first re-solve after the cold first solve is checked first (nothing to carry was seen yet)
    assert guessing._cache.speculation == {"used": 4} and not checking._cache.speculation
    for s in solvers:
        s.close()


def _controls(s) -> list:
    return variable_points(s.transcription, "u", 0)[0]


def _bound_behind_the_back(s) -> None:
    s.set_initial_state([0.2, 0.0])
    for var in _controls(s):
        var.setub(3.0)  # not through set_bounds: the resolver does not know


def _dual_by_hand(s) -> None:
    s.set_initial_state([0.1, 0.0])
    row = next(iter(s.model.dual))
    s.model.dual[row] = 0.5  # carried multipliers no longer the ones the last solve returned


def _variable_fixed(s) -> None:
    s.set_initial_state([0.15, 0.0])
    _controls(s)[2].fix(0.0)  # a new structure: the file is written again


@pytest.mark.parametrize("change", [_bound_behind_the_back, _dual_by_hand, _variable_fixed])
def test_a_wrong_guess_is_dropped_and_sent_again(server, change):  # noqa: F811
    solvers = _twins()
    _both(solvers, lambda s: s.set_initial_state([0.0, 0.0]))
    _both(solvers, lambda s: s.set_initial_state([0.3, 0.0]))
    a, b = _both(solvers, change)
    _same(a, b)
    guessing = solvers[0]._cache
    assert guessing.speculation["missed"] == 1
    if change is _variable_fixed:  # the checked request then finds the new structure: a full write
        assert a.info["nl_write"] == "full" and "variables (fixed" in guessing.last_reason
    else:
        assert a.info["nl_write"] == "live" and "guessed request dropped" in guessing.last_reason
    a, b = _both(solvers, lambda s: s.set_initial_state([-0.1, 0.0]))  # checked first after a miss, then ...
    _same(a, b)
    a, b = _both(solvers, lambda s: s.set_initial_state([0.05, 0.0]))  # ... guessed again
    _same(a, b)
    assert guessing.speculation["missed"] == 1 and guessing.speculation["used"] >= 1
    if change is _bound_behind_the_back:
        assert a.controls["tau"].max() <= 3.0 + 1e-8
    for s in solvers:
        s.close()


def test_what_runs_during_a_solve_fails_after_the_reply(server, ipopt):  # noqa: F811
    """An exception of ``during`` comes after the reply was read: the process is ready for the next request."""
    solver = pendulum_ocp(T=8, tf=2.0).solver()
    solver.solve()
    live: IpoptServer = solver._cache._server
    seen = []

    def fails() -> None:
        seen.append(live.alive)
        raise RuntimeError("checked and refused")

    x0 = np.zeros(live.n)
    bounds = (np.full(live.n, -np.inf), np.full(live.n, np.inf), np.zeros(live.m), np.zeros(live.m))
    with pytest.raises(RuntimeError, match="checked and refused"):
        live.solve("tol 1e-6\n", x0, bounds, during=fails)
    assert seen == [True] and live.alive and live.replies == 2
    assert solver.solve().status == "optimal" and live.starts == 1
    solver.close()


# -- load_solutions=False: the point kept out of the model ------------------------------------------------------
def _values(model) -> list:
    return [v.value for v in model.component_data_objects(pe.Var)]


def test_a_held_solution_is_the_loaded_one_and_leaves_the_model_alone(server):  # noqa: F811
    holding, loading = _twins()
    holding._cache.speculate = True
    for s in (holding, loading):
        s.solve()
    for k, theta0 in enumerate((0.3, -0.2, 0.1)):
        before = _values(holding.model)
        for s in (holding, loading):
            s.set_initial_state([theta0, 0.0])
        a, b = holding.solve(load_solutions=False), loading.solve()
        _same(a, b)
        assert a.info["loaded"] is False and b.info["loaded"] is True and a.info["nl_write"] == "live"
        np.testing.assert_array_equal(a.info["multipliers"].dual, b.info["multipliers"].dual)
        after = _values(holding.model)
        # untouched but for the new initial state the resolver set (its bounds and value)
        changed = [i for i, (u, w) in enumerate(zip(before, after)) if u != w]
        assert len(changed) <= 1, k
    a, b = (s.solve(load_solutions=k == 1) for k, s in enumerate((holding, loading)))  # held, bounds noted
    _same(a, b)
    holding.load_solution()
    assert _values(holding.model) == _values(loading.model)
    for name in ("dual", "ipopt_zL_out", "ipopt_zU_out"):
        held = {c.name: v for c, v in holding.model.component(name).items()}
        assert held == {c.name: v for c, v in loading.model.component(name).items()}, name
    for s in (holding, loading):
        s.close()


@pytest.mark.parametrize("then", ["loading", "set_bounds", "initial_guess", "fixed"])
def test_after_a_held_solution_every_way_on_is_the_loaded_one(server, then):  # noqa: F811
    holding, loading = _twins()
    holding._cache.speculate = True
    for s in (holding, loading):
        s.solve()
        s.set_initial_state([0.25, 0.0])
    first, _ = holding.solve(load_solutions=False), loading.solve()
    for s in (holding, loading):
        s.set_initial_state([-0.15, 0.0])
        if then == "set_bounds":
            s.set_bounds("tau", -3.5, 3.5)
        elif then == "fixed":
            _controls(s)[3].fix(0.0)
    kw = {"initial_guess": first} if then == "initial_guess" else {}
    a = holding.solve(load_solutions=then in ("loading", "initial_guess"), **kw)
    _same(a, loading.solve(**kw))
    if then == "fixed":
        assert a.info["nl_write"] == "full"
    holding.load_solution()
    assert _values(holding.model) == _values(loading.model)
    for s in (holding, loading):
        s.close()


def test_held_solutions_need_the_live_route_and_no_pairs(server):  # noqa: F811
    files = pendulum_ocp(T=8, tf=2.0).solver(persistent=False)
    files.solve()
    res = files.solve(load_solutions=False)
    assert res.status == "optimal" and res.info["loaded"] is True and res.info["nl_write"] == "cached"
    with pytest.raises(ProblemError, match="load_solutions=False is for problems without pairs"):
        vbp_ocp(T=10).solver().solve(load_solutions=False)
