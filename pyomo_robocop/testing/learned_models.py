"""Test problems with learned or elastic models (spec §6.12-§6.14) as PyRoboCOP-compatible classes.

Each class's model is described in the example script that solves it: ``examples/belt_drive.py`` (the
belt-drive subtasks), ``examples/pendulum_nn.py`` (the pendulum with a tanh network for ω̇),
``examples/maze/maze.py`` (the circular maze with a GP one-step model; the GP files ``gp_ring<r>.npz`` and
the simulator they were fitted on live in ``examples/maze/``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pyomo_robocop.learned import GaussianProcess, gp_expression, network_expressions
from pyomo_robocop.testing.smooth import InvertedPendulum

BIG = 1e30  # the reference's "unbounded"

# -- belt drive (spec §6.13, §6.14) ----------------------------------------------------------------------
BELT_DRIVE_REFERENCE = {
    1: {"objective": 86.82027569, "iterations": 38, "final_p1": (0.55, 0.1901, 0.5097), "n": 8812, "m": 7800},
    2: {
        "objective": 107.1898294,
        "iterations": 2117,
        "final_p1": (0.38997, 0.23000, 0.35028),
        "n": 3168,
        "m": 2800,
    },
}
# the reference's subtask-2 fallback start: subtask 1's target positions
TARGET_START = (0.55, 0.23, 0.5325, 0.55, 0.23, 0.34)

K_LOOP = 63.34  # N/m, belt stiffness
C_LOOP = 4.613  # N s/m, belt damping
MASS = 0.042  # kg, each key point
GRAVITY = 10.0  # m/s², as hard-coded in the reference
LENGTH = 0.1418  # m, rest length of the loop between the key points


def _norm(v):
    return np.sqrt(sum(vi**2 for vi in v))


class BeltDriveSubtask1:
    """Hook the lower key point under the first pulley: 12 states, 5 algebraic (2 pairs), 3 controls."""

    def __init__(self, T: int = 200, dt: float = 0.03):
        self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc = 12, 5, 3, 0, 2
        self.T = T
        self.times = dt * np.arange(T + 1)
        self.k, self.c, self.m1, self.m2 = K_LOOP, C_LOOP, MASS, MASS
        self.length = LENGTH
        self.bottom = np.array([0.55, 0.23, 0.34])  # pulley bottom point
        self.eps = 1e-8
        self.start = np.array([0.55, 0.0, 0.4825, 0.55, 0.0, 0.34])
        self.target = np.array(TARGET_START)
        self.u_target = np.array([0.0, 0.0, (self.target[2] - self.target[5] - self.length) * self.k])

    def get_info(self):
        return self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc, self.T, self.times, 0, 0

    def bounds(self, t: int):
        """[p (6), v (6), xdot (12), y (5), u (3)]."""
        lb = np.r_[
            np.full(6, -0.7), np.full(6, -0.12), np.full(12, -BIG), [0, 0, 0, self.eps, 0], np.full(3, -20.0)
        ]
        ub = np.r_[np.full(6, 0.7), np.full(6, 0.12), np.full(12, BIG), np.full(5, BIG), np.full(3, 20.0)]
        return lb, ub

    def initialpoint(self, t: int):
        x = np.r_[0.55, 0.23, 0.4825, 0.55, 0.23, 0.34, np.zeros(6)]
        return x, np.zeros(12), np.zeros(5), np.zeros(3)

    def initialcondition(self):
        return np.r_[self.start, np.zeros(6)]

    def get_complementarity_info(self):
        """y0 ⊥ y2 and y1 ⊥ y3, both measured from their lower bounds."""
        return np.array([0, 1]), np.array([0, 0]), np.array([2, 3]), np.array([0, 0])

    def objective(self, t, x, xdot, y, u, params):
        pos = sum((x[i] - self.target[i]) ** 2 for i in range(6))
        vel = sum(x[i] ** 2 for i in range(6, 12))
        eff = sum((u[i] - self.u_target[i]) ** 2 for i in range(3))
        return 1000 * pos + 10 * vel + 1e-5 * eff

    def constraint(self, c, t, x, xdot, y, u, params):
        """15 residuals: kinematics (6), key-point dynamics (6), elastic slack, pulley distance, obstacle."""
        p1, p2, v1, v2 = x[0:3], x[3:6], x[6:9], x[9:12]
        dist = _norm(p1 - p2)
        F = [y[0] * (p1[i] - p2[i]) / dist for i in range(3)]
        D = [self.c * (v1[i] - v2[i]) for i in range(3)]
        for i in range(3):
            c[i] = xdot[i] - v1[i]
            c[3 + i] = xdot[3 + i] - v2[i]
            c[6 + i] = xdot[6 + i] - ((u[i] - F[i] - D[i]) / self.m1 - (GRAVITY if i == 2 else 0.0))
            c[9 + i] = xdot[9 + i] - ((F[i] + D[i]) / self.m2 - ((y[1] / self.m2 + GRAVITY) if i == 2 else 0.0))
        c[12] = y[2] - (y[0] / self.k + self.length - dist)
        c[13] = y[3] - np.sqrt(sum((p2[i] - self.bottom[i]) ** 2 for i in range(3)) + self.eps**2)
        c[14] = y[4] - (
            (p2[0] - 0.55) ** 2 / 20**2 + (p2[1] - 0.21) ** 2 / 2**2 + (p2[2] - 0.37) ** 2 / 8**2 - 1e-4
        )


class BeltDriveSubtask2:
    """Carry the upper key point to the second pulley: 18 states, 3 algebraic (1 pair), 6 controls.

    ``start``: the six initial key-point coordinates (p1, p2), e.g. subtask 1's final state.
    """

    def __init__(self, start: Sequence[float] = TARGET_START, T: int = 50, dt: float = 0.02):
        self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc = 18, 3, 6, 0, 1
        self.T = T
        self.times = dt * np.arange(T + 1)
        self.k, self.c, self.m1 = K_LOOP, C_LOOP, MASS
        self.length = LENGTH - 0.03  # the part of the loop already wrapped on the first pulley
        self.centre = np.array([0.55, 0.23, 0.37])  # first pulley's centre c_p
        second = np.array([0.42, 0.23, 0.37])  # second pulley's centre (scenario 1)
        self.ellipse_centre = second - np.array([1.0, 0.0, 0.0])
        self.start = np.asarray(start, dtype=float).reshape(6)
        self.target = np.array([0.39, 0.23, 0.35, 0.55, 0.23, 0.3])
        self.angle_target = np.array([0.0, -math.pi / 2, 3 * math.pi / 8])
        self.y0_target = (float(np.linalg.norm(self.target[:3] - self.centre)) - self.length) * self.k

    def get_info(self):
        return self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc, self.T, self.times, 0, 0

    def bounds(self, t: int):
        """[p (6), v (6), angles (3), rates (3), xdot (18), y (3), u (6)]."""
        lb = np.r_[
            np.full(6, -0.7), np.full(6, -0.27), np.full(6, -10.0), np.full(18, -BIG), [self.y0_target / 2, 0, 0]
        ]
        ub = np.r_[np.full(6, 0.7), np.full(6, 0.27), np.full(6, 10.0), np.full(18, BIG), np.full(3, BIG)]
        return np.r_[lb, [-10, -10, -10, 0, -10, -200]], np.r_[ub, [10, 10, 10, 0, 10, 200]]

    def initialpoint(self, t: int):
        """Target positions and angles, zero rates; the tension starts at its target y0* (the spec leaves
        the y guess open: with y = 0 Ipopt's L-BFGS run ends in a restoration failure after 1482 iterations,
        with y0 = y0* it takes 2104 iterations to J = 107.18982, the reference's 2117 to 107.18983)."""
        x = np.r_[self.target, np.zeros(6), self.angle_target, np.zeros(3)]
        return x, np.zeros(18), np.array([self.y0_target, 0.0, 0.0]), np.zeros(6)

    def initialcondition(self):
        return np.r_[self.start, np.zeros(12)]

    def get_complementarity_info(self):
        """y0 ⊥ y1 (tension only when the belt is taut), y0 measured from its lower bound y0*/2."""
        return np.array([0]), np.array([0]), np.array([1]), np.array([0])

    def objective(self, t, x, xdot, y, u, params):
        pos = sum((x[i] - self.target[i]) ** 2 for i in range(3))
        vel = sum(x[i] ** 2 for i in range(6, 9))
        eff = sum(u[i] ** 2 for i in range(6))
        ang = sum((x[12 + i] - self.angle_target[i]) ** 2 for i in range(3))
        rate = sum(x[15 + i] ** 2 for i in range(3))
        return (
            1000 * pos
            + vel
            + 1e-5 * eff
            + 100 * ang
            + rate
            + 100 * (y[0] - self.y0_target) ** 2
            + 1e4 * (x[1] - self.target[1]) ** 2
        )

    def constraint(self, c, t, x, xdot, y, u, params):
        """20 residuals: kinematics (6), dynamics (6), angles (6), elastic slack, ellipsoid."""
        p1, v1 = x[0:3], x[6:9]
        rel = [p1[i] - self.centre[i] for i in range(3)]
        dist = _norm(rel)
        for i in range(3):
            c[i] = xdot[i] - x[6 + i]
            c[3 + i] = xdot[3 + i] - x[9 + i]
            F = y[0] * rel[i] / dist
            c[6 + i] = xdot[6 + i] - ((u[i] - F - self.c * v1[i]) / self.m1 - (GRAVITY if i == 2 else 0.0))
            c[9 + i] = xdot[9 + i]  # the hooked key point does not move
            c[12 + i] = xdot[12 + i] - x[15 + i]
            c[15 + i] = xdot[15 + i] - u[3 + i]
        c[18] = y[1] - (y[0] / self.k + self.length - dist)
        e = self.ellipse_centre
        c[19] = y[2] - ((p1[0] - e[0]) ** 2 / 4 + (p1[1] - e[1]) ** 2 + (p1[2] - e[2]) ** 2 / 4 - 1e-4)


# -- pendulum through a tanh network -----------------------------------------------------------------
class NeuralPendulum(InvertedPendulum):
    """The swing-up with ω̇ given by a network instead of the physics (``compiled``: the network's route,
    as :func:`~pyomo_robocop.learned.network_expressions` takes it)."""

    def __init__(self, net, compiled: bool | str = "auto", **kw):
        super().__init__(**kw)
        self.net = net
        self.compiled = compiled

    def constraint(self, c, t, x, xdot, y, u, params):
        c[0] = xdot[0] - x[1]
        inputs = [np.sin(x[0]), np.cos(x[0]), x[1], u[0]]
        c[1] = xdot[1] - network_expressions(self.net, inputs, compiled=self.compiled)[0]


# -- circular maze with a GP one-step model (spec §6.12 style) -----------------------------------------
H = 1.0 / 30.0  # s, the maze's control / sampling step


@dataclass(frozen=True)
class Ring:
    """One ring channel: radius (m), gate angle and half-width (rad), barrier angle (rad)."""

    radius: float
    gate: float
    gate_half_width: float
    barrier: float


# ring 1 (outer) … ring 4 (inner); starts and gates as the reference's tasks (spec §6.12)
RINGS = {
    1: Ring(0.110, math.pi / 4, 0.06, math.pi / 4 + math.pi),
    2: Ring(0.085, 0.0, 0.08, math.pi),
    3: Ring(0.060, math.pi / 4, 0.11, math.pi / 4 + math.pi),
    4: Ring(0.035, 0.0, 0.18, math.pi),
}
START = {1: 0.0, 2: math.pi / 4, 3: 0.0, 4: math.pi / 4}


def load_model(ring: int, folder: Path) -> tuple[GaussianProcess, np.ndarray]:
    """(GP of the marble acceleration, servo coefficients (2, 2, 3)) of ring ``ring``."""
    path = Path(folder) / f"gp_ring{ring}.npz"
    with np.load(path) as f:
        servo = np.asarray(f["servo"], dtype=float)
    return GaussianProcess.load(path), servo


class MazeGP:
    """Marble on ring ``ring`` driven to the gate: 6 states, 2 controls, explicit Euler on the learned map.

    ``folder`` holds the fitted models ``gp_ring<r>.npz`` (examples/maze/); ``compiled`` the GP's route, as
    :func:`~pyomo_robocop.learned.gp_expression` takes it.
    """

    def __init__(self, ring: int, T: int = 90, *, folder: Path, compiled: bool | str = "auto"):
        if ring not in RINGS:
            raise ValueError(f"ring = {ring}: the maze has rings 1, 2, 3, 4")
        self.ring = ring
        self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc = 6, 0, 2, 0, 0
        self.T = T
        self.times = H * np.arange(T + 1)
        self.gp, self.servo = load_model(ring, folder)
        self.theta0 = START[ring]
        self.target = RINGS[ring].gate
        self.u_alpha, self.u_max = 0.2, 0.1
        self.compiled = compiled

    def get_info(self):
        return self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc, self.T, self.times, 0, 0

    def bounds(self, t: int):
        """[θ, θ̇, β, β̇, γ, γ̇, xdot (6), u (2)]."""
        xb = np.array([2 * np.pi, 10, 2 * np.pi, 10, 2 * np.pi, 10])
        ub = np.r_[xb, np.full(6, BIG), np.full(2, self.u_max)]
        return -ub, ub

    def initialpoint(self, t: int):
        return np.zeros(6), np.zeros(6), np.zeros(0), np.zeros(2)

    def initialcondition(self):
        return np.array([self.theta0, 0, 0, 0, 0, 0.0])

    def one_step(self, x, u):
        """F(x, u): the learned one-step map (works on floats and on the solver's symbols alike)."""
        nxt = []
        for axis in range(2):
            a, ad, uu = x[2 + 2 * axis], x[3 + 2 * axis], u[axis]
            c = self.servo[axis]
            nxt.append((c[0, 0] * a + c[0, 1] * ad + c[0, 2] * uu, c[1, 0] * a + c[1, 1] * ad + c[1, 2] * uu))
        mid_b = 0.5 * (x[2] + nxt[0][0])
        mid_g = 0.5 * (x[4] + nxt[1][0])
        acc = gp_expression(self.gp, [x[1], np.sin(x[0]), np.cos(x[0]), mid_b, mid_g], compiled=self.compiled)
        omega = x[1] + H * acc
        return [x[0] + 0.5 * H * (x[1] + omega), omega, nxt[0][0], nxt[0][1], nxt[1][0], nxt[1][1]]

    def objective(self, t, x, xdot, y, u, params):
        effort = sum(self.u_alpha**2 * (np.cosh((u[i] / self.u_max) / self.u_alpha) - 1) for i in range(2))
        return (x[0] - self.target) ** 2 + 0.1 * x[1] ** 2 + effort

    def constraint(self, c, t, x, xdot, y, u, params):
        F = self.one_step(x, u)
        for i in range(6):
            c[i] = xdot[i] - (F[i] - x[i]) / H


def maze_features(X: np.ndarray, U: np.ndarray, servo: np.ndarray) -> np.ndarray:
    """GP inputs (θ̇, sin θ, cos θ, β̄, γ̄) for states X (M, 6) and controls U (M, 2)."""
    mid = []
    for axis in range(2):
        a, ad, u = X[:, 2 + 2 * axis], X[:, 3 + 2 * axis], U[:, axis]
        nxt = servo[axis, 0, 0] * a + servo[axis, 0, 1] * ad + servo[axis, 0, 2] * u
        mid.append(0.5 * (a + nxt))
    return np.c_[X[:, 1], np.sin(X[:, 0]), np.cos(X[:, 0]), mid[0], mid[1]]
