"""Time scaling over a fixed mode sequence on a pyomo.dae model: ``robocop.mode_sequence``.

Use it like Pyomo's own transformations, on a model *before* discretisation::

    TransformationFactory("robocop.mode_sequence").apply_to(
        m, modes=[{"cc": 2}, {"cc": 1}], nfe_per_mode=20, scheme="radau", ncp=1, time_cost=1.0)
    seq = get_mode_sequence(m)        # durations, switch times, residual of the original pairs, frames

The model is an ordinary pyomo.dae model written in *physical* time: a ``ContinuousSet`` (bounds
``(a, b)``, nothing inside — typically ``(0, 1)``; its length is only a scale), ``DerivativeVar`` s, Vars
and Constraints indexed by it, and an objective that may hold a pyomo.dae ``Integral`` over the set (the
Lagrange term) and end-point terms (Mayer).  The transformation

1. splits ``[a, b]`` into K equal stretches of width ``w = (b - a)/K`` — mode k on ``[a + k w, a + (k+1) w]``,
   which is τ ∈ [0, K] up to the affine map — puts ``nfe_per_mode`` uniform finite elements in each and
   discretises with ``dae.collocation`` (Radau or Legendre, ``ncp`` points), so switches are element
   boundaries;
2. adds the durations ``T_k`` (Var on the block ``_robocop_modes``, bounds ``duration_bounds``, strictly
   positive) and replaces, in every constraint and objective the user wrote, each derivative ``dx/ds`` at
   a point of mode k by the physical ``(w/T_k)·dx/ds`` (n-th derivatives by ``(w/T_k)^n``); bounds declared on
   a ``DerivativeVar`` become rows on the physical rate (``rate_bounds="physical"``) or stay on ``dx/ds``
   (``"scaled"``, the reference's parameter pattern, spec §6.10);
3. re-expresses each ``Integral`` over the set by the scheme's own quadrature at the collocation points,
   weighted by ``T_k/w`` (so it is the integral over physical time), and adds ``time_cost·Σ T_k``;
4. applies the modes (:class:`~pyomo_robocop.model.modes.Mode`): (a) ``sides`` — every pyomo.mpec
   ``Complementarity`` indexed by the set is removed (pyomo.dae cannot discretise it) and, at every point,
   the chosen side is set to its bound (a variable side by ``lb = ub``, the paper's time-varying bounds;
   an expression side by an equality row) while the other side keeps its inequality; (b) ``constraints``
   — a component named by some modes is deactivated at the points of the other modes; ``bounds`` tighten
   variable bounds at the points of the mode.

A point on a switch belongs to the mode it ends (Radau's last collocation point), the initial point to
mode 0.  The state needs no continuity row across a switch: it is one variable on one grid.  Continuity
of algebraic variables and controls is not imposed (they may jump at a switch, as in the paper).

Mode sides accept pairs written with one bound per side: ``complements(a >= l, b >= l2)``, ``<=`` forms,
``a >= b`` (read as ``a - b ≥ 0``), or a bare variable with exactly one finite bound.  A side is 1 (first
argument) or 2 (second).  Integrands are read from the ``Integral`` component (a pyomo.dae internal, checked
by the tests); an Integral indexed by more than the time set is refused.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd
import pyomo.environ as pe
from pyomo.common.config import ConfigDict, ConfigValue, In
from pyomo.core.base.transformation import Transformation, TransformationFactory
from pyomo.core.expr.numvalue import native_numeric_types
from pyomo.core.expr.relational_expr import EqualityExpression, InequalityExpression, RangedExpression
from pyomo.core.expr.visitor import replace_expressions
from pyomo.dae import ContinuousSet, DerivativeVar, Integral
from pyomo.mpec import Complementarity

from pyomo_robocop.model.collocation import collocation_roots, quadrature_weights
from pyomo_robocop.model.modes import (
    Mode,
    ModeError,
    Schedule,
    as_modes,
    check_durations,
    check_elements,
    check_side,
)
from pyomo_robocop.problem import INFINITY_THRESHOLD as INFINITY  # |bound| at or above: no bound

SCHEMES = {"radau": "LAGRANGE-RADAU", "legendre": "LAGRANGE-LEGENDRE"}


def _config() -> ConfigDict:
    config = ConfigDict("robocop.mode_sequence")
    config.declare(
        "modes",
        ConfigValue(default=None, description="Ordered list of Mode objects (or dicts {Complementarity: side})"),
    )
    config.declare(
        "time",
        ConfigValue(default=None, description="The ContinuousSet to scale (default: the model's only one)"),
    )
    config.declare(
        "scheme",
        ConfigValue(default="radau", domain=In(tuple(SCHEMES)), description="Collocation: 'radau' or 'legendre'"),
    )
    config.declare("ncp", ConfigValue(default=1, domain=int, description="Collocation points per element (1-5)"))
    config.declare(
        "nfe_per_mode",
        ConfigValue(default=10, description="Finite elements per mode: an int or one per mode"),
    )
    config.declare(
        "duration_bounds",
        ConfigValue(
            default=None,
            description="(lb, ub) of every T_k or one pair per mode; lb > 0 (default (0.01, None))",
        ),
    )
    config.declare(
        "duration_init", ConfigValue(default=None, description="Initial T_k: a number or one per mode (default 1)")
    )
    config.declare(
        "time_cost",
        ConfigValue(
            default=0.0, domain=float, description="Weight of Σ T_k added to the objective (1: minimum time)"
        ),
    )
    config.declare(
        "total_duration",
        ConfigValue(default=None, description="If given, Σ T_k is fixed to it (free switching times)"),
    )
    config.declare(
        "rate_bounds",
        ConfigValue(
            default="physical",
            domain=In(("physical", "scaled")),
            description="Bounds declared on a DerivativeVar hold for the physical rate (rows) or for the "
            "scaled dx/ds (kept as variable bounds, the reference's reading)",
        ),
    )
    config.declare(
        "block_name",
        ConfigValue(default="_robocop_modes", domain=str, description="Name of the block that holds T and rows"),
    )
    return config


@dataclass
class Pair:
    """One original complementarity pair at one point: ``G ≥ 0``, ``H ≥ 0`` (measured from their bounds)."""

    name: str
    tau: float
    mode: int
    G: Any
    H: Any


@dataclass
class ModeSequence:
    """What :class:`ModeSequenceTransformation` did (``get_mode_sequence(model)`` returns it).

    ``block`` holds ``T`` (durations), ``total_time``, ``time`` (physical time, indexed by the set),
    the rows ``forced``, ``free``, ``rate_bounds``; ``time_set`` the scaled ContinuousSet; ``schedule``;
    ``modes``; ``elements`` the finite-element boundaries; ``pairs`` the original pairs at every point.
    """

    block: pe.Block
    time_set: Any
    schedule: Schedule
    modes: list[Mode]
    elements: list[float]
    pairs: list[Pair] = field(default_factory=list)
    removed: list[str] = field(default_factory=list)

    def durations(self) -> np.ndarray:
        """Current values of T_0 … T_{K-1} (physical time units)."""
        return np.array([pe.value(self.block.T[k]) for k in range(self.schedule.n_modes)], dtype=float)

    def switch_times(self) -> np.ndarray:
        """Physical times of start, switches and end (K+1 values)."""
        return self.schedule.switch_times(self.durations())

    def mode_of(self, tau: float) -> int:
        return self.schedule.mode_of(tau)

    def residual(self) -> tuple[float, float]:
        """Complementarity residual of the *original* pairs at the current point: (max |min(G, H)|,
        max |G·H|); 0 when no pairs were declared."""
        if not self.pairs:
            return 0.0, 0.0
        G = np.array([pe.value(p.G) for p in self.pairs], dtype=float)
        H = np.array([pe.value(p.H) for p in self.pairs], dtype=float)
        return float(np.max(np.abs(np.minimum(G, H)))), float(np.max(np.abs(G * H)))

    def frame(self, *components: Any) -> pd.DataFrame:
        """Trajectories of the given time-indexed Vars (or Expressions) as a DataFrame indexed by physical
        ``time``, with columns ``tau`` (scaled time), ``mode`` and one column per component entry."""
        taus = sorted(self.time_set)
        df = pd.DataFrame({"tau": taus})
        df["mode"] = [self.mode_of(t) for t in taus]
        for comp in components:
            pos = _time_position(comp, self.time_set)
            columns: dict[Any, list] = {}
            for idx in comp:
                full = idx if isinstance(idx, tuple) else (idx,)
                rest = full[:pos] + full[pos + 1 :]
                columns.setdefault(rest, {})[full[pos]] = pe.value(comp[idx], exception=False)
            for rest, values in columns.items():
                label = comp.local_name + (f"[{','.join(map(str, rest))}]" if rest else "")
                df[label] = [values.get(t, np.nan) for t in taus]
        df.index = pd.Index(self.schedule.physical_time(taus, self.durations()), name="time", dtype=float)
        return df


def get_mode_sequence(model: pe.Block) -> ModeSequence | None:
    """The :class:`ModeSequence` record left on ``model`` (None if not transformed)."""
    return getattr(model, "_robocop_mode_sequence", None)


@TransformationFactory.register(
    "robocop.mode_sequence",
    doc="Time-scale a pyomo.dae model over a fixed mode sequence with unknown durations, and discretise it",
)
class ModeSequenceTransformation(Transformation):
    """Scale time per mode, add the durations, fix each mode's sides/constraints, discretise (module doc)."""

    CONFIG = _config()

    def _apply_to(self, model: pe.Block, **kwds: Any) -> None:
        config = self.CONFIG(kwds.pop("options", {}))
        config.set_value(kwds)
        if get_mode_sequence(model) is not None:
            raise ModeError(f"{model.name} was already transformed by robocop.mode_sequence")
        tset = _time_set(model, config.time)
        modes = as_modes(config.modes)
        K = len(modes)
        nfe = check_elements(config.nfe_per_mode, K)
        if not 1 <= config.ncp <= 5:
            raise ModeError(f"ncp = {config.ncp} must be between 1 and 5")
        dur_lb, dur_ub, dur_init = check_durations(K, config.duration_bounds, config.duration_init)
        if config.total_duration is not None and not float(config.total_duration) > 0:
            raise ModeError(f"total_duration = {config.total_duration} must be > 0")
        a, b = float(tset.first()), float(tset.last())
        inside = [p for p in tset if a < p < b]
        if inside:
            raise ModeError(
                f"{tset.name} holds the points {inside[:5]} inside its bounds; declare it with bounds only — "
                "robocop.mode_sequence lays out the finite elements itself"
            )
        w = (b - a) / K
        schedule = Schedule(tuple(a + k * w for k in range(K + 1)), tuple(m.name for m in modes), start=a)

        # what the user wrote, read before pyomo.dae adds its own rows
        pairs = _read_complementarities(model, tset)
        sides = [_resolve_sides(model, m, pairs) for m in modes]
        owned = _resolve_constraints(model, modes, tset)
        bounds = [_resolve_bounds(model, m, tset) for m in modes]
        user_constraints = list(model.component_objects(pe.Constraint, active=True, descend_into=True))
        user_expressions = [
            e for e in model.component_objects(pe.Expression, descend_into=True) if e.ctype is pe.Expression
        ]
        derivatives = [
            (dv, _time_position(dv, tset), dv.get_continuousset_list().count(tset))
            for dv in model.component_objects(DerivativeVar, descend_into=True)
            if tset in dv.get_continuousset_list()
        ]
        integrals = _read_integrals(model, tset)
        for comp, _rule, _pos, parent in pairs.values():
            parent.del_component(comp)

        # grid: uniform elements per mode, switches on element boundaries
        elements = sorted({a + w * (k + j / n) for k, n in enumerate(nfe) for j in range(n)} | {b})
        for p in elements:
            if p not in tset:
                tset.add(p)
        tset._fe = list(tset)  # pyomo.dae reads the element boundaries from here (set when it adds them itself)
        tset.set_changed(True)
        pe.TransformationFactory("dae.collocation").apply_to(
            model, wrt=tset, nfe=len(elements) - 1, ncp=config.ncp, scheme=SCHEMES[config.scheme]
        )

        blk = pe.Block(concrete=True)
        model.add_component(config.block_name, blk)
        blk.T = pe.Var(range(K), initialize=lambda _, k: float(dur_init[k]))
        for k in range(K):
            blk.T[k].setlb(float(dur_lb[k]))
            blk.T[k].setub(None if math.isinf(dur_ub[k]) else float(dur_ub[k]))
        blk.total_time = pe.Expression(expr=sum(blk.T[k] for k in range(K)))

        def physical(_, tau):
            k = schedule.mode_of(tau)
            start = a + sum(blk.T[j] for j in range(k))
            return start + blk.T[k] * (tau - schedule.boundaries[k]) / w

        blk.time = pe.Expression(tset, rule=physical)
        if config.total_duration is not None:
            blk.total_duration = pe.Constraint(expr=blk.total_time == float(config.total_duration))
        record = ModeSequence(blk, tset, schedule, modes, elements, removed=list(pairs))

        mapping, rates = _derivative_map(derivatives, schedule, blk, w, config.rate_bounds == "physical")
        blk.rate_bounds = pe.ConstraintList()
        for row in rates:
            blk.rate_bounds.add(row)
        for e in user_expressions:
            for data in e.values():
                if data.expr is not None:
                    data.set_value(replace_expressions(data.expr, mapping, remove_named_expressions=False))
        for con in user_constraints:
            for data in con.values():
                data.set_value(replace_expressions(data.expr, mapping, descend_into_named_expressions=False))
        objectives = list(model.component_data_objects(pe.Objective, active=True, descend_into=True))
        for obj in objectives:
            obj.set_value(
                replace_expressions(
                    obj.expr, mapping, descend_into_named_expressions=False, remove_named_expressions=False
                )
            )
        _set_integrals(integrals, tset, elements, config, schedule, blk, w, mapping)
        if config.time_cost:
            if len(objectives) > 1:
                raise ModeError(f"time_cost needs one active objective, the model has {len(objectives)}")
            if objectives:
                sign = 1.0 if objectives[0].sense == pe.minimize else -1.0
                objectives[0].set_value(objectives[0].expr + sign * config.time_cost * blk.total_time)
            else:
                blk.objective = pe.Objective(expr=config.time_cost * blk.total_time)

        blk.forced, blk.free = pe.ConstraintList(), pe.ConstraintList()
        _apply_sides(record, pairs, sides, tset)
        _apply_constraints(owned, schedule, tset)
        _apply_bounds(bounds, schedule, tset)
        model._robocop_mode_sequence = record


