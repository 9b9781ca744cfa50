"""Cart-pole swing-up (spec §6.3), a PyRoboCOP-compatible problem class.

Model, SI units (m, rad, m/s, rad/s, N, s), equations from Tedrake's Underactuated Robotics notes:

    x = (p, θ, ṗ, θ̇),  u = (f) horizontal force on the cart,  no algebraic variables
    p̈ = (f + m_p sin θ (l θ̇² + g cos θ)) / (m_c + m_p sin² θ)
    θ̈ = (-f cos θ - m_p l θ̇² cos θ sin θ - (m_c + m_p) g sin θ) / (l (m_c + m_p sin² θ))
    L = (θ - π)² + 0.1 ṗ² + 0.1 θ̇² + 0.1 (p - 0.5)² + 0.01 f²

θ = 0 hangs down. Horizon 3.3 s on T = 100 elements of 0.033 s, from (3, 0, 0, 0) to the fixed final
state (0.5, π, 0, 0). The reference main uses Radau with 3 collocation points.

Run from the repository root: ``python -m examples.cartpole [--roots radau] [--ncolloc 3]``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

# Expected results (spec §6.3 / Appendix A), keyed by (roots, ncolloc);
# n_ipopt, m_ipopt are the reference NLP's sizes (spec §2.2, §2.4), not those of a pyomo.dae model.
REFERENCE = {
    ("radau", 3): {
        "objective": 13.42514636,
        "final_state": (0.5, np.pi, 0.0, 0.0),
        "iterations": 109,
        "n_ipopt": 3104,
        "m_ipopt": 2800,
    },
}


class CartPole:
    """Cart-pole swing-up: 4 states (p, θ, ṗ, θ̇), 1 control (f), 100 elements of 0.033 s."""

    def __init__(self, T: int = 100, dt: float = 0.033):
        self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc = 4, 0, 1, 0, 0
        self.T = T
        self.times = dt * np.arange(T + 1)
        self.m_c = 1.0  # cart mass, kg
        self.m_p = 1.0  # pole (point) mass, kg
        self.l = 0.75  # pole length, m
        self.g = 9.8  # m/s²
        self.x_init = np.array([3.0, 0.0, 0.0, 0.0])
        self.x_final = np.array([0.5, np.pi, 0.0, 0.0])

    def get_info(self):
        """(n_d, n_a, n_u, n_p, n_cc, T, times, nnz_jac, nnz_hess); the nnz counts are unused with autodiff."""
        return self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc, self.T, self.times, 0, 0

    def bounds(self, t: int):
        """(lb, ub) over [p, θ, ṗ, θ̇, ṗ, θ̇, p̈, θ̈, f] for element index t."""
        lb = np.array([-5.0, -2 * np.pi, -10.0, -10.0, -10.0, -10.0, -100.0, -100.0, -20.0])
        ub = np.array([5.0, 2 * np.pi, 10.0, 10.0, 10.0, 10.0, 100.0, 100.0, 20.0])
        return lb, ub

    def bounds_finaltime(self):
        """Equal bounds pinning the final state to (0.5, π, 0, 0)."""
        return self.x_final.copy(), self.x_final.copy()

    def initialpoint(self, t: int):
        """Initial guess (x, xdot, y, u) for element index t: the initial state, zero rates, f = 5 N."""
        return self.x_init.copy(), np.zeros(self.n_d), np.zeros(self.n_a), np.array([5.0])

    def initialcondition(self):
        """Initial state (3, 0, 0, 0): cart at p = 3 m, pole hanging down, at rest."""
        return self.x_init.copy()

    def objective(self, t, x, xdot, y, u, params):
        """Running cost density L at one collocation point (time t in s)."""
        return (x[1] - np.pi) ** 2 + 0.1 * x[2] ** 2 + 0.1 * x[3] ** 2 + 0.1 * (x[0] - 0.5) ** 2 + 0.01 * u[0] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        """Write the 4 implicit ODE residuals into c (shape (4, 1))."""
        m_c, m_p, l, g = self.m_c, self.m_p, self.l, self.g
        s, co = np.sin(x[1]), np.cos(x[1])
        f = u[0]
        denom = m_c + m_p * s**2
        c[0] = xdot[0] - x[2]
        c[1] = xdot[1] - x[3]
        c[2] = xdot[2] - (f + m_p * s * (l * x[3] ** 2 + g * co)) / denom
        c[3] = xdot[3] - (-f * co - m_p * l * x[3] ** 2 * co * s - (m_c + m_p) * g * s) / (l * denom)


def main(argv: Sequence[str] | None = None):
    """Solve the swing-up, print a summary, write a plot; returns the pyomo_robocop Result."""
    # imported here so the problem class above stays usable without the solver package
    from pyomo_robocop.cli import run_example

    return run_example(
        CartPole,
        "cartpole",
        __doc__.splitlines()[0],
        REFERENCE,
        ncolloc=3,
        options={"tol": 1e-6},
        plot_dir=Path(__file__).parent / "output",
        argv=argv,
    )


if __name__ == "__main__":
    main()
