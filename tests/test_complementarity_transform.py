"""Unit tests of the robocop.complementarity transformation on hand-written Pyomo models.

Numbers are checked against closed forms: with 0 ≤ x1 ⊥ x2 ≥ 0 and min ½((x1-1)² + (x2-1)²) started
off the diagonal, every relaxation at δ = 1e-4 must land within its relaxed set next to (1, 0).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pyomo.environ as pe
import pytest
from pyomo.mpec import Complementarity, complements

import pyomo_robocop.transform  # noqa: F401  (registers robocop.complementarity)
from pyomo_robocop.solve.ipopt import ModelNotReadyError, run_ipopt
from pyomo_robocop.solve.mpcc import solve_mpcc
from pyomo_robocop.transform.complementarity import (
    RELAXATIONS,
    ComplementarityError,
    get_relaxation,
    measure,
)
from pyomo_robocop.transform.pair_values import positions

DELTA = 1e-4


def corner_model():
    m = pe.ConcreteModel()
    m.x = pe.Var([1, 2], bounds=(0, None))
    m.x[1].set_value(0.9)
    m.x[2].set_value(0.2)
    m.f = pe.Objective(expr=0.5 * ((m.x[1] - 1) ** 2 + (m.x[2] - 1) ** 2))
    m.cc = Complementarity(expr=complements(m.x[1] >= 0, m.x[2] >= 0))
    return m


def apply(m, **kw):
    pe.TransformationFactory("robocop.complementarity").apply_to(m, **kw)
    return get_relaxation(m)


@pytest.mark.parametrize("relaxation", RELAXATIONS)
def test_each_relaxation_solves_into_its_relaxed_set(relaxation):
    m = corner_model()
    record = apply(m, relaxation=relaxation, delta=DELTA)
    run = run_ipopt(m, {"bound_relax_factor": 0, "tol": 1e-10})
    assert run.status == "optimal"
    x1, x2 = pe.value(m.x[1]), pe.value(m.x[2])
    # every relaxed set keeps x1 within O(δ) of 1 (measured ≤ 1.0001e-4); x2 ≤ √δ, the Kanzow–Schwartz corner
    assert x1 == pytest.approx(1.0, abs=2 * DELTA) and x2 <= DELTA**0.5 * (1 + 1e-6)
    product = x1 * x2
    if relaxation in ("scholtes", "scholtes_sum"):
        assert product <= DELTA * (1 + 1e-6)
    elif relaxation in ("scholtes_equality", "fischer_burmeister"):
        assert product == pytest.approx(DELTA, rel=1e-6)  # the FB zero set is G·H = δ
    elif relaxation == "kanzow_schwartz":
        assert min(x1, x2) <= math.sqrt(DELTA) * (1 + 1e-6)
    else:  # penalty forms: a product of size δ costs one unit, the optimum keeps it far below δ
        assert product <= DELTA
    assert measure(record).product == pytest.approx(product, abs=1e-12)


def test_delta_is_a_mutable_param_and_no_rebuild_is_needed():
    m = corner_model()
    record = apply(m, delta=1e-2)
    rows_before = list(record.block.component_data_objects(pe.Constraint))
    record.delta.set_value(1e-6)
    run_ipopt(m, {"bound_relax_factor": 0, "tol": 1e-10})
    assert pe.value(m.x[1] * m.x[2]) <= 1e-6 * (1 + 1e-6)
    assert list(record.block.component_data_objects(pe.Constraint)) == rows_before


def test_variable_sides_need_no_auxiliary_and_nonzero_bounds_are_shifted():
    m = pe.ConcreteModel()
    m.a = pe.Var(initialize=3.0)  # no bound of its own: the side a >= 2 becomes its lower bound
    m.b = pe.Var(bounds=(None, 10), initialize=1.0)
    m.f = pe.Objective(expr=(m.a - 4) ** 2 + (m.b - 1) ** 2)
    m.cc = Complementarity(expr=complements(m.a >= 2, m.b <= 5))  # upper-bound side: G = 5 - b
    record = apply(m, delta=0.0)
    assert len(record.block.aux) == 0
    assert m.a.lb == 2 and m.b.ub == 5
    run_ipopt(m, {"bound_relax_factor": 0})
    # branch b = 5 costs 16, branch a = 2 costs 4: optimum a = 2, b = 1
    assert pe.value(m.a) == pytest.approx(2, abs=1e-6) and pe.value(m.b) == pytest.approx(1, abs=1e-6)
    assert measure(record).min_residual <= 1e-6


def test_expression_side_gets_one_auxiliary_variable_and_is_measured_on_the_expression():
    m = pe.ConcreteModel()
    m.x = pe.Var(bounds=(0, None), initialize=1.0)
    m.y = pe.Var(bounds=(0, None), initialize=1.0)
    m.f = pe.Objective(expr=2 * m.x - m.y)
    m.cc = Complementarity(expr=complements(0 <= m.y, m.y - m.x >= 0))
    record = apply(m)
    assert len(record.block.aux) == 1 and len(record.block.aux_def) == 1
    m.x.set_value(0.5)
    m.y.set_value(2.0)
    res = measure(record)
    assert res.min_residual == pytest.approx(1.5) and res.product == pytest.approx(3.0)


def test_mixed_complementarity_box_side():
    m = pe.ConcreteModel()
    m.x = pe.Var(initialize=0.5)
    m.f = pe.Objective(expr=(m.x - 2) ** 2)
    # x = argmin over [0, 1] of ½x² - 0.3x  ⇔  0 ≤ x ≤ 1 ⊥ x - 0.3  ⇒  x = 0.3
    m.cc = Complementarity(expr=complements(pe.inequality(0, m.x, 1), m.x - 0.3))
    out = solve_mpcc(m)
    assert out.status == "optimal"
    assert pe.value(m.x) == pytest.approx(0.3, abs=1e-7)
    assert len(get_relaxation(m).relaxed) == 2  # (x - 0) ⊥ g⁺ and (1 - x) ⊥ g⁻


def test_mixed_complementarity_from_variable_bounds():
    m = pe.ConcreteModel()
    m.x = pe.Var(bounds=(0, 1), initialize=0.5)
    m.f = pe.Objective(expr=(m.x - 2) ** 2)
    m.cc = Complementarity(expr=complements(m.x, m.x - 1.5))  # x = clip(1.5) = 1
    out = solve_mpcc(m)
    assert out.status == "optimal" and pe.value(m.x) == pytest.approx(1.0, abs=1e-7)


def test_no_finite_bound_on_either_side_is_refused():
    m = pe.ConcreteModel()
    m.x = pe.Var()
    m.y = pe.Var()
    m.f = pe.Objective(expr=m.x**2 + m.y**2)
    m.cc = Complementarity(expr=complements(m.x, m.y))
    with pytest.raises(ComplementarityError, match="neither side has a finite bound"):
        apply(m)


def test_a_fixed_variable_in_a_pair_is_refused():
    m = corner_model()
    m.x[2].fix(0.0)
    with pytest.raises(ComplementarityError, match="fixed variable x\\[2\\]"):
        apply(m)


def test_untransformed_complementarity_reaching_the_writer_is_a_clear_error():
    with pytest.raises(ModelNotReadyError, match="robocop.complementarity"):
        run_ipopt(corner_model())


def test_transforming_twice_is_refused():
    m = corner_model()
    apply(m)
    with pytest.raises(ComplementarityError, match="already transformed"):
        apply(m)


def test_unknown_relaxation_name_is_refused():
    with pytest.raises(ValueError, match="scholtes_typo"):
        apply(corner_model(), relaxation="scholtes_typo")


def test_infeasible_relaxed_problem_gives_failed_status_with_reason():
    m = corner_model()
    m.both = pe.Constraint(expr=m.x[1] + m.x[2] >= 1)
    m.prod = pe.Constraint(expr=m.x[1] * m.x[2] >= 0.5)  # contradicts x1·x2 ≤ δ for δ < 0.5
    out = solve_mpcc(m, delta0=1e-3)
    assert out.status == "failed"
    assert "infeasible" in out.message


def test_iteration_limit_gives_a_non_optimal_status_with_reason():
    m = corner_model()
    out = solve_mpcc(m, options={"max_iter": 1}, max_backoffs=0)
    assert out.status == "failed"
    assert "max_iterations" in out.message


def test_outer_iteration_limit_is_reported():
    out = solve_mpcc(corner_model(), max_outer=2, polish=False)
    assert out.status == "max_outer_iterations"
    assert len(out.trace) == 2


# -- options, record and atomicity (issue 15 item 6, issue 16 item 7) ----------------------------------------
def two_condition_model():
    """c1 is fine; c2 = complements(z, w) has no finite bound on either side, so it cannot be relaxed."""
    m = pe.ConcreteModel()
    m.x = pe.Var([1, 2], initialize=0.5)  # no bounds: c1 tightens x[1] ≥ 0 and x[2] ≥ 0
    m.z = pe.Var(initialize=0.5)
    m.w = pe.Var(initialize=0.5)
    m.f = pe.Objective(expr=(m.x[1] - 1) ** 2 + (m.x[2] - 1) ** 2 + (m.z - 1) ** 2 + (m.w - 1) ** 2)
    m.c1 = Complementarity(expr=complements(m.x[1] >= 0, m.x[2] >= 0))
    m.c2 = Complementarity(expr=complements(m.z, m.w))
    return m


def snapshot(m):
    """Everything a transformation may touch: components, activity, bounds, values."""
    return (
        sorted(c.name for c in m.component_objects(descend_into=False)),
        [(c.name, c.active) for c in m.component_data_objects((Complementarity, pe.Objective), descend_into=True)],
        [(v.name, v.lb, v.ub, v.value) for v in m.component_data_objects(pe.Var, descend_into=True)],
    )


def test_a_failure_on_the_second_condition_leaves_the_model_as_it_was_and_the_fixed_model_transforms():
    m = two_condition_model()
    before = snapshot(m)
    with pytest.raises(ComplementarityError, match="c2: neither side has a finite bound"):
        apply(m)
    assert snapshot(m) == before  # no block, c1 still active, x[1], x[2] still unbounded
    assert get_relaxation(m) is None and m.component("_robocop_cc") is None
    m.z.setlb(0)  # the user fixes the pair ...
    record = apply(m)  # ... and the transformation runs (it is not "already transformed")
    assert [p.name for p in record.measured] == ["c1", "c2"]
    assert m.x[1].lb == 0 and m.x[2].lb == 0 and not m.c1.active and not m.c2.active
    out = solve_mpcc(m)
    assert out.status == "optimal", out.message
    # min Σ (v - 1)² with x1·x2 = 0 and z·w = 0: one of each pair at 1, the other at 0 → J = 2
    assert pe.value(m.f) == pytest.approx(2.0, abs=1e-6)


def test_a_failure_after_every_pair_was_read_undoes_bounds_and_keeps_the_objectives():
    """The penalty forms need one objective; with two the error comes after c1's bounds were tightened."""
    m = two_condition_model()
    m.z.setlb(0)
    m.g = pe.Objective(expr=m.z)
    before = snapshot(m)
    with pytest.raises(ComplementarityError, match="2 active objectives"):
        apply(m, relaxation="penalty")
    assert snapshot(m) == before
    m.g.deactivate()
    record = apply(m, relaxation="penalty")
    assert record.original_objective is m.f and not m.f.active and m._robocop_cc.objective.active