# -- reading the model ----------------------------------------------------------------------------------
def _time_set(model: pe.Block, given: Any) -> ContinuousSet:
    if given is not None:
        tset = model.find_component(given) if isinstance(given, str) else given
        if not isinstance(tset, ContinuousSet):
            raise ModeError(f"time={given!r} is not a ContinuousSet of {model.name}")
    else:
        sets = list(model.component_objects(ContinuousSet, descend_into=True))
        if len(sets) != 1:
            raise ModeError(
                f"{model.name} has {len(sets)} ContinuousSets ({', '.join(s.name for s in sets)}); "
                "say which is time with time=..."
            )
        tset = sets[0]
    if "scheme" in tset.get_discretization_info():
        raise ModeError(
            f"{tset.name} is already discretised; apply robocop.mode_sequence to the model before "
            "discretisation (it places the elements on the switches and discretises itself)"
        )
    return tset


def _time_position(comp: Any, tset: Any) -> int:
    """Position of ``tset`` in the (flattened) index of ``comp``."""
    pos = 0
    for s in comp.index_set().subsets():
        if s is tset:
            return pos
        pos += s.dimen if isinstance(s.dimen, int) else 1
    raise ModeError(f"{comp.name} is not indexed by {tset.name}")


def _indexed_by(comp: Any, tset: Any) -> bool:
    return comp.is_indexed() and any(s is tset for s in comp.index_set().subsets())


