"""The persistent route of the one ipopt runner: a cached ``.nl`` solved by a live ipopt process.

:func:`~pyomo_robocop.solve.ipopt.run_ipopt` asks its NL source whether it can solve without files
(:meth:`~pyomo_robocop.solve.nl_cache.NlCache.solve_live`).  An :class:`~pyomo_robocop.solve.nl_cache.NlCache`
whose file is current (only values changed since it was written) can, when the persistent driver was built
beside the executable (:func:`~pyomo_robocop.solve.server.find_server`): it sends the values of its file — the
numbers it would otherwise write into the ``x``, ``b``, ``r``, ``d`` and ``S`` segments — to an
:class:`~pyomo_robocop.solve.server.IpoptServer` started on that file, and :func:`run_from_reply` turns the reply
into the :class:`~pyomo_robocop.solve.ipopt.IpoptRun` the file route would have produced: the status from Ipopt's
``EXIT`` line (:func:`~pyomo_robocop.solve.ipopt.parse_log`), the point and the import suffixes (``dual``,
``ipopt_zL_out``, ``ipopt_zU_out``) loaded as Pyomo loads a ``.sol`` file — the same numbers, bit for bit, and
the same rule for when a point is loaded at all (Pyomo's ``.sol`` reader loads none after Ipopt's failures and
divergence).
"""

from __future__ import annotations

import math
from itertools import repeat
from operator import is_, itemgetter
from typing import Any

import numpy as np
import pyomo.environ as pe
from pyomo.common.collections import ComponentMap
from pyomo.core.base.suffix import active_import_suffix_generator
from pyomo.core.staleflag import StaleFlagManager

from pyomo_robocop._pyomo_compat import fill_map, load_values
from pyomo_robocop.solve.ipopt import IpoptRun, failure_message, note_evaluation_errors, parse_log
from pyomo_robocop.solve.nl_segments import Changed
from pyomo_robocop.solve.server import ServerReply

# Ipopt's SolverReturn values after which the .sol file's solve_result_num lets Pyomo load the point:
# SUCCESS, MAXITER_EXCEEDED, CPUTIME_EXCEEDED, STOP_AT_ACCEPTABLE_POINT, LOCAL_INFEASIBILITY, FEASIBLE_POINT_FOUND
POINT_LOADED = frozenset({0, 1, 2, 4, 5, 7})


def run_from_reply(
    model: pe.Block,
    reply: ServerReply,
    variables: list,
    rows: list,
    executable: str,
    time_limit: float | None,
    evaluate_objective: bool,
    order: ModelOrder | None = None,
    sense: int | None = None,
    starts: LiveStarts | None = None,
    hold: dict | None = None,
) -> IpoptRun:
    """The :class:`IpoptRun` of one live solve; the point and suffixes are loaded into ``model``; with
    ``order``, ``run.multipliers`` holds ((variables, rows), dual, zL, zU) in the model's order.  ``sense``:
    that of the file's objective (None without one); with ``evaluate_objective`` the run's objective is the
    value Ipopt computed at the returned point (:func:`reply_objective`), not evaluated again in Python.
    ``starts``: the cached file's :class:`LiveStarts`, told what was loaded.  ``hold``: the file's places
    (component id → (kind, index)) to keep the point out of the model instead: ``run.held`` is then its
    :class:`HeldPoint` (and ``point_loaded`` False)."""
    timing = {"process": reply.seconds}
    log = reply.log
    if reply.timed_out:
        message = failure_message(f"ipopt killed after time_limit = {time_limit} s of wall-clock time", log)
        return IpoptRun("time_limit", message, None, None, timing, log, executable)
    if reply.died:
        message = failure_message(f"ipopt run failed: the persistent driver ended ({reply.died})", log)
        return IpoptRun("error", message, None, None, timing, log, executable)
    status, message, iterations, parsed = parse_log(log)
    timing.update(parsed)
    run = IpoptRun(status, message, iterations, None, timing, log, executable)
    if status == "error":
        return run
    if reply.solver_return < 0 or reply.x is None:
        if status in ("optimal", "acceptable"):
            run.status = "error"
        run.message = f"Ipopt printed 'EXIT: {message}' but returned no point"
        return run
    if reply.solver_return in POINT_LOADED:
        if hold is not None:
            run.held = HeldPoint(reply, hold, starts.held_positions if starts is not None else None)
            duals = isinstance(model.component("dual"), pe.Suffix)
        else:
            suffixes = load_point(model, reply, variables, rows)
            run.point_loaded = True
            if starts is not None:
                starts.remember(suffixes, reply)
            duals = "dual" in suffixes
        if order is not None and duals:
            run.multipliers = (order.counts, *order.multipliers(reply))
    note_evaluation_errors(run, model, False)
    if evaluate_objective and (run.point_loaded or run.held is not None) and sense is not None:
        reply_objective(run, reply, sense)
    return run


