"""Mode sequences for PyRoboCOP-style problem classes: :func:`transcribe_modes` (paper, "Optimizing over mode
sequences"; spec §5).

A thin adapter around the core :mod:`pyomo_robocop.model.mode_sequence` (which also explains the modes and the
scaled time).  It transcribes (with :func:`~pyomo_robocop.model.transcription.transcribe`, either layout) a view
of the class on the scaled grid — mode k on τ ∈ [k, k+1] — with the durations appended to the parameters ``p``,
and hands the transcription's points to :func:`~pyomo_robocop.model.mode_sequence.add_mode_sequence`.  The
user's hooks see the *physical* ``xdot`` (``dx/dτ / T_k``), the scaled time τ as ``t`` and their own ``params``
only; the running cost is weighted by ``T_k``.  For plain pyomo.dae models use the transformation
``robocop.mode_sequence`` (:mod:`pyomo_robocop.transform.mode_sequence`).
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
import pandas as pd

from pyomo_robocop.model.collocation import collocation_options
from pyomo_robocop.model.mode_sequence import (
    DEFAULT_DURATION_BOUNDS,
    RATE_BOUNDS,
    Mode,
    ModeError,
    ModeSequence,
    Schedule,
    add_mode_sequence,
    add_rate_bounds,
    add_time_cost,
    as_modes,
    check_durations,
    check_elements,
    check_side,
    check_total_duration,
    fix_total_duration,
)
from pyomo_robocop.model.transcription import Transcription, transcribe
from pyomo_robocop.problem import INFINITY_THRESHOLD, ProblemData, ProblemError, has_hook


# -- user problem classes -------------------------------------------------------------------------------
class _ScaledProblem:
    """The user's class seen on the scaled grid: a PyRoboCOP-style class the core transcribes as is.

    Parameters ``[p (n_p), T_0 … T_{K-1}]``; no pairs (each becomes its forced-side row ``y_j - bound = 0``
    in the rows the framework would have filled); ``xdot`` bounds of the class are *physical* rates, so
    the scaled ``dx/dτ`` is left unbounded here and :func:`transcribe_modes` adds ``T_k·lb ≤ dx/dτ ≤ T_k·ub``.
    """

    def __init__(
        self,
        problem: Any,
        data: ProblemData,
        modes: list[Mode],
        sides: list[list[tuple[int, int]]],
        schedule: Schedule,
        elements: list[int],
        durations: tuple,
        scheme: str,
        rate_bounds: str,
    ):
        self.problem, self.data, self.modes, self.sides = problem, data, modes, sides
        self.scaled_rates = rate_bounds == "scaled"
        self.scheme = scheme
        self.dur_lb, self.dur_ub, self.dur_init = durations
        s = data.sizes
        self.n_d, self.n_p, self.K = s.n_d, s.n_p, len(modes)
        grid = schedule.element_starts(elements) + [float(schedule.boundaries[-1])]
        self.times = np.asarray(grid)
        self.T = len(grid) - 1
        self.element_mode = np.repeat(np.arange(self.K), elements)
        self.rows: dict[int, tuple[np.ndarray, np.ndarray]] = {}  # element → (lb, ub) as handed to the core

    # -- data hooks -------------------------------------------------------------------------------------
    def get_info(self):
        s = self.data.sizes
        return s.n_d, s.n_a, s.n_u, s.n_p + self.K, 0, self.T, self.times, 0, 0

    def _mode_of_element(self, t: int) -> int:
        return int(self.element_mode[min(t, self.T - 1)])

    def bounds(self, t: int):
        value = self.problem.bounds(t)
        if value is None or len(value) != 2:
            raise ProblemError(f"bounds(t={t}) must return (lb, ub), got {value!r}")
        lb, ub = (np.array(v, dtype=float).reshape(-1) for v in value)
        mode = self.modes[self._mode_of_element(t)]
        if mode.bounds is not None:
            lb, ub = np.maximum(lb, mode.bounds[0]), np.minimum(ub, mode.bounds[1])
        lb[lb <= -INFINITY_THRESHOLD], ub[ub >= INFINITY_THRESHOLD] = -np.inf, np.inf
        self.rows[t] = (lb.copy(), ub.copy())
        if not self.scaled_rates:
            n_d = self.n_d
            lb[n_d : 2 * n_d], ub[n_d : 2 * n_d] = -np.inf, np.inf
        return lb, ub

    def initialpoint(self, t: int):
        x0, xdot0, y0, u0 = self.problem.initialpoint(t)
        scale = self.dur_init[self._mode_of_element(t)]
        return x0, scale * np.asarray(xdot0, dtype=float), y0, u0

    def initialcondition(self):
        return self.problem.initialcondition()

    def bounds_finaltime(self):
        lb, ub = self.data.final_lb, self.data.final_ub
        last = self.modes[-1]
        if last.bounds is not None:
            lb, ub = np.maximum(lb, last.bounds[0][: self.n_d]), np.minimum(ub, last.bounds[1][: self.n_d])
        return lb, ub

    def bounds_params(self):
        return np.concatenate([self.data.p_lb, self.dur_lb]), np.concatenate([self.data.p_ub, self.dur_ub])

    def initialpoint_params(self):
        return np.concatenate([self.data.p_guess, self.dur_init])

    # -- functions --------------------------------------------------------------------------------------
    def _element(self, tau: float) -> int:
        h = 1e-9 / max(1, self.T)
        if self.scheme == "explicit_euler":  # residuals sit at the element's start
            e = int(np.searchsorted(self.times, tau + h, side="right")) - 1
        else:  # collocation points lie in (τ_e, τ_{e+1}]
            e = int(np.searchsorted(self.times, tau - h, side="left")) - 1
        return min(max(e, 0), self.T - 1)

    def _split(self, params):
        user = params[: self.n_p] if self.n_p else []
        return user, params[self.n_p :, 0]

    def objective(self, t, x, xdot, y, u, params):
        user, durations = self._split(params)
        T = durations[self.element_mode[self._element(t)]]
        return T * self.problem.objective(t, x, xdot / T, y, u, user)

    def constraint(self, c, t, x, xdot, y, u, params):
        user, durations = self._split(params)
        e = self._element(t)
        k = int(self.element_mode[e])
        T = durations[k]
        n_res = self.data.sizes.n_res
        rows = np.zeros((n_res, 1), dtype=object)
        (self.modes[k].residuals or self.problem.constraint)(rows, t, x, xdot / T, y, u, user)
        c[:n_res] = rows
        lb, ub = self.rows[e]
        col0 = 2 * self.n_d
        for i, (j, flag) in enumerate(self.sides[k]):
            bound = ub[col0 + j] if flag else lb[col0 + j]
            if not np.isfinite(bound):
                raise ModeError(
                    f"{self.modes[k].name}: y[{j}] is forced to its {'upper' if flag else 'lower'} bound, which "
                    f"bounds(t={e}) leaves infinite"
                )
            c[n_res + i] = y[j] - float(bound)

    def get_names(self) -> dict[str, list[str]]:
        """The class's names (``data.names``: its ``get_names()`` or the defaults), the durations ``T0 …``."""
        names = {key: list(value) for key, value in self.data.names.items()}
        names["p"] = names["p"] + [f"T{k}" for k in range(self.K)]
        return names

    def objective_mayer(self, x0, xf, params):
        user, _ = self._split(params)
        return self.problem.objective_mayer(x0, xf, user) if has_hook(self.problem, "objective_mayer") else 0.0