def _read_complementarities(model: pe.Block, tset: Any) -> dict[str, tuple]:
    """name → (component, rule, time position, parent block) of each active Complementarity indexed by time."""
    out = {}
    for comp in model.component_objects(Complementarity, active=True, descend_into=True):
        if not _indexed_by(comp, tset):
            continue
        rule = getattr(comp, "_init_rule", None)
        if rule is None:
            raise ModeError(
                f"{comp.name}: a Complementarity indexed by time needs a rule= (to place it on new points)"
            )
        out[comp.name] = (comp, rule, _time_position(comp, tset), comp.parent_block())
    return out


def _resolve_sides(model: pe.Block, mode: Mode, pairs: dict[str, tuple]) -> dict[str, Any]:
    """Complementarity name → side (int) or {non-time index: side}, checked; every pair covered."""
    if not isinstance(mode.sides, Mapping):
        raise ModeError(f"{mode.name}: sides must be a dict {{Complementarity or name: side}}, got {mode.sides!r}")
    out = {}
    for key, value in mode.sides.items():
        name = key if isinstance(key, str) else getattr(key, "name", None)
        if name not in pairs:
            known = ", ".join(pairs) or "none"
            raise ModeError(
                f"{mode.name}: {key!r} is not a Complementarity component indexed by time (known: {known})"
            )
        if isinstance(value, Mapping):
            out[name] = {idx: check_side(mode, f"{name}[{idx}]", s) for idx, s in value.items()}
        else:
            out[name] = check_side(mode, name, value)
    missing = [n for n in pairs if n not in out]
    if missing:
        raise ModeError(
            f"{mode.name} gives no side for {', '.join(missing)}: every mode gives every pair a side (1 or 2), "
            "so that no complementarity remains"
        )
    return out


