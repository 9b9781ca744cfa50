"""Solving: the ipopt executable, one solve, and the optimal-control front end.

``pyomo_robocop.solve`` is both this subpackage and the call ``prc.solve(tr, options)``: the module is
callable and forwards to :func:`pyomo_robocop.solve.ocp.solve`, so that ``prc.solve(tr)`` and
``import pyomo_robocop.solve.mpcc`` both work (a function of the same name would hide the subpackage).
"""

import sys
import types

from pyomo_robocop.solve.executable import IpoptNotFoundError, find_ipopt
from pyomo_robocop.solve.ipopt import IpoptRun, ModelNotReadyError, run_ipopt
from pyomo_robocop.solve.mpcc import solve_mpcc, solve_ocp_mpcc
from pyomo_robocop.solve.ocp import solve

__all__ = [
    "IpoptNotFoundError",
    "IpoptRun",
    "ModelNotReadyError",
    "find_ipopt",
    "run_ipopt",
    "solve",
    "solve_mpcc",
    "solve_ocp_mpcc",
]


class _CallableModule(types.ModuleType):
    def __call__(self, *args, **kwargs):
        """``prc.solve(tr, options=None, executable=None)``: :func:`pyomo_robocop.solve.ocp.solve`."""
        return solve(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
