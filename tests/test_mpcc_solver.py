"""The MPCC solver's interfaces: options checked once, presets, SolverFactory('robocop.mpcc'), strict-JSON results,
progress through logging, and max_time bounding each run.

The model is the corner MPCC min ½((x1-1)² + (x2-1)²), 0 ≤ x1 ⊥ x2 ≥ 0, whose solution from (0.9, 0.2) is
(1, 0) with J = 0.5 (closed form).
"""

from __future__ import annotations

import json
import logging
import math

import pyomo.environ as pe
import pytest
from pyomo.common.log import LoggingIntercept
from pyomo.mpec import Complementarity, complements
from pyomo.opt import SolverStatus, TerminationCondition

import pyomo_robocop as prc
from pyomo_robocop.solve import mpcc_step
from pyomo_robocop.solve.certificate import Certificate
from pyomo_robocop.solve.mpcc import solve_mpcc
from pyomo_robocop.solve.mpcc_options import REFERENCE_IPOPT, MpccOptionsError, mpcc_options
from pyomo_robocop.solve.solver import MpccSolver
from pyomo_robocop.transform.complementarity import ComplementarityError, get_relaxation


def corner_model() -> pe.ConcreteModel:
    """The corner MPCC (module docstring), started at (0.9, 0.2)."""
    m = pe.ConcreteModel()
    m.x = pe.Var([1, 2], bounds=(0, None), initialize={1: 0.9, 2: 0.2})
    m.f = pe.Objective(expr=sum(0.5 * (m.x[i] - 1) ** 2 for i in (1, 2)))
    m.cc = Complementarity(expr=complements(m.x[1] >= 0, m.x[2] >= 0))
    return m


# -- options --------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "bad",
    [
        {"delta0": math.nan},
        {"delta0": math.inf},
        {"delta0": 0.0},
        {"kappa": 1.0},
        {"theta": 1.0},
        {"tol": 0.0},
        {"rule": "quadratic"},
        {"stop": "never"},
        {"relaxation": "scholtes_typo"},
        {"max_outer": -1},
        {"step_options": 3},
        {"kappa": None},
        {"no_such_option": 1},
    ],
)
def test_a_bad_option_fails_before_the_model_is_touched(bad):
    m = corner_model()
    name = next(iter(bad))
    with pytest.raises(MpccOptionsError, match=name):
        solve_mpcc(m, **bad)
    assert get_relaxation(m) is None  # not transformed
    assert isinstance(MpccOptionsError("x"), prc.RobocopError) and isinstance(MpccOptionsError("x"), ValueError)


def test_presets_merge_ipopt_options_and_unknown_presets_fail():
    config = mpcc_options("pyrobocop_reference", options={"max_iter": 5}, delta_scale=2)
    assert config.options == {**REFERENCE_IPOPT, "max_iter": 5}
    assert (config.rule, config.delta0, config.delta_min, config.delta_scale) == ("barrier_in_run", 1.0, 1e-6, 2.0)
    assert config.polish is False and config.in_run_fallback is True
    assert mpcc_options().options == {}  # the loop adds DEFAULT_IPOPT beneath
    with pytest.raises(MpccOptionsError, match="pyrobocop_reference"):
        mpcc_options("pyrobocop")


def test_a_different_relaxation_for_a_transformed_model_is_an_error(ipopt):
    m = corner_model()
    pe.TransformationFactory("robocop.complementarity").apply_to(m, relaxation="penalty")
    with pytest.raises(ComplementarityError, match="relaxation='penalty'"):
        solve_mpcc(m, "scholtes")
    with pytest.raises(ComplementarityError, match="transform_options"):
        solve_mpcc(m, transform_options={"group_by": "all"})
    out = solve_mpcc(m, "penalty")  # its own relaxation, or none given: fine
    assert out.status == "optimal" and out.objective == pytest.approx(0.5, abs=1e-6)


# -- SolverFactory --------------------------------------------------------------------------------------
def test_solver_factory_solves_and_reports_optimal(ipopt):
    opt = pe.SolverFactory("robocop.mpcc")
    assert opt.available() and opt.license_is_valid() and opt.version() == ipopt.version
    m = corner_model()
    results = opt.solve(m, tol=1e-8)
    assert pe.check_optimal_termination(results)
    assert results.solver.status == SolverStatus.ok
    assert results.solver.termination_condition == TerminationCondition.optimal
    assert (pe.value(m.x[1]), pe.value(m.x[2])) == pytest.approx((1.0, 0.0), abs=1e-6)
    assert opt.last_result.objective == pytest.approx(0.5, abs=1e-6)
    assert results.problem.upper_bound == pytest.approx(0.5, abs=1e-6)


