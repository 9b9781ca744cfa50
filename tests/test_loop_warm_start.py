"""The δ loop's warm start between steps (issue 21): ``warm_start="multipliers"`` (the point and its multipliers),
``"primal"`` (the point only, pushes off the bounds min(0.01, 0.01·δ)) and ``"auto"`` (primal for the nonsmooth
routes: OCP.switched, robocop.fesd; multipliers otherwise)."""

from __future__ import annotations

import numpy as np
import pyomo.environ as pe
import pytest

import pyomo_robocop as prc
from pyomo_robocop.solve.mpcc_options import MpccOptionsError, mpcc_options
from pyomo_robocop.solve.warm_start import point_warm_start, warm_start_mode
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
