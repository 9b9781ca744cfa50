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
from typing import Any

import numpy as np
import pyomo.environ as pe
from pyomo.core.base.suffix import active_import_suffix_generator

from pyomo_robocop._pyomo_compat import fill_map
from pyomo_robocop.solve.ipopt import IpoptRun, failure_message, note_evaluation_errors, parse_log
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
) -> IpoptRun:
    """The :class:`IpoptRun` of one live solve; the point and suffixes are loaded into ``model``; with
    ``order``, ``run.multipliers`` holds ((variables, rows), dual, zL, zU) in the model's order.  ``sense``:
    that of the file's objective (None without one); with ``evaluate_objective`` the run's objective is the
    value Ipopt computed at the returned point (:func:`reply_objective`), not evaluated again in Python."""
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
        load_point(model, reply, variables, rows)
        run.point_loaded = True
        if order is not None and "dual" in dict(active_import_suffix_generator(model)):
            run.multipliers = (order.counts, *order.multipliers(reply))
    note_evaluation_errors(run, model, False)
    if evaluate_objective and run.point_loaded and sense is not None:
        reply_objective(run, reply, sense)
    return run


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


def load_point(model: pe.Block, reply: ServerReply, variables: list, rows: list) -> None:
    """Values and import suffixes as ``model.solutions.load_from`` loads them from the ``.sol`` file: every
    active import suffix of ``model`` is cleared, then ``dual`` gets every row's dual and ``ipopt_zL_out`` /
    ``ipopt_zU_out`` the nonzero bound multipliers (ASL writes a suffix's nonzero entries only)."""
    for var, value in zip(variables, reply.x.tolist()):
        var.set_value(value, skip_validation=True)
    suffixes = dict(active_import_suffix_generator(model))
    for suffix in suffixes.values():
        suffix.clear_all_values()
    if "dual" in suffixes:
        fill_map(suffixes["dual"], zip(rows, reply.duals.tolist()))
    for name, values in (("ipopt_zL_out", reply.zl), ("ipopt_zU_out", reply.zu)):
        if name in suffixes:
            nonzero = np.flatnonzero(values)
            fill_map(suffixes[name], ((variables[i], float(values[i])) for i in nonzero.tolist()))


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


def as_bound(value: Any, infinite: float) -> float:
    """A bound as the driver takes it: ±inf for none."""
    return infinite if value is None else float(value)


def no_value(value: Any) -> float:
    """A start value as the driver takes it: NaN for none."""
    return math.nan if value is None else float(value)
