"""A fully actuated two-link arm swinging up (issue 18's small one-shot case), as a PyRoboCOP-compatible class.

Two uniform links (mass 1 kg, length 1 m, centre of mass at the middle) hang from a fixed shoulder; a torque
acts at each joint.  States (q1, q2, q̇1, q̇2): the shoulder angle from hanging down and the elbow angle
relative to the first link; controls (τ1, τ2).  The dynamics are the manipulator equations M(q) q̈ + c(q, q̇) +
G(q) = τ written implicitly (no inverse of M), once, in :func:`arm_residual` with the sine and cosine passed in,
so the same function builds the Pyomo model (numpy's ``np.sin`` on the package's symbols) and CasADi's symbols
(``ca.sin``) for the side-by-side comparison.  From hanging at rest to upright at rest (π, 0, 0, 0) in 3 s.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from pyomo_robocop.testing.smooth import _PinnedFinalState

MASS, LENGTH, GRAVITY = 1.0, 1.0, 9.81  # kg, m, m/s² (both links alike)
TORQUE = 25.0  # N·m, bound on each joint torque
SPEED = 20.0  # rad/s, bound on each joint speed


def arm_residual(x: Sequence[Any], xdot: Sequence[Any], u: Sequence[Any], sin: Callable, cos: Callable) -> list:
    """The 4 implicit residuals at one point: ẋ0 - q̇1, ẋ1 - q̇2 and M(q) [ẋ2, ẋ3] + c(q, q̇) + G(q) - τ."""
    m, length, g = MASS, LENGTH, GRAVITY
    lc, inertia = length / 2, m * length**2 / 12
    q1, q2, dq1, dq2 = x[0], x[1], x[2], x[3]
    c2, s2 = cos(q2), sin(q2)
    m11 = 2 * inertia + m * lc**2 + m * (length**2 + lc**2 + 2 * length * lc * c2)
    m12 = inertia + m * (lc**2 + length * lc * c2)
    m22 = inertia + m * lc**2
    h = m * length * lc * s2
    g2 = m * lc * g * sin(q1 + q2)
    g1 = (m * lc + m * length) * g * sin(q1) + g2
    return [
        xdot[0] - dq1,
        xdot[1] - dq2,
        m11 * xdot[2] + m12 * xdot[3] - h * (2 * dq1 * dq2 + dq2 * dq2) + g1 - u[0],
        m12 * xdot[2] + m22 * xdot[3] + h * dq1 * dq1 + g2 - u[1],
    ]


def arm_running_cost(x: Sequence[Any], u: Sequence[Any]) -> Any:
    """The running-cost density (q1 - π)² + q2² + 0.1 (q̇1² + q̇2²) + 0.01 (τ1² + τ2²)."""
    return (x[0] - np.pi) ** 2 + x[1] ** 2 + 0.1 * (x[2] ** 2 + x[3] ** 2) + 0.01 * (u[0] ** 2 + u[1] ** 2)


class TwoLinkArm(_PinnedFinalState):
    """The arm's swing-up on ``T`` elements of ``dt`` s (module docstring); zero guess, final state pinned."""

    def __init__(self, T: int = 100, dt: float = 0.03):
        self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc = 4, 0, 2, 0, 0
        self.T = T
        self.times = dt * np.arange(T + 1)
        self.x_final = np.array([np.pi, 0.0, 0.0, 0.0])

    def bounds(self, t: int):
        """(lb, ub) over [q1, q2, q̇1, q̇2, ẋ (4), τ1, τ2] for element index t."""
        ub = np.array([2 * np.pi, 2 * np.pi, SPEED, SPEED] + [1e3] * 4 + [TORQUE, TORQUE])
        return -ub, ub

    def objective(self, t, x, xdot, y, u, params):
        return arm_running_cost(x, u)

    def constraint(self, c, t, x, xdot, y, u, params):
        """Write the 4 implicit ODE residuals into c (shape (4, 1))."""
        for i, row in enumerate(arm_residual(x, xdot, u, np.sin, np.cos)):
            c[i] = row
