"""Piecewise-constant controls on a control grid coarser than the elements (issue 21, fourth part)."""

from __future__ import annotations

import numpy as np
import pytest

import pyomo_robocop as prc
from pyomo_robocop.testing.smooth import InvertedPendulum


def _intervals(controls, column: str, m: int) -> list[np.ndarray]:
    interval = controls["element"].to_numpy() // m
    return [controls[column].to_numpy()[interval == c] for c in np.unique(interval)]


@pytest.mark.parametrize("scheme,ncp", [("radau", 1), ("radau", 3), ("legendre", 2)])
def test_class_controls_held_over_intervals(ipopt, scheme, ncp):
    free = prc.solve(prc.transcribe(InvertedPendulum(T=40), scheme=scheme, ncp=ncp))
    held = prc.solve(prc.transcribe(InvertedPendulum(T=40), scheme=scheme, ncp=ncp, hold_controls=5))
    assert free.status == held.status == "optimal"
    pieces = _intervals(held.controls, "u0", 5)
    assert len(pieces) == 8 and all(np.ptp(p) < 1e-8 for p in pieces)  # one value per interval of 5 elements
    assert len({round(p[0], 6) for p in pieces}) > 1  # and they differ between intervals
    assert held.objective >= free.objective - 1e-9  # a restriction of the same problem
    assert max(np.ptp(p) for p in _intervals(free.controls, "u0", 5)) > 1e-2  # the free one varies inside


def test_ocp_hold_per_control_and_a_shorter_last_interval(ipopt):
    ocp = prc.OCP(T=42, tf=2.1)
    ocp.state("theta", start=0.0)
    ocp.state("omega", start=0.0)
    ocp.control("tau", lb=-10, ub=10, hold=4)  # held over 4 elements
    ocp.control("push", lb=-1, ub=1)  # free
    ocp.set_der("theta", lambda v: v.omega)
    ocp.set_der("omega", lambda v: (v.tau + v.push - 9.81 * np.sin(v.theta)) / 9.81)
    ocp.add_objective(running=lambda v: (v.theta - np.pi) ** 2 + v.omega**2 + 0.01 * v.tau**2 + v.push**2)
    res = ocp.solve()
    assert res.status == "optimal"
    pieces = _intervals(res.controls, "tau", 4)
    assert [len(p) for p in pieces] == [4] * 10 + [2]  # 42 = 10·4 + 2
    assert all(np.ptp(p) < 1e-8 for p in pieces)
    assert max(np.ptp(p) for p in _intervals(res.controls, "push", 4)) > 1e-4  # the other control is free


@pytest.mark.parametrize("hold", [0, 1.5, True, -2])
def test_bad_hold_is_refused(hold):
    with pytest.raises(prc.ProblemError, match="hold"):
        prc.transcribe(InvertedPendulum(T=10), hold_controls=hold)
    ocp = prc.OCP(T=10, tf=1.0)
    with pytest.raises(prc.ProblemError, match="hold"):
        ocp.control("u", hold=hold)
    assert ocp._holds == {} and ocp._controls == []  # noqa: SLF001 — a refused declaration leaves nothing
