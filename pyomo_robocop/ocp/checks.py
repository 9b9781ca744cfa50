"""The checks of what a user hands to :class:`~pyomo_robocop.ocp.OCP`: numbers, intervals, final times, guesses.

Each check returns the value in the form the OCP keeps (floats with ``±inf`` for "no bound") or raises
:class:`~pyomo_robocop.problem.ProblemError` with a message that names the entry (``state 'x': lb``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from pyomo_robocop.problem import ProblemError, bound_number, finite_number, is_number

# a guess: a number, values over the grid (1-D array) or a function of (physical) time
Guess = float | np.ndarray | Callable[[float], Any]


@dataclass(frozen=True)
class FreeTime:
    """A free final time: ``lb ≤ t_f ≤ ub`` (``0 < lb``, ``ub`` may be ``inf``) with the guess ``init``."""

    lb: float
    ub: float
    init: float


def element_count(T: Any) -> int:
    if not is_number(T) or not math.isfinite(T) or T != int(T) or T < 1:
        raise ProblemError(f"T = {T!r} must be a whole number of finite elements (≥ 1); it is not rounded")
    return int(T)


def final_time(tf: Any, tf_init: Any = None) -> float | FreeTime:
    """A fixed final time (a positive number), or a :class:`FreeTime` from ``tf=(lb, ub)`` and ``tf_init``
    (default: the middle of a finite interval)."""
    if is_number(tf):
        if not (math.isfinite(tf) and tf > 0):
            raise ProblemError(f"tf = {tf!r} must be a positive final time (or (lb, ub) for a free final time)")
        if tf_init is not None:
            raise ProblemError(
                f"tf_init = {tf_init!r} is the guess of a free final time, but tf = {tf!r} is fixed: drop "
                "tf_init, or give tf=(lb, ub) to make the final time a decision"
            )
        return float(tf)
    if isinstance(tf, np.ndarray) and tf.ndim == 1:
        tf = tuple(tf.tolist())
    if not isinstance(tf, (tuple, list)) or len(tf) != 2:
        raise ProblemError(
            f"tf = {tf!r} must be a positive final time (a number) or (lb, ub) for a free final time"
        )
    lb, ub = (bound(f"tf = {tuple(tf)!r}: {side}", v, math.inf) for side, v in zip(("lb", "ub"), tf))
    if not (math.isfinite(lb) and lb > 0):
        raise ProblemError(
            f"tf = {tuple(tf)!r}: the lower bound {lb} of a free final time must be a positive finite number "
            "(the time-scaled problem divides by t_f)"
        )
    if lb > ub:
        raise ProblemError(f"tf = {tuple(tf)!r}: lb = {lb} > ub = {ub}")
    if tf_init is None:
        if not math.isfinite(ub):
            raise ProblemError(f"tf = {tuple(tf)!r} has no upper bound: give a guess tf_init=...")
        return FreeTime(lb, ub, 0.5 * (lb + ub))
    init = finite("tf_init", tf_init)
    if not lb <= init <= ub:
        raise ProblemError(f"tf_init = {init} lies outside tf = {tuple(tf)!r}")
    return FreeTime(lb, ub, init)


bound, finite = bound_number, finite_number


def interval(what: str, pair: Any) -> tuple[float, float]:
    """(lb, ub) with lb ≤ ub, each a number or ±inf."""
    try:
        lo, hi = pair
    except (TypeError, ValueError):
        raise ProblemError(f"{what} = {pair!r} must be a pair (lb, ub)") from None
    lo, hi = bound(f"{what} lb", lo, -np.inf), bound(f"{what} ub", hi, np.inf)
    if lo > hi:
        raise ProblemError(f"{what}: lb = {lo} > ub = {hi}")
    return lo, hi


def guess(what: str, value: Any) -> Guess:
    """An ``init=``: a finite number, a callable of time, or a 1-D array of finite numbers (its length is
    checked against the grid when the problem is transcribed, :func:`guess_values`)."""
    if callable(value):
        return value
    if is_number(value):
        return finite(what, value)
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.ndim != 1 or arr.size == 0:
        raise ProblemError(f"{what} = {value!r} must be a number, a 1-D array over the grid or a function of time")
    if not np.isfinite(arr).all():
        raise ProblemError(f"{what}: entry {int(np.flatnonzero(~np.isfinite(arr))[0])} is not a finite number")
    return arr


def guess_values(what: str, value: Guess, times: np.ndarray, nodes: np.ndarray) -> np.ndarray:
    """The guess at the physical ``times`` of a variable's points: a number everywhere; a callable at each
    time; an array of one value per node (``len(nodes)`` = T+1 values at t_0 … t_T) interpolated linearly;
    an array of one value per point (``len(times)``) as it is."""
    if callable(value):
        out = []
        for t in times:
            try:
                out.append(finite(f"{what}({t:g})", _scalar(value(float(t)))))
            except ProblemError:
                raise
            except Exception as err:
                raise ProblemError(f"{what}: the guess raised {type(err).__name__} at t = {t:g}: {err}") from err
        return np.array(out)
    if not isinstance(value, np.ndarray):
        return np.full(len(times), float(value))
    if value.size == len(times):
        return value.copy()
    if value.size == len(nodes):
        return np.interp(times, nodes, value)
    raise ProblemError(
        f"{what} has {value.size} values; give T+1 = {len(nodes)} (one per node t_0 … t_T) or {len(times)} "
        "(one per point of this variable on the chosen scheme)"
    )


def _scalar(value: Any) -> Any:
    arr = np.asarray(value)
    return arr.item() if arr.size == 1 and arr.dtype != object else value
