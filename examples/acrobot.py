"""Acrobot swing-up (spec §6.4), a PyRoboCOP-compatible problem class.

Model, SI units (rad, rad/s, N·m, s); q = (θ1, θ2) with θ2 relative to link 1, torque only at the elbow:

    x = (θ1, θ2, θ̇1, θ̇2),  u = (τ),  no algebraic variables
    M(q) q̈ = -(C(q, q̇) q̇ + G(q)) + (0, τ),  solved with the explicit 2×2 inverse of M
    M11 = I1 + I2 + m2 l1² + 2 m2 l1 lc2 cos θ2,  M12 = M21 = I2 + m2 l1 lc2 cos θ2,  M22 = I2
    C11 = -2 m2 l1 lc2 sin θ2 θ̇2,  C12 = -m2 l1 lc2 sin θ2 θ̇2,  C21 = m2 l1 lc2 sin θ2 θ̇1,  C22 = 0
    G1 = (m1 lc1 + m2 l1) g sin θ1 + m2 g l2 sin(θ1 + θ2),  G2 = m2 g l2 sin(θ1 + θ2)
    L = (θ1 - π)² + θ2² + 0.1 θ̇1² + 0.1 θ̇2² + 0.1 τ²

Horizon 5 s on T = 100 elements of 0.05 s, from hanging down (0, 0, 0, 0) to the fixed final state
(π, 0, 0, 0).

Run from the repository root: ``python -m examples.acrobot [--roots radau] [--ncolloc 1]``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

# Expected results (spec §6.4 / Appendix A), keyed by (roots, ncolloc);
# n_ipopt, m_ipopt are the reference NLP's sizes (spec §2.2, §2.4), not those of a pyomo.dae model.
REFERENCE = {
    ("radau", 1): {
        "objective": 62.52330074,
        "final_state": (np.pi, 0.0, 0.0, 0.0),
        "iterations": 318,
        "n_ipopt": 1304,
        "m_ipopt": 1200,
    },
}


class Acrobot:
    """Acrobot swing-up: 4 states (θ1, θ2, θ̇1, θ̇2), 1 elbow torque, 100 elements of 0.05 s."""

    def __init__(self, T: int = 100, dt: float = 0.05):
        self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc = 4, 0, 1, 0, 0
        self.T = T
        self.times = dt * np.arange(T + 1)
        self.m1 = self.m2 = 0.5  # link masses, kg
        self.l1 = self.l2 = 0.5  # link lengths, m
        self.lc1 = self.lc2 = 0.2  # joint-to-centre-of-mass distances, m
        self.I1 = self.I2 = 0.5  # link inertias, kg·m²
        self.g = 9.81  # m/s²
        self.x_final = np.array([np.pi, 0.0, 0.0, 0.0])

    def get_info(self):
        """(n_d, n_a, n_u, n_p, n_cc, T, times, nnz_jac, nnz_hess); the nnz counts are unused with autodiff."""
        return self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc, self.T, self.times, 0, 0

    def bounds(self, t: int):
        """(lb, ub) over [θ1, θ2, θ̇1, θ̇2, θ̇1, θ̇2, θ̈1, θ̈2, τ] for element index t."""
        lb = np.array([-2 * np.pi, -2 * np.pi] + [-40.0] * 7)
        ub = np.array([2 * np.pi, 2 * np.pi] + [40.0] * 7)
        return lb, ub

    def bounds_finaltime(self):
        """Equal bounds pinning the final state to (π, 0, 0, 0): upright, at rest."""
        return self.x_final.copy(), self.x_final.copy()

    def initialpoint(self, t: int):
        """Initial guess (x, xdot, y, u) for element index t: all zeros."""
        return np.zeros(self.n_d), np.zeros(self.n_d), np.zeros(self.n_a), np.zeros(self.n_u)

    def initialcondition(self):
        """Initial state (0, 0, 0, 0): hanging down, at rest."""
        return np.zeros(self.n_d)

    def objective(self, t, x, xdot, y, u, params):
        """Running cost density L at one collocation point (time t in s)."""
        return (x[0] - np.pi) ** 2 + x[1] ** 2 + 0.1 * x[2] ** 2 + 0.1 * x[3] ** 2 + 0.1 * u[0] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        """Write the 4 implicit ODE residuals into c (shape (4, 1))."""
        m1, m2, l1, l2, g = self.m1, self.m2, self.l1, self.l2, self.g
        lc1, lc2, I1, I2 = self.lc1, self.lc2, self.I1, self.I2
        th1, th2, dth1, dth2 = x[0], x[1], x[2], x[3]
        c2, s2 = np.cos(th2), np.sin(th2)

        M11 = I1 + I2 + m2 * l1**2 + 2 * m2 * l1 * lc2 * c2
        M12 = I2 + m2 * l1 * lc2 * c2
        M22 = I2
        C11 = -2 * m2 * l1 * lc2 * s2 * dth2
        C12 = -m2 * l1 * lc2 * s2 * dth2
        C21 = m2 * l1 * lc2 * s2 * dth1
        # Reference quirk copied to match its numbers: gravity on link 2 uses l2, not lc2.
        G2 = m2 * g * l2 * np.sin(th1 + th2)
        G1 = (m1 * lc1 + m2 * l1) * g * np.sin(th1) + G2

        r1 = -(C11 * dth1 + C12 * dth2 + G1)
        r2 = -(C21 * dth1 + G2) + u[0]
        det = M11 * M22 - M12 * M12
        c[0] = xdot[0] - dth1
        c[1] = xdot[1] - dth2
        c[2] = xdot[2] - (M22 * r1 - M12 * r2) / det
        c[3] = xdot[3] - (-M12 * r1 + M11 * r2) / det


def ordering_options(ipopt) -> dict:
    """Extra Ipopt options for this example on ``ipopt`` (an ``IpoptExecutable`` from ``find_ipopt()``).

    Measured on Debian 13's Ipopt 3.14.17 (MUMPS 5.7): the iterates equal 3.11.9's up to the restoration phase
    at iteration 149, where MUMPS's automatic ordering leads to another local optimum (J = 101.12); its QAMD
    ordering (``mumps_pivot_order`` 6) keeps the reference's (J = 62.5233).  3.11's driver has no such option.
    """
    return {"mumps_pivot_order": 6} if ipopt.version >= (3, 14) else {}


def main(argv: Sequence[str] | None = None):
    """Solve the swing-up, print a summary, write a plot; returns the pyomo_robocop Result."""
    # imported here so the problem class above stays usable without the solver package
    from pyomo_robocop import find_ipopt
    from pyomo_robocop.cli import run_example

    return run_example(
        Acrobot,
        "acrobot",
        __doc__.splitlines()[0],
        REFERENCE,
        ncolloc=1,
        options={"tol": 1e-6, "mu_strategy": "monotone", "max_iter": 1000, **ordering_options(find_ipopt())},
        plot_dir=Path(__file__).parent / "output",
        argv=argv,
    )


if __name__ == "__main__":
    main()
