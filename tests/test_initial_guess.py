"""Issue 17 item 3: guesses as numbers, arrays or functions of time, and warm starts from a previous Result
(any grid; with the multipliers where the grid is the same)."""

import numpy as np
import pyomo.environ as pe
import pytest

import pyomo_robocop as prc
from pyomo_robocop.solve.initial_guess import guess_from_result, variable_points
from pyomo_robocop.testing.ocps import double_integrator, pendulum_ocp, vbp_ocp


def _pendulum(T=40, **init):
    return pendulum_ocp(T=T, tf=2.0, **init)


def _values(tr, kind, i):
    variables, grid = variable_points(tr, kind, i)
    return np.array([v.value for v in variables]), grid


# -- init= ---------------------------------------------------------------------------------------------------
def test_a_function_of_time_is_set_at_every_point():
    tr = _pendulum(T=8, theta=lambda t: np.pi * t / 2, tau=np.cos).transcribe("legendre", 2)
    theta, times = _values(tr, "x", 0)
    assert times[-1] == 2.0 and len(times) == 8 * 3 + 1  # Legendre-2: element starts, 2 points, the end
    assert np.array_equal(theta[1:], np.pi * times[1:] / 2)  # x(t_0) is the fixed start 0
    assert theta[0] == 0.0
    tau, ctimes = _values(tr, "u", 0)
    assert np.array_equal(tau, np.cos(ctimes))


def test_arrays_over_the_nodes_or_over_the_points():
    T = 10
    nodes = np.linspace(0.0, 2.0, T + 1)
    per_point = np.arange(2 * T, dtype=float)  # Radau-2: two collocation points per element
    tr = _pendulum(T=T, omega=nodes**2, tau=per_point).transcribe("radau", 2)
    omega, times = _values(tr, "x", 1)
    assert np.allclose(omega[1:], np.interp(times[1:], nodes, nodes**2), rtol=1e-15)  # linear between nodes
    assert np.array_equal(_values(tr, "u", 0)[0], per_point)
    # the direct layout's copies x_{e,0} take their node's value
    assert tr.block.x[3, 0, 1].value == pytest.approx(nodes[3] ** 2, rel=1e-15)


def test_a_free_final_time_guess_is_in_physical_time():
    ocp = prc.OCP(T=4, tf=(1.0, 5.0), tf_init=4.0)
    ocp.state("x", start=0.0, init=lambda t: t)
    ocp.control("u", init=np.array([1.0, 2.0, 3.0, 4.0, 5.0]))  # T+1 node values at t = 0, 1, 2, 3, 4
    ocp.set_der("x", lambda v: v.u)
    ocp.add_objective(terminal=lambda v: v.tf)
    tr = ocp.transcribe()
    assert list(_values(tr, "x", 0)[0]) == [0.0, 1.0, 2.0, 3.0, 4.0]  # t = 4·τ at τ = 0, ¼, ½, ¾, 1
    assert list(_values(tr, "u", 0)[0]) == [2.0, 3.0, 4.0, 5.0]  # Radau-1: the elements' ends
    assert tr.final_time_var.value == 4.0


@pytest.mark.parametrize(
    "init,message",
    [
        (np.ones(7), r"theta: init has 7 values; give T\+1 = 11 \(one per node t_0 … t_T\) or 11"),
        (lambda t: np.nan, r"theta: init\(0\) = nan must be a finite number"),
        (lambda t: 1 / (t - 0.2), r"theta: init: the guess raised ZeroDivisionError at t = 0.2"),
        ("x", r"state 'theta': init = 'x' must be a number, a 1-D array over the grid or a function of time"),
        ([1.0, np.inf], r"state 'theta': init: entry 1 is not a finite number"),
        (np.ones((2, 2)), r"must be a number, a 1-D array"),
    ],
)
def test_bad_guesses_name_the_variable(init, message):
    with pytest.raises(prc.ProblemError, match=message):
        _pendulum(T=10, theta=init).transcribe()


def test_a_per_point_array_for_another_scheme_names_the_lengths():
    with pytest.raises(prc.ProblemError, match=r"tau: init has 10 values; give T\+1 = 11 .* or 20"):
        _pendulum(T=10, tau=np.ones(10)).transcribe("radau", 2)


