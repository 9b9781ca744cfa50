"""Problem builders for sweeps (``prc.solve_many``): module-level, so they pickle to process pools.

``pendulum_from(theta0, omega0, T)`` is the swing-up of :class:`~pyomo_robocop.testing.smooth.InvertedPendulum`
from another initial state.  ``faulty_case(kind, ...)`` builds a case that fails in a named way, for the tests
of failures-as-rows: ``"ok"`` a pendulum; ``"raise"`` an exception in the builder; ``"infeasible"`` a pendulum
that must be upright at t_f with a torque of at most 0.01 (15 iterations); ``"slow"`` the same with a torque of
2 on 400 elements (230 iterations, 2.5 s here: five times a time limit of 0.5 s; on 200 elements it took 0.86 s
once the build had become faster, and a quiet run could end before the limit); ``"kill"`` a builder that
kills its own worker process (never run it serially).
"""

from __future__ import annotations

import os
import signal

import numpy as np

from pyomo_robocop.testing.smooth import InvertedPendulum


class PendulumFrom(InvertedPendulum):
    """The swing-up from (θ₀, ω₀), optionally with the final state pinned upright and a torque limit."""

    def __init__(self, theta0: float, omega0: float, T: int = 40, dt: float | None = None, torque: float = 10.0):
        super().__init__(T=T, dt=dt if dt is not None else 6.0 / T)
        self.x0 = np.array([float(theta0), float(omega0)])
        self.torque = float(torque)
        self.upright = torque < 10.0

    def bounds(self, t: int):
        lb, ub = super().bounds(t)
        lb[4], ub[4] = -self.torque, self.torque
        return lb, ub

    def initialcondition(self):
        return self.x0.copy()

    def get_names(self):
        return {"x": ["theta", "omega"], "u": ["tau"]}

    def bounds_finaltime(self):
        if not self.upright:
            return [-2 * np.pi, -10.0], [2 * np.pi, 10.0]
        return [np.pi, 0.0], [np.pi, 0.0]


def pendulum_from(theta0: float, omega0: float, T: int = 40) -> PendulumFrom:
    return PendulumFrom(theta0, omega0, T)


def faulty_case(kind: str, theta0: float = 0.0, omega0: float = 0.0) -> PendulumFrom:
    if kind == "ok":
        return PendulumFrom(theta0, omega0, T=30)
    if kind == "raise":
        raise ValueError(f"no problem for theta0 = {theta0}")
    if kind == "infeasible":
        return PendulumFrom(theta0, omega0, T=30, torque=0.01)
    if kind == "slow":  # 230 Ipopt iterations, 2.5 s, before it declares local infeasibility
        return PendulumFrom(theta0, omega0, T=400, torque=2.0)
    if kind == "kill":
        os.kill(os.getpid(), signal.SIGKILL)
    raise ValueError(f"unknown kind {kind!r}")