def _resolve_constraints(model: pe.Block, modes: list[Mode], tset: Any) -> list[tuple[Any, int, set[int]]]:
    owners: dict[int, tuple[Any, set[int]]] = {}
    for k, mode in enumerate(modes):
        if mode.residuals is not None:
            raise ModeError(f"{mode.name}: 'residuals' is for user classes; on a Pyomo model name constraints")
        for item in mode.constraints:
            comp = model.find_component(item) if isinstance(item, str) else item
            if comp is None or getattr(comp, "ctype", None) is not pe.Constraint:
                raise ModeError(f"{mode.name}: {item!r} is not a Constraint component of {model.name}")
            if not _indexed_by(comp, tset):
                raise ModeError(
                    f"{mode.name}: {comp.name} is not indexed by {tset.name}, so it cannot hold per mode"
                )
            owners.setdefault(id(comp), (comp, set()))[1].add(k)
    return [(comp, _time_position(comp, tset), ks) for comp, ks in owners.values()]


def _resolve_bounds(model: pe.Block, mode: Mode, tset: Any) -> list[tuple[Any, int, float | None, float | None]]:
    if mode.bounds is None:
        return []
    if not isinstance(mode.bounds, Mapping):
        raise ModeError(f"{mode.name}: bounds on a Pyomo model are a dict {{Var or name: (lb, ub)}}")
    out = []
    for item, (lo, hi) in mode.bounds.items():
        comp = model.find_component(item) if isinstance(item, str) else item
        if comp is None or not isinstance(comp, pe.Var) or not _indexed_by(comp, tset):
            raise ModeError(f"{mode.name}: bounds name {item!r}, which is not a Var indexed by {tset.name}")
        if lo is not None and hi is not None and lo > hi:
            raise ModeError(f"{mode.name}: bounds of {comp.name}: lower {lo} > upper {hi}")
        out.append((comp, _time_position(comp, tset), lo, hi))
    return out


