"""Issue 17 item 4: one transcribed model re-solved after its values change — same components, the .nl file
rewritten in its values only, each answer the fresh solve's."""

import numpy as np
import pyomo.environ as pe
import pytest

import pyomo_robocop as prc
from pyomo_robocop.solve.executable import find_ipopt
from pyomo_robocop.solve.server import find_server
from pyomo_robocop.testing.ocps import double_integrator, pendulum_ocp, vbp_ocp
from pyomo_robocop.testing.smooth import InvertedPendulum

# how a re-solve reaches Ipopt: values sent to the live process of the persistent driver (where make built it),
# else the .nl rewritten in its value segments; either way the structure is written once
LATER = "live" if find_server(find_ipopt()) else "cached"
REL = 1e-7  # both converge to Ipopt's tol = 1e-6 from different starts; measured 4e-9 apart


def _pendulum(T=40, start=0.0, tau=10.0, damping=0.01):
    return pendulum_ocp(T=T, tf=2.0, theta0=start, tau_max=tau, damping=damping)


def _structure(model):
    return [id(v) for v in model.component_data_objects(pe.Var)] + [
        id(c) for c in model.component_data_objects(pe.Constraint)
    ]


def test_a_new_initial_state_gives_the_fresh_solve_on_the_same_model():
    solver = _pendulum().solver()
    first = solver.solve()
    model, structure = solver.model, _structure(solver.model)
    for theta0 in (0.3, -0.2, 0.5):
        solver.set_initial_state([theta0, 0.0])
        res = solver.solve()
        fresh = _pendulum(start=theta0).solve()
        assert res.status == fresh.status == "optimal", res.message
        assert res.objective == pytest.approx(fresh.objective, rel=REL)
        assert res.states["theta"].iloc[0] == theta0
        assert res.iterations < first.iterations  # warm-started: measured 6–7 against 11
    assert solver.model is model and _structure(solver.model) == structure  # no component rebuilt
    assert solver.nl_writes == {"full": 1, LATER: 3}  # the .nl structure written once
    assert solver.solves == 4 and solver.last is res


def test_parameters_and_bounds_change_between_solves():
    solver = _pendulum().solver()
    solver.solve()
    solver.set_parameter("damping", 0.5)
    solver.set_bounds("tau", -5.0, 5.0)
    res = solver.solve()
    fresh = _pendulum(tau=5.0, damping=0.5).solve()
    assert res.status == "optimal" and res.objective == pytest.approx(fresh.objective, rel=REL)
    assert res.parameters["damping"] == 0.5 and res.controls["tau"].abs().max() <= 5.0 + 1e-8
    assert solver.nl_writes["full"] == 1


def _bounds(solver):
    return [(v.lb, v.ub, v.value) for v in solver.model.component_data_objects(pe.Var)]


@pytest.mark.parametrize(
    "change,message",
    [
        (lambda s: s.set_initial_state([0.1]), r"1 values for 2 states \(theta, omega\)"),
        (lambda s: s.set_initial_state([0.1, np.nan]), r"set_initial_state: omega = nan must be a finite number"),
        (lambda s: s.set_initial_state({"theta": 0.1, "phi": 1}), r"\['phi'\] are not states"),
        (lambda s: s.set_initial_state("up"), r"'up' must be 2 numbers"),
        (lambda s: s.set_bounds("tau", 1.0, -1.0), r"set_bounds\('tau'\): lb = 1.0 > ub = -1.0"),
        (lambda s: s.set_bounds("tau", np.nan, 1.0), r"set_bounds\('tau'\): lb = nan must be a number"),
        (lambda s: s.set_bounds("theta", 0, 1), r"'theta' is a state; a resolver changes the initial state"),
        (lambda s: s.set_parameter("mass", 1.0), r"'mass' is not a control, algebraic variable or parameter"),
    ],
)
def test_bad_input_raises_and_leaves_the_model_as_it_was(change, message):
    solver = _pendulum(T=5).solver()
    before = _bounds(solver)
    with pytest.raises(prc.ProblemError, match=message):
        change(solver)
    assert _bounds(solver) == before


