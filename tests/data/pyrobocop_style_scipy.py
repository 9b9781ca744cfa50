"""A PyRoboCOP-style class file that imports scipy at the top, as the reference's files do (tests of
pyomo_robocop.load_problem_file: without scipy the error names the extra that provides it)."""

import numpy as np
import scipy  # noqa: F401


class NeedsScipy:
    def get_info(self):
        return 1, 0, 1, 0, 0, 2, np.array([0.0, 0.5, 1.0]), 0, 0

    def bounds(self, t):
        return np.array([-np.infty, -np.infty, -1.0]), np.array([np.Infinity, np.Infinity, 1.0])

    def initialpoint(self, t):
        return np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1)

    def initialcondition(self):
        return np.ones(1)

    def objective(self, t, x, xdot, y, u, params):
        return x[0] ** 2 + u[0] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        c[0] = xdot[0] - u[0]
