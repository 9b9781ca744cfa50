"""The two-link arm of issue 18's small one-shot case (pyomo_robocop.testing.arm) solves to its optimum."""

from __future__ import annotations

import numpy as np
import pytest

import pyomo_robocop as prc
from pyomo_robocop.testing.arm import TwoLinkArm, arm_residual


def test_arm_swings_up(ipopt):
    res = prc.solve(prc.transcribe(TwoLinkArm(), scheme="radau", ncp=1))
    assert res.status == "optimal" and res.iterations == 36
    assert res.objective == pytest.approx(8.78902428, rel=1e-8)  # CasADi's optimum of the same NLP: 2e-16 rel
    np.testing.assert_allclose(res.final_state, [np.pi, 0, 0, 0], atol=1e-9)


def test_residual_is_the_manipulator_equation():
    x, xdot, u = [0.3, -0.7, 1.1, 0.4], [1.1, 0.4, 0.5, -0.2], [2.0, -1.0]
    r = arm_residual(x, xdot, u, np.sin, np.cos)
    assert r[:2] == [0.0, 0.0]
    # at rest, hanging straight down, with no torque: no residual; a torque alone shows up as -τ
    assert np.allclose(arm_residual([0, 0, 0, 0], [0, 0, 0, 0], [0, 0], np.sin, np.cos), 0)
    assert np.allclose(arm_residual([0, 0, 0, 0], [0, 0, 0, 0], [1.5, -2.0], np.sin, np.cos)[2:], [-1.5, 2.0])
    assert all(np.isfinite(r))