@pytest.mark.parametrize(
    "options, message",
    [
        ({"delta": float("nan")}, "'delta'.*must be a finite number >= 0"),
        ({"delta": -1.0}, "'delta'.*must be a finite number >= 0"),
        ({"group_by": "elements"}, "'group_by'.*use one of"),
        ({"weights": 3.0}, "'weights'.*callable"),
        ({"block_name": "two words"}, "'block_name'.*identifier"),
        ({"relaxation": "scholtes_typo"}, "'relaxation'.*scholtes_typo"),
        ({"deltaa": 1.0}, "no option 'deltaa'; its options are relaxation, delta"),
        ({"options": {"weight": None}}, "no option 'weight'"),
    ],
)
def test_a_bad_option_fails_at_the_call_and_names_it(options, message):
    m = corner_model()
    before = snapshot(m)
    with pytest.raises(ComplementarityError, match=message):
        apply(m, **options)
    assert snapshot(m) == before


def test_the_record_lives_in_pyomo_private_data_and_follows_clone():
    m = corner_model()
    record = apply(m, delta=0.5)
    assert not hasattr(m, "_robocop_relaxation")  # no ad-hoc attribute on the model
    assert record.block is m._robocop_cc and record.delta.value == 0.5
    copy = m.clone()
    cloned = get_relaxation(copy)
    assert cloned.block is copy._robocop_cc and cloned.components == [copy.cc]
    assert cloned.measured[0].G is not record.measured[0].G  # the clone's own expressions


