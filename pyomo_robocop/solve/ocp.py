"""Solve a transcribed optimal-control problem and return a :class:`~pyomo_robocop.results.Result`."""

from __future__ import annotations

from typing import Any

from pyomo_robocop.model.transcription import Transcription
from pyomo_robocop.results.result import Result
from pyomo_robocop.solve.executable import IpoptExecutable
from pyomo_robocop.solve.ipopt import run_ipopt

DEFAULT_OPTIONS = {"tol": 1e-6}  # the reference mains' setting (spec §3.4)


def solve(
    tr: Transcription, options: dict[str, Any] | None = None, executable: IpoptExecutable | None = None
) -> Result:
    """Solve ``tr.model`` with the ipopt executable; Ipopt ``options`` override ``DEFAULT_OPTIONS``.

    Returns a :class:`Result` whose status is ``"optimal"`` only when Ipopt reported an optimal solution.
    """
    run = run_ipopt(tr.model, {**DEFAULT_OPTIONS, **(options or {})}, executable)
    timing = {**tr.timing, **run.timing}
    info = {"executable": run.executable, "scheme": tr.scheme, "ncolloc": tr.ncolloc}
    result = Result.from_transcription(tr, run.status, run.message, run.objective, run.iterations, timing, info)
    # a mode-sequence transcription adds physical time, the mode index and the durations
    return tr.annotate(result) if hasattr(tr, "annotate") else result