class HeldPoint:
    """A live solve's point kept out of the model (a re-solve with ``load_solutions=False``): ``reply`` the
    driver's answer, ``place`` the cached file's component id → (kind, index in the file); ``known`` the
    positions of lists read before (kept by the caller across solves of one file)."""

    def __init__(self, reply: ServerReply, place: dict, known: dict | None = None):
        self.reply, self.place = reply, place
        self.known = {} if known is None else known

    def values(self, items: list) -> list:
        """The values of ``items`` at this point, as :func:`~pyomo_robocop._pyomo_compat.var_values` reads the
        model's (a variable not in the file: its own value).  Raises ``LookupError`` for an item that is not a
        variable (an expression's value needs the point in the model)."""
        key = tuple(map(id, items))
        at = self.known.get(key)
        if at is None:
            at = self.known[key] = np.array([self._position(item) for item in items], dtype=np.int64)
        out = self.reply.x[np.maximum(at, 0)].tolist()
        for i in np.flatnonzero(at < 0).tolist():  # variables the file does not hold
            out[i] = items[i].value
        return out

    def move(self, targets: list, sources: list) -> None:
        """Give the variables ``targets`` the values ``sources`` have at this point (those the file holds) — a
        receding horizon's shifted start, :mod:`~pyomo_robocop.solve.shift`."""
        key = ("move", id(targets), id(sources))
        moved = self.known.get(key)
        if moved is None:
            pos = [(self.place.get(id(t)), self.place.get(id(s))) for t, s in zip(targets, sources)]
            kept = [(t[1], s[1]) for t, s in pos if t and s and t[0] == s[0] == 0]
            moved = self.known[key] = np.array(kept, dtype=np.int64).reshape(-1, 2)
        x = np.array(self.reply.x)  # (the reply's own array is read-only)
        x[moved[:, 0]] = self.reply.x[moved[:, 1]]
        self.reply.x = x

    def _position(self, item: Any) -> int:
        hit = self.place.get(id(item))
        if hit is not None and hit[0] == 0:
            return hit[1]
        if getattr(item, "is_variable_type", None) is not None and item.is_variable_type():
            return -1
        raise LookupError(f"{item} is an expression")


def reply_objective(run: IpoptRun, reply: ServerReply, sense: int) -> None:
    """``run.objective`` from Ipopt's own value at the returned point: AMPL hands Ipopt ``-f`` for a
    maximisation, so that is undone here.  It equals Pyomo's evaluation of the objective at the loaded point to
    rounding (the file route evaluates it in Python: a ``.sol`` file holds no objective).  A NaN there makes a
    converged status ``error``, as an objective that cannot be evaluated does on the file route."""
    value = -reply.objective if sense == pe.maximize else reply.objective
    if math.isnan(value):
        run.message += "; the objective cannot be evaluated at the returned point (it evaluates to NaN)"
        if run.status in ("optimal", "acceptable"):
            run.status = "error"
        return
    run.objective = float(value)