def test_a_class_problem_and_a_free_final_time():
    # the class protocol: prc.Resolver over prc.transcribe(...)
    solver = prc.Resolver(prc.transcribe(InvertedPendulum(T=40)))
    assert solver.solve().objective == pytest.approx(
        prc.solve(prc.transcribe(InvertedPendulum(T=40))).objective, rel=REL
    )
    # minimum time from x(0) = 0.5 to rest at 1: t_f = 2·sqrt(0.5), exact on an even T (the example's note)
    solver = double_integrator(T=40).solver()
    assert solver.solve().parameters["tf"] == pytest.approx(2.0, rel=1e-5)
    solver.set_initial_state({"x": 0.5})
    res = solver.solve()
    assert res.status == "optimal" and res.parameters["tf"] == pytest.approx(2 * np.sqrt(0.5), rel=1e-5)
    assert solver.nl_writes == {"full": 1, LATER: 1}


def test_a_problem_with_pairs_reruns_the_delta_loop():
    solver = vbp_ocp(T=20).solver()
    assert solver.solve().status == "optimal"
    solver.set_initial_state([-0.5])
    res, fresh = solver.solve(), vbp_ocp(T=20, x0=-0.5).solve()
    assert res.status == fresh.status == "optimal", res.message
    assert res.info["residual"] <= 1e-8 and res.objective == pytest.approx(fresh.objective, rel=1e-6)


def test_the_resolver_checks_what_it_is_given():
    with pytest.raises(prc.ProblemError, match="Resolver takes a Transcription"):
        prc.Resolver(InvertedPendulum(T=5))
    with pytest.raises(prc.ProblemError, match="options of the δ loop"):
        prc.Resolver(prc.transcribe(InvertedPendulum(T=5)), rule="linear")
    with pytest.raises(TypeError, match=r"OCP.solver\(\) got unexpected keyword argument\(s\) 'warm'"):
        _pendulum(T=5).solver(warm=True)


def test_a_result_keeps_its_own_solution_after_later_solves():
    """A result's tables are made when first read, from the values taken at its solve: a later re-solve of the
    same model does not change them, and a result pickles with its tables."""
    import pickle

    solver = vbp_ocp(T=10).solver(progress=False)
    first = solver.solve()
    model_values = [v.value for v in solver.model.component_data_objects(pe.Var)]
    solver.set_initial_state([0.8])
    second = solver.solve()
    assert first.states["x"].iloc[0] == 1.0 and second.states["x"].iloc[0] == 0.8
    assert not np.allclose(first.controls.to_numpy(), second.controls.to_numpy())
    assert [v.value for v in solver.model.component_data_objects(pe.Var)] != model_values
    table = first.complementarity
    assert list(table.columns) == ["pair", "a", "b", "product", "min", "element", "point"]
    assert (table["product"] - table["a"] * table["b"]).abs().max() == 0.0
    assert table["min"].abs().max() < 1e-6  # optimal: every pair complementary
    smooth = _pendulum(T=10).solve()
    copy = pickle.loads(pickle.dumps(smooth))
    for name in ("states", "derivatives", "algebraic", "controls", "parameters"):
        assert getattr(copy, name).equals(getattr(smooth, name)), name


def test_warm_resolves_keep_mumps_analysis_where_ipopt_has_the_option(ipopt):
    """A warm re-solve asks the package's Ipopt to keep MUMPS's analysis of the last solve of one structure
    (test_persistent_structure.py shows it is kept); an Ipopt without the option gets Ipopt's warm start only."""
    from pyomo_robocop.solve.executable import option_catalogue
    from pyomo_robocop.solve.warm_start import WARM_RESOLVE, resolve_options

    options = resolve_options(ipopt)
    known = "mumps_keep_analysis" in (option_catalogue(ipopt) or {})
    assert options == {**WARM_RESOLVE, **({"mumps_keep_analysis": "yes"} if known else {})}
    solver = _pendulum(T=20).solver()
    for theta0 in (0.0, 0.2, -0.1):  # the later two re-solve live with the analysis kept
        solver.set_initial_state([theta0, 0.0])
        res, fresh = solver.solve(), _pendulum(T=20, start=theta0).solve()
        assert res.status == fresh.status == "optimal" and res.objective == pytest.approx(fresh.objective, rel=REL)
