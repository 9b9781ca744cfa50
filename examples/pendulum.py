"""Inverted-pendulum swing-up (spec §6.1), a PyRoboCOP-compatible problem class.

Model, SI units (rad, rad/s, N·m, s):

    x = (θ, ω),  u = (τ),  no algebraic variables
    θ̇ = ω
    I ω̇ = τ - m g l sin θ - b ω,    I = m g l²  (reference quirk, see below)
    L = (θ - π)² + ω² + 0.01 τ²

θ = 0 hangs down, θ = π is upright. Horizon 7.5 s on T = 150 elements of 0.05 s, start at rest hanging
down, no final condition.

Run from the repository root: ``python -m examples.pendulum [--roots legendre] [--ncolloc 2]``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

BIG = 1e30  # the reference's "unbounded"; Ipopt treats |b| >= 1e19 as infinite

# Expected results (spec §6.1 / Appendix A), keyed by (roots, ncolloc);
# n_ipopt, m_ipopt are the reference NLP's sizes (spec §2.2, §2.4), not those of a pyomo.dae model.
REFERENCE = {
    ("radau", 1): {
        "objective": 19.88562742,
        "final_state": (3.12044672, 9.47635628e-4),
        "n_ipopt": 1052,
        "m_ipopt": 900,
    },
    ("legendre", 1): {"objective": 20.11876965, "final_state": (3.12032506, -8.91109595e-4)},
    ("radau", 2): {
        "objective": 20.11744936,
        "final_state": (3.12030615, -8.94265208e-4),
        "n_ipopt": 1802,
        "m_ipopt": 1500,
    },
    ("explicit", 1): {"objective": 20.37175777, "final_state": (3.11999490, -2.75932772e-3)},
}


class InvertedPendulum:
    """Torque-limited pendulum swing-up: 2 states (θ, ω), 1 control (τ), 150 elements of 0.05 s."""

    def __init__(self, T: int = 150, dt: float = 0.05):
        self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc = 2, 0, 1, 0, 0
        self.T = T
        self.times = dt * np.arange(T + 1)
        self.m = 1.0  # kg
        self.l = 1.0  # m
        self.b = 0.01  # N·m·s/rad
        self.g = 9.81  # m/s²
        # Reference quirk copied to match its numbers: I = m g l² (= 9.81), not m l².
        self.I = self.m * self.g * self.l**2

    def get_info(self):
        """(n_d, n_a, n_u, n_p, n_cc, T, times, nnz_jac, nnz_hess); the nnz counts are unused with autodiff."""
        return self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc, self.T, self.times, 0, 0

    def bounds(self, t: int):
        """(lb, ub) over [θ, ω, θ̇, ω̇, τ] for element index t."""
        lb = np.array([-2 * np.pi, -10.0, -BIG, -BIG, -10.0])
        ub = np.array([2 * np.pi, 10.0, BIG, BIG, 10.0])
        return lb, ub

    def initialpoint(self, t: int):
        """Initial guess (x, xdot, y, u) for element index t: all zeros."""
        return np.zeros(self.n_d), np.zeros(self.n_d), np.zeros(self.n_a), np.zeros(self.n_u)

    def initialcondition(self):
        """Initial state (θ, ω) = (0, 0): at rest, hanging down."""
        return np.zeros(self.n_d)

    def objective(self, t, x, xdot, y, u, params):
        """Running cost density L at one collocation point (time t in s)."""
        return (x[0] - np.pi) ** 2 + x[1] ** 2 + 0.01 * u[0] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        """Write the 2 implicit ODE residuals into c (shape (2, 1))."""
        c[0] = xdot[0] - x[1]
        c[1] = self.I * xdot[1] - (u[0] - self.m * self.g * self.l * np.sin(x[0]) - self.b * x[1])


def main(argv: Sequence[str] | None = None):
    """Solve the swing-up, print a summary, write a plot; returns the pyomo_robocop Result."""
    # imported here so the problem class above stays usable without the solver package
    from pyomo_robocop.cli import run_example

    return run_example(
        InvertedPendulum,
        "pendulum",
        __doc__.splitlines()[0],
        REFERENCE,
        ncolloc=1,
        options={"tol": 1e-6},
        plot_dir=Path(__file__).parent / "output",
        argv=argv,
    )


if __name__ == "__main__":
    main()