def test_the_block_name_is_made_unique_when_taken():
    m = corner_model()
    m._robocop_cc = pe.Var(initialize=3.0)  # a user's component of that name
    record = apply(m)
    assert record.block.local_name.startswith("_robocop_cc_") and m._robocop_cc.value == 3.0


def _pair_by_pair(record):
    """The residual's formulas pair by pair in Python floats (the reference for measure's one pass)."""
    rows = []
    for pair in record.measured:
        G, H = (math.nan if pe.value(e, exception=False) is None else float(pe.value(e)) for e in (pair.G, pair.H))
        if pair.kind == "pair":
            rmin, prod = abs(min(G, H)), abs(G * H)
        else:
            rmin = abs(G - min(max(pair.lo, G - H), pair.hi))
            prod = abs((G - pair.lo) * max(H, 0.0) + (pair.hi - G) * max(-H, 0.0))
        rows.append((pair.name, G, H, rmin, prod))
    if any(math.isnan(r[3]) or math.isnan(r[4]) for r in rows):
        return math.inf, math.inf, rows
    return max(r[3] for r in rows), max(r[4] for r in rows), rows


def pairs_model(n: int, g: Any) -> pe.ConcreteModel:
    """``n`` pairs x[i] ⊥ y[i] and the boxed pair -1 <= v <= 2 ⊥ g(w)."""
    m = pe.ConcreteModel()
    m.x = pe.Var(range(n), bounds=(0, None))
    m.y = pe.Var(range(n), bounds=(0, None))
    m.v = pe.Var(bounds=(-1, 2))
    m.w = pe.Var()
    m.f = pe.Objective(expr=sum(m.x.values()))
    m.cc = Complementarity(range(n), rule=lambda m, i: complements(m.x[i] >= 0, m.y[i] >= 0))
    m.box = Complementarity(expr=complements(pe.inequality(-1, m.v, 2), g(m.w)))
    return m