def _user_sides(mode: Mode, pairs: tuple | None) -> list[tuple[int, int]]:
    """(y index, flag) of the member each pair forces to its bound in ``mode``, in pair order."""
    n_cc = 0 if pairs is None else len(pairs[0])
    sides = mode.sides
    if not isinstance(sides, Mapping):
        try:
            sides = dict(enumerate(sides))
        except TypeError:
            raise ModeError(f"{mode.name}: sides must be a dict {{pair: side}} or a list of sides") from None
    for pair in sides:
        if isinstance(pair, (bool, np.bool_)) or not isinstance(pair, (int, np.integer)) or not 0 <= pair < n_cc:
            known = f"pairs 0 … {n_cc - 1}" if n_cc else "no complementarity pairs"
            raise ModeError(f"{mode.name}: pair {pair!r} does not exist; the problem declares {known}")
    missing = [i for i in range(n_cc) if i not in sides]
    if missing:
        raise ModeError(
            f"{mode.name} leaves pair(s) {missing} without a side: every mode gives every pair a side (1 or 2), "
            "so that no complementarity remains"
        )
    out = []
    for i in range(n_cc):
        side = check_side(mode, i, sides[i])
        var1, flag1, var2, flag2 = pairs
        out.append((int(var1[i]), int(flag1[i])) if side == 1 else (int(var2[i]), int(flag2[i])))
    return out


def _mode_bounds(mode: Mode, n_var: int) -> Mode:
    if mode.bounds is None:
        return mode
    try:
        lb, ub = (np.asarray(v, dtype=float).reshape(-1) for v in mode.bounds)
    except (TypeError, ValueError):
        raise ModeError(f"{mode.name}: bounds must be (lb, ub) arrays over [x, xdot, y, u]") from None
    if lb.size != n_var or ub.size != n_var:
        raise ModeError(
            f"{mode.name}: bounds need {n_var} entries each ([x, xdot, y, u]), got {lb.size}, {ub.size}"
        )
    if (lb > ub).any():
        i = int(np.flatnonzero(lb > ub)[0])
        raise ModeError(f"{mode.name}: bounds entry {i} has lower {lb[i]} > upper {ub[i]}")
    return Mode(mode.sides, mode.residuals, mode.constraints, (lb, ub), mode.name)


