"""Polishing: the tightened NLP at the loop's point, which confirms it and decides its stationarity.

The relaxation is switched off and each pair's smaller side fixed to 0 by an equality row (both sides for
biactive pairs): the NLP at δ = 0 with the active set the loop found.  If that solve does not confirm the
point, a second one fixes the other side of the *undecided* pairs (smaller side > ``tol`` and within a factor
1/:data:`UNDECIDED_RATIO` of the larger: near a degenerate solution both sides stall at ~√(Ipopt's feasibility
tolerance)).  A zero side shared by several pairs (cross complementarity: λ(e, k) is the H of every pair
G(e, j) ⊥ H(e, k) and of FESD's boundary pairs) gets one row in both solves: with a row per pair the NLP holds
repeated rows, and Ipopt stopped on them before its first iteration ("too few degrees of freedom") on every
Radau ≥ 2 and FESD problem with pairs — polishing never confirmed a point there before.  Without shared sides
(implicit Euler, no cross pairs) the rows are those of one per pair.  A polished point is kept when Ipopt
solves it to optimality and its
residual is ≤ ``tol``; the certificate then holds the multipliers of the biactive rows
(:mod:`pyomo_robocop.solve.certificate`).
"""

from __future__ import annotations

import math
import re
import time
from typing import Any

import pyomo.environ as pe

from pyomo_robocop.solve.certificate import polished
from pyomo_robocop.solve.ipopt import IpoptRun
from pyomo_robocop.solve.mpcc_options import within_tol
from pyomo_robocop.solve.mpcc_step import LoopState, record_step, run_step
from pyomo_robocop.solve.nl_cache import NlCache
from pyomo_robocop.solve.warm_start import WARM_START, carry_multipliers, restore_point, save_point
from pyomo_robocop.transform.complementarity import Relaxation, Residual, measure

# a pair is undecided when neither side is this many times smaller than the other
UNDECIDED_RATIO = 0.1
# relaxations whose rows (G·H ≤ δ, Σ G·H ≤ nδ) are inactive once a side of each pair is 0: the polish may keep
# them and fix the sides by bounds (_tightened_by_bounds)
BOUND_POLISHED = ("scholtes", "scholtes_sum")
# δ of those rows during such a polish: with a side of each pair at 0 they hold for any δ ≥ 0, and at the loop's
# last δ (1e-10 … 1e-16) each row's slack would sit at ~δ from its bound — nearly active, degenerate (pushing
# among obstacles: 319 iterations to `acceptable`, then `infeasible`; with δ = 1 the point of the row polish)
POLISH_DELTA = 1.0


def attempt_polish(state: LoopState) -> bool:
    """The tightened-NLP solve — and, if it fails, once more with the undecided pairs' other side fixed; keep
    a solve (and set ``state.certificate``) only if it is optimal and within ``tol``; else the point back."""
    config, record = state.config, state.record
    before = save_point(state.model, state.variables, record.delta.value)
    undecided = undecided_pairs(record, config.biactive_tol, config.tol)
    # a side shared by pairs gets one row: with a row per pair Ipopt stops at once (too few degrees of freedom)
    once = shared_sides(record, config.biactive_tol)
    attempts = [(frozenset(), once)] + ([(undecided, once)] if undecided else [])
    for flip, once in attempts:
        t0 = time.perf_counter()
        run, res, multipliers = tightened_solve(state, flip, once)
        record_step(state, "polish", run, res, time.perf_counter() - t0)
        if run.status == "optimal" and within_tol(res, config):
            state.last_run = run
            side = f"larger side for {len(flip)} undecided pair(s), else smaller" if flip else "smaller side"
            note = (
                f"polished: tightened NLP (relaxation off, {side} of each pair = 0"
                f"{', a side shared by pairs fixed once' if once else ''}) solved to optimality; "
                "stationarity from the multipliers of the biactive rows"
            )
            state.certificate = polished(res, record.n_pairs, multipliers, config.tol, note)
            return True
        restore_point(state.model, state.variables, before)
        state.polish_note = f"polishing solve did not confirm the point ({run.status}, residual {res.value:.2e})"
    return False


def undecided_pairs(record: Relaxation, biactive_tol: float, tol: float) -> frozenset[str]:
    """Names of the pairs whose smaller side exceeds ``tol`` while the other is less than 1/UNDECIDED_RATIO
    times larger (and which are not biactive): at the stalled point the relaxation has not told which side
    is zero — near a degenerate solution (e.g. a polytope edge almost perpendicular to the distance vector)
    both sides settle at ~√(Ipopt's feasibility tolerance) and "the smaller side" is a coin toss."""
    out = set()
    for pair in record.relaxed:
        G, H = side_value(pair.G), side_value(pair.H)
        small, large = min(G, H), max(G, H)
        if large > biactive_tol and small > tol and small >= UNDECIDED_RATIO * large:
            out.add(pair.name)
    return frozenset(out)


