"""Two small contact problems with complementarity, PyRoboCOP-compatible classes: a hopping mass and a block
pushed against a wall (``examples/hopper.py``, ``examples/block_wall.py`` describe and solve them).

Both are stated in SI units with unit mass and g = 9.81 m/s².  Their initial guesses are the point of the
``guess`` argument: ``"hop"`` / ``"push"`` give a physically consistent guess (each pair exactly
complementary), ``"rest"`` the trivial one.
"""

from __future__ import annotations

import numpy as np

G = 9.81  # m/s²
BIG = 1e30  # the reference's "unbounded"


class Hopper:
    """A point mass on the ground with a vertical thrust, which must reach a height at t_f (a hop).

    x = (z, v)        height above the ground and vertical velocity
    y = (s, λ)        the gap s = z (≥ 0) and the ground's contact force λ (≥ 0), pair s ⊥ λ
    u = (f,)          thrust, 0 ≤ f ≤ f_max
    ż = v,  v̇ = λ + f - g,  s = z;   J = ∫ ρ f² dt + W (z(t_f) - H)²

    Standing still (f = 0, λ = g, z ≡ 0) costs W·H² and is a local minimum of the MPCC: any thrust below g
    is taken by the ground.  A hop — thrust above g, then a flight to H — is cheaper (``examples/hopper.py``
    has the numbers).
    """

    def __init__(
        self,
        T: int = 20,
        tf: float = 1.0,
        height: float = 1.0,
        weight: float = 10.0,
        effort: float = 0.01,
        f_max: float = 40.0,
        guess: str = "hop",
    ):
        if guess not in ("hop", "rest"):
            raise ValueError(f"guess={guess!r}: use 'hop' or 'rest'")
        self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc = 2, 2, 1, 0, 1
        self.T, self.tf = T, tf
        self.times = np.linspace(0.0, tf, T + 1)
        self.height, self.weight, self.effort, self.f_max = height, weight, effort, f_max
        self.guess = guess

    def get_info(self):
        return self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc, self.T, self.times, 0, 0

    def get_names(self):
        return {"x": ["z", "v"], "y": ["gap", "force"], "u": ["thrust"]}

    def bounds(self, t: int):
        """(lb, ub) over [z, v, ż, v̇, s, λ, f]."""
        lb = np.array([0.0, -BIG, -BIG, -BIG, 0.0, 0.0, 0.0])
        ub = np.array([BIG, BIG, BIG, BIG, BIG, BIG, self.f_max])
        return lb, ub

    def initialcondition(self):
        return np.zeros(2)

    def hop_guess(self, time: float) -> tuple[float, float, float, float]:
        """(z, v, λ, f) of a consistent hop that is at the target height at t_f: thrust 2g for the first p
        seconds, then a ballistic flight; z(t_f) = g(-p² + 2p t_f - t_f²/2) = H gives p."""
        tf = self.tf
        push = tf - (0.5 * tf**2 - self.height / G) ** 0.5
        if time <= push:  # net upward acceleration g
            return 0.5 * G * time**2, G * time, 0.0, 2 * G
        dt = time - push
        return 0.5 * G * push**2 + G * push * dt - 0.5 * G * dt**2, G * push - G * dt, 0.0, 0.0

    def initialpoint(self, t: int):
        if self.guess == "rest":
            return np.zeros(2), np.zeros(2), np.array([0.0, G]), np.zeros(1)
        z, v, lam, f = self.hop_guess(float(self.times[t]))
        return np.array([z, v]), np.array([v, lam + f - G]), np.array([z, lam]), np.array([f])

    def get_complementarity_info(self):
        """s ⊥ λ, both from their lower bounds (0)."""
        return np.array([0]), np.array([0]), np.array([1]), np.array([0])

    def objective(self, t, x, xdot, y, u, params):
        return self.effort * u[0] ** 2

    def objective_mayer(self, x0, xf, params):
        return self.weight * (xf[0] - self.height) ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        c[0] = xdot[0] - x[1]
        c[1] = xdot[1] - (y[1] + u[0] - G)
        c[2] = y[0] - x[0]
