"""robocop.compact: the direct layout without ẋ, free start copies and held controls as variables."""

from __future__ import annotations

import numpy as np
import pyomo.environ as pe
import pytest
from pyomo.core.expr.visitor import identify_variables
from pyomo.mpec import Complementarity, complements

import pyomo_robocop as prc
from pyomo_robocop.testing import nonsmooth as ns
from pyomo_robocop.transform.compact import CompactError, get_compact, restore_eliminated
from pyomo_robocop.transform.fesd import FesdError


def nlp_variables(model: pe.Block) -> int:
    """Unfixed variables that an active row or the objective reads (the NLP Ipopt sees)."""
    seen = set()
    for ctype in (pe.Constraint, pe.Objective):
        for data in model.component_data_objects(ctype, active=True, descend_into=True):
            seen.update(id(v) for v in identify_variables(data.expr) if not v.fixed)
    return len(seen)


def compact(tr, **options):
    pe.TransformationFactory("robocop.compact").apply_to(tr.model, **options)
    return tr


def test_cartpole_on_implicit_euler_keeps_its_optimum_on_nosnocs_size():
    tr = compact(ns.cartpole_friction_ocp(20, 2, 5.0).transcribe("radau", 1))
    # x 40·4 + θ, λ, μ 40·5 + u 20 (one per control interval): nosnoc's 380 (direct layout: 720)
    assert nlp_variables(tr.model) == 380
    res = prc.solve_ocp_mpcc(tr, tol=1e-6, progress=False)
    assert res.status == "optimal"
    assert res.objective == pytest.approx(1259.951988, abs=1e-5)
    b, h = tr.block, 5.0 / 40
    # the eliminated variables hold their expressions' values: start copies, final state, derivatives
    for e in (1, 17, 39):
        for i in range(4):
            assert b.x[e, 0, i].value == pytest.approx(b.x[e - 1, 1, i].value, abs=1e-12)
            assert b.dxdt[e, 1, i].value == pytest.approx((b.x[e, 1, i].value - b.x[e - 1, 1, i].value) / h)
    assert [b.xf[i].value for i in range(4)] == pytest.approx([b.x[39, 1, i].value for i in range(4)], abs=1e-12)
    assert b.u[3, 1, 0].value == pytest.approx(b.u[2, 1, 0].value, abs=1e-12)  # held over elements 2, 3


def test_rows_after_fesd_take_the_same_values_as_before():
    def build():
        tr = ns.motor_friction_ocp(4, 2, 0.08).transcribe("radau", 2)
        pe.TransformationFactory("robocop.fesd").apply_to(tr.model, elements_per_group=2)
        return tr

    full, small = build(), compact(build())
    assert len(get_compact(small.model).rows) == 8 * 2 * 5 + 8 * 5 + 4 * 3  # deriv, continuity, control_hold
    assert nlp_variables(small.model) == nlp_variables(full.model) - 8 * 2 * 5 - 8 * 5 - 4 * 3
    rng = np.random.default_rng(0)
    for var in small.model.component_data_objects(pe.Var):
        if not var.fixed:
            var.set_value(float(rng.uniform(0.1, 1.0)), skip_validation=True)
    restore_eliminated(small.model)
    for var in full.model.component_data_objects(pe.Var):
        var.set_value(small.model.find_component(var.name).value, skip_validation=True)
    rows = list(small.model.component_data_objects(pe.Constraint, active=True))
    assert len(rows) > 100
    for row in rows:
        assert pe.value(row.body) == pytest.approx(pe.value(full.model.find_component(row.name).body), rel=1e-10)
    assert pe.value(small.block.objective) == pytest.approx(pe.value(full.block.objective), rel=1e-12)


def test_order_options_and_refusals():
    tr = compact(ns.motor_friction_ocp(3, 2, 0.08).transcribe("radau", 2))
    with pytest.raises(FesdError, match="before robocop.compact"):
        pe.TransformationFactory("robocop.fesd").apply_to(tr.model)
    with pytest.raises(CompactError, match="already applied"):
        compact(tr)
    relaxed = ns.motor_friction_ocp(3, 2, 0.08).transcribe("radau", 2)
    pe.TransformationFactory("robocop.complementarity").apply_to(relaxed.model)
    with pytest.raises(CompactError, match="before robocop.complementarity"):
        compact(relaxed)
    with pytest.raises(CompactError, match="derivatives"):
        compact(ns.motor_friction_ocp(3, 2, 0.08).transcribe("radau", 2), derivatives="sometimes")
    kept = compact(ns.motor_friction_ocp(3, 2, 0.08).transcribe("radau", 2), starts=False, holds=False)
    b = kept.block
    assert all(r.active for r in [*b.continuity.values(), *b.control_hold.values()])
    assert not any(r.active for r in b.deriv.values())
    assert len(get_compact(kept.model).eliminated) == 6 * 2 * 5  # the derivatives only
    legendre = compact(ns.motor_friction_ocp(3, 2, 0.08).transcribe("legendre", 2))
    assert all(r.active for r in legendre.block.continuity.values())  # Legendre's starts carry bounds: kept
    paired = ns.motor_friction_ocp(3, 2, 0.08).transcribe("radau", 2)
    paired.model.s = pe.Var(bounds=(0.0, None))
    paired.model.extra = Complementarity(expr=complements(paired.block.x[1, 0, 0] >= 0, paired.model.s >= 0))
    with pytest.raises(CompactError, match="reads a variable"):
        compact(paired)


def test_the_delta_loop_compacts_switched_models_by_default():
    """``compact="auto"``: robocop.compact for OCP.switched / FESD models of the direct layout, not for others,
    not under the nosnoc preset; ``True`` insists (and raises where it cannot), ``False`` leaves the layout."""
    runs = {}
    for given in ("auto", False):
        tr = ns.cartpole_friction_ocp(20, 2, 5.0).transcribe("radau", 1)
        res = prc.solve_ocp_mpcc(tr, tol=1e-6, progress=False, compact=given)
        runs[given] = (get_compact(tr.model) is not None, nlp_variables(tr.model), res.objective)
    assert runs["auto"][:2] == (True, 380)  # nosnoc's size (the relaxed rows G·H ≤ δ add no variable)
    assert runs[False][:2] == (False, 720)
    assert runs["auto"][2] == pytest.approx(1259.951988, abs=1e-5)
    assert runs[False][2] == pytest.approx(1259.951988, abs=1e-5)
    recipe = ns.motor_friction_ocp(3, 2, 0.08).transcribe("radau", 1)
    prc.solve_ocp_mpcc(recipe, progress=False, preset="nosnoc")
    assert get_compact(recipe.model) is None
    dae = ns.motor_friction_ocp(3, 2, 0.08).transcribe("radau", 1, method="pyomo.dae")
    with pytest.raises(CompactError, match="direct layout"):
        prc.solve_ocp_mpcc(dae, progress=False, compact=True)
    with pytest.raises(prc.RobocopError, match="compact"):
        prc.solve_ocp_mpcc(dae, progress=False, compact="sometimes")
