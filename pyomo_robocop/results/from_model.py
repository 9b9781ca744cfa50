"""A :class:`~pyomo_robocop.results.Result` from any solved pyomo.dae model: ``Result.from_model(m, time=m.t)``.

The frames are read from the model's components indexed by the time set (one column per variable and
non-time index, named ``x`` or ``x[1]``, ``x[1,'a']``):

* ``states``      — variables that have a ``DerivativeVar`` with respect to ``time``;
* ``derivatives`` — those ``DerivativeVar`` components (columns ``"d" + name``);
* ``controls``    — the variables named in ``controls=`` (a plain model does not say which are controls);
* ``algebraic``   — every other variable indexed by ``time``;
* ``parameters``  — scalar variables (not indexed).

Every frame is indexed by time (all points of the discretised set) with the columns ``element`` (the
finite element whose interval [left, right) holds the point; the final time belongs to the last element) and
``point`` (its index inside the element, 0 at the element's left boundary), as for transcribed problems.
``status``, ``message``, ``objective`` and ``iterations`` come from ``outcome``: an
:class:`~pyomo_robocop.solve.ipopt.IpoptRun` (``run_ipopt``), an :class:`~pyomo_robocop.solve.mpcc.MpccResult`
(``solve_mpcc``, or ``SolverFactory("robocop.mpcc").last_result``) or Pyomo's ``SolverResults``; without one
the status is ``"unknown"`` and the objective the active one's value.
"""

from __future__ import annotations

import bisect
from collections.abc import Iterable
from typing import Any

import numpy as np
import pandas as pd
import pyomo.environ as pe
from pyomo.dae import ContinuousSet, DerivativeVar

from pyomo_robocop.errors import RobocopError
from pyomo_robocop.model.time_sets import index_position, only_continuous_set


class FromModelError(RobocopError, ValueError):
    """The model cannot be read into a Result as asked; the message says why."""


def _columns(comp: Any, time: ContinuousSet, pos: int, label: str) -> dict[str, list[float]]:
    """One column per non-time index of ``comp``: name → values at every point of ``time``."""
    out: dict[str, list[float]] = {}
    points = {t: i for i, t in enumerate(time)}
    for index, data in comp.items():
        key = index if isinstance(index, tuple) else (index,)
        rest = key[:pos] + key[pos + 1 :]
        name = label if not rest else f"{label}[{','.join(map(repr, rest))}]".replace("'", "")
        column = out.setdefault(name, [np.nan] * len(points))
        value = data.value
        column[points[key[pos]]] = np.nan if value is None else float(value)
    return out


def _frame(columns: dict[str, list[float]], time: ContinuousSet) -> pd.DataFrame:
    """The frame of ``columns`` over the points of ``time``, with ``element`` (the element whose interval
    [left, right) holds the point; the final time belongs to the last) and ``point`` (0 at its left end)."""
    times = list(time)
    df = pd.DataFrame(columns, index=pd.Index(times, name="time"), dtype=float)
    elements = list(time.get_finite_elements()) if time.get_discretization_info() else [times[0], times[-1]]
    last = max(len(elements) - 2, 0)
    element = [min(bisect.bisect_right(elements, t) - 1, last) for t in times]
    first = {}
    for i, e in enumerate(element):
        first.setdefault(e, i)
    df["element"] = element
    df["point"] = [i - first[e] for i, e in enumerate(element)]
    return df


def _outcome(outcome: Any, model: pe.Block) -> tuple[str, str, float | None, int | None]:
    if outcome is None:
        active = list(model.component_data_objects(pe.Objective, active=True))
        obj = float(pe.value(active[0], exception=False)) if active else None
        return "unknown", "no solver outcome given", obj, None
    if hasattr(outcome, "status") and hasattr(outcome, "iterations"):  # IpoptRun, MpccResult
        return outcome.status, outcome.message, outcome.objective, outcome.iterations
    solver = getattr(outcome, "solver", None)
    if solver is not None:  # Pyomo's SolverResults
        condition = str(solver.termination_condition)
        active = list(model.component_data_objects(pe.Objective, active=True))
        obj = float(pe.value(active[0], exception=False)) if active else None
        return condition, str(getattr(solver, "message", "") or condition), obj, None
    raise FromModelError(f"outcome={outcome!r}: pass an IpoptRun, an MpccResult or Pyomo's SolverResults")


def result_from_model(
    cls: type, model: pe.Block, time: ContinuousSet | None = None, outcome: Any = None, controls: Iterable = ()
) -> Any:
    """``cls`` (a Result) read from ``model`` (module docstring).  ``time``: the ContinuousSet (default the
    model's only one); ``controls``: Var components (or names) to report as controls."""
    if time is None:
        time = only_continuous_set(model, FromModelError, "time")
    wanted = {id(model.find_component(c) if isinstance(c, str) else c) for c in controls}
    # pyomo.dae files a DerivativeVar under the Var ctype once it has discretised its set
    derivatives = [v for v in model.component_objects((pe.Var, DerivativeVar), descend_into=True)]
    derivatives = [v for v in derivatives if isinstance(v, DerivativeVar)]
    with_derivative = {id(d.get_state_var()) for d in derivatives if d.get_continuousset_list()[0] is time}
    groups: dict[str, dict[str, list[float]]] = {"x": {}, "dx": {}, "y": {}, "u": {}}
    params = {}
    for var in model.component_objects((pe.Var, DerivativeVar), descend_into=True):
        pos = index_position(var, time)
        if pos is None:
            if not var.is_indexed():
                params[var.name] = np.nan if var.value is None else float(var.value)
            continue
        if isinstance(var, DerivativeVar):
            groups["dx"].update(_columns(var, time, pos, "d" + var.get_state_var().name))
            continue
        kind = "u" if id(var) in wanted else "x" if id(var) in with_derivative else "y"
        groups[kind].update(_columns(var, time, pos, var.name))
    status, message, objective, iterations = _outcome(outcome, model)
    frames = {key: _frame(cols, time) for key, cols in groups.items()}
    names = {key: list(groups[key]) for key in ("x", "y", "u")}
    info = {"source": "model", "model": model.name}
    return cls(
        status,
        message,
        objective,
        iterations,
        frames["x"],
        frames["dx"],
        frames["y"],
        frames["u"],
        pd.Series(params, dtype=float),
        {},
        info,
        names,
    )
