"""Where the chunks run: in this process, on a ``concurrent.futures`` executor, or on a Dask cluster.

Each engine calls ``on_done(chunk, outcomes)`` as chunks finish (so a sweep that is interrupted keeps what
finished) and never raises for a case: a lost worker is a row.

* **Dask** (``client``): chunks are submitted to the cluster; a worker that dies is Dask's business — the
  scheduler re-runs its task elsewhere up to ``distributed.scheduler.allowed-failures`` times, then reports
  ``KilledWorker``.  A chunk of several cases lost that way is split into single cases; a single case lost that
  way is submitted once more at the end, alone (Dask also counts the tasks that merely shared the dying worker),
  and is the row ``worker_died`` if it is lost again.
* **A process pool** made here (``executor="processes"`` or a callable returning an executor): a dying worker
  breaks a ``ProcessPoolExecutor`` and every chunk in flight with it.  Each case notes in a marker folder when
  it starts and ends, so the case that was running is known: the unfinished rest is resubmitted to a new pool,
  the running cases are re-run alone, one per fresh single-worker pool; a case that breaks its own pool is
  ``worker_died``.
* **An executor you pass in** is used as is: if it breaks, the cases it had not finished are ``worker_died``
  (it cannot be rebuilt from here; pass a callable instead).
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from concurrent.futures import Executor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from pyomo_robocop.batch.task import CaseOutcome, Settings, run_chunk

WORKER_DIED = "worker_died"


@dataclass(frozen=True)
class Chunk:
    """Cases solved in order by one task (one case each unless warm starts chain them)."""

    cases: tuple[dict[str, Any], ...]
    keys: tuple[str, ...]

    def split(self) -> list[Chunk]:
        return [Chunk((c,), (k,)) for c, k in zip(self.cases, self.keys)]


Done = Callable[[Chunk, list[CaseOutcome]], None]


def died(chunk: Chunk, message: str) -> list[CaseOutcome]:
    return [CaseOutcome(key, WORKER_DIED, message) for key in chunk.keys]


def run_serial(make_problem: Any, chunks: list[Chunk], settings: Settings, on_done: Done) -> None:
    for chunk in chunks:
        on_done(chunk, run_chunk(make_problem, list(chunk.cases), list(chunk.keys), settings))


def run_given_executor(
    executor: Executor, make_problem: Any, chunks: list[Chunk], settings: Settings, on_done: Done
) -> None:
    """On the caller's executor, which is not rebuilt: a break makes the unfinished cases ``worker_died``."""
    futures = {executor.submit(run_chunk, make_problem, list(c.cases), list(c.keys), settings): c for c in chunks}
    for future in as_completed(futures):
        chunk = futures[future]
        try:
            on_done(chunk, future.result())
        except BrokenProcessPool as err:
            on_done(chunk, died(chunk, f"the executor broke (a worker process died): {err}"))


def run_own_pool(
    make_pool: Callable[[int], Executor],
    workers: int,
    make_problem: Any,
    chunks: list[Chunk],
    settings: Settings,
    on_done: Done,
) -> None:
    """On pools made by ``make_pool(n_workers)``, rebuilt after a worker dies (module docstring)."""
    markers = Path(settings.marker_dir)
    pending, suspects = list(chunks), []
    while pending:
        lost = _run_pool_round(make_pool(workers), make_problem, pending, settings, on_done)
        pending = []
        if lost and not any(_state(markers, k) == "running" for c in lost for k in c.keys):
            for chunk in lost:  # the pool broke before any case ran: nothing to blame, nothing to retry
                on_done(chunk, died(chunk, "the process pool broke before this case started"))
            return
        for chunk in lost:
            running = [c for c in chunk.split() if _state(markers, c.keys[0]) == "running"]
            rest = [c for c in chunk.split() if _state(markers, c.keys[0]) != "running"]
            suspects += running
            for c in rest:  # they run again from the start: forget their old marks
                for mark in ("started", "done"):
                    (markers / f"{c.keys[0]}.{mark}").unlink(missing_ok=True)
            if rest:
                pending.append(Chunk(tuple(c.cases[0] for c in rest), tuple(c.keys[0] for c in rest)))
    for chunk in suspects:  # alone, each in its own pool: the case that breaks it is the one that kills
        if not _run_pool_round(make_pool(1), make_problem, [chunk], replace(settings, warm_start=False), on_done):
            continue
        on_done(chunk, died(chunk, "the worker process died while solving this case (run alone to confirm)"))


def _run_pool_round(pool: Executor, make_problem: Any, chunks: list[Chunk], settings: Settings, on_done: Done):
    """Run ``chunks`` on ``pool``; the chunks a break lost."""
    lost = []
    with pool:
        futures = {pool.submit(run_chunk, make_problem, list(c.cases), list(c.keys), settings): c for c in chunks}
        for future in as_completed(futures):
            chunk = futures[future]
            try:
                outcomes = future.result()
            except BrokenProcessPool:
                lost.append(chunk)
                continue
            on_done(chunk, outcomes)
    return lost


def _state(markers: Path, key: str) -> str:
    if (markers / f"{key}.done").exists():
        return "done"
    return "running" if (markers / f"{key}.started").exists() else "waiting"


def run_dask(
    client: Any, make_problem: Any, chunks: list[Chunk], settings: Settings, on_done: Done, progress: bool
) -> None:
    """On a ``dask.distributed.Client`` (module docstring): a chunk Dask reports as ``KilledWorker`` is split
    into its cases; each such case is run again alone at the end (a task on a dying worker counts as suspect
    to Dask even when another task killed it), and is ``worker_died`` only if it is lost again."""
    from distributed.scheduler import KilledWorker

    suspects = _dask_round(client, make_problem, chunks, settings, on_done, progress, KilledWorker)
    for chunk in suspects:
        if _dask_round(client, make_problem, [chunk], settings, on_done, False, KilledWorker):
            on_done(chunk, died(chunk, "Dask lost the worker solving this case every time, also when run alone"))


def _dask_round(client, make_problem, chunks, settings, on_done, progress, killed) -> list[Chunk]:
    """Submit ``chunks``, pass finished ones to ``on_done``; the single cases Dask lost to dying workers."""
    from distributed import as_completed as dask_completed

    def submit(chunk: Chunk):
        cases, keys = list(chunk.cases), list(chunk.keys)
        return client.submit(run_chunk, make_problem, cases, keys, settings, pure=False, key=_task_key(chunk))

    futures = {submit(c): c for c in chunks}
    if progress:
        _dask_progress(list(futures))
    stream, lost = dask_completed(list(futures)), []
    for future in stream:
        chunk = futures.pop(future)
        try:
            on_done(chunk, future.result())
        except killed:
            if len(chunk.keys) == 1:
                lost.append(chunk)
                continue
            for single in chunk.split():  # one of its cases kills workers: find which, case by case
                new = submit(single)
                futures[new] = single
                stream.add(new)
        except Exception as err:  # what Dask itself raises for a task (cancelled, scheduler gone, ...)
            on_done(chunk, died(chunk, f"Dask did not return this case: {type(err).__name__}: {err}"))
    return lost


def _task_key(chunk: Chunk) -> str:
    import uuid

    return f"robocop-case-{chunk.keys[0]}-{len(chunk.keys)}-{uuid.uuid4().hex[:8]}"


def _dask_progress(futures: list) -> None:
    """Dask's own text progress bar, in a thread, so that results stream in meanwhile."""
    from distributed import progress

    threading.Thread(target=progress, args=(futures,), kwargs={"notebook": False}, daemon=True).start()
