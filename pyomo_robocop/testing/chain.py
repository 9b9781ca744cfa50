"""The chain of masses (Wirsching, Ohtsuka and Diehl 2006, "Fast NMPC of a chain of masses"), in a vertical plane.

n point masses hang between a fixed anchor at the origin and a free end E, joined by n + 1 springs; the end's
velocity is the control.  States per mass i = 1 … n: its position (x_i, z_i) and velocity (vx_i, vz_i), then
the end's position (x_E, z_E): 4n + 2 states, 2 controls.  The OCP moves the chain from a straight line to a
new end point and damps it; sized by n, it is the benchmark family of banded KKT systems whose bandwidth grows
with the number of states (``benchmarks/factorisation.py``).

The dynamics are written once, on plain arithmetic (``+ - * / **``), so the same functions build the Pyomo
expressions of :func:`chain_ocp` and the CasADi symbols of the comparison (``chain_rates`` on ``SX`` entries).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from pyomo_robocop.ocp import OCP

# One elastic string cut into n masses: at n = 5 the constants of Wirsching et al. (m = 0.03 kg, L = 0.033 m)
# with acados's D = 1 N/m; for other n the same total mass, stiffness and rest length, so the family differs
# in size, not in physics.
TOTAL_MASS = 0.15  # kg
STRING_STIFFNESS = 1.0 / 6.0  # N/m, the n + 1 springs in series
STRING_LENGTH = 0.2  # m, their rest lengths summed
GRAVITY = 9.81  # m/s², along -z
END_START = (1.0, 0.0)  # m, the free end at t = 0 (the masses on the straight line to it, at rest)
END_GOAL = (0.6, -0.4)  # m, where the running cost pulls the end
WEIGHTS = {"end": 10.0, "velocity": 1.0, "control": 0.01}  # of |E - goal|², Σ|v_i|², |u|²
SPEED = 1.0  # m/s, bound on each component of the end's velocity


def state_names(n: int) -> list[str]:
    """The 4n + 2 state names in declaration order: x1, z1, vx1, vz1, …, xE, zE."""
    return [f"{c}{i}" for i in range(1, n + 1) for c in ("x", "z", "vx", "vz")] + ["xE", "zE"]


def _tension(dx: Any, dz: Any, n: int) -> tuple[Any, Any]:
    """The force a spring of the n-mass chain stretched by (dx, dz) pulls its far end back with, as (F_x, F_z):
    D (1 - L/|d|) d with D = (n + 1) D_string, L = L_string / (n + 1)."""
    stiffness, rest = (n + 1) * STRING_STIFFNESS, STRING_LENGTH / (n + 1)
    scale = stiffness * (1.0 - rest / (dx * dx + dz * dz) ** 0.5)
    return scale * dx, scale * dz


def chain_rate(x: Sequence[Any], u: Sequence[Any], n: int, k: int) -> Any:
    """The k-th entry of ẋ for the states ``x`` (in :func:`state_names` order) and the end velocity ``u`` =
    (u_x, u_z), in the scalars' own arithmetic (floats, Pyomo expressions, CasADi SX)."""
    if k >= 4 * n:
        return u[k - 4 * n]
    i, component = divmod(k, 4)
    if component < 2:
        return x[k + 2]

    def node(j: int) -> tuple[Any, Any]:  # node 0 the anchor, 1 … n the masses, n + 1 the end
        return (0.0, 0.0) if j == 0 else (x[4 * j - 4], x[4 * j - 3]) if j <= n else (x[4 * n], x[4 * n + 1])

    (x0, z0), (x1, z1), (x2, z2) = node(i), node(i + 1), node(i + 2)
    pull_in, pull_out = _tension(x1 - x0, z1 - z0, n), _tension(x2 - x1, z2 - z1, n)
    force = pull_out[component - 2] - pull_in[component - 2]
    mass = TOTAL_MASS / n
    return force / mass - GRAVITY if component == 3 else force / mass


def chain_rates(x: Sequence[Any], u: Sequence[Any], n: int) -> list[Any]:
    """ẋ, all 4n + 2 entries of :func:`chain_rate` in :func:`state_names` order."""
    return [chain_rate(x, u, n, k) for k in range(4 * n + 2)]


def chain_running_cost(x: Sequence[Any], u: Sequence[Any], n: int) -> Any:
    """The running-cost density 10 |E - goal|² + Σ_i |v_i|² + 0.01 |u|² (x, u as for :func:`chain_rate`)."""
    end = (x[4 * n] - END_GOAL[0]) ** 2 + (x[4 * n + 1] - END_GOAL[1]) ** 2
    speed = sum(x[4 * i + 2] ** 2 + x[4 * i + 3] ** 2 for i in range(n))
    return WEIGHTS["end"] * end + WEIGHTS["velocity"] * speed + WEIGHTS["control"] * (u[0] ** 2 + u[1] ** 2)


def chain_start(n: int) -> np.ndarray:
    """The initial state: the masses evenly on the straight line from the anchor to the end, at rest."""
    start = []
    for i in range(1, n + 1):
        s = i / (n + 1)
        start += [s * END_START[0], s * END_START[1], 0.0, 0.0]
    return np.array(start + list(END_START))


def chain_ocp(n: int = 5, T: int = 40, tf: float = 4.0) -> OCP:
    """The chain of ``n`` masses over [0, ``tf``] s on ``T`` elements (module docstring); the guess is the
    initial state held constant, the controls 0."""
    ocp = OCP(T=T, tf=tf)
    names = state_names(n)
    for name, x0 in zip(names, chain_start(n)):
        ocp.state(name, start=float(x0), init=float(x0))
    ocp.control("ux", lb=-SPEED, ub=SPEED)
    ocp.control("uz", lb=-SPEED, ub=SPEED)

    def values(v: Any) -> tuple[list[Any], list[Any]]:
        return [getattr(v, s) for s in names], [v.ux, v.uz]

    for k, name in enumerate(names):
        ocp.set_der(name, lambda v, k=k: chain_rate(*values(v), n, k))
    ocp.add_objective(running=lambda v: chain_running_cost(*values(v), n))
    return ocp