def _read_integrals(model: pe.Block, tset: Any) -> list[tuple[Any, Any]]:
    out = []
    for integral in model.component_objects(Integral, descend_into=True):
        if integral.get_continuousset() is not tset:
            continue
        if integral.is_indexed():
            raise ModeError(
                f"{integral.name}: an Integral indexed by more than {tset.name} is not supported by "
                "robocop.mode_sequence; integrate over time only"
            )
        # pyomo.dae wraps the user's integrand in its trapezoid rule; the integrand is the wrapped `rule`
        wrapped = getattr(getattr(integral, "_rule", None), "_fcn", None)
        integrand = getattr(wrapped, "__globals__", {}).get("rule")
        if not callable(integrand):
            raise ModeError(f"{integral.name}: cannot read its integrand from this Pyomo version")
        out.append((integral, integrand))
    return out


# -- the scaled model -----------------------------------------------------------------------------------
def _derivative_map(
    derivatives: list, schedule: Schedule, blk: pe.Block, w: float, physical_rates: bool
) -> tuple[dict, list]:
    """id(dx/ds at a point) → physical derivative, and rows for bounds declared on derivatives."""
    mapping, rates = {}, []
    for dv, pos, order in derivatives:
        for idx in dv:
            data = dv[idx]
            full = idx if isinstance(idx, tuple) else (idx,)
            k = schedule.mode_of(full[pos])
            physical = data * w / blk.T[k] if order == 1 else (w / blk.T[k]) ** order * data
            mapping[id(data)] = physical
            if not physical_rates:
                continue
            lo, hi = data.lb, data.ub
            if lo is not None and abs(lo) < INFINITY:
                rates.append(physical >= lo)
            if hi is not None and abs(hi) < INFINITY:
                rates.append(physical <= hi)
            data.setlb(None)
            data.setub(None)
    return mapping, rates


