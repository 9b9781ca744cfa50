"""Horizons for model-predictive control (``pyomo_robocop.control.run_mpc``), as :class:`~pyomo_robocop.OCP`.

``cartpole_horizon()`` is :class:`~pyomo_robocop.testing.smooth.CartPole`'s dynamics (the MJCF model of
:mod:`~pyomo_robocop.testing.mujoco_models` has the same parameters) on a short horizon — 40 elements of
0.05 s — with a cost that does not care which way up the pole is counted: ``1 + cos θ`` is 0 at θ = ±π, so
the controller may swing either way.  The first plan starts from a guess that swings up (θ from 0 to π over
the horizon): from the hanging rest the zero guess is a stationary point of the cost.

``PusherSliderHorizon(goal)`` is :class:`~pyomo_robocop.testing.contacts.PlanarPusherSlipping`'s dynamics and
pairs (the same bounds, μ, limit surface) on a short horizon — 25 elements of 0.1 s — with a running cost
towards a goal pose instead of the goal pinned at the final time: what a receding horizon needs, since the goal
is usually beyond the horizon's reach (the slider moves ≤ 0.083 m/s).  Its limit surface's c (the ratio
m_max/f_max) is ``c_scale``·c_m, by default 2 c_m: MuJoCo's slider on 25 Coulomb feet
(:mod:`~pyomo_robocop.testing.pushing_plant`) turns about three times less readily than the ellipsoid with
c_m predicts; measured on the 8 s loop to (0.3, 0.1, 0): final error 37.9 mm / 0.096 rad with c_m, 18.5 mm /
0.053 rad with 2 c_m, 40.5 mm / 0.046 rad with 3 c_m.
"""

from __future__ import annotations

import numpy as np

from pyomo_robocop.ocp import OCP
from pyomo_robocop.testing.contacts import PlanarPusherSlipping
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


class PusherSliderHorizon(PlanarPusherSlipping):
    """The pusher–slider on a horizon of ``T`` elements of ``dt`` s towards ``goal`` = (x, y, θ):
    running cost w_p |p − p_goal|² + w_θ (θ − θ_goal)² + w_3 x3² + w_u |f|², the terminal cost ``terminal``
    times the pose terms; no final-time bounds; limit surface with c = ``c_scale``·c_m."""

    bounds_finaltime = None  # the goal is a cost, not a constraint

    def __init__(
        self, goal=(0.3, 0.1, 0.0), T: int = 25, dt: float = 0.1, weights=(10.0, 0.1, 0.01, 1e-3), c_scale=2.0
    ):
        super().__init__(goal[:2], T=T, dt=dt)
        self.Lmat = self.Lmat.copy()
        self.Lmat[2, 2] /= c_scale**2  # c = c_scale·c_m (module docstring)
        self.goal = tuple(float(g) for g in goal)
        self.weights, self.terminal = weights, 10.0

    def get_names(self):
        return {"x": ["x", "y", "theta", "x3"], "y": ["y0", "y1", "y2", "y3"], "u": ["f_n", "f_t"]}

    def pose_cost(self, x):
        gx, gy, gth = self.goal
        w_p, w_th = self.weights[:2]
        return w_p * ((x[0] - gx) ** 2 + (x[1] - gy) ** 2) + w_th * (x[2] - gth) ** 2

    def objective(self, t, x, xdot, y, u, params):
        w_3, w_u = self.weights[2:]
        return self.pose_cost(x) + w_3 * x[3] ** 2 + w_u * (u[0] ** 2 + u[1] ** 2)

    def objective_mayer(self, x0, xf, params):
        return self.terminal * self.pose_cost(xf)


# How the pusher–slider horizon's pairs are handled per re-solve (options of the δ loop, solve/mpcc_options.py):
PAIR_HANDLING = {
    # our default: scholtes per pair, δ from 1 by κ = 0.1 to a measured residual of 1e-8, then the polish
    "delta_loop": {},
    # δ following Ipopt's barrier parameter inside one run (δ = max(δ_min, min(δ, μ))) to 1e-10, Ipopt tol 1e-8
    # (μ then ends near 1e-9), accepted at a residual of 1e-4
    "in_run": {"preset": "pyrobocop_reference", "delta_min": 1e-10, "tol": 1e-4, "options": {"tol": 1e-8}},
}
