"""One step of the δ loop: the state the loop carries, the one Ipopt run, the trace row and the progress line.

Every Ipopt run of the loop — relaxed steps, the in-run rule, polishing — goes through :func:`run_step`.
Progress goes to ``logging.getLogger("pyomo_robocop.mpcc")``: one INFO record per step (``progress=True``,
or after :data:`~pyomo_robocop.solve.mpcc_options.PROGRESS_AFTER` seconds with ``progress=None``; DEBUG
otherwise); while a solve runs and logging is not configured, :func:`progress_display` shows them on stdout.
"""

from __future__ import annotations

import logging
import math
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import pyomo.environ as pe
from pyomo.common.config import ConfigDict

from pyomo_robocop.solve.executable import IpoptExecutable
from pyomo_robocop.solve.ipopt import IpoptRun, run_ipopt
from pyomo_robocop.solve.mpcc_options import PROGRESS_AFTER
from pyomo_robocop.solve.nl_cache import NlCache
from pyomo_robocop.solve.warm_start import Point
from pyomo_robocop.transform.complementarity import Relaxation, Residual

logger = logging.getLogger("pyomo_robocop.mpcc")

OK_STATUSES = ("optimal", "acceptable")


@dataclass
class LoopState:
    """What the loop knows between steps (``config`` the resolved options, ``base`` the Ipopt options of
    every step, ``good`` the last point a step solved, ``rows`` the trace)."""

    model: pe.Block
    record: Relaxation
    config: ConfigDict
    exe: IpoptExecutable
    base: dict[str, Any]
    variables: list
    initial: Point
    cache: NlCache | None = None
    start: float = field(default_factory=time.perf_counter)
    rows: list[dict[str, Any]] = field(default_factory=list)
    iterations: int = 0
    step: int = 0
    last_run: IpoptRun | None = None
    good: Point | None = None
    history: list[float] = field(default_factory=list)
    certificate: Any = None
    polish_tried: bool = False
    polish_note: str = ""
    status: str = ""
    message: str = ""
    delta_path: Any = None
    cold: dict[str, Any] = field(default_factory=dict)  # Ipopt options of a step with no solved point before it
    notes: list[str] = field(default_factory=list)  # how δ0 was chosen, retried first steps
    retries: int = 0  # retries of a failed first step (solve/first_step.py)

    def elapsed(self) -> float:
        return time.perf_counter() - self.start

    def remaining(self) -> float | None:
        """Seconds left of ``max_time`` (None: no limit)."""
        return None if self.config.max_time is None else self.config.max_time - self.elapsed()

    def stop(self, status: str, message: str) -> None:
        self.status, self.message = status, message


def run_step(
    model: pe.Block,
    options: dict[str, Any],
    exe: IpoptExecutable,
    cache: NlCache | None = None,
    env: dict[str, str] | None = None,
    time_limit: float | None = None,
    evaluate_objective: bool = True,
) -> IpoptRun:
    """One Ipopt run of the loop, through :func:`~pyomo_robocop.solve.ipopt.run_ipopt` with ``cache`` as its
    ``.nl`` source when given (else Pyomo's writer).  ``env`` holds variables for the ipopt process only;
    ``time_limit`` (seconds of wall time) bounds the run: Ipopt gets most of it as its own limit and the
    process is killed at the limit (status ``time_limit``)."""
    if time_limit is not None:
        time_limit = max(time_limit, 1e-3)
    if cache is not None:
        return cache.solve(options, time_limit=time_limit, env=env)
    return run_ipopt(model, options, exe, evaluate_objective=evaluate_objective, time_limit=time_limit, env=env)


def objective_values(
    model: pe.Block, record: Relaxation, relaxed: float | None = None
) -> tuple[float | None, float | None]:
    """(the model's own objective, what Ipopt minimised) at the current point; None where undefined.
    ``relaxed``: the active objective's value there when the caller has it (a run's ``objective``)."""
    if relaxed is None:
        active = list(model.component_data_objects(pe.Objective, active=True, descend_into=True))
        relaxed = float(pe.value(active[0], exception=False)) if active else None
    if record.original_objective is not None:
        return float(pe.value(record.block.original_objective, exception=False)), relaxed
    return relaxed, relaxed


def record_step(state: LoopState, kind: str, run: IpoptRun, res: Residual, seconds: float) -> None:
    """Count the run, add its trace row and log its progress line."""
    state.step += 1
    state.iterations += run.iterations or 0
    # the run evaluated the active objective at its point already (when it loaded one)
    point = run.point_loaded or run.held is not None  # (a held point's objective is Ipopt's own value there)
    obj, relaxed = objective_values(state.model, state.record, run.objective if point else None)
    delta = state.record.delta.value
    state.rows.append(
        {
            "step": state.step,
            "kind": kind,
            "delta": delta,
            "status": run.status,
            "iterations": run.iterations,
            "objective": obj,
            "relaxed_objective": relaxed,
            "residual_min": res.min_residual,
            "residual_product": res.product,
            "seconds": seconds,
            "nl_write": run.nl_write,
            "nl_write_seconds": run.timing.get("nl_write", math.nan),
            # Ipopt's own time as it prints it (3.11: CPU seconds in Ipopt + in function evaluations)
            "ipopt_seconds": run.timing.get(
                "ipopt_total", run.timing.get("ipopt_cpu", math.nan) + run.timing.get("function_evaluations", 0.0)
            ),
        }
    )
    if state.config.tee and run.log:
        logger.info("%s", run.log.rstrip())
    elapsed = state.elapsed()
    progress = state.config.progress
    shown = progress or (progress is None and elapsed > PROGRESS_AFTER)
    if progress is not False:
        logger.log(
            logging.INFO if shown else logging.DEBUG,
            "step %2d %-8s delta=%.2e %-14s it=%s obj=%s res=%.2e/%.2e %.2fs (total %.1fs)",
            state.step,
            kind,
            delta,
            run.status,
            run.iterations,
            obj if obj is None else f"{obj:.10g}",
            res.min_residual,
            res.product,
            seconds,
            elapsed,
        )


@contextmanager
def progress_display(progress: bool | None) -> Iterator[None]:
    """While inside, the loop's INFO records go to stdout (as ``[mpcc] step ...``) — unless ``progress`` is
    False or logging is configured (a handler on this logger or an ancestor), which then decides."""
    if progress is False or logger.hasHandlers():
        yield
        return
    handler = logging.StreamHandler(sys.stdout)
    handler.setFormatter(logging.Formatter("[mpcc] %(message)s"))
    level = logger.level
    logger.addHandler(handler)
    if not logger.isEnabledFor(logging.INFO):
        logger.setLevel(logging.INFO)
    try:
        yield
    finally:
        logger.removeHandler(handler)
        logger.setLevel(level)