@dataclass
class ModeTranscription(Transcription):
    """A :class:`Transcription` of a mode sequence (solve it with ``pyomo_robocop.solve`` as any other).

    ``sequence`` the core's :class:`~pyomo_robocop.model.mode_sequence.ModeSequence` (its block
    ``block.mode_sequence`` holds ``total_time``, ``time``, ``rate_bounds``, ``total_duration``);
    ``schedule`` the scaled layout; ``modes``; ``element_mode`` the mode of every element; ``n_p_user`` the
    class's own parameters (the durations are ``block.p[n_p_user + k]``, also ``durations``).
    """

    schedule: Schedule | None = None
    modes: tuple = ()
    element_mode: np.ndarray | None = None
    n_p_user: int = 0
    sequence: ModeSequence | None = None

    @property
    def durations(self) -> list:
        """The duration variables T_0 … T_{K-1}."""
        return list(self.sequence.duration_vars)

    def duration_values(self) -> np.ndarray:
        return self.sequence.durations()

    def annotate(self, result: Any) -> Any:
        """Put physical time and the mode on ``result`` (a :class:`~pyomo_robocop.results.Result` of this
        transcription) and return it: every DataFrame gets the index ``time`` in physical time and the
        columns ``tau`` (scaled time) and ``mode`` (``parameters`` name the durations ``T0 …``); ``info``
        gains ``durations``, ``switch_times`` (physical, K+1 values) and ``mode_names``."""
        durations = self.duration_values()
        last = len(self.element_mode) - 1
        for name in ("states", "derivatives", "algebraic", "controls"):
            df = getattr(result, name)
            tau = df.index.to_numpy(dtype=float)
            df.insert(0, "tau", tau)
            df["mode"] = self.element_mode[np.minimum(df["element"].to_numpy(dtype=int), last)]
            df.index = pd.Index(self.schedule.physical_time(tau, durations), name="time", dtype=float)
        result.info["durations"] = durations.tolist()  # lists: Result.save writes info as JSON
        result.info["switch_times"] = self.schedule.switch_times(durations).tolist()
        result.info["mode_names"] = list(self.schedule.names)
        return result