def tightened_solve(
    state: LoopState, flip: frozenset[str] = frozenset(), once: bool = False
) -> tuple[IpoptRun, Residual, dict[str, tuple[float, float]]]:
    """Solve the tightened NLP at the current point (the pairs named in ``flip`` get their larger side fixed
    instead of the smaller; ``once``: a side shared by pairs gets one row); every change to the model is undone
    before returning.  Returns the run, the residual at its point and (ν_G, ν_H) of each pair with both sides
    fixed."""
    model, record = state.model, state.record
    b = record.block
    relax, objective = b.component("relax"), b.component("objective")
    if record.relaxation in BOUND_POLISHED and objective is None:
        done = _tightened_by_bounds(state, flip)
        if done is not None:
            return done
    b.polish_rows = pe.ConstraintList()
    changed, rows = _fix_sides(record, state.config.biactive_tol, flip, b.polish_rows, once)
    if relax is not None:
        relax.deactivate()
    if objective is not None:
        objective.deactivate()
        record.original_objective.activate()
    try:
        opts = {**state.base, **WARM_START, "mu_init": 1e-9}
        carry_multipliers(model)
        slack = b.component("slack")
        if slack is not None:  # elastic slacks leave the NLP with the relaxation rows
            for name in ("ipopt_zL_in", "ipopt_zU_in"):
                for var in slack.values():
                    model.component(name).pop(var, None)
        run = _polish_run(state, opts)
        res = measure(record)
        dual = model.component("dual")
        multipliers = {
            name: (float(dual.get(pair[0], 0.0)), float(dual.get(pair[1], 0.0)))
            for name, pair in rows.items()
            if len(pair) == 2
        }
    finally:
        for var, domain, old, kind in reversed(changed):
            var.domain = domain
            (var.setlb if kind == "lb" else var.setub)(old)
        if relax is not None:
            relax.activate()
        if objective is not None:
            record.original_objective.deactivate()
            objective.activate()
        b.del_component(b.polish_rows)
    return run, res, multipliers


def _tightened_by_bounds(
    state: LoopState, flip: frozenset[str]
) -> tuple[IpoptRun, Residual, dict[str, tuple[float, float]]] | None:
    """:func:`tightened_solve` on the loop's own file, by values only: each zero side's variable fixed at the
    bound where the side is 0 (lb = ub), so Ipopt holds it by an equality (``fixed_variable_treatment
    make_constraint``) whose multiplier it returns as the variable's bound multipliers; a side shared by
    pairs is one variable, fixed once.  The relaxation rows stay: with a side of each pair at 0 they read
    0 ≤ δ, and δ is :data:`POLISH_DELTA` meanwhile, so they are inactive.  No row is added, so the loop's
    cached file (and live process) solves it — no ``.nl`` written, no process started.  ν of a side
    ``v - lb`` is zL - zU of ``v``, of ``ub - v`` zU - zL.
    None (nothing changed) when the file's equality rows would outnumber the variables left free: Ipopt
    then takes no fixed variable as a row (it relaxes their bounds, whose multipliers are no ν), and the rows
    of :func:`tightened_solve` are needed."""
    model, record = state.model, state.record
    sides = _zero_sides(record, state.config.biactive_tol, flip)
    fixed: dict[int, tuple[Any, Any, Any]] = {}
    for _, side in sides:
        var = side.var
        if id(var) not in fixed:
            fixed[id(var)] = (var, var.lower, var.upper)
            at = var.lb if side.bound == "lb" else var.ub
            var.setlb(at)
            var.setub(at)
    variables = [var for var, _, _ in fixed.values()]
    if not _enough_freedom(state, fixed):
        _unfix(fixed)
        return None
    cache, delta = state.cache, record.delta.value
    record.delta.set_value(POLISH_DELTA)  # the relaxation rows far from active (a slack of ~δ is not)
    try:
        if cache is not None:
            cache.note_bounds(variables)
        opts = {**state.base, **WARM_START, "mu_init": 1e-9, "fixed_variable_treatment": "make_constraint"}
        carry_multipliers(model)
        run = run_step(model, opts, state.exe, cache, time_limit=state.remaining())
        res = measure(record)
        zl, zu = model.component("ipopt_zL_out"), model.component("ipopt_zU_out")

        def nu(side: Any) -> float:
            net = float(zl.get(side.var, 0.0)) - float(zu.get(side.var, 0.0))
            return net if side.bound == "lb" else -net

        both: dict[str, list[Any]] = {}
        for name, side in sides:
            both.setdefault(name, []).append(side)
        multipliers = {name: (nu(pair[0]), nu(pair[1])) for name, pair in both.items() if len(pair) == 2}
    finally:
        _unfix(fixed)
        record.delta.set_value(delta)
        if cache is not None:
            cache.note_bounds(variables)
    return run, res, multipliers


