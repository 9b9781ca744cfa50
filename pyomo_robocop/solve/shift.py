"""A transcription's trajectories moved earlier in time by whole elements: the receding horizon's next start.

An MPC loop starts each re-solve from the last plan moved one sample earlier (``run_mpc(shift=True)``).  Through
a Result that is :func:`~pyomo_robocop.solve.initial_guess.guess_from_result` of the plan with its frames
re-indexed: every state, derivative, algebraic variable and control interpolated in time onto the grid, held at
its last value past the horizon's end.  On a grid of equal elements and a shift by whole elements, the times
moved to fall on grid times, so that interpolation *selects* values: each variable takes the value of the
variable of the same entry whose time is its own plus the shift (the last one's past the end).  :func:`shift_map`
makes that selection once per transcription and shift, as two lists of variables (``targets`` take the values
of ``sources``), for :meth:`~pyomo_robocop.solve.resolver.Resolver.shift` to apply to the model's values or to a
solution kept out of the model — the same numbers as the Result route, without making its tables.
"""

from __future__ import annotations

import numpy as np

from pyomo_robocop.model.transcription import Transcription
from pyomo_robocop.problem import ProblemError
from pyomo_robocop.solve.initial_guess import KINDS, time_scale, variable_points


def shift_map(tr: Transcription, elements: int) -> tuple[list, list]:
    """(targets, sources): the variables whose values a shift by ``elements`` elements sets, and the variables
    whose values they take (module docstring); made once per transcription and shift.  Raises
    :class:`~pyomo_robocop.problem.ProblemError` unless the elements are of equal width and ``elements`` ≥ 1."""
    cache = tr.__dict__.setdefault("_shift_maps", {})
    if elements not in cache:
        cache[elements] = _shift_map(tr, elements)
    return cache[elements]


def _shift_map(tr: Transcription, elements: int) -> tuple[list, list]:
    times = np.asarray(tr.data.times, dtype=float)
    widths = np.diff(times)
    if not (isinstance(elements, int) and elements >= 1):
        raise ProblemError(f"shift: elements = {elements!r} must be a whole number ≥ 1")
    if time_scale(tr) != 1.0 or not np.allclose(widths, widths[0], rtol=1e-9):
        raise ProblemError("shift needs a horizon of equal elements on a fixed time grid")
    by = elements * float(widths[0])
    targets, sources = [], []
    names = tr.data.names
    for kind in KINDS:
        for i in range(len(names["x" if kind == "dx" else kind])):
            variables, grid = variable_points(tr, kind, i)
            src = _selection(grid, grid + by, f"{kind}[{i}]")
            targets += variables
            sources += [variables[j] for j in src]
            if kind == "x" and tr.method == "direct" and tr.scheme != "legendre":  # the copies x_{e,0}
                nodes = times[1 : tr.sizes.T]
                targets += [tr.block.x[e, 0, i] for e in range(1, tr.sizes.T)]
                sources += [variables[j] for j in _selection(grid, nodes + by, f"x[{i}]")]
    return targets, sources


def _selection(grid: np.ndarray, wanted: np.ndarray, what: str) -> list[int]:
    """For each wanted time, the index of the grid time it is (the last one past the grid's end)."""
    at = np.interp(wanted, grid, np.arange(len(grid), dtype=float))
    index = np.rint(at)
    if not np.allclose(at, index, atol=1e-9):
        raise ProblemError(f"shift: the times of {what} moved by the shift are not times of its grid")
    return index.astype(np.int64).tolist()