def load_point(model: pe.Block, reply: ServerReply, variables: list, rows: list) -> dict[str, Any]:
    """Values and import suffixes as ``model.solutions.load_from`` loads them from the ``.sol`` file: every
    active import suffix of ``model`` is cleared, then ``dual`` gets every row's dual and ``ipopt_zL_out`` /
    ``ipopt_zU_out`` the nonzero bound multipliers (ASL writes a suffix's nonzero entries only).  Returns the
    active import suffixes by name."""
    StaleFlagManager.mark_all_as_stale()  # as the file route: a variable not in the file is stale
    load_values(variables, reply.x.tolist())
    suffixes = dict(active_import_suffix_generator(model))
    for suffix in suffixes.values():
        suffix.clear_all_values()
    if "dual" in suffixes:
        fill_map(suffixes["dual"], zip(rows, reply.duals.tolist()))
    for name, values in (("ipopt_zL_out", reply.zl), ("ipopt_zU_out", reply.zu)):
        if name in suffixes:
            nonzero = np.flatnonzero(values)
            fill_map(suffixes[name], zip(map(variables.__getitem__, nonzero.tolist()), values[nonzero].tolist()))
    return suffixes


class ModelOrder:
    """Positions of the model's variables and active rows (in ``component_data_objects`` order, as
    :func:`~pyomo_robocop.solve.warm_start.read_multipliers` lists them) in the file's order; -1 where one is
    not in the file.  Built once per live process (the structure is fixed while it lives)."""

    def __init__(self, model_vars: list, model_rows: list, variables: list, rows: list):
        at_var = {id(v): i for i, v in enumerate(variables)}
        at_row = {id(c): i for i, c in enumerate(rows)}
        self.var_pos = np.array([at_var.get(id(v), -1) for v in model_vars], dtype=np.int64)
        self.row_pos = np.array([at_row.get(id(c), -1) for c in model_rows], dtype=np.int64)
        self.counts = (len(model_vars), len(model_rows))

    def multipliers(self, reply: ServerReply) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(dual, zL, zU) as read_multipliers reads them back from the suffixes load_point filled: NaN for
        what is not in the file, and for a bound multiplier of 0 (ASL writes only the nonzero ones)."""

        def pick(values: np.ndarray, pos: np.ndarray, zero_is_none: bool) -> np.ndarray:
            out = np.full(len(pos), math.nan)
            inside = pos >= 0
            picked = values[pos[inside]]
            out[inside] = np.where(picked != 0, picked, math.nan) if zero_is_none else picked
            return out

        return (
            pick(reply.duals, self.row_pos, False),
            pick(reply.zl, self.var_pos, True),
            pick(reply.zu, self.var_pos, True),
        )


# -- the values sent to the driver, as arrays in the file's order -----------------------------------------------
LIVE_STARTS = ("dual", "ipopt_zL_in", "ipopt_zU_in")  # the export suffixes the driver takes


def start_array(values: list) -> np.ndarray:
    """A start point as the driver takes it: NaN where a variable has no value (numpy reads None as NaN)."""
    return np.array(values, dtype=float)


def bound_arrays(lower: list, upper: list) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) bounds as the driver takes them: ±inf for none (``lower``, ``upper``: numbers or None,
    :func:`~pyomo_robocop._pyomo_compat.var_bound_lists`)."""
    # (numpy reads None as NaN, but ~4x slower than this pass)
    xl = np.array([-math.inf if lb is None else lb for lb in lower], dtype=float)
    xu = np.array([math.inf if ub is None else ub for ub in upper], dtype=float)
    return xl, xu


def merge_suffixes(suffixes: list) -> Any:
    """One map of several same-named suffixes (later ones override earlier ones, as the NL writer merges them)."""
    if len(suffixes) == 1:
        return suffixes[0]
    merged = ComponentMap()
    for suffix in suffixes:
        merged.update(suffix)
    return merged


