"""Issue 18: a first step from a start that says nothing (δ0 read from it, every pair undecided) lets a restoration
phase go on until the infeasibility is down to ``first_infeasibility_reduction`` (solve/first_step.py); every other
step keeps Ipopt's own 0.9."""

from __future__ import annotations

import pyomo.environ as pe
import pytest
from pyomo.mpec import Complementarity, complements

from pyomo_robocop.solve import delta_loop
from pyomo_robocop.solve.first_step import cold_options
from pyomo_robocop.solve.mpcc import solve_mpcc
from pyomo_robocop.solve.mpcc_options import MpccOptionsError, mpcc_options
from pyomo_robocop.transform.complementarity import get_relaxation


def corner_on_a_line(x1: float, x2: float) -> pe.ConcreteModel:
    """min ½((x1-1)² + (x2-1)²) s.t. x1 + x2 = 3, 0 ≤ x1 ⊥ x2 ≥ 0 (solutions (3, 0) and (0, 3), J = 2.5),
    started at (x1, x2)."""
    m = pe.ConcreteModel()
    m.x = pe.Var([1, 2], bounds=(0, None), initialize={1: x1, 2: x2})
    m.f = pe.Objective(expr=sum(0.5 * (m.x[i] - 1) ** 2 for i in (1, 2)))
    m.line = pe.Constraint(expr=m.x[1] + m.x[2] == 3)
    m.cc = Complementarity(expr=complements(m.x[1] >= 0, m.x[2] >= 0))
    pe.TransformationFactory("robocop.complementarity").apply_to(m)
    return m


@pytest.mark.parametrize(
    "start,options,reduction",
    [
        ((0.0, 0.0), {}, 0.1),  # every pair undecided
        ((0.0, 0.0), {"first_infeasibility_reduction": 0.5}, 0.5),
        ((0.0, 0.0), {"delta0": 1.0}, None),  # δ0 given: the caller chose the first step
        ((0.0, 0.0), {"rule": "barrier"}, None),  # the barrier rules keep their own start
        ((0.0, 0.0), {"warm_start": "primal"}, None),  # later steps from the point only (switched, FESD)
        ((1.0, 0.0), {}, None),  # the guess decides the pair
        ((0.5, 0.5), {}, None),  # both sides positive: the guess asks for its product
    ],
)
def test_only_a_start_that_decides_no_pair_changes_the_first_step(start, options, reduction):
    m = corner_on_a_line(*start)
    cold, note = cold_options(get_relaxation(m), mpcc_options(**options))
    assert cold == ({} if reduction is None else {"required_infeasibility_reduction": reduction})
    assert (note is None) == (reduction is None)
    if reduction is not None:
        assert "decides none of the 1 pairs" in note and f"down to {reduction:.3g}" in note


def test_bad_first_infeasibility_reduction_fails_at_the_call():
    for bad in (1.0, -0.1, 2.0):
        with pytest.raises(MpccOptionsError, match="first_infeasibility_reduction"):
            mpcc_options(first_infeasibility_reduction=bad)
    assert mpcc_options(first_infeasibility_reduction=0.9).first_infeasibility_reduction == 0.9


@pytest.mark.parametrize("start,options,first", [((0.0, 0.0), {}, 0.1), ((1.0, 0.0), {}, None)])
def test_only_the_first_step_gets_it_and_the_loop_still_certifies(ipopt, monkeypatch, start, options, first):
    sent = []
    run_step = delta_loop.run_step

    def spy(model, opts, *args, **kwargs):
        sent.append(opts.get("required_infeasibility_reduction"))
        return run_step(model, opts, *args, **kwargs)

    monkeypatch.setattr(delta_loop, "run_step", spy)
    out = solve_mpcc(corner_on_a_line(*start), progress=False, **options)
    assert sent[0] == first and len(sent) > 2 and set(sent[1:]) == {None}  # the warm steps keep Ipopt's
    assert out.status == "optimal" and out.objective == pytest.approx(2.5, abs=1e-7)
    assert out.residual <= 1e-8 and out.certificate.stationarity == "S"
