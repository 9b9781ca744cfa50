"""Solving: the ipopt executable, one solve, the δ loop for MPCCs and its Pyomo solver ``robocop.mpcc``.

The package's front end exports the function ``pyomo_robocop.solve``
(:func:`~pyomo_robocop.solve.trajectory.solve`), which shadows this subpackage as an attribute of
``pyomo_robocop``: reach the modules with ``from pyomo_robocop.solve import mpcc`` or
``from pyomo_robocop.solve.mpcc import solve_mpcc``.
"""

from pyomo_robocop.solve import solver  # noqa: F401  (registers SolverFactory('robocop.mpcc'))
from pyomo_robocop.solve.executable import IpoptNotFoundError, find_ipopt
from pyomo_robocop.solve.ipopt import IpoptRun, ModelNotReadyError, run_ipopt
from pyomo_robocop.solve.mpcc import MpccResult, solve_mpcc, solve_ocp_mpcc
from pyomo_robocop.solve.mpcc_options import PRESETS, mpcc_options
from pyomo_robocop.solve.resolver import Resolver
from pyomo_robocop.solve.trajectory import solve

__all__ = [
    "PRESETS",
    "IpoptNotFoundError",
    "IpoptRun",
    "ModelNotReadyError",
    "MpccResult",
    "Resolver",
    "find_ipopt",
    "mpcc_options",
    "run_ipopt",
    "solve",
    "solve_mpcc",
    "solve_ocp_mpcc",
]