def _enough_freedom(state: LoopState, fixed: dict[int, tuple[Any, Any, Any]]) -> bool:
    """Whether the variables left free outnumber the equality rows once the sides are fixed: Ipopt's counts
    of the loop's last solve (its log: free variables, equality rows) less the sides that were free."""
    log = state.last_run.log if state.last_run is not None else ""
    free, equalities = (re.search(rf"Total number of {what}\.+:\s*(\d+)", log) for what in _COUNTS)
    if free is None or equalities is None:
        return False
    newly = sum(1 for _, lower, upper in fixed.values() if lower is None or upper is None or lower != upper)
    return int(free.group(1)) - newly >= int(equalities.group(1))


_COUNTS = ("variables", "equality constraints")


def _unfix(fixed: dict[int, tuple[Any, Any, Any]]) -> None:
    for var, lower, upper in fixed.values():
        var.lower, var.upper = lower, upper


def _polish_run(state: LoopState, opts: dict[str, Any]) -> IpoptRun:
    """The tightened NLP's Ipopt run.  On the loop's live route, through a live process shared by files of
    one structure (:mod:`~pyomo_robocop.solve.server_pool`): a later loop on this model (a re-solve) or on
    another of the same structure (a sweep) whose polish fixes the same sides takes it, so only the first
    polish of a structure starts a process."""
    if state.cache is None or not state.cache.live:
        return run_step(state.model, opts, state.exe, time_limit=state.remaining())
    cache = NlCache(state.model, state.exe, live=True, share=True)
    try:
        return run_step(state.model, opts, state.exe, cache, time_limit=state.remaining())
    finally:
        cache.close()


def _zero_sides(record: Relaxation, biactive_tol: float, flip: frozenset[str]) -> list[tuple[str, Any]]:
    """(pair name, side) for each side the tightened NLP fixes to 0: the smaller one (the larger for a pair in
    ``flip``), both for a biactive pair."""
    out = []
    for pair in record.relaxed:
        G, H = side_value(pair.G), side_value(pair.H)
        both = max(G, H) <= biactive_tol
        g_smaller = (G <= H) != (pair.name in flip)
        out.extend((pair.name, side) for side in ([pair.G, pair.H] if both else [pair.G if g_smaller else pair.H]))
    return out


def shared_sides(record: Relaxation, biactive_tol: float) -> bool:
    """Whether a side the tightened NLP fixes is a side of more than one pair (the same variable and bound)."""
    keys = [(id(side.var), side.bound) for _, side in _zero_sides(record, biactive_tol, frozenset())]
    return len(set(keys)) < len(keys)


def _fix_sides(
    record: Relaxation, biactive_tol: float, flip: frozenset[str], polish_rows: Any, once: bool = False
) -> tuple[list[tuple[Any, Any, float | None, str]], dict[str, list[Any]]]:
    """Add a row ``side == 0`` for each pair's zero side(s) (``once``: one row for a side several pairs share)
    and free the variable bound it replaces (so the row's dual is the whole multiplier; a domain bound counts
    too).  Returns the changed bounds (to undo) and each pair's rows."""
    changed: list[tuple[Any, Any, float | None, str]] = []
    rows: dict[str, list[Any]] = {pair.name: [] for pair in record.relaxed}
    made: dict[tuple[int, str], Any] = {}
    for name, side in _zero_sides(record, biactive_tol, flip):
        var, key = side.var, (id(side.var), side.bound)
        if once and key in made:
            rows[name].append(made[key])
            continue
        changed.append((var, var.domain, var.lb if side.bound == "lb" else var.ub, side.bound))
        var.domain = pe.Reals
        (var.setlb if side.bound == "lb" else var.setub)(None)
        made[key] = polish_rows.add(side.expr == 0)
        rows[name].append(made[key])
    return changed, rows


def side_value(side: Any) -> float:
    """Value of one side of a pair at the current point (infinity where it cannot be evaluated)."""
    value = pe.value(side.expr, exception=False)
    return math.inf if value is None else float(value)