def test_measure_in_one_pass_gives_the_pair_by_pair_numbers():
    """Variable sides, expression sides, shifted bounds and boxed pairs, at points with signed zeros, ties,
    infinities and an unset variable: the same floats as the formulas pair by pair."""
    m = pairs_model(4, lambda w: w**3 - 0.1)
    m.shift = Complementarity(expr=complements(m.x[0] >= 0.3, 1.7 - m.y[1] >= 0))
    m.expr = Complementarity(expr=complements(m.x[2] * m.y[3] >= 0, m.y[0] >= 0))
    m.nan = Complementarity(expr=complements(m.y[2] >= 0, m.x[3] * m.y[1] >= 0))  # inf·0 on the H side
    record = apply(m)
    rng = np.random.default_rng(7)
    specials = [0.0, -0.0, 1e-300, 1e300, math.inf, 2.0, -1.0]
    for trial in range(60):
        for var in [*m.x.values(), *m.y.values(), m.v, m.w]:
            pick = rng.integers(3)
            value = float(rng.choice(specials)) if pick == 0 else float(rng.normal()) if pick == 1 else 2.0
            var.set_value(value, skip_validation=True)
        if trial % 10 == 9:
            m.w.set_value(None)
        if trial % 10 == 4:
            m.y[1].set_value(None)
        res = measure(record)
        rmin, prod, rows = _pair_by_pair(record)
        assert str(res.per_pair) == str(rows)  # bit for bit, NaN and -0.0 included
        assert (res.min_residual, res.product) == (rmin, prod)


def test_measure_at_a_point_given_as_an_array_is_measure_after_loading_it():
    """The residual from a vector of variable values (a solver's point in its own order) at the sides'
    positions equals the residual after the values are put into the model; a side that is an expression has
    no position."""
    m = pairs_model(3, lambda w: w)
    record = apply(m)
    order = [m.w, *m.y.values(), m.v, *m.x.values()]  # some other order than the model's
    at = positions(record.measured_sides(), {id(v): i for i, v in enumerate(order)})
    point = np.array([0.3, 1e-9, 0.0, 2.0, 1.5, -0.0, 4.0, 1e-3])
    given = measure(record, point[at])
    for var, value in zip(order, point.tolist()):
        var.set_value(value)
    assert str(given) == str(measure(record))
    assert positions(record.measured_sides(), {id(v): i for i, v in enumerate(order[1:])}) is None
    e = pe.ConcreteModel()
    e.x = pe.Var([0, 1], bounds=(0, None))
    e.cc = Complementarity(expr=complements(e.x[0] + e.x[1] >= 0, e.x[1] >= 0))
    sides = apply(e).measured_sides()
    assert positions(sides, {id(v): i for i, v in enumerate(e.x.values())}) is None
