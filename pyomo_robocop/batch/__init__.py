"""Many solves at once: parameter sweeps and batches, serially, on a process pool or on Dask.

:func:`solve_many` is the entry point (``prc.solve_many``); see :mod:`pyomo_robocop.batch.sweep`.
"""

from pyomo_robocop.batch.cases import SweepError, case_key
from pyomo_robocop.batch.engines import WORKER_DIED
from pyomo_robocop.batch.sweep import solve_many

__all__ = ["WORKER_DIED", "SweepError", "case_key", "solve_many"]
