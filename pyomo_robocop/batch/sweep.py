"""``solve_many``: many independent solves — serially, on a process pool, or on a Dask cluster.

Dask does the distributing (``dask.distributed``: a ``LocalCluster`` on one machine, the same code on an SSH,
Kubernetes or HPC cluster through ``dask-jobqueue``); this module only says what a task is
(:mod:`~pyomo_robocop.batch.task`), keeps failures as rows (:mod:`~pyomo_robocop.batch.engines`) and streams
finished rows to an output a re-run can resume from (:mod:`~pyomo_robocop.batch.store`).
"""

from __future__ import annotations

import math
import os
import pickle
import sys
import tempfile
import time
from collections.abc import Callable
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path
from typing import Any

import pandas as pd

from pyomo_robocop.batch import engines
from pyomo_robocop.batch.cases import SweepError, as_cases, case_key, chunks, neighbour_order
from pyomo_robocop.batch.engines import Chunk
from pyomo_robocop.batch.store import Store
from pyomo_robocop.batch.task import CaseOutcome, Settings
from pyomo_robocop.errors import LOGGER

COLUMNS = ["status", "objective", "iterations", "residual", "seconds", "worker", "seeded", "message", "key"]
_LOG = LOGGER.getChild("batch")
CASES_PER_TASK = 8  # on workers without warm starts: cases that share one task's submit → result cost


def solve_many(
    make_problem: Callable[..., Any],
    cases: Any,
    *,
    client: Any = None,
    executor: Executor | str | Callable[[int], Executor] | None = None,
    workers: int | None = None,
    scheme: str = "radau",
    ncp: int = 1,
    options: dict[str, Any] | None = None,
    mpcc: dict[str, Any] | None = None,
    time_limit: float | None = None,
    warm_start: bool = False,
    output: str | Path | None = None,
    save_results: bool = False,
    keep_results: bool = True,
    progress: bool | None = None,
) -> pd.DataFrame:
    """Solve ``make_problem(**case)`` for every case; one row per case, in the order of ``cases``.

    ``cases``: a DataFrame (one row a case) or a sequence of dicts of keyword arguments.  ``make_problem``
    returns a problem class instance, a :class:`~pyomo_robocop.OCP` or a transcription; each is transcribed
    (``scheme``, ``ncp``) and solved in a worker — by :func:`pyomo_robocop.solve` with Ipopt ``options``, or by
    the δ loop (:func:`pyomo_robocop.solve_ocp_mpcc` with the ``mpcc`` options) when it has complementarity
    pairs or polytopes.  Where: ``client`` a ``dask.distributed.Client``; else ``executor`` —
    ``"processes"`` (a process pool of ``workers`` processes, default the CPU count, rebuilt if a worker
    dies), a callable ``n -> Executor`` (likewise), or any ``concurrent.futures.Executor`` used as is; with
    neither, serially in this process.  ``make_problem`` and the cases must pickle for processes (Dask uses
    cloudpickle, so lambdas work there).

    Failures are rows: ``status`` ``error`` (the exception, from ``make_problem`` or the solve), Ipopt's and the
    δ loop's own statuses (``infeasible``, ``time_limit`` when a ``time_limit`` in seconds per case ran out, …)
    and ``worker_died``.  ``warm_start=True`` orders the cases by similarity (nearest neighbour over their
    numeric parameters) and solves chains of neighbours in one worker, each case started from the previous
    one's solution.  ``output`` (``.csv`` file or Parquet folder) gets a row per finished case as it finishes;
    a re-run with the same output skips the cases already there (their rows come back from it;
    ``save_results=True`` also stores and reloads each full Result).  ``progress``: Dask's progress bar for a
    client, a one-line counter otherwise (default: on when stderr is a terminal).

    The table's columns: the cases' parameters, then ``status``, ``objective``, ``iterations``, ``residual``,
    ``seconds`` (wall time of the case in its worker), ``worker``, ``seeded`` (started from a neighbour),
    ``message``, ``key`` (a stable hash of the case) and ``result`` (the :class:`~pyomo_robocop.Result`, or
    None with ``keep_results=False`` or for a case that produced none).
    """
    if not callable(make_problem):
        raise SweepError(f"make_problem must be callable (case → problem), got {make_problem!r}")
    if client is not None and executor is not None:
        raise SweepError("give client= (Dask) or executor=, not both")
    if time_limit is not None and not (isinstance(time_limit, (int, float)) and time_limit > 0):
        raise SweepError(f"time_limit = {time_limit!r} must be a positive number of seconds (or None)")
    rows = as_cases(cases)
    keys = [case_key(c) for c in rows]
    store = Store(output, save_results) if output is not None else None
    before = store.finished() if store is not None else pd.DataFrame()
    todo = [i for i, k in enumerate(keys) if k not in before.index]
    settings = Settings(scheme, ncp, dict(options or {}), dict(mpcc or {}), time_limit, warm_start, keep_results)
    n_workers = _worker_count(client, executor, workers)
    work = _chunks([rows[i] for i in todo], [keys[i] for i in todo], warm_start, n_workers, client, executor)
    parameters = list(dict.fromkeys(k for c in rows for k in c))
    finished: dict[str, tuple[dict[str, Any], Any]] = {}
    show = progress if progress is not None else sys.stderr.isatty()
    counter = _Counter(len(todo), show and client is None)  # a client shows Dask's own bar instead
    case_of = dict(zip(keys, rows))

    def on_done(chunk: Chunk, outcomes: list[CaseOutcome]) -> None:
        for outcome in outcomes:
            row = _row(case_of[outcome.key], parameters, outcome)
            finished[outcome.key] = (row, outcome.result)
            if store is not None:
                store.append(row, outcome.result)
            counter.update(outcome.status)

    if work:
        _run(make_problem, work, settings, on_done, client, executor, n_workers, bool(show))
    counter.close()
    return _table(rows, keys, parameters, finished, before, store)


