"""The δ loop's warm start between steps (issue 21): ``warm_start="multipliers"`` (the point and its multipliers),
``"primal"`` (the point only, pushes off the bounds min(0.01, 0.01·δ)) and ``"auto"`` (primal for the nonsmooth
routes: OCP.switched, robocop.fesd; multipliers otherwise)."""

from __future__ import annotations

import numpy as np
import pyomo.environ as pe
import pytest
from test_pyomo_compat import rows_model

import pyomo_robocop as prc
from pyomo_robocop.solve.mpcc_options import MpccOptionsError, mpcc_options
from pyomo_robocop.solve.warm_start import (
    SUFFIXES,
    carry_multipliers,
    declare_suffixes,
    point_warm_start,
    restore_point,
    save_point,
    warm_start_mode,
)
from pyomo_robocop.testing.mpcc_problems import scholtes3
from pyomo_robocop.transform.fesd import get_fesd


def sliding_block(T: int = 8) -> prc.OCP:
    """A block (m = 1) sliding from v = 1 against Coulomb friction F = 1 with u = 0: it sticks at t = 1."""
    ocp = prc.OCP(T=T, tf=2.2)
    ocp.state("p", start=0.0)
    ocp.state("v", start=1.0)
    ocp.control("u", lb=0.0, ub=0.0)
    ocp.set_der("p", lambda v: v.v)
    ocp.switched("friction", lambda v: [v.v], [[1], [-1]], {"v": [lambda v: v.u - 1.0, lambda v: v.u + 1.0]})
    ocp.add_objective(running=lambda v: v.u**2)
    return ocp


def stewart_by_hand() -> prc.OCP:
    """The same block with Stewart's variables and pairs written out (not through OCP.switched)."""
    ocp = prc.OCP(T=8, tf=2.2)
    ocp.state("p", start=0.0)
    ocp.state("v", start=1.0)
    ocp.control("u", lb=0.0, ub=0.0)
    for name, ub in (("th0", 1.0), ("th1", 1.0), ("la0", None), ("la1", None)):
        ocp.algebraic(name, lb=0.0, ub=ub)
    ocp.algebraic("mu")
    ocp.subject_to(lambda v: v.th0 + v.th1 - 1.0)
    ocp.subject_to(lambda v: -v.v - v.la0 - v.mu)
    ocp.subject_to(lambda v: v.v - v.la1 - v.mu)
    ocp.complementarity("th0", "la0")
    ocp.complementarity("th1", "la1")
    ocp.set_der("p", lambda v: v.v)
    ocp.set_der("v", lambda v: v.th0 * (v.u - 1.0) + v.th1 * (v.u + 1.0))
    ocp.add_objective(running=lambda v: v.u**2)
    return ocp


def test_the_option_its_domain_and_the_nosnoc_preset():
    assert mpcc_options().warm_start == "auto"
    nosnoc = mpcc_options("nosnoc")
    # nosnoc's recipe starts from the point only with Ipopt's own pushes, which the "primal" step keeps
    assert nosnoc.warm_start == "primal" and nosnoc.options["bound_push"] == nosnoc.options["bound_frac"] == 0.01
    with pytest.raises(MpccOptionsError, match="warm_start"):
        mpcc_options(warm_start="duals")
    assert point_warm_start(1.0) == {"warm_start_init_point": "no", "bound_push": 0.01, "bound_frac": 0.01}
    assert point_warm_start(1e-6)["bound_push"] == pytest.approx(1e-8)


def test_auto_is_primal_on_the_nonsmooth_routes_only():
    switched = sliding_block().transcribe("radau", 2).model
    assert warm_start_mode(switched, "auto") == "primal"
    assert warm_start_mode(switched, "multipliers") == "multipliers"  # a given mode stays
    assert warm_start_mode(scholtes3(), "auto") == "multipliers"  # pairs of any other model
    tr = stewart_by_hand().transcribe("radau", 2)  # the same pairs, not from OCP.switched
    assert warm_start_mode(tr.model, "auto") == "multipliers"
    pe.TransformationFactory("robocop.fesd").apply_to(tr.model)  # switch detection makes it a nonsmooth route
    assert warm_start_mode(tr.model, "auto") == "primal"