def test_solver_factory_says_what_was_not_reached(ipopt):
    opt = pe.SolverFactory("robocop.mpcc", polish=False)
    results = opt.solve(corner_model(), max_outer=1)
    assert not pe.check_optimal_termination(results)
    assert results.solver.termination_condition == TerminationCondition.maxIterations
    assert "1 outer steps" in results.solver.message
    # at the δ floor 1e-2 the relaxed problem is solved, the pair is not: "relaxed", Pyomo's "other"
    results = opt.solve(corner_model(), delta0=1e-2, delta_min=1e-2, stop="delta_floor")
    assert opt.last_result.status == "relaxed"
    assert results.solver.termination_condition == TerminationCondition.other
    assert results.solver.status == SolverStatus.warning
    # an infeasible relaxed problem: Pyomo's "infeasible"
    m = corner_model()
    m.prod = pe.Constraint(expr=m.x[1] * m.x[2] >= 0.5)
    results = opt.solve(m, delta0=1e-3)
    assert opt.last_result.status == "failed"
    assert results.solver.termination_condition == TerminationCondition.infeasible
    assert not pe.check_optimal_termination(results)


def test_solver_factory_options_and_defaults(ipopt):
    opt = pe.SolverFactory("robocop.mpcc", options={"max_iter": 1}, max_backoffs=0)
    opt.options["tol"] = 1e-8  # Pyomo's solver-options idiom reaches Ipopt
    results = opt.solve(corner_model())
    assert opt.last_result.status == "failed" and "max_iterations" in opt.last_result.message
    assert results.solver.termination_condition == TerminationCondition.maxIterations
    with pytest.raises(MpccOptionsError, match="kappa"):
        MpccSolver(kappa=2.0)
    # Pyomo's factory logs a constructor's error and hands back a placeholder that is not available
    with LoggingIntercept() as log:
        assert not pe.SolverFactory("robocop.mpcc", kappa=2.0).available(exception_flag=False)
    assert "kappa" in log.getvalue()


# -- results as strict JSON -----------------------------------------------------------------------------
def test_result_and_certificate_serialise_to_strict_json(ipopt):
    out = solve_mpcc(corner_model())
    data = out.to_dict()
    text = json.dumps(data, allow_nan=False)
    back = json.loads(text)
    assert back["status"] == "optimal" and back["objective"] == pytest.approx(0.5, abs=1e-6)
    assert len(back["trace"]) == len(out.trace)
    # every run now times its .nl write; a NaN in the trace (a time not measured) still becomes None in JSON
    assert all(row["nl_write_seconds"] >= 0 for row in back["trace"])
    out.trace.loc[out.trace.index[-1], "nl_write_seconds"] = math.nan
    assert json.loads(json.dumps(out.to_dict(), allow_nan=False))["trace"][-1]["nl_write_seconds"] is None
    assert back["certificate"]["stationarity"] == out.certificate.stationarity
    cert = Certificate(math.inf, math.nan, 1, multipliers={"cc": (math.inf, 1.0)})
    assert json.loads(json.dumps(cert.to_dict(), allow_nan=False))["multipliers"] == {"cc": [None, 1.0]}
    assert cert.to_dict()["residual_min"] is None


# -- progress through logging ---------------------------------------------------------------------------
def test_progress_goes_to_the_mpcc_logger(ipopt, caplog):
    with caplog.at_level(logging.INFO, logger="pyomo_robocop.mpcc"):
        out = solve_mpcc(corner_model(), progress=True, delta0=1.0)  # issue 17: by default δ0 = 0.18 here
    lines = [r for r in caplog.records if r.name == "pyomo_robocop.mpcc" and r.levelno == logging.INFO]
    assert len(lines) == len(out.trace)
    assert lines[0].getMessage().startswith("step  1 relaxed ")
    assert "delta=1.00e+00" in lines[0].getMessage()
    caplog.clear()
    with caplog.at_level(logging.DEBUG, logger="pyomo_robocop.mpcc"):
        solve_mpcc(corner_model(), progress=False)
    assert not [r for r in caplog.records if r.name == "pyomo_robocop.mpcc"]