def _worker_count(client: Any, executor: Any, workers: int | None) -> int:
    if workers is not None and not (isinstance(workers, int) and not isinstance(workers, bool) and workers >= 1):
        raise SweepError(f"workers = {workers!r} must be a whole number ≥ 1")
    if client is not None:
        return max(1, sum(client.nthreads().values()))
    if executor is None:
        return 1
    return workers or os.cpu_count() or 1


def _chunks(rows, keys, warm_start: bool, n_workers: int, client: Any, executor: Any) -> list[Chunk]:
    """Tasks: serially one chain (warm starts) or one case each; on workers, warm-start chains of neighbours
    (2 per worker), else up to ``CASES_PER_TASK`` consecutive cases per task, at least 4 tasks per worker (a
    task's fixed cost is shared by its cases; the rows of a task arrive when its last case is done)."""
    if not rows:
        return []
    serial = client is None and executor is None
    if warm_start:
        order = neighbour_order(rows)
        pieces = chunks(order, 1 if serial else min(len(rows), 2 * n_workers))
    elif serial:
        pieces = [[i] for i in range(len(rows))]
    else:
        tasks = min(len(rows), max(4 * n_workers, math.ceil(len(rows) / CASES_PER_TASK)))
        pieces = chunks(list(range(len(rows))), tasks)
    return [Chunk(tuple(rows[i] for i in piece), tuple(keys[i] for i in piece)) for piece in pieces]


def _run(make_problem, work, settings, on_done, client, executor, n_workers, progress) -> None:
    if client is not None:
        engines.run_dask(client, make_problem, work, settings, on_done, progress)
        return
    if executor is None:
        engines.run_serial(make_problem, work, settings, on_done)
        return
    _check_picklable(make_problem, work)
    if isinstance(executor, Executor):
        engines.run_given_executor(executor, make_problem, work, settings, on_done)
        return
    if executor == "processes":
        make_pool: Callable[[int], Executor] = lambda n: ProcessPoolExecutor(max_workers=n)  # noqa: E731
    elif callable(executor):
        make_pool = executor
    else:
        raise SweepError(f"executor = {executor!r}: give 'processes', a callable n -> Executor, or an Executor")
    with tempfile.TemporaryDirectory(prefix="robocop-sweep-") as markers:
        engines.run_own_pool(
            make_pool, n_workers, make_problem, work, replace(settings, marker_dir=markers), on_done
        )


def _check_picklable(make_problem: Any, work: list[Chunk]) -> None:
    try:
        pickle.dumps(make_problem)
        pickle.dumps(work[0].cases)
    except Exception as err:
        raise SweepError(
            f"make_problem (or a case) does not pickle, so it cannot go to a process pool: {err}. Define it at "
            "module level (not a lambda or a local function), or use a Dask client (cloudpickle) or run serially"
        ) from None


def _row(case: dict[str, Any], parameters: list[str], outcome: CaseOutcome) -> dict[str, Any]:
    row = {name: case.get(name) for name in parameters}
    row.update(
        status=outcome.status,
        objective=outcome.objective,
        iterations=outcome.iterations,
        residual=outcome.residual,
        seconds=outcome.seconds,
        worker=outcome.worker,
        seeded=outcome.seeded,
        message=outcome.message,
        key=outcome.key,
    )
    return row


def _table(rows, keys, parameters, finished, before: pd.DataFrame, store: Store | None) -> pd.DataFrame:
    records, results = [], []
    for case, key in zip(rows, keys):
        if key in finished:
            row, result = finished[key]
        else:  # finished by an earlier run into the same output
            old = before.loc[key]
            row = {**{name: case.get(name) for name in parameters}, **{c: old.get(c) for c in COLUMNS}}
            result = store.result(key) if store is not None else None
        records.append(row)
        results.append(result)
    table = pd.DataFrame.from_records(records, columns=[*parameters, *COLUMNS])
    table["result"] = pd.Series(results, index=table.index, dtype=object)
    return table


class _Counter:
    """``solve_many: 12/200 done (1 not optimal), 3.2 s`` on stderr, at most twice a second."""

    def __init__(self, total: int, enabled: bool):
        self.total, self.enabled = total, enabled and total > 0
        self.done = self.bad = 0
        self.start = self.shown = time.perf_counter()

    def update(self, status: str) -> None:
        self.done += 1
        self.bad += status != "optimal"
        if status == engines.WORKER_DIED:
            _LOG.warning("a worker died while solving a case (%d of %d done)", self.done, self.total)
        now = time.perf_counter()
        if self.enabled and (now - self.shown >= 0.5 or self.done == self.total):
            self.shown = now
            sys.stderr.write(
                f"\rsolve_many: {self.done}/{self.total} done ({self.bad} not optimal), {now - self.start:.1f} s"
            )
            sys.stderr.flush()

    def close(self) -> None:
        if self.enabled:
            sys.stderr.write("\n")