def transcribe_modes(
    problem: Any,
    modes: Sequence[Mode | Mapping],
    scheme: str = "radau",
    ncp: int = 1,
    nfe_per_mode: int | Sequence[int] | None = None,
    duration_bounds: Any = None,
    duration_init: Any = None,
    time_cost: float = 0.0,
    total_duration: float | None = None,
    rate_bounds: str = "physical",
    method: str = "direct",
    common_subexpressions: bool = False,
    *,
    elements_per_mode: int | Sequence[int] | None = None,
    roots: str | None = None,
    ncolloc: int | None = None,
) -> ModeTranscription:
    """Transcribe a PyRoboCOP-style class over a fixed mode sequence with unknown durations.

    ``modes``: the ordered :class:`Mode` list (:mod:`pyomo_robocop.model.mode_sequence`).  ``nfe_per_mode``:
    finite elements per mode, an int or one per mode; default ``T / K`` of the class's ``get_info`` (its
    ``times`` are replaced by the scaled grid and ``bounds(t)``/``initialpoint(t)`` are called with the scaled
    grid's element index); ``elements_per_mode`` is its deprecated spelling.  ``duration_bounds``/
    ``duration_init``: see :func:`~pyomo_robocop.model.mode_sequence.check_durations` (physical time units).
    ``time_cost``: weight of ``Σ T_k`` in the objective (1 = minimum time).  ``total_duration``: fix ``Σ T_k``
    (free switching times on a fixed horizon).  ``rate_bounds``: the class's ``xdot`` bounds hold for the
    physical rate ``ẋ`` (``"physical"``, rows ``rate_bounds``) or, as in the reference's parameter pattern, for
    the scaled ``dx/dτ = T_k·ẋ`` (``"scaled"``, variable bounds).  ``scheme``, ``ncp`` (deprecated:
    ``roots``, ``ncolloc``), ``method``,
    ``common_subexpressions`` as for :func:`~pyomo_robocop.model.transcription.transcribe`.  Returns a
    :class:`ModeTranscription`; raises :class:`ModeError` on a bad sequence.
    """
    if has_hook(problem, "get_objects_info"):  # the scaled view below would lose them silently
        raise ModeError(
            f"{type(problem).__name__} declares polytopes (get_objects_info()), which transcribe_modes does not "
            "add; apply robocop.collision to the mode-sequence model yourself"
        )
    data = ProblemData(problem)
    mode_list = as_modes(modes)
    K = len(mode_list)
    nfe, keyword = _nfe_keyword(nfe_per_mode, elements_per_mode)
    if nfe is None:
        if data.sizes.T % K:
            raise ModeError(
                f"the class has T = {data.sizes.T} elements, not divisible among {K} modes; give nfe_per_mode"
            )
        nfe = data.sizes.T // K
    elements = check_elements(nfe, K, keyword)
    durations = check_durations(K, duration_bounds, duration_init)
    mode_list, sides = _user_modes(mode_list, data)
    total = check_total_duration(total_duration)
    if rate_bounds not in RATE_BOUNDS:
        raise ModeError(f"rate_bounds={rate_bounds!r} is not one of {', '.join(RATE_BOUNDS)}")
    scheme, ncp = collocation_options(scheme, ncp, roots, ncolloc, where="transcribe_modes")
    schedule = Schedule(tuple(m.name for m in mode_list))  # mode k on τ ∈ [k, k+1]
    scaled = _ScaledProblem(problem, data, mode_list, sides, schedule, elements, durations, scheme, rate_bounds)
    tr = transcribe(scaled, scheme, ncp, method=method, common_subexpressions=common_subexpressions)
    last = len(scaled.element_mode) - 1
    points = {  # the direct layout's final state has no key: its time is total_time
        pt.key: (float(pt.time), int(scaled.element_mode[min(pt.element, last)]))
        for pt in tr.points
        if pt.key is not None
    }
    n_p = data.sizes.n_p
    sequence = add_mode_sequence(
        tr.block,
        points,
        schedule,
        mode_list,
        durations,
        duration_vars=[tr.block.p[n_p + k] for k in range(K)],
    )
    out = ModeTranscription(
        **{f.name: getattr(tr, f.name) for f in fields(Transcription)},
        schedule=schedule,
        modes=tuple(mode_list),
        element_mode=scaled.element_mode,
        n_p_user=n_p,
        sequence=sequence,
    )
    add_rate_bounds(sequence, _rate_rows(out, scaled) if rate_bounds == "physical" else [])
    fix_total_duration(sequence, total)
    add_time_cost(sequence, time_cost, tr.block)
    return out


def _user_modes(modes: list[Mode], data: ProblemData) -> tuple[list[Mode], list[list[tuple[int, int]]]]:
    """The modes with checked bounds arrays, and the forced member of every pair in each (:func:`_user_sides`)."""
    modes = [_mode_bounds(m, data.sizes.n_var) for m in modes]
    for m in modes:
        if m.constraints:
            raise ModeError(f"{m.name}: 'constraints' names Pyomo components; for a user class use 'residuals'")
        if m.residuals is not None and not callable(m.residuals):
            raise ModeError(f"{m.name}: residuals must be a callable(c, t, x, xdot, y, u, params)")
    return modes, [_user_sides(m, data.complementarity) for m in modes]


def _nfe_keyword(nfe_per_mode: Any, elements_per_mode: Any) -> tuple[Any, str]:
    """The elements per mode and the keyword they came by (``elements_per_mode`` warns: deprecated)."""
    if elements_per_mode is None:
        return nfe_per_mode, "nfe_per_mode"
    if nfe_per_mode is not None:
        raise ModeError("give nfe_per_mode only (elements_per_mode is its deprecated spelling)")
    warnings.warn(
        "transcribe_modes(elements_per_mode=...) is deprecated; use nfe_per_mode=... (the same number)",
        DeprecationWarning,
        stacklevel=3,
    )
    return elements_per_mode, "elements_per_mode"


def _rate_rows(tr: ModeTranscription, scaled: _ScaledProblem) -> list[tuple]:
    """``((point key, state), mode, dx/dτ, lb, ub, 1)`` of the finite physical ``xdot`` bounds of the class."""
    rows = []
    n_d = tr.sizes.n_d
    for pt in tr.collocation_points:
        lb, ub = scaled.rows[pt.element]
        dxdt = tr.point_vars(pt)[1]
        k = int(scaled.element_mode[pt.element])
        rows += [((pt.key, i), k, dxdt[i], lb[n_d + i], ub[n_d + i], 1) for i in range(n_d)]
    return rows


__all__ = [
    "DEFAULT_DURATION_BOUNDS",
    "Mode",
    "ModeError",
    "ModeTranscription",
    "Schedule",
    "as_modes",
    "check_durations",
    "check_elements",
    "check_side",
    "transcribe_modes",
]
