"""Complementarity pairs on any collocation scheme (issue 21, first part): a pair at every collocation point and
cross pairs between the points of an element, so the active side is one per element."""

from __future__ import annotations

import pytest

import pyomo_robocop as prc
from pyomo_robocop.testing.contacts import VBPExample


@pytest.mark.parametrize(
    "scheme,ncp,method", [("radau", 2, "direct"), ("legendre", 2, "direct"), ("radau", 2, "pyomo.dae")]
)
def test_pairs_on_two_point_schemes(ipopt, scheme, ncp, method):
    tr = prc.transcribe(VBPExample(1, T=20), scheme=scheme, ncp=ncp, method=method)
    # one pair per point (T·K) and K(K-1) cross pairs per element
    assert len(tr.block.cc) == 20 * ncp and len(tr.block.cc_cross) == 20 * ncp * (ncp - 1)
    res = prc.solve_ocp_mpcc(tr, progress=False)
    assert res.status == "optimal", res.message
    assert res.info["residual"] <= 1e-8
    # one active side per element: v ≡ 0 or w ≡ 0 at all of its points
    for _, rows in res.complementarity.groupby("element"):
        assert (rows.a.abs() < 1e-6).all() or (rows.b.abs() < 1e-6).all()
    # measured: 0.80349234 (Radau 2), 0.80360453 (Legendre 2, Radau 3) against 0.72039 for implicit Euler on the
    # same 20 elements and 0.80192 on 100 (spec §6.11): the higher orders agree with each other to 1.4e-4
    assert res.objective == pytest.approx(0.8036, rel=2e-3)


def test_one_point_per_element_adds_no_cross_pairs(ipopt):
    tr = prc.transcribe(VBPExample(1, T=20), scheme="radau", ncp=1)
    assert tr.block.component("cc_cross") is None and len(tr.block.cc) == 20
    res = prc.solve_ocp_mpcc(tr, progress=False)
    assert res.status == "optimal" and res.objective == pytest.approx(0.7203933757, rel=1e-8)
