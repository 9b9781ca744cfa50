"""pyomo-robocop: trajectory optimisation with contacts and collision avoidance, built on Pyomo.

Typical use::

    import pyomo_robocop as prc
    tr = prc.transcribe(MyProblem(), scheme="radau", ncp=1)       # plain Pyomo model in tr.model
    res = prc.solve(tr, options={"tol": 1e-6})                  # ipopt executable through .nl
    print(res.summary()); res.plot("plot.png")
"""

import pyomo_robocop.transform  # noqa: F401  (registers the robocop.* transformations)
from pyomo_robocop.api import transcribe, transcribe_with_objects
from pyomo_robocop.batch import SweepError, solve_many
from pyomo_robocop.errors import RobocopError
from pyomo_robocop.learned import DenseNetwork, GaussianProcess
from pyomo_robocop.model import Mode, ModeError, ModeTranscription, Transcription, transcribe_modes
from pyomo_robocop.ocp import OCP
from pyomo_robocop.problem import ProblemError
from pyomo_robocop.problem_files import ProblemFileError, load_problem_file
from pyomo_robocop.results import Result

# the ipopt runner and the MPCC solver: everything solve/ exports (its __all__)
from pyomo_robocop.solve import *  # noqa: F403
from pyomo_robocop.solve import __all__ as _SOLVE_NAMES

# the function prc.solve(tr, options=...); it shadows the subpackage as an attribute of this package
# (its modules stay importable: from pyomo_robocop.solve import mpcc)
from pyomo_robocop.solve.trajectory import solve  # noqa: F401  (in __all__ through _SOLVE_NAMES)
from pyomo_robocop.transform import discretize

__all__ = [
    "DenseNetwork",
    "GaussianProcess",
    "Mode",
    "ModeError",
    "ModeTranscription",
    "OCP",
    "ProblemError",
    "ProblemFileError",
    "Result",
    "RobocopError",
    "SweepError",
    "Transcription",
    "discretize",
    "load_problem_file",
    "transcribe",
    "transcribe_modes",
    "solve_many",
    "transcribe_with_objects",
    *_SOLVE_NAMES,
]
__version__ = "0.1.0"
