"""Warm starts: the suffixes Ipopt reads and writes, saved points, and multipliers kept with a result.

Primal values, bound multipliers (``ipopt_zL_out/zU_out`` read back, sent as ``ipopt_zL_in/zU_in``) and
constraint duals (``dual``) travel from one solve to the next — between the δ loop's steps, a
:class:`~pyomo_robocop.solve.resolver.Resolver`'s re-solves, or from a ``Result`` (its ``info["multipliers"]``,
a :class:`Multipliers`) to a new solve on the same grid.  A :class:`Point` keeps all of them so a failed step
can go back to the last good one.

**Two warm starts between the δ loop's steps** (``warm_start=`` of the loop, :data:`WARM_STARTS`):
``"multipliers"`` — the point and its multipliers, Ipopt's warm start with both pushes at 1e-9
(:data:`WARM_START`); ``"primal"`` — the point only: Ipopt estimates the multipliers afresh and moves the point
off its bounds by min(0.01, 0.01·δ) (``bound_push``, ``bound_frac``; Ipopt's default 0.01 moves every variable
at a bound — θ, λ, FESD's element lengths — by up to 1% of its range: the motor's FESD step at δ = 1e-3 then
started at an infeasibility of 25).  ``"auto"`` (the
default) is ``"primal"`` for the nonsmooth routes — a model built with ``OCP.switched`` (marked by
:func:`prefer_point_warm_start`) or given ``robocop.fesd`` — and ``"multipliers"`` for every other model.  Why
the nonsmooth routes: a step's multipliers belong to μ ≈ 1e-9 at its end, and the next step starts at
μ = δ with its rows G·H ≤ δ violated by 0.9·δ, so the carried multipliers jam the first iterations (the
motor with friction on Radau 2: one step of 349 iterations with steps of 1e-4; 612 → 221 iterations over the
loop, the cart-pole's Radau 2 + FESD 488 → 460: ``docs/guide/nonsmooth.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import compress
from operator import not_
from typing import Any

import numpy as np
import pyomo.environ as pe
from pyomo.common.collections import ComponentMap
from pyomo.core.base.constraint import ConstraintData

from pyomo_robocop._pyomo_compat import copy_map, fill_map, load_values, rows_in_model, stored_values
from pyomo_robocop.solve.executable import IpoptExecutable, option_catalogue
from pyomo_robocop.transform.complementarity import ComplementarityError
from pyomo_robocop.transform.fesd import get_fesd

# only options the 3.11 AMPL driver knows as keywords (others abort the run: "Unknown keyword")
WARM_START = {"warm_start_init_point": "yes", "warm_start_bound_push": 1e-9, "warm_start_mult_bound_push": 1e-9}
WARM_STARTS = ("auto", "multipliers", "primal")
# "primal": the pushes off the bounds scale with δ, never above Ipopt's default 0.01
PRIMAL_PUSH = 0.01
# a solve started from a previous solution with its multipliers (a re-solve, initial_guess=<Result>): Ipopt's
# warm start, with the barrier parameter near where the previous solve ended
WARM_RESOLVE = {**WARM_START, "mu_init": 1e-6}
# the package's Ipopt (scripts/ipopt_driver/ipopt-3.11.9-mumps-keep-analysis.patch) can keep MUMPS's analysis
# (ordering, symbolic factorisation) from the last solve of the same KKT structure, as the iterations of one
# solve do: a re-solve in a live process then skips it (cart-pole MPC horizon: 10.3 -> 6.2 ms of Ipopt's time
# per re-solve, the same iterations and objectives to 1e-15; comparisons/results/persistent_driver.md)
KEEP_ANALYSIS = {"mumps_keep_analysis": "yes"}


def resolve_options(exe: IpoptExecutable) -> dict[str, Any]:
    """The Ipopt options of a warm re-solve on ``exe``: :data:`WARM_RESOLVE`, and :data:`KEEP_ANALYSIS` when
    ``exe`` documents that option (an Ipopt without the package's patch does not)."""
    catalogue = option_catalogue(exe) or {}
    return {**WARM_RESOLVE, **(KEEP_ANALYSIS if all(k in catalogue for k in KEEP_ANALYSIS) else {})}


SUFFIXES = {
    "ipopt_zL_out": pe.Suffix.IMPORT,
    "ipopt_zU_out": pe.Suffix.IMPORT,
    "ipopt_zL_in": pe.Suffix.EXPORT,
    "ipopt_zU_in": pe.Suffix.EXPORT,
    "dual": pe.Suffix.IMPORT_EXPORT,
}


class _WarmStartData:
    def __init__(self) -> None:
        self.point_only = False


pe.Block.register_private_data_initializer(_WarmStartData)


def prefer_point_warm_start(model: pe.Block) -> None:
    """Mark ``model`` for ``warm_start="auto"`` to start each δ step from the point only (module docstring)."""
    model.private_data().point_only = True


def warm_start_mode(model: pe.Block, given: str) -> str:
    """``given`` resolved: "auto" → "primal" for a marked model or one with ``robocop.fesd``, else
    "multipliers"; "multipliers" and "primal" stay."""
    if given != "auto":
        return given
    return "primal" if model.private_data().point_only or get_fesd(model) is not None else "multipliers"


def point_warm_start(delta: float) -> dict[str, Any]:
    """Ipopt's options for a step at ``delta`` started from the last point only (``warm_start="primal"``)."""
    push = min(PRIMAL_PUSH, PRIMAL_PUSH * delta)
    return {"warm_start_init_point": "no", "bound_push": push, "bound_frac": push}


def _set_direction(suffix: pe.Suffix, direction: Any) -> None:
    if isinstance(getattr(type(suffix), "direction", None), property):
        suffix.direction = direction
    else:  # Pyomo < 6.7.1 has no direction property
        suffix.set_direction(direction)


def declare_suffixes(model: pe.Block) -> None:
    """Add the warm-start suffixes to ``model`` (a user's own ``dual`` suffix is made IMPORT_EXPORT)."""
    for name, direction in SUFFIXES.items():
        existing = model.component(name)
        if existing is None:
            model.add_component(name, pe.Suffix(direction=direction))
        elif isinstance(existing, pe.Suffix):
            if name == "dual":
                _set_direction(existing, pe.Suffix.IMPORT_EXPORT)
        else:
            raise ComplementarityError(f"{model.name}.{name} exists and is not a Suffix; rename it")


def has_suffixes(model: pe.Block) -> bool:
    """Whether ``model`` imports Ipopt's multipliers (its ``dual`` suffix)."""
    return isinstance(model.component("dual"), pe.Suffix)


def _in_model(comp: Any) -> bool:
    """Whether a suffix key is an active row still in its model (a deleted row's data has no component:
    e.g. the polishing rows of an earlier δ loop on the same model)."""
    try:
        return isinstance(comp, ConstraintData) and comp.active and comp.parent_block() is not None
    except AttributeError:
        return False


def carry_multipliers(model: pe.Block) -> None:
    """Send the bound multipliers Ipopt returned back in for the next solve; drop duals of rows that are
    not in the next NL file (deactivated or deleted), which the writer would warn about."""
    dual = model.component("dual")
    keys = list(dual.keys())
    if all(issubclass(cls, ConstraintData) for cls in set(map(type, keys))):
        kept = rows_in_model(keys)
        stale = [] if all(kept) else list(compress(keys, map(not_, kept)))
    else:
        stale = [c for c in keys if not _in_model(c)]
    for c in stale:
        del dual[c]
    for out, inp in (("ipopt_zL_out", "ipopt_zL_in"), ("ipopt_zU_out", "ipopt_zU_in")):
        copy_map(model.component(out), model.component(inp))


@dataclass
class Point:
    """Variable values (in the order of the variable list they were saved from), a copy of each warm-start
    suffix (a ``ComponentMap``) and δ — or, for a δ step whose point the live route kept out of the model,
    that point (``held``, a :class:`~pyomo_robocop.solve.live.HeldPoint`; ``values`` and ``suffixes`` empty)."""

    values: list[float | None]
    suffixes: dict[str, ComponentMap]
    delta: float
    held: Any = None


def save_point(model: pe.Block, variables: list, delta: float) -> Point:
    """The point of ``model`` at ``delta``: the values of ``variables`` (variables only, as
    ``component_data_objects(Var)`` lists them) and its :data:`SUFFIXES`."""
    suffixes = {}
    for name in SUFFIXES:
        suffixes[name] = ComponentMap()
        copy_map(model.component(name), suffixes[name])
    return Point(stored_values(variables), suffixes, delta)


def restore_point(model: pe.Block, variables: list, point: Point) -> None:
    """Put the point back: each variable's value as ``set_value(value, skip_validation=True)``, each suffix
    holding exactly the saved entries."""
    if None in point.values:  # set_value(None) also marks the variable stale
        for var, value in zip(variables, point.values):
            var.set_value(value, skip_validation=True)
    else:
        load_values(variables, point.values)
    for name, saved in point.suffixes.items():
        copy_map(saved, model.component(name))


# -- multipliers kept with a result, for a later solve on the same grid ------------------------------------
@dataclass
class Multipliers:
    """The multipliers of a solved model, by position: ``dual`` over its active rows, ``zL``/``zU`` over its
    variables (in ``component_data_objects`` order; NaN where Ipopt returned none), and ``grid`` what must agree
    for the positions to mean the same rows (:func:`~pyomo_robocop.solve.initial_guess.grid_key`)."""

    grid: list
    dual: Any
    zL: Any
    zU: Any


def rows_and_variables(model: pe.Block) -> tuple[list, list]:
    """The model's active rows and its variables, in the order :class:`Multipliers` keeps their values."""
    rows = list(model.component_data_objects(pe.Constraint, active=True, descend_into=True))
    return rows, list(model.component_data_objects(pe.Var, descend_into=True))


def read_multipliers(model: pe.Block, grid: list) -> Multipliers | None:
    """The multipliers Ipopt returned into ``model``'s suffixes (None when it has no ``dual`` suffix)."""
    if not has_suffixes(model):
        return None
    rows, variables = rows_and_variables(model)

    def values(suffix: str, comps: list) -> Any:
        source = model.component(suffix)
        return np.array([source.get(c, np.nan) if source is not None else np.nan for c in comps], dtype=float)

    zL, zU = values("ipopt_zL_out", variables), values("ipopt_zU_out", variables)
    return Multipliers(grid, values("dual", rows), zL, zU)


def set_multipliers(
    model: pe.Block, multipliers: Any, grid: list, listed: tuple[list, list] | None = None
) -> bool:
    """Put ``multipliers`` (a :class:`Multipliers`, or its dict as ``Result.load`` returns it) into
    ``model``'s export suffixes when ``grid`` matches theirs; returns whether it did.  ``listed``: the model's
    :func:`rows_and_variables` when the caller has them."""
    if isinstance(multipliers, dict):
        multipliers = Multipliers(**{k: multipliers[k] for k in ("grid", "dual", "zL", "zU")})
    if multipliers is None or list(multipliers.grid) != list(grid):
        return False
    rows, variables = listed if listed is not None else rows_and_variables(model)
    if len(multipliers.dual) != len(rows) or len(multipliers.zL) != len(variables):
        return False
    declare_suffixes(model)
    for name, comps, values in (
        ("dual", rows, multipliers.dual),
        ("ipopt_zL_in", variables, multipliers.zL),
        ("ipopt_zU_in", variables, multipliers.zU),
    ):
        suffix = model.component(name)
        suffix.clear()
        values = np.asarray(values, dtype=float).tolist()
        fill_map(suffix, ((comp, value) for comp, value in zip(comps, values) if math.isfinite(value)))
    return True
