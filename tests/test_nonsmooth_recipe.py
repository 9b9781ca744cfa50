"""nosnoc's recipe restated (issue 21): ``preset="nosnoc"`` (``tol_measure="product"``: stop on max G·H ≤ tol),
Stewart's uniform start ``OCP.switched(..., start="uniform")``."""

from __future__ import annotations

import pytest

import pyomo_robocop as prc
from pyomo_robocop.problem import ProblemError
from pyomo_robocop.solve.mpcc_options import NOSNOC_IPOPT, MpccOptionsError, mpcc_options
from pyomo_robocop.testing import nonsmooth as ns


def test_the_preset_and_the_measure_option():
    config = mpcc_options("nosnoc")
    assert (config.rule, config.kappa, config.delta0, config.tol_measure, config.polish) == (
        "linear",
        0.1,
        1.0,
        "product",
        False,
    )
    assert NOSNOC_IPOPT.items() <= config.options.items()
    assert mpcc_options().tol_measure == "both"
    with pytest.raises(MpccOptionsError, match="tol_measure"):
        mpcc_options(tol_measure="min")


def test_the_product_measure_stops_where_the_relaxation_bounds_the_products(ipopt):
    """Scholtes' rows bound every product by δ, so the solve at δ = tol already meets max G·H ≤ tol: from
    δ0 = 1 by ×0.1 that is the 7th solve, where max |min(G, H)| is still far above tol."""
    tr = ns.motor_friction_ocp(30, 2, guess="nosnoc").transcribe("radau", 1)
    res = prc.solve_ocp_mpcc(tr, tol=1e-6, preset="nosnoc", progress=False)
    out = res.info["mpcc"]
    assert res.status == "optimal"
    assert len(out.trace) == 7 and out.trace["delta"].iloc[-1] == pytest.approx(1e-6)
    assert out.residual.product <= 1e-6 < out.residual.min_residual
    assert "max G·H" in res.message


def test_the_uniform_start():
    tr = ns.motor_friction_ocp(2, 1, guess="nosnoc").transcribe("radau", 1)
    values = {(idx[-1]): tr.model.ocp.y[idx].value for idx in tr.model.ocp.y}
    assert values == {0: 0.5, 1: 0.5, 2: 0.5, 3: 0.5, 4: 1.0}  # θ₊, θ₋, λ₊, λ₋, μ
    zero = ns.motor_friction_ocp(2, 1, guess="zero").transcribe("radau", 1)
    assert {tr.value for tr in zero.model.ocp.y.values()} == {0.0}
    ocp = prc.OCP(T=2, tf=1.0)
    ocp.state("v", start=0.0)
    with pytest.raises(ProblemError, match="start"):
        ocp.switched("f", lambda v: [v.v], [[1], [-1]], {"v": [lambda v: -1.0, lambda v: 1.0]}, start="half")
