"""Issue 18: a first step from a start that says nothing (every pair undecided, far from feasible) begins in
Ipopt's restoration phase (solve/first_step.py, ``first_restoration``); every other start keeps the plain step."""

from __future__ import annotations

import logging
import math

import pyomo.environ as pe
import pytest
from pyomo.mpec import Complementarity, complements

from pyomo_robocop.solve.first_step import RESTORATION_START, cold_options, start_violation
from pyomo_robocop.solve.mpcc import solve_mpcc
from pyomo_robocop.solve.mpcc_options import MpccOptionsError, mpcc_options
from pyomo_robocop.transform.complementarity import get_relaxation


def corner_on_a_line(x1: float, x2: float, total: float = 3.0) -> pe.ConcreteModel:
    """min ½((x1-1)² + (x2-1)²) s.t. x1 + x2 = ``total``, 0 ≤ x1 ⊥ x2 ≥ 0 (solutions (total, 0) and (0, total),
    J = ½((total-1)² + 1)), started at (x1, x2)."""
    m = pe.ConcreteModel()
    m.x = pe.Var([1, 2], bounds=(0, None), initialize={1: x1, 2: x2})
    m.f = pe.Objective(expr=sum(0.5 * (m.x[i] - 1) ** 2 for i in (1, 2)))
    m.line = pe.Constraint(expr=m.x[1] + m.x[2] == total)
    m.cc = Complementarity(expr=complements(m.x[1] >= 0, m.x[2] >= 0))
    pe.TransformationFactory("robocop.complementarity").apply_to(m)
    return m


def test_start_violation_counts_free_bounds_and_active_rows():
    m = pe.ConcreteModel()
    m.x = pe.Var(bounds=(1.0, 2.0), initialize=-0.5)  # 1.5 below its lower bound
    m.fixed = pe.Var(bounds=(0.0, 0.0), initialize=7.0)
    m.fixed.fix()  # fixed: Ipopt does not move it, so it does not count
    m.unset = pe.Var(bounds=(0.0, 1.0))  # no value: skipped
    m.row = pe.Constraint(expr=m.x + m.fixed <= 4.0)  # 6.5 - 4 = 2.5 above its bound
    m.off = pe.Constraint(expr=m.x >= 100.0)
    m.off.deactivate()
    m.blank = pe.Constraint(expr=m.unset >= 0.5)  # cannot be evaluated: skipped
    assert start_violation(m) == pytest.approx(2.5)
    assert start_violation(m, limit=1.0) == pytest.approx(1.5)  # stops at the first one above the limit
    m.row.deactivate()
    assert start_violation(m) == pytest.approx(1.5)
    m.x.set_value(1.5)
    assert start_violation(m) == 0.0


@pytest.mark.parametrize(
    "start,options,starts_in_restoration",
    [
        ((0.0, 0.0), {}, True),  # every pair undecided, the line violated by 3 > 1
        ((0.0, 0.0), {"first_restoration": 5.0}, False),  # within the threshold
        ((0.0, 0.0), {"first_restoration": math.inf}, False),  # off
        ((0.0, 0.0), {"delta0": 1.0}, False),  # δ0 given: the caller chose the first step
        ((0.0, 0.0), {"rule": "barrier"}, False),  # the barrier rules keep their own start
        ((1.0, 0.0), {}, False),  # the guess decides the pair (the line still violated by 2)
    ],
)
def test_only_a_start_that_says_nothing_starts_in_restoration(start, options, starts_in_restoration):
    m = corner_on_a_line(*start)
    cold, note = cold_options(m, get_relaxation(m), mpcc_options(**options))
    assert cold == (RESTORATION_START if starts_in_restoration else {})
    assert (note is not None) == starts_in_restoration
    if starts_in_restoration:
        assert "violates a bound or row by 3 > first_restoration = 1" in note
    assert RESTORATION_START == {"start_with_resto": "yes", "required_infeasibility_reduction": 0.1}


def test_bad_first_restoration_fails_at_the_call():
    with pytest.raises(MpccOptionsError, match="first_restoration"):
        mpcc_options(first_restoration=-1.0)
    assert mpcc_options(first_restoration=math.inf).first_restoration == math.inf


def test_the_first_step_starts_in_restoration_and_the_loop_still_certifies(ipopt, caplog):
    with caplog.at_level(logging.DEBUG, logger="pyomo_robocop.mpcc"):
        out = solve_mpcc(corner_on_a_line(0.0, 0.0), progress=False, tee=True)
    notes = [r.getMessage() for r in caplog.records if "starts in Ipopt's restoration phase" in r.getMessage()]
    assert len(notes) == 1
    first_log = next(r.getMessage() for r in caplog.records if "iter    objective" in r.getMessage())
    assert " 1r " in first_log  # Ipopt's first iteration is a restoration iteration
    assert out.status == "optimal" and out.objective == pytest.approx(2.5, abs=1e-8)
    assert out.residual <= 1e-8
    plain = solve_mpcc(corner_on_a_line(0.0, 0.0), progress=False, first_restoration=math.inf)
    assert plain.status == "optimal" and plain.objective == pytest.approx(2.5, abs=1e-8)