def _set_integrals(integrals, tset, elements, config, schedule, blk, w, mapping) -> None:
    """Each Integral over time ← Σ_e Σ_j h_e ω_j (T_k/w) L(t_ej): the scheme's quadrature in physical time."""
    if not integrals:
        return
    roots = collocation_roots(config.scheme, config.ncp)
    weights = quadrature_weights(roots)
    points = sorted(tset)
    terms: list[tuple[float, Any, int]] = []  # (h·ω, point, mode)
    for e in range(len(elements) - 1):
        lo, hi = elements[e], elements[e + 1]
        inner = [p for p in points if lo < p < hi]
        colloc = inner + ([hi] if config.scheme == "radau" else [])
        if len(colloc) != config.ncp:
            raise ModeError(f"element [{lo}, {hi}] has {len(colloc)} collocation points, expected {config.ncp}")
        k = schedule.mode_of(colloc[-1])
        for j, p in enumerate(colloc):
            terms.append(((hi - lo) * float(weights[j]), p, k))
    for integral, integrand in integrals:
        model = integral.parent_block()
        expr = sum(c * (blk.T[k] / w) * integrand(model, p) for c, p, k in terms)
        integral.set_value(replace_expressions(expr, mapping, descend_into_named_expressions=False))


def _side(arg: Any, where: str) -> tuple[Any, Any, bool]:
    """(body, bound, lower) of one complementarity argument: the side is ``body - bound ≥ 0`` when lower."""
    if isinstance(arg, EqualityExpression) or isinstance(arg, RangedExpression):
        raise ModeError(
            f"{where}: mode sequences need each side with exactly one bound (a >= l or a <= u); got {arg}"
        )
    if isinstance(arg, InequalityExpression):
        lhs, rhs = arg.args
        if _constant(rhs):
            return lhs, rhs, False  # lhs <= rhs
        if _constant(lhs):
            return rhs, lhs, True  # lhs <= rhs, rhs is the body
        return rhs - lhs, 0.0, True
    if arg.__class__ not in native_numeric_types and arg.is_variable_type():
        lo = arg.lb if arg.lb is not None and abs(arg.lb) < INFINITY else None
        hi = arg.ub if arg.ub is not None and abs(arg.ub) < INFINITY else None
        if (lo is None) == (hi is None):
            raise ModeError(f"{where}: the side {arg.name} needs exactly one finite bound to be measured from")
        return (arg, lo, True) if lo is not None else (arg, hi, False)
    raise ModeError(f"{where}: the side {arg} has no bound; write it as an inequality (e.g. expr >= 0)")


