"""What one worker does with one chunk of cases: build, solve, and send back plain data.

``run_chunk`` is the only function that crosses a process boundary (it and its arguments are pickled to the
worker; its return value back).  Each case: ``make_problem(**case)`` → a problem class, an
:class:`~pyomo_robocop.OCP` or a transcription → solved by the package's own entry points (the δ loop where
there are complementarity pairs or polytopes); a compact :class:`~pyomo_robocop.results.Result` comes back,
with no Pyomo object in it.  Every failure is data: an exception in ``make_problem`` or in the solve is a row
with status ``error`` and the exception's type and message; a per-case ``time_limit`` bounds every Ipopt
process of the case (``time_limit`` status).  Python code of ``make_problem`` itself is not interrupted.
"""

from __future__ import annotations

import os
import socket
import time
import traceback
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from pyomo_robocop.api import transcribe
from pyomo_robocop.model.transcription import Transcription
from pyomo_robocop.ocp import OCP
from pyomo_robocop.problem import has_hook
from pyomo_robocop.results import Result
from pyomo_robocop.solve.initial_guess import guess_from_result
from pyomo_robocop.solve.mpcc import solve_ocp_mpcc
from pyomo_robocop.solve.nl_cache import NlCache
from pyomo_robocop.solve.trajectory import solve
from pyomo_robocop.solve.warm_start import WARM_RESOLVE, declare_suffixes
from pyomo_robocop.transform.collision_records import get_collision


@dataclass(frozen=True)
class Settings:
    """How every case is solved: ``scheme``/``ncp`` of the transcription, Ipopt ``options``, δ-loop ``mpcc``
    options (cases with pairs), a per-case ``time_limit`` (seconds, None: none), ``warm_start`` (seed each
    case of a chunk from the previous solved one), ``keep_results`` (send the full Result back), and
    ``marker_dir`` (a folder where a case notes that it started: how a lost worker's case is found)."""

    scheme: str = "radau"
    ncp: int = 1
    options: dict[str, Any] = field(default_factory=dict)
    mpcc: dict[str, Any] = field(default_factory=dict)
    time_limit: float | None = None
    warm_start: bool = False
    keep_results: bool = True
    marker_dir: str | None = None


@dataclass
class CaseOutcome:
    """One case's row: its ``key``, status, message, numbers, wall ``seconds``, ``worker`` and the Result."""

    key: str
    status: str
    message: str
    objective: float | None = None
    iterations: int | None = None
    residual: float | None = None
    seconds: float = 0.0
    worker: str = ""
    seeded: bool = False
    result: Result | None = None


def worker_name() -> str:
    """``host:pid`` of this process (a Dask worker's address when running inside one)."""
    try:  # inside a Dask worker, its address says which worker of the cluster it was
        from distributed import get_worker

        return get_worker().address
    except (ImportError, ValueError):
        return f"{socket.gethostname()}:{os.getpid()}"


def run_chunk(make_problem: Any, cases: list[dict[str, Any]], keys: list[str], settings: Settings):
    """Solve ``cases`` in order in this process; a list of :class:`CaseOutcome`, one per case."""
    outcomes, previous = [], None
    for case, key in zip(cases, keys):
        if settings.marker_dir is not None:
            Path(settings.marker_dir, f"{key}.started").touch()
        outcome = run_case(make_problem, case, key, settings, previous if settings.warm_start else None)
        if settings.marker_dir is not None:
            Path(settings.marker_dir, f"{key}.done").touch()
        if outcome.status == "optimal" and outcome.result is not None:
            previous = outcome.result
        outcomes.append(outcome)
    for outcome in outcomes:  # what goes back: no multipliers (the chain's business), no Result if not kept
        if outcome.result is not None:
            outcome.result.info.pop("multipliers", None)
        if not settings.keep_results:
            outcome.result = None
    return outcomes


def run_case(make_problem: Any, case: dict[str, Any], key: str, settings: Settings, seed: Result | None):
    """One case, every failure caught and described."""
    start, worker = time.perf_counter(), worker_name()
    try:
        problem = make_problem(**case)
    except Exception as err:  # the user's builder: its failure is this case's row
        seconds = time.perf_counter() - start
        return CaseOutcome(key, "error", f"make_problem raised {_describe(err)}", seconds=seconds, worker=worker)
    try:
        result, seeded = solve_problem(problem, settings, seed)
    except Exception as err:
        return CaseOutcome(
            key, "error", f"solve raised {_describe(err)}", seconds=time.perf_counter() - start, worker=worker
        )
    return CaseOutcome(
        key,
        result.status,
        result.message,
        result.objective,
        result.iterations,
        result.info.get("residual"),
        time.perf_counter() - start,
        worker,
        seeded,
        compact(result),
    )


def _describe(err: BaseException) -> str:
    where = traceback.extract_tb(err.__traceback__)[-1] if err.__traceback__ else None
    at = f" (at {Path(where.filename).name}:{where.lineno})" if where else ""
    return f"{type(err).__name__}: {err}{at}"


def solve_problem(problem: Any, settings: Settings, seed: Result | None) -> tuple[Result, bool]:
    """``problem`` (a class, an OCP or a transcription) solved; returns the Result and whether it was seeded."""
    if isinstance(problem, OCP):  # its own transcription: free final time, init= profiles, held controls
        tr = problem.transcribe(settings.scheme, settings.ncp)
    elif isinstance(problem, Transcription):
        tr = problem
    elif has_hook(problem, "get_info"):
        tr = transcribe(problem, settings.scheme, settings.ncp)
    else:
        raise TypeError(
            f"make_problem returned a {type(problem).__name__}; it must return a problem class instance "
            "(the PyRoboCOP protocol), a prc.OCP or a prc.Transcription"
        )
    pairs = bool(tr.sizes.n_cc or get_collision(tr.block))
    if settings.warm_start and not pairs:
        declare_suffixes(tr.model)  # the result keeps Ipopt's multipliers for the next case of the chain
    # the neighbour's solution, interpolated onto this grid (with its multipliers where the grids match)
    warm = guess_from_result(tr, seed) if seed is not None else False
    seeded = seed is not None
    if pairs:
        mpcc = {"progress": False, **settings.mpcc}  # no per-step lines from workers
        if settings.time_limit is not None:
            mpcc.setdefault("max_time", settings.time_limit)
        if settings.options:
            mpcc.setdefault("options", dict(settings.options))
        return solve_ocp_mpcc(tr, **mpcc), seeded
    options = {**WARM_RESOLVE, **settings.options} if warm else settings.options
    # through a live ipopt process, taken from (and given back to) this worker's idle ones of the same file
    # structure: the cases of a sweep that differ in values only start no process after the first
    cache = NlCache(tr.model, share=True)
    try:
        return solve(tr, options or None, time_limit=settings.time_limit, nl_source=cache), seeded
    finally:
        cache.close()


def compact(result: Result) -> Result:
    """``result`` without the objects that hold Pyomo components or Ipopt's log (the MPCC loop's record)."""
    return replace(result, info={k: v for k, v in result.info.items() if k != "mpcc"})