def test_without_logging_configured_the_step_lines_show_on_stdout(ipopt, capsys, monkeypatch):
    # no handler on the way up, as in a plain script (pytest's own handlers sit on the root logger)
    monkeypatch.setattr(mpcc_step.logger, "propagate", False)
    out = solve_mpcc(corner_model(), progress=True)
    printed = [line for line in capsys.readouterr().out.splitlines() if line.startswith("[mpcc] step")]
    assert len(printed) == len(out.trace)
    assert not mpcc_step.logger.handlers  # the display is gone after the solve
    solve_mpcc(corner_model(), progress=False)
    assert "[mpcc]" not in capsys.readouterr().out


# -- max_time bounds each run ---------------------------------------------------------------------------
def test_max_time_reaches_each_run_as_its_time_limit(ipopt, monkeypatch):
    seen = []
    real = mpcc_step.run_ipopt

    def spy(model, options, exe, evaluate_objective=True, **kwargs):
        seen.append(kwargs.get("time_limit"))
        return real(model, options, exe, evaluate_objective=evaluate_objective, **kwargs)

    monkeypatch.setattr(mpcc_step, "run_ipopt", spy)
    out = solve_mpcc(corner_model(), max_time=60.0, nl_cache=False)
    assert out.status == "optimal"
    assert seen and all(limit is not None and 0 < limit <= 60.0 for limit in seen)
    assert seen == sorted(seen, reverse=True)  # the remaining time, shrinking
    seen.clear()
    pe.SolverFactory("robocop.mpcc").solve(corner_model(), timelimit=30.0, nl_cache=False)  # Pyomo's name
    assert seen and all(limit is not None and 0 < limit <= 30.0 for limit in seen)
    seen.clear()
    solve_mpcc(corner_model(), nl_cache=False)
    assert seen and all(limit is None for limit in seen)  # no limit asked, none passed


def test_max_time_stops_the_step_in_progress(ipopt):
    """Before, max_time was checked only between steps (6.6 s for max_time = 2); now each run gets the time
    left as Ipopt's own limit, so the step in progress stops, and the status says so."""
    from pyomo_robocop.testing.contacts import PlanarPusherSlipping

    tr = prc.transcribe(PlanarPusherSlipping(), scheme="radau", ncp=1)
    # transformed beforehand, the set-up before the first step is 0.08 s; that step (δ = 1 from the initial
    # guess, 281 iterations with Ipopt's own required_infeasibility_reduction: first_infeasibility_reduction=0.9)
    # needs 2.2 s of Ipopt CPU time, so 0.5 s cuts it
    pe.TransformationFactory("robocop.complementarity").apply_to(tr.model, relaxation="scholtes")
    out = solve_mpcc(tr.model, max_time=0.5, polish=False, first_infeasibility_reduction=0.9)
    assert out.status == "time_limit", out.message
    assert list(out.trace["status"]) == ["time_limit"]  # the step in progress was cut, not finished
    assert "max_time" in out.message and "ran out in the step" in out.message
    assert out.iterations < 281
    # with the 3.11 executable the limit is Ipopt's CPU time (max_cpu_time) and the .nl write is not in it,
    # so the wall time is not bounded by max_time on a loaded machine


def test_a_users_dual_suffix_is_made_import_export_without_a_deprecation_warning():
    from pyomo_robocop.solve.warm_start import declare_suffixes

    m = corner_model()
    m.dual = pe.Suffix(direction=pe.Suffix.IMPORT)
    with LoggingIntercept(level=logging.WARNING) as log:
        declare_suffixes(m)
    assert m.dual.direction == pe.Suffix.IMPORT_EXPORT
    assert "set_direction" not in log.getvalue() and "deprecat" not in log.getvalue().lower()


# -- a failed first step keeps Ipopt's last iterate (issue 16 item 9) -------------------------------------------
@pytest.mark.parametrize("nl_cache", [True, False])
def test_a_first_step_stopped_at_max_iter_keeps_its_last_iterate(ipopt, nl_cache):
    m = corner_model()
    start = (m.x[1].value, m.x[2].value)
    out = solve_mpcc(m, options={"max_iter": 1}, max_backoffs=0, polish=False, nl_cache=nl_cache)
    assert out.status == "failed" and "last iterate" in out.message
    assert out.last_run.status == "max_iterations" and out.last_run.point_loaded
    assert (m.x[1].value, m.x[2].value) != start  # where Ipopt stopped, not the initial guess
    assert (out.last_run.start[m.x[1]], out.last_run.start[m.x[2]]) == start