# -- solve(initial_guess=<Result>) -----------------------------------------------------------------------
TIGHT = {"tol": 1e-10}  # both solves converge far below the 1e-8 the objectives are compared at


def test_a_warm_start_from_the_same_grid_needs_fewer_iterations():
    cold = _pendulum().solve(options=TIGHT)
    assert cold.status == "optimal" and isinstance(cold.info["multipliers"].dual, np.ndarray)
    warm = _pendulum().solve(options=TIGHT, initial_guess=cold)
    assert warm.status == "optimal", warm.message
    assert warm.iterations < cold.iterations  # measured 4 against 14
    assert warm.objective == pytest.approx(cold.objective, rel=1e-8)


def test_a_saved_result_warm_starts_with_its_multipliers(tmp_path):
    cold = _pendulum().solve(options=TIGHT)
    back = prc.Result.load(cold.save(tmp_path / "cold.json"))
    warm = _pendulum().solve(options=TIGHT, initial_guess=back)
    assert warm.iterations < cold.iterations and warm.objective == pytest.approx(cold.objective, rel=1e-8)


def test_a_coarser_result_is_interpolated_onto_the_new_grid():
    coarse = _pendulum(T=10).solve()
    ocp = _pendulum(T=40)
    tr = ocp.transcribe("legendre", 2)
    carried = guess_from_result(tr, coarse)
    assert carried is False  # another grid: the primal point only
    theta, times = _values(tr, "x", 0)
    expected = np.interp(times, coarse.states.index.to_numpy(), coarse.states["theta"].to_numpy())
    assert np.allclose(theta[1:], expected[1:], rtol=0, atol=1e-15)
    res = ocp.solve("legendre", 2, initial_guess=coarse)
    fresh = _pendulum(T=40).solve("legendre", 2)
    assert res.status == fresh.status == "optimal"
    assert res.objective == pytest.approx(fresh.objective, rel=1e-6)


def test_a_free_final_time_result_guesses_a_finer_grid():
    coarse = double_integrator(T=10).solve()
    fine = double_integrator(T=82)
    tr = fine.transcribe()
    guess_from_result(tr, coarse)
    assert tr.final_time_var.value == coarse.parameters["tf"]
    x, times = _values(tr, "x", 0)  # placed at t_f(coarse)·τ
    tf = coarse.parameters["tf"]
    assert np.allclose(x, np.interp(times * tf, coarse.states.index, coarse.states["x"]), atol=1e-15)
    res = fine.solve(initial_guess=coarse)
    assert res.status == "optimal" and res.parameters["tf"] == pytest.approx(2.0, rel=1e-5)


def test_a_problem_with_pairs_starts_from_a_result():
    coarse = vbp_ocp(T=10).solve()
    res, fresh = vbp_ocp(T=20).solve(initial_guess=coarse), vbp_ocp(T=20).solve()
    assert res.status == fresh.status == "optimal"
    assert res.objective == pytest.approx(fresh.objective, rel=1e-6)


# -- keywords ------------------------------------------------------------------------------------------------
def test_unknown_keywords_are_type_errors_naming_them():
    ocp = _pendulum(T=5)
    with pytest.raises(TypeError, match=r"OCP.solve\(\) got unexpected keyword argument\(s\) 'init'"):
        ocp.solve(init=None)
    with pytest.raises(TypeError, match=r"'initial_gues', 'tole'"):
        ocp.solve(initial_gues=None, tole=1)


def test_delta_loop_options_without_pairs_say_so():
    with pytest.raises(prc.ProblemError, match=r"rule are options of the δ loop, which runs only for problems"):
        _pendulum(T=5).solve(rule="linear")


def test_the_ocp_model_keeps_its_multipliers():
    res = _pendulum(T=5).solve()
    m = res.info["multipliers"]
    tr = _pendulum(T=5).transcribe()
    n_rows = sum(1 for _ in tr.model.component_data_objects(pe.Constraint, active=True))
    assert len(m.dual) == n_rows and np.isfinite(m.dual).all()
