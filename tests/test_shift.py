"""Resolver.shift: the receding horizon's next start moved in place (pyomo_robocop/solve/shift.py) — the start
``solve(initial_guess=shifted(last, k·h))`` makes through a Result, without the Result's tables."""

from __future__ import annotations

import numpy as np
import pytest
from test_persistent import server  # noqa: F401  (the fixture)

import pyomo_robocop as prc
from pyomo_robocop.control.mpc import shifted
from pyomo_robocop.problem import ProblemError
from pyomo_robocop.testing.ocps import pendulum_ocp


def _pair():
    return [pendulum_ocp(T=16, tf=2.0).solver() for _ in range(2)]


@pytest.mark.parametrize("load", [True, False])
@pytest.mark.parametrize("elements", [1, 3])
def test_a_shift_starts_where_the_shifted_result_does(server, load, elements):  # noqa: F811
    moving, guessing = _pair()
    h = 2.0 / 16
    last = [s.solve() for s in (moving, guessing)][1]
    for theta0 in (0.2, -0.1):
        for s in (moving, guessing):
            s.set_initial_state([theta0, 0.0])
        moving.shift(elements)
        a = moving.solve(load_solutions=load)
        b = guessing.solve(initial_guess=shifted(last, elements * h))
        last = b
        assert a.status == b.status == "optimal" and a.iterations == b.iterations
        assert a.objective == pytest.approx(b.objective, rel=1e-10)
        np.testing.assert_allclose(a.states.to_numpy(), b.states.to_numpy(), rtol=1e-8, atol=1e-10)
    for s in (moving, guessing):
        s.close()


def test_a_shift_moves_the_trajectories_and_keeps_the_initial_state():
    solver = pendulum_ocp(T=8, tf=2.0).solver(persistent=False)
    res = solver.solve()
    solver.set_initial_state([0.3, 0.0])
    solver.shift(2)
    theta = [v.value for v in solver.transcription.state_vars(solver.transcription.points[0])]
    assert theta == [0.3, 0.0]  # held by its bounds: not moved
    states = res.states["theta"].to_numpy()
    tr = solver.transcription
    now = np.array([tr.state_vars(pt)[0].value for pt in tr.points])
    np.testing.assert_array_equal(now[1:-2], states[3:])  # two elements (one point each) earlier
    assert (now[-2:] == states[-1]).all()  # past the end: the last point's


def test_a_shift_needs_whole_elements_of_one_width():
    solver = pendulum_ocp(T=8, tf=2.0).solver(persistent=False)
    solver.solve()
    with pytest.raises(ProblemError, match="whole number"):
        solver.shift(0)
    ocp = prc.OCP([0.0, 0.2, 0.5, 1.2, 2.0])
    ocp.state("x", start=1.0)
    ocp.control("u")
    ocp.set_der("x", lambda v: -v.x + v.u)
    ocp.add_objective(running=lambda v: v.x**2 + v.u**2)
    uneven = ocp.solver(persistent=False)
    uneven.solve()
    with pytest.raises(ProblemError, match="equal elements"):
        uneven.shift(1)