class LiveStarts:
    """The export suffixes the driver takes (:data:`LIVE_STARTS`) as arrays in the order of one cached file
    (``variables``, ``rows``).  What a live solve loaded into the model's import suffixes is remembered
    (:meth:`remember`): a warm re-solve sends the same numbers back (``dual`` is both; ``ipopt_zL_in`` is
    ``ipopt_zL_out`` carried over, :func:`~pyomo_robocop.solve.warm_start.carry_multipliers`), so a suffix
    whose keys and values are still those is sent from the reply's arrays without placing its entries again."""

    def __init__(self, variables: list, rows: list):
        self.var_at = dict(zip(map(id, variables), range(len(variables))))
        self.row_at = dict(zip(map(id, rows), range(len(rows))))
        self.n, self.m = len(variables), len(rows)
        self.loaded: dict[str, tuple[list, np.ndarray]] = {}
        self.held_positions: dict[tuple, np.ndarray] = {}  # HeldPoint.known: lists read from held points

    def remember(self, suffixes: dict[str, Any], reply: ServerReply) -> None:
        """Keep what :func:`load_point` loaded from ``reply`` into the import ``suffixes`` (by name): the entries
        it put into each (every row's dual; the nonzero bound multipliers), the very ``(key, value)`` objects the
        suffix holds, and the array they came from.  A suffix still holding those objects holds those numbers
        (an entry set again is a new object: it is then placed anew)."""
        self.loaded = {}
        pairs = (
            ("dual", "dual", reply.duals),
            ("ipopt_zL_out", "ipopt_zL_in", reply.zl),
            ("ipopt_zU_out", "ipopt_zU_in", reply.zu),
        )
        for out, inp, values in pairs:
            if out in suffixes and values is not None:
                placed = values if out == "dual" else np.where(values != 0, values, 0.0)  # 0 where none is held
                self.loaded[inp] = (list(suffixes[out].items()), placed)

    def arrays(self, lists: dict[str, list], place: Any) -> tuple:
        """(row duals, zL, zU) to send — None for a start not given — from the active export suffixes
        ``lists`` (name → suffixes to merge); ``place`` places a merged map's entries one by one (the NL
        writer's rules: keys outside the file skipped).  Raises ``Changed`` for an export suffix the driver
        does not take."""
        starts: dict[str, np.ndarray | None] = {}
        for name, suffixes in lists.items():
            if name in LIVE_STARTS:
                starts[name] = self._array(name, suffixes)
                if starts[name] is not None:
                    continue
            fields = place(merge_suffixes(suffixes))  # one by one: keys outside the file, odd values
            kind = 1 if name == "dual" else 0
            if name not in LIVE_STARTS:
                if any(fields):
                    raise Changed(f"the export suffix {name!r}, which the persistent driver does not take")
            elif fields[kind]:
                values = np.full(self.m, math.nan) if kind else np.zeros(self.n)
                values[list(fields[kind])] = list(fields[kind].values())
                starts[name] = values
        return tuple(starts.get(k) for k in LIVE_STARTS)

    def _array(self, name: str, suffixes: list) -> np.ndarray | None:
        """One suffix's values over the file's positions (NaN for a row without a dual, 0 for a variable
        without a bound multiplier); None when it must be placed one by one (merged from several, a key
        outside the file, a value that is not a number)."""
        if len(suffixes) != 1:
            return None
        items = list(suffixes[0].items())
        loaded = self.loaded.get(name)
        if loaded is not None and len(items) == len(loaded[0]) and all(map(is_, items, loaded[0])):
            return loaded[1]  # the entries the last solve loaded (the carried ones are the same objects)
        keys = list(map(id, map(itemgetter(0), items)))
        at, size, missing = (self.row_at, self.m, math.nan) if name == "dual" else (self.var_at, self.n, 0.0)
        pos = np.fromiter(map(at.get, keys, repeat(-1)), np.int64, len(items))
        if (pos < 0).any():
            return None
        try:
            values = np.fromiter(map(itemgetter(1), items), float, len(items))
        except (TypeError, ValueError):
            return None
        out = np.full(size, missing)
        out[pos] = values
        return out
