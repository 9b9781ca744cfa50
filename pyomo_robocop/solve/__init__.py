"""Solving: the ipopt executable, one solve, and the optimal-control front end."""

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