def _constant(e: Any) -> bool:
    return e.__class__ in native_numeric_types or not e.is_potentially_variable()


def _apply_sides(record: ModeSequence, pairs: dict, sides: list[dict], tset: Any) -> None:
    blk = record.block
    for name, (comp, rule, pos, parent) in pairs.items():
        for idx in comp.index_set():
            full = idx if isinstance(idx, tuple) else (idx,)
            tau = full[pos]
            rest = full[:pos] + full[pos + 1 :]
            rest_key = rest[0] if len(rest) == 1 else rest
            k = record.schedule.mode_of(tau)
            choice = sides[k][name]
            if isinstance(choice, dict):
                if rest_key not in choice:
                    raise ModeError(
                        f"{record.modes[k].name}: {name}[{rest_key}] has no side (given: {list(choice)})"
                    )
                choice = choice[rest_key]
            args = rule(parent, full)
            if args is Complementarity.Skip:
                continue
            label = f"{name}[{idx}]"
            (b1, l1, low1), (b2, l2, low2) = (_side(arg, label) for arg in args)
            G = b1 - l1 if low1 else l1 - b1
            H = b2 - l2 if low2 else l2 - b2
            record.pairs.append(Pair(label, float(tau), k, G, H))
            forced, free = ((b1, l1, low1), (b2, l2, low2)) if choice == 1 else ((b2, l2, low2), (b1, l1, low1))
            _force(blk, forced, label)
            _keep(blk, free)


def _force(blk: pe.Block, side: tuple, label: str) -> None:
    body, bound, _ = side
    value = float(pe.value(bound))
    if body.__class__ not in native_numeric_types and body.is_variable_type():
        if (body.lb is not None and body.lb > value) or (body.ub is not None and body.ub < value):
            raise ModeError(
                f"{label}: forcing {body.name} to {value} conflicts with its bounds [{body.lb}, {body.ub}]"
            )
        body.setlb(value)
        body.setub(value)
    else:
        blk.forced.add(body == value)


def _keep(blk: pe.Block, side: tuple) -> None:
    body, bound, lower = side
    value = float(pe.value(bound))
    if body.__class__ not in native_numeric_types and body.is_variable_type():
        if lower and body.lb is not None and body.lb >= value:
            return
        if not lower and body.ub is not None and body.ub <= value:
            return
    blk.free.add(body >= value if lower else body <= value)


def _apply_constraints(owned: list, schedule: Schedule, tset: Any) -> None:
    for comp, pos, ks in owned:
        for idx, data in comp.items():
            full = idx if isinstance(idx, tuple) else (idx,)
            if schedule.mode_of(full[pos]) not in ks:
                data.deactivate()


def _apply_bounds(bounds: list[list], schedule: Schedule, tset: Any) -> None:
    for k, items in enumerate(bounds):
        for comp, pos, lo, hi in items:
            for idx, data in comp.items():
                full = idx if isinstance(idx, tuple) else (idx,)
                if schedule.mode_of(full[pos]) != k:
                    continue
                if lo is not None:
                    data.setlb(lo if data.lb is None else max(data.lb, lo))
                if hi is not None:
                    data.setub(hi if data.ub is None else min(data.ub, hi))


__all__ = ["ModeSequence", "ModeSequenceTransformation", "get_mode_sequence"]
