"""A problem class written the way PyRoboCOP's own files are (spec §1, §8), for tests of
pyomo_robocop.load_problem_file: NumPy 1.x names (np.Infinity, np.infty), an object-array constraint that fills
the preallocated ``c``, and np.linalg.norm of a vector that is zero at the initial guess.

A point mass in the plane, x = (px, py, vx, vy), u = (ax, ay), y = (speed,) with speed = |v| <= 1, from rest at
the origin to the point (1, 0.5) in 2 s (final velocity free), minimising the integral of |u|^2.
"""

import numpy as np


class PointMassSpeedLimit:
    def __init__(self, T=20):
        self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc = 4, 1, 2, 0, 0
        self.T = T
        self.times = np.linspace(0.0, 2.0, T + 1)

    def get_info(self):
        return self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc, self.T, self.times, 0, 0

    def bounds(self, t):
        inf = np.Infinity
        lb = np.array([-inf, -inf, -inf, -inf, -np.infty, -np.infty, -np.infty, -np.infty, 0.0, -5.0, -5.0])
        ub = np.array([inf, inf, inf, inf, np.infty, np.infty, np.infty, np.infty, 1.0, 5.0, 5.0])
        return lb, ub

    def bounds_finaltime(self):
        return np.array([1.0, 0.5, -np.Infinity, -np.Infinity]), np.array([1.0, 0.5, np.infty, np.infty])

    def initialpoint(self, t):
        return np.zeros(4), np.zeros(4), np.zeros(1), np.zeros(2)

    def initialcondition(self):
        return np.zeros(4)

    def objective(self, t, x, xdot, y, u, params):
        return u[0] ** 2 + u[1] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        c[0] = xdot[0] - x[2]
        c[1] = xdot[1] - x[3]
        c[2] = xdot[2] - u[0]
        c[3] = xdot[3] - u[1]
        c[4] = y[0] - np.linalg.norm(x[2:4])
