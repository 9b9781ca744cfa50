"""Quadrotor point-to-point flight (spec §6.5), a PyRoboCOP-compatible problem class.

Model, SI units (m, rad, m/s, rad/s, N, N·m, s); world z axis points down, Euler angles (ψ, θ, φ) =
(yaw, pitch, roll), body rates (p, q, r):

    x = (x, y, z, ψ, θ, φ, ẋ, ẏ, ż, p, q, r),  u = (u1 thrust, u2, u3, u4 body torques)
    ψ̇ = (q sin φ + r cos φ) / cos θ
    θ̇ = q cos φ - r sin φ
    φ̇ = p + (q sin φ + r cos φ) tan θ
    ẍ = -(u1/m)(sin φ sin ψ + cos φ cos ψ sin θ)
    ÿ = -(u1/m)(cos ψ sin φ - cos φ sin ψ sin θ)
    z̈ = g - (u1/m) cos φ cos θ
    ṗ = ((Iy - Iz)/Ix) q r + u2/Ix,  q̇ = ((Iz - Ix)/Iy) p r + u3/Iy,  ṙ = ((Ix - Iy)/Iz) p q + u4/Iz
    L = (x - 2)² + (y - 2)² + (z - 3)² + Σ u_i²

Horizon 6.6 s on T = 200 elements of 0.033 s, from rest at the origin to the fixed final state
(2, 2, 3, 0, …, 0). States are unbounded, u ∈ [-10, 10]⁴.

Run from the repository root: ``python -m examples.quadrotor [--roots radau] [--ncolloc 1]``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

# Reference quirk copied to match its numbers: "4.856·10e-3" is 4.856e-2, ten times the usual inertias.
DEFAULT_PARAMS = {
    "m": 0.468,  # kg
    "g": 9.8,  # m/s²
    "Ix": 4.856 * 10e-3,  # kg·m²
    "Iy": 4.856 * 10e-3,  # kg·m²
    "Iz": 8.801 * 10e-3,  # kg·m²
}

# Expected results (spec §6.5 / Appendix A), keyed by (roots, ncolloc);
# n_ipopt, m_ipopt are the reference NLP's sizes (spec §2.2, §2.4), not those of a pyomo.dae model.
REFERENCE = {
    ("radau", 1): {
        "objective": 156.014402,
        "final_state": (2.0, 2.0, 3.0) + (0.0,) * 9,
        "iterations": 21,
        "n_ipopt": 8012,
        "m_ipopt": 7200,
    },
}


class Quadrotor:
    """Quadrotor flight to (2, 2, 3): 12 states, 4 controls, 200 elements of 0.033 s.

    ``params`` overrides entries of ``DEFAULT_PARAMS`` (m, g, Ix, Iy, Iz).
    """

    def __init__(self, params: dict | None = None, T: int = 200, dt: float = 0.033):
        p = {**DEFAULT_PARAMS, **(params or {})}
        self.m, self.g, self.Ix, self.Iy, self.Iz = p["m"], p["g"], p["Ix"], p["Iy"], p["Iz"]
        self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc = 12, 0, 4, 0, 0
        self.T = T
        self.times = dt * np.arange(T + 1)
        self.x_final = np.array([2.0, 2.0, 3.0] + [0.0] * 9)

    def get_info(self):
        """(n_d, n_a, n_u, n_p, n_cc, T, times, nnz_jac, nnz_hess); the nnz counts are unused with autodiff."""
        return self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc, self.T, self.times, 0, 0

    def bounds(self, t: int):
        """(lb, ub) over [x (12), xdot (12), u (4)] for element index t; only u is bounded."""
        # np.inf here, 1e30 in the other examples: spec §1.2 allows both spellings of "unbounded".
        free = np.full(2 * self.n_d, np.inf)
        lb = np.concatenate([-free, np.full(self.n_u, -10.0)])
        ub = np.concatenate([free, np.full(self.n_u, 10.0)])
        return lb, ub

    def bounds_finaltime(self):
        """Equal bounds pinning the final state to (2, 2, 3) at rest, level."""
        return self.x_final.copy(), self.x_final.copy()

    def initialpoint(self, t: int):
        """Initial guess (x, xdot, y, u) for element index t: all zeros."""
        return np.zeros(self.n_d), np.zeros(self.n_d), np.zeros(self.n_a), np.zeros(self.n_u)

    def initialcondition(self):
        """Initial state: at rest at the origin, level."""
        return np.zeros(self.n_d)

    def objective(self, t, x, xdot, y, u, params):
        """Running cost density L at one collocation point (time t in s)."""
        return (x[0] - 2) ** 2 + (x[1] - 2) ** 2 + (x[2] - 3) ** 2 + np.dot(u, u)

    def constraint(self, c, t, x, xdot, y, u, params):
        """Write the 12 implicit ODE residuals into c (shape (12, 1))."""
        m, g, Ix, Iy, Iz = self.m, self.g, self.Ix, self.Iy, self.Iz
        psi, theta, phi = x[3], x[4], x[5]
        p, q, r = x[9], x[10], x[11]
        sps, cps = np.sin(psi), np.cos(psi)
        sth, cth = np.sin(theta), np.cos(theta)
        sph, cph = np.sin(phi), np.cos(phi)
        a = u[0] / m  # thrust acceleration

        for i in range(3):
            c[i] = xdot[i] - x[6 + i]
        c[3] = xdot[3] - (q * sph + r * cph) / cth
        c[4] = xdot[4] - (q * cph - r * sph)
        c[5] = xdot[5] - (p + (q * sph + r * cph) * np.tan(theta))
        c[6] = xdot[6] + a * (sph * sps + cph * cps * sth)
        c[7] = xdot[7] + a * (cps * sph - cph * sps * sth)
        c[8] = xdot[8] - (g - a * cph * cth)
        c[9] = xdot[9] - ((Iy - Iz) / Ix * q * r + u[1] / Ix)
        c[10] = xdot[10] - ((Iz - Ix) / Iy * p * r + u[2] / Iy)
        c[11] = xdot[11] - ((Ix - Iy) / Iz * p * q + u[3] / Iz)


def main(argv: Sequence[str] | None = None):
    """Solve the flight, print a summary, write a plot; returns the pyomo_robocop Result."""
    # imported here so the problem class above stays usable without the solver package
    from pyomo_robocop.cli import run_example

    return run_example(
        Quadrotor,
        "quadrotor",
        __doc__.splitlines()[0],
        REFERENCE,
        ncolloc=1,
        options={"tol": 1e-6, "mu_strategy": "monotone"},
        plot_dir=Path(__file__).parent / "output",
        argv=argv,
    )


if __name__ == "__main__":
    main()
