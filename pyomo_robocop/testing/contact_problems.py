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
        # the guess of element t is used at its collocation point, the element's end (Radau, ncp = 1)
        z, v, lam, f = self.hop_guess(float(self.times[min(t + 1, self.T)]))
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


class BlockWall:
    """A block on the floor, pushed along x against Coulomb friction to a wall, where it must stop.

    x = (p, v)                    position and velocity (the wall at p_w; the block starts at 0, at rest)
    y = (v⁺, v⁻, a⁺, a⁻, s, λ)    v = v⁺ - v⁻; friction f = (a⁻ - a⁺)/2 with a⁺ = μmg - f, a⁻ = μmg + f (≥ 0,
                                  so |f| ≤ μmg); the gap s = p_w - p and the wall's force λ
    u = (F,)                      the push, |F| ≤ F_max
    ṗ = v⁺ - v⁻,  m v̇ = F - f - λ;  pairs v⁺ ⊥ a⁺, v⁻ ⊥ a⁻ (sliding forward only with f = μmg, backward only
    with f = -μmg; sticking anywhere in the cone) and s ⊥ λ (the wall pushes only at contact)
    J = ∫ F² dt;  at t_f the block is at the wall, at rest.
    """

    def __init__(self, T: int = 20, tf: float = 2.0, wall: float = 1.0, mu: float = 0.3, guess: str = "push"):
        if guess not in ("push", "rest"):
            raise ValueError(f"guess={guess!r}: use 'push' or 'rest'")
        self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc = 2, 6, 1, 0, 3
        self.T, self.tf = T, tf
        self.times = np.linspace(0.0, tf, T + 1)
        self.wall, self.mu, self.f_max, self.guess = wall, mu, 20.0, guess
        self.friction = mu * G  # μ m g with m = 1

    def get_info(self):
        return self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc, self.T, self.times, 0, 0

    def get_names(self):
        return {"x": ["p", "v"], "y": ["v_fwd", "v_back", "a_fwd", "a_back", "gap", "wall_force"], "u": ["push"]}

    def bounds(self, t: int):
        """(lb, ub) over [p, v, ṗ, v̇, v⁺, v⁻, a⁺, a⁻, s, λ, F]."""
        lb = np.array([-BIG, -BIG, -BIG, -BIG, 0, 0, 0, 0, 0, 0, -self.f_max])
        ub = np.array([BIG, BIG, BIG, BIG, BIG, BIG, BIG, BIG, BIG, BIG, self.f_max])
        return lb, ub

    def bounds_finaltime(self):
        return np.array([self.wall, 0.0]), np.array([self.wall, 0.0])

    def initialcondition(self):
        return np.zeros(2)

    def initialpoint(self, t: int):
        c = self.friction
        if self.guess == "rest":
            return np.zeros(2), np.zeros(2), np.array([0, 0, c, c, self.wall, 0]), np.zeros(1)
        speed = self.wall / self.tf  # a steady slide to the wall against friction
        p = speed * float(self.times[t])
        gap = self.wall - p
        return (
            np.array([p, speed]),
            np.array([speed, 0.0]),
            np.array([speed, 0.0, 0.0, 2 * c, gap, 0.0]),
            np.array([c]),
        )

    def get_complementarity_info(self):
        """v⁺ ⊥ a⁺, v⁻ ⊥ a⁻, s ⊥ λ, all from their lower bounds (0)."""
        return np.array([0, 1, 4]), np.zeros(3, dtype=int), np.array([2, 3, 5]), np.zeros(3, dtype=int)

    def objective(self, t, x, xdot, y, u, params):
        return u[0] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        friction = (y[3] - y[2]) / 2
        c[0] = xdot[0] - (y[0] - y[1])
        c[1] = xdot[1] - (u[0] - friction - y[5])
        c[2] = x[1] - (y[0] - y[1])
        c[3] = y[2] + y[3] - 2 * self.friction
        c[4] = y[4] - (self.wall - x[0])
