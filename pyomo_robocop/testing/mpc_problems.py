"""Horizons for model-predictive control (``pyomo_robocop.control.run_mpc``), as :class:`~pyomo_robocop.OCP`.

``cartpole_horizon()`` is :class:`~pyomo_robocop.testing.smooth.CartPole`'s dynamics (the MJCF model of
:mod:`~pyomo_robocop.testing.mujoco_models` has the same parameters) on a short horizon — 40 elements of
0.05 s — with a cost that does not care which way up the pole is counted: ``1 + cos θ`` is 0 at θ = ±π, so
the controller may swing either way.  The first plan starts from a guess that swings up (θ from 0 to π over
the horizon): from the hanging rest the zero guess is a stationary point of the cost.
"""

from __future__ import annotations

import numpy as np

from pyomo_robocop.ocp import OCP
from pyomo_robocop.testing.smooth import CartPole


def cartpole_horizon(T: int = 40, dt: float = 0.05, system: CartPole | None = None, swing_up: bool = True) -> OCP:
    """The horizon; ``swing_up`` the guess of the first plan: θ from 0 to π (from hanging), else θ ≡ π."""
    cp = system or CartPole()
    m_c, m_p, l, g = cp.m_c, cp.m_p, cp.l, cp.g
    horizon = T * dt
    ocp = OCP(T=T, tf=horizon)
    ocp.state("p", lb=-5.0, ub=5.0, start=0.0)
    guess = (lambda t: np.pi * np.minimum(t / horizon, 1.0)) if swing_up else np.pi
    ocp.state("theta", start=0.0, init=guess)
    ocp.state("pdot", lb=-10.0, ub=10.0, start=0.0)
    ocp.state("thetadot", lb=-20.0, ub=20.0, start=0.0)
    ocp.control("f", lb=-20.0, ub=20.0)

    def denominator(v):
        return m_c + m_p * np.sin(v.theta) ** 2

    ocp.set_der("p", lambda v: v.pdot)
    ocp.set_der("theta", lambda v: v.thetadot)
    ocp.set_der(
        "pdot",
        lambda v: (v.f + m_p * np.sin(v.theta) * (l * v.thetadot**2 + g * np.cos(v.theta))) / denominator(v),
    )
    ocp.set_der(
        "thetadot",
        lambda v: (
            (
                -v.f * np.cos(v.theta)
                - m_p * l * v.thetadot**2 * np.cos(v.theta) * np.sin(v.theta)
                - (m_c + m_p) * g * np.sin(v.theta)
            )
            / (l * denominator(v))
        ),
    )
    ocp.add_objective(
        running=lambda v: running_cost(v.p, v.theta, v.pdot, v.thetadot, v.f),
        terminal=lambda v: terminal_cost(v.p, v.theta, v.pdot, v.thetadot),
    )
    return ocp


def running_cost(p, theta, pdot, thetadot, f):
    """The horizon's running-cost density (numpy functions: works on Pyomo and CasADi symbols alike)."""
    return 10 * (1 + np.cos(theta)) + 0.5 * p**2 + 0.05 * pdot**2 + 0.05 * thetadot**2 + 1e-3 * f**2


def terminal_cost(p, theta, pdot, thetadot):
    """The horizon's terminal cost at t_f."""
    return 50 * (1 + np.cos(theta)) + 5 * thetadot**2 + 5 * p**2 + pdot**2


def upright_error(theta: np.ndarray) -> np.ndarray:
    """|θ − π| wrapped to [0, π]: the distance from upright whichever way the pole went round."""
    return np.abs((np.asarray(theta) - np.pi + np.pi) % (2 * np.pi) - np.pi)
