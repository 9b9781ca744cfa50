"""Start points of a transcribed problem: profiles over time, and a previous :class:`Result` on a new grid.

A transcription's variables sit at its points (:class:`~pyomo_robocop.model.transcription.Point`): states at
``tr.points`` (and, in the direct layout, the free copies x_{e,0} at the nodes), derivatives, algebraic
variables and controls at the collocation points, at the times the Result frames are indexed by
(:meth:`Transcription.collocation_time`).  :func:`set_profile` sets one variable from values at those times;
:func:`guess_from_result` interpolates every column of a Result (any grid, scheme or element count) onto them
— linearly in time, held constant beyond the result's first and last time — after taking its parameters by
name, and where the grids match also its multipliers (:func:`~pyomo_robocop.solve.warm_start.set_multipliers`).

A transcription with a scaled time provides ``time_scale()`` (a free final time: physical time = scale·τ and
dx/dτ = scale·ẋ); one of a mode sequence (several durations) cannot take a Result's profile yet.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pyomo.environ as pe

from pyomo_robocop.model.modes import ModeTranscription
from pyomo_robocop.model.transcription import Transcription
from pyomo_robocop.problem import ProblemError
from pyomo_robocop.solve.warm_start import rows_and_variables, set_multipliers

KINDS = ("x", "dx", "y", "u")  # states, their derivatives, algebraic variables, controls


def time_scale(tr: Transcription) -> float:
    """Physical time per unit of the grid's time (1 unless the transcription scales time)."""
    scale = getattr(tr, "time_scale", None)
    return 1.0 if scale is None else float(scale())


def variable_points(tr: Transcription, kind: str, index: int) -> tuple[list, np.ndarray]:
    """(the variables of entry ``index`` of ``kind`` at its points, their times on the grid): states at
    ``tr.points`` (the rows of ``Result.states``), the rest at the collocation points.  Looked up once per
    transcription (its components never change; a re-solve or an MPC loop asks at every solve)."""
    cache = tr.__dict__.setdefault("_variable_points", {})
    if (kind, index) not in cache:
        cache[kind, index] = _variable_points(tr, kind, index)
    return cache[kind, index]


def _variable_points(tr: Transcription, kind: str, index: int) -> tuple[list, np.ndarray]:
    if kind == "x":
        return [tr.state_vars(pt)[index] for pt in tr.points], np.array([pt.time for pt in tr.points])
    slot = KINDS.index(kind)
    points = tr.collocation_points
    return [tr.point_vars(pt)[slot][index] for pt in points], np.array([tr.collocation_time(pt) for pt in points])


def set_profile(tr: Transcription, kind: str, index: int, profile: Callable[[np.ndarray], np.ndarray]) -> None:
    """Set entry ``index`` of ``kind`` (:data:`KINDS`) to ``profile(physical times)`` at all its points (one
    value per point of :func:`variable_points`); fixed variables (the initial state) keep their values.
    Derivatives are given as physical rates.  The direct layout's copies x_{e,0} of Radau and Euler take the
    value at their node, t_e."""
    variables, grid = variable_points(tr, kind, index)
    scale = time_scale(tr)
    values = np.asarray(profile(grid * scale), dtype=float) * (scale if kind == "dx" else 1.0)
    for var, value in zip(variables, values.tolist()):
        if not var.fixed:
            var.set_value(value, skip_validation=True)
    if kind == "x" and tr.method == "direct" and tr.scheme != "legendre":
        copies = np.interp(np.asarray(tr.data.times[1 : tr.sizes.T], dtype=float), grid, values).tolist()
        x = tr.block.x
        for e, value in enumerate(copies, start=1):
            x[e, 0, index].set_value(value, skip_validation=True)


def guess_from_result(tr: Transcription, result: Any) -> bool:
    """Put ``result`` (a :class:`~pyomo_robocop.results.Result`, e.g. of a coarser grid) into ``tr``'s start
    point: parameters by name, then states, derivatives, algebraic variables and controls interpolated in
    physical time, by name; names the result lacks keep their guess.  Returns whether the multipliers were
    carried too (only when the result was solved on the same grid; :mod:`~pyomo_robocop.solve.warm_start`)."""
    if isinstance(tr, ModeTranscription):
        raise ProblemError(
            "initial_guess=<Result> is not available for a mode-sequence transcription (its physical time "
            "depends on every duration); set the model's variables directly"
        )
    names = tr.data.names
    for i, name in enumerate(names["p"]):
        if name in result.parameters.index and np.isfinite(result.parameters[name]):
            tr.block.p[i].set_value(float(result.parameters[name]), skip_validation=True)
    frames = {"x": result.states, "dx": result.derivatives, "y": _algebraic(result), "u": result.controls}
    for kind, frame in frames.items():
        for i, name in enumerate(names["x" if kind == "dx" else kind]):
            column = f"d{name}" if kind == "dx" else name
            if column in frame.columns:
                set_profile(tr, kind, i, _interpolant(frame, column))
    multipliers = result.info.get("multipliers")
    if multipliers is None:
        return False
    rows, variables = listed = rows_and_variables(tr.model)  # one walk for the grid's counts and the suffixes
    return set_multipliers(tr.model, multipliers, grid_key(tr, (len(variables), len(rows))), listed)


def _algebraic(result: Any) -> Any:
    """The algebraic frame with the package's slacks beside the user's variables (both are ``y`` entries)."""
    slacks = result.info.get("slacks")
    if slacks is None or not len(slacks):
        return result.algebraic
    frame = result.algebraic.copy()
    for column in slacks.columns:
        if column not in ("element", "point", "tau"):
            frame[column] = slacks[column].to_numpy()
    return frame


def _interpolant(frame: Any, column: str) -> Callable[[np.ndarray], np.ndarray]:
    times = frame.index.to_numpy(dtype=float)
    values = frame[column].to_numpy(dtype=float)
    keep = np.isfinite(values)
    times, values = times[keep], values[keep]
    order = np.argsort(times, kind="stable")
    return lambda t: np.interp(t, times[order], values[order])


def grid_key(tr: Transcription, counts: tuple[int, int] | None = None) -> list:
    """What must agree for multipliers to carry over: layout, scheme, points, grid, sizes and the model's
    numbers of variables and active rows (``counts``, when the caller has counted them)."""
    m = tr.model
    if counts is None:
        n_vars = sum(1 for _ in m.component_data_objects(pe.Var, descend_into=True))
        n_rows = sum(1 for _ in m.component_data_objects(pe.Constraint, active=True, descend_into=True))
    else:
        n_vars, n_rows = counts
    s = tr.sizes
    sizes = [s.n_d, s.n_a, s.n_u, s.n_p]
    return [tr.method, tr.scheme, tr.ncolloc, [float(t) for t in tr.data.times], sizes, n_vars, n_rows]