@pytest.mark.parametrize("mode", ["primal", "multipliers"])
def test_both_warm_starts_find_the_stop(ipopt, mode):
    tr = sliding_block().transcribe("radau", 2)
    pe.TransformationFactory("robocop.fesd").apply_to(tr.model, step_equilibration="heuristic_mean")
    res = prc.solve_ocp_mpcc(tr, warm_start=mode, progress=False)
    assert res.info["mpcc"].warm_start == mode and res.status == "optimal"
    fesd = get_fesd(tr.model)
    assert np.abs(fesd.boundaries - 1.0).min() < 1e-6  # a boundary on the stop, then p = 1 − 1²/2 exactly
    assert fesd.retime(res).states["p"].iloc[-1] == pytest.approx(0.5, abs=1e-6)


def test_auto_on_implicit_euler_is_the_same_trajectory(ipopt):
    res = sliding_block().solve("radau", 1, progress=False)  # OCP.switched: primal
    by_hand = stewart_by_hand().solve("radau", 1, progress=False)  # the same pairs written out: multipliers
    assert (res.info["mpcc"].warm_start, by_hand.info["mpcc"].warm_start) == ("primal", "multipliers")
    assert res.status == by_hand.status == "optimal"
    assert res.states["p"].to_numpy() == pytest.approx(by_hand.states["p"].to_numpy(), abs=1e-6)


def _state(m):
    """Every variable's (value, stale flag) and every warm-start suffix's entries, in storage order."""
    variables = [(v.value, v.stale) for v in m.component_data_objects(pe.Var)]
    return variables, {name: list(m.component(name).items()) for name in SUFFIXES}


def test_restore_point_puts_back_values_stale_flags_and_suffix_entries():
    """What a step changes — values (one to None), multipliers, duals of a row deleted since — goes back to
    the saved point exactly as saving item by item and setting each value and entry again would."""
    m = pe.ConcreteModel()
    m.x = pe.Var(range(4), initialize=lambda m, i: 0.5 * i)
    m.y = pe.Var()  # no value
    m.c = pe.Constraint(range(3), rule=lambda m, i: m.x[i] >= -1)
    declare_suffixes(m)
    for i in range(3):
        m.dual[m.c[i]] = float(i)
        m.ipopt_zL_out[m.x[i]] = 0.1 * i
    variables = list(m.component_data_objects(pe.Var))
    point = save_point(m, variables, 1e-3)
    before = _state(m)
    assert point.values == [0.0, 0.5, 1.0, 1.5, None] and point.delta == 1e-3
    for v in variables:
        v.set_value(7.0)
    m.x[2].set_value(None)
    m.dual[m.c[0]] = 9.0
    m.ipopt_zL_out.clear()
    m.ipopt_zU_in[m.x[3]] = 2.0
    restore_point(m, variables, point)
    assert _state(m) == before
    point.values[-1] = 3.0  # a point with every value set
    restore_point(m, variables, point)
    assert [v.value for v in variables] == [0.0, 0.5, 1.0, 1.5, 3.0] and not any(v.stale for v in variables)


def test_carry_multipliers_drops_only_rows_not_in_the_model():
    m = rows_model()
    declare_suffixes(m)
    rows = [*m.c.values(), m.d, *m.gone.values()]
    for i, row in enumerate(rows):
        m.dual[row] = float(i)
    m.ipopt_zL_out[m.x[1]] = 0.5
    carry_multipliers(m)
    assert list(m.dual.values()) == [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]
    assert list(m.ipopt_zL_in.items()) == [(m.x[1], 0.5)] and len(m.ipopt_zU_in) == 0
    m.c[1].deactivate()
    m.del_component(m.gone)
    carry_multipliers(m)
    assert list(m.dual.items()) == [(m.c[0], 0.0), (m.c[2], 2.0), (m.d, 3.0)]
