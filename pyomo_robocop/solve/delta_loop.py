"""The two ways δ goes to its floor: the outer loop of warm-started solves, and δ following μ in one run.

:func:`run_outer_loop` — set δ (the relaxation's mutable Param), run Ipopt warm-started from the previous
point (``mu_init`` = ``mu_init_factor``·δ bounded to [1e-9, 0.1]; with its multipliers or without,
``warm_start``: :mod:`~pyomo_robocop.solve.warm_start`), measure the residual on the user's own
expressions, tighten δ by the rule; a failed step backs off from the last good point with half the step (on a
log scale) up to ``max_backoffs`` times.  :func:`run_in_one` — PyRoboCOP's ``compladapt = 1`` in one Ipopt run
(:mod:`pyomo_robocop.solve.in_run`).  :func:`finish` — the final polishing solve and the certificate.  Each
sets ``state.status`` and ``state.message`` (statuses: :mod:`pyomo_robocop.solve.mpcc`).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

from pyomo.common.config import ConfigDict

from pyomo_robocop.solve.certificate import unpolished
from pyomo_robocop.solve.first_step import cold_options, retry_delta, start_delta
from pyomo_robocop.solve.in_run import DeltaRule, delta_environment, live_delta, read_delta_log
from pyomo_robocop.solve.ipopt import IpoptRun
from pyomo_robocop.solve.mpcc_options import first_delta, within_tol
from pyomo_robocop.solve.mpcc_step import OK_STATUSES, LoopState, logger, record_step, run_step
from pyomo_robocop.solve.polish import attempt_polish
from pyomo_robocop.solve.warm_start import (
    WARM_START,
    Point,
    carry_multipliers,
    point_warm_start,
    restore_point,
    save_point,
)
from pyomo_robocop.transform.complementarity import Residual, measure


def next_delta(delta: float, config: ConfigDict) -> float:
    """δ after one outer step: ``linear`` κδ, ``superlinear`` min(κδ, δ^θ), ``barrier`` min(0.2δ, δ^1.5)
    (Ipopt's monotone μ update), or the callable ``rule`` applied to δ."""
    rule = config.rule
    if callable(rule):
        return float(rule(delta))
    if rule == "linear":
        return config.kappa * delta
    if rule == "superlinear":
        return min(config.kappa * delta, delta**config.theta)
    return min(0.2 * delta, delta**1.5)


def run_outer_loop(state: LoopState) -> None:
    """Relaxed solves with decreasing δ until a stop condition holds (:func:`_finished`) or the budget ends;
    the model holds the loop's point when it returns."""
    if state.cache is not None:  # its first step starts cold: not the pattern of whatever solved before
        state.cache.forget_guess()
    try:
        _outer_loop(state)
    finally:
        _settle(state)


def _outer_loop(state: LoopState) -> None:
    config = state.config
    delta, how = start_delta(state.record, config)
    state.notes.append(how)
    if config.progress is not False:
        logger.debug("%s", how)
    # the first step and its retries start from this point: its options are read here, once
    state.cold, note = cold_options(state.record, config)
    if note is not None:
        state.notes.append(note)
        logger.debug("%s", note)
    backoffs = 0
    while True:
        if state.step >= config.max_outer:
            state.stop("max_outer_iterations", f"stopped after {config.max_outer} outer steps")
            return
        remaining = state.remaining()
        if remaining is not None and remaining < 0:
            state.stop("time_limit", f"stopped after {state.elapsed():.1f} s > max_time")
            return
        run, res = _relaxed_step(state, delta)
        if run.status == "time_limit":
            _out_of_time(state, run, delta)
            return
        if run.status not in OK_STATUSES:
            first = state.good is None
            delta = _back_off(state, run, delta, backoffs)
            if delta is None:
                return
            backoffs += 0 if first else 1
            continue
        state.good = _keep(state, run, delta)
        state.history.append(res.value)
        if _finished(state, run, res, delta):
            return
        delta = max(config.delta_min, next_delta(delta, config))


def _relaxed_step(state: LoopState, delta: float) -> tuple[IpoptRun, Residual]:
    """One relaxed solve at ``delta``, warm-started from the last good point if there is one."""
    config, model = state.config, state.model
    state.record.delta.set_value(delta)
    opts = dict(state.base)
    if config.step_options is not None:
        opts.update(config.step_options(delta))
    if state.good is not None or config.rule == "barrier":
        opts.setdefault("mu_init", min(0.1, max(1e-9, config.mu_init_factor * delta)))
    holding = state.good is not None and _holds(state)
    if state.good is not None:
        primal = config.warm_start == "primal"
        for key, value in (point_warm_start(delta) if primal else WARM_START).items():
            opts.setdefault(key, value)
        if not primal and not (holding and state.cache.held is not None):  # (a held point carries its own)
            carry_multipliers(model)
    else:
        for key, value in state.cold.items():
            opts.setdefault(key, value)
    t0 = time.perf_counter()
    if holding:
        state.cache.hold = True
    try:
        run = run_step(model, opts, state.exe, state.cache, time_limit=state.remaining())
    finally:
        if holding:
            state.cache.hold = False
    state.last_run = run
    if run.held is not None:
        res = measure(state.record, run.held.values(state.record.measured_sides().variables))
    else:
        res = measure(state.record)
    record_step(state, "relaxed", run, res, time.perf_counter() - t0)
    return run, res


# -- δ steps whose points stay out of the model ---------------------------------------------------------------
def _holds(state: LoopState) -> bool:
    """Whether the later steps keep their points out of the model (``load_solutions=False`` of the live route):
    with a live cache and every measured side a variable (the residual then comes from the reply)."""
    cache = state.cache
    return cache is not None and cache.live and not state.record.measured_sides().others


def _keep(state: LoopState, run: IpoptRun, delta: float) -> Point:
    """The solved step's point: held by the live route, or saved from the model."""
    if run.held is not None:
        return Point([], {}, delta, run.held)
    return save_point(state.model, state.variables, delta)


def _restore(state: LoopState, point: Point) -> None:
    """Make ``point`` the next step's start: a held one is handed back to the live route (the model is written
    from it when the loop needs the model), a saved one put into the model."""
    if point.held is not None:
        state.cache.held = point.held
    else:
        if state.cache is not None:
            state.cache.held = None
        restore_point(state.model, state.variables, point)


def _settle(state: LoopState) -> None:
    """Write a held point into the model (the loop's end, a polish, anything that reads the model)."""
    if state.cache is not None:
        state.cache.load_held()


def _out_of_time(state: LoopState, run: IpoptRun, delta: float) -> None:
    """The step at ``delta`` hit the time limit: keep the last good point, or Ipopt's last iterate if none."""
    where = f"in the step at delta={delta:.3e} ({run.message})"
    if state.good is None:
        state.stop("time_limit", f"max_time = {state.config.max_time} s ran out {where}; Ipopt's last point kept")
        return
    _restore(state, state.good)
    state.record.delta.set_value(state.good.delta)
    state.stop(
        "time_limit",
        f"max_time = {state.config.max_time} s ran out {where}; kept the point of delta={state.good.delta:.3e}",
    )


def _where_left(state: LoopState, run: IpoptRun) -> str:
    """After a failed run with no solved step before it: the model keeps Ipopt's last iterate, so that it can be
    inspected or restarted (the start point stays in ``MpccResult.last_run.start``); the start point goes
    back only when Ipopt returned none."""
    if run.point_loaded:
        return "; the model holds Ipopt's last iterate (the start point: last_run.start)"
    restore_point(state.model, state.variables, state.initial)
    return "; Ipopt returned no point: the model holds the start point again"


def _back_off(state: LoopState, run: IpoptRun, delta: float, backoffs: int) -> float | None:
    """After a failed step: the next δ (half the step from the last good point, on a log scale), or None when
    the loop ends ``failed`` (first step, or ``max_backoffs`` used up) with the model at its last good point."""
    reason = f"Ipopt: {run.status} ({run.message}) at delta={delta:.3e}"
    good = state.good
    if good is None:
        looser = retry_delta(delta, state.retries, state.config)
        if looser is not None:
            state.retries += 1
            state.notes.append(f"first step failed at delta={delta:.3e} ({run.status}), retried at {looser:.3e}")
            restore_point(state.model, state.variables, state.initial)
            return looser
        tried = f" (after {state.retries} retries at looser delta)" if state.retries else ""
        state.stop("failed", f"the first relaxed problem failed{tried}: {reason}{_where_left(state, run)}")
        return None
    _restore(state, good)
    if backoffs >= state.config.max_backoffs:
        state.record.delta.set_value(good.delta)
        state.stop("failed", f"{reason}; {backoffs} back-offs from delta={good.delta:.3e} failed too")
        return None
    return math.sqrt(good.delta * delta)


def _finished(state: LoopState, run: IpoptRun, res: Residual, delta: float) -> bool:
    """Whether the loop stops after the solved step at ``delta`` (and with which status)."""
    config = state.config
    tol = config.tol
    at_floor = delta <= config.delta_min * (1 + 1e-12)
    if config.stop == "residual" and within_tol(res, config):
        what = "max G·H" if config.tol_measure == "product" else "residual"
        state.stop(run.status, f"{what} {_measured(res, config):.2e} <= tol {tol:.1e} at delta={delta:.3e}")
        return True
    if config.stop == "delta_floor" and at_floor:
        ok = within_tol(res, config) and run.status == "optimal"
        state.stop(
            "optimal" if ok else "relaxed",
            f"relaxed problem solved at the delta floor {delta:.3e}; residual {_measured(res, config):.2e} "
            f"{'<=' if ok else '>'} tol {tol:.1e}",
        )
        return True
    if config.stop == "residual" and at_floor:
        state.stop(
            "delta_floor", f"delta reached {config.delta_min:.1e}, residual {_measured(res, config):.2e} > tol"
        )
        return True
    # the measured residual stalls where Ipopt's own feasibility tolerance, not δ, bounds the products
    history = state.history
    stalled = len(history) >= 3 and history[-1] > 0.5 * history[-3]
    if config.stop == "residual" and config.polish and stalled and not state.polish_tried:
        state.polish_tried = True
        _settle(state)  # the polish reads and changes the model
        if attempt_polish(state):
            state.stop("optimal", f"residual stalled at {res.value:.2e}; polishing solve reached tol")
            return True
    return False


def _measured(res: Residual, config: ConfigDict) -> float:
    """The number ``tol`` bounds (``tol_measure``): max G·H, or the larger of the two measures."""
    return res.product if config.tol_measure == "product" else res.value


def run_in_one(state: LoopState, library: Path) -> None:
    """δ ← ``delta_scale``·max(``delta_min``, min(δ, μ)) inside one Ipopt run (``rule="barrier_in_run"``):
    ``optimal`` when Ipopt converged and the residual is ≤ ``tol``, ``relaxed`` when only the relaxed problem
    is solved, ``failed`` (Ipopt's last iterate kept) when Ipopt failed, ``time_limit`` (Ipopt's point kept)."""
    config, model, record = state.config, state.model, state.record
    opts = dict(state.base)
    delta = first_delta(config)
    if config.step_options is not None:
        opts.update(config.step_options(delta))
    rule = DeltaRule(
        config.delta_scale, config.delta_min, delta, float(opts.get("mu_init", 0.1)), config.delta_on_objective
    )
    t0 = time.perf_counter()
    with delta_environment(rule) as delta_env, live_delta(record, library):
        run = run_step(
            model, opts, state.exe, env=delta_env.env, time_limit=state.remaining(), evaluate_objective=False
        )
        state.delta_path = read_delta_log(delta_env.log)
    # the Param holds δ of the last evaluation, so the relaxed objective evaluates as Ipopt's did
    if len(state.delta_path):
        record.delta.set_value(float(state.delta_path["delta"].iloc[-1]))
    state.last_run = run
    res = measure(record)
    record_step(state, "in_run", run, res, time.perf_counter() - t0)
    if run.status == "time_limit":  # the point Ipopt stopped at stays, as the loop keeps its best one
        state.stop(
            "time_limit",
            f"Ipopt stopped on max_time = {config.max_time} s ({run.message}) with delta following mu",
        )
    elif run.status not in OK_STATUSES:
        reason = f"Ipopt: {run.status} ({run.message}) with delta following mu inside the run"
        state.stop("failed", reason + _where_left(state, run))
    else:
        state.good = save_point(model, state.variables, record.delta.value)
        ok = within_tol(res, config) and run.status == "optimal"
        state.stop(
            "optimal" if ok else "relaxed",
            f"one run with delta following mu, last delta {record.delta.value:.3e}; residual "
            f"{_measured(res, config):.2e} {'<=' if ok else '>'} tol {config.tol:.1e}",
        )


def finish(state: LoopState) -> Residual:
    """The final polishing solve (not after ``failed`` or ``time_limit``, nor when one already confirmed the
    point), the certificate, and ``optimal`` only if the final residual is within ``tol``; returns it."""
    config, record = state.config, state.record
    if (
        config.polish
        and record.n_pairs
        and state.good is not None
        and state.status not in ("failed", "time_limit")
        and state.certificate is None
    ):
        if attempt_polish(state) and state.status != "optimal":
            reached = f"polishing solve reached residual {measure(record).value:.2e} <= tol"
            state.stop("optimal", f"{state.message}; {reached}")
    res = measure(record)
    if state.certificate is None:
        note = state.polish_note or "no polishing solve: stationarity undecided"
        state.certificate = unpolished(res, record.n_pairs, config.biactive_tol, note)
    state.certificate.residual_min, state.certificate.residual_product = res.min_residual, res.product
    if state.status == "optimal" and not within_tol(res, config):
        state.stop("failed", f"final residual {_measured(res, config):.2e} > tol {config.tol:.1e}")
    retried = [note for note in state.notes if note.startswith("first step failed")]
    if retried:
        state.message += "; " + "; ".join(retried)
    return res
