"""Finite elements with switch detection (FESD, Nurkanović et al. 2022): ``robocop.fesd``.

Use it like Pyomo's own transformations, on a *discretised* model with complementarity pairs at its points —
a transcription of the package (``prc.transcribe``, ``OCP.transcribe``; either layout) or a pyomo.dae model
discretised by :func:`pyomo_robocop.discretize`::

    tr = ocp.transcribe("radau", ncp=2)
    TransformationFactory("robocop.fesd").apply_to(tr.model, gamma=0.9, elements_per_group=2)
    res = prc.solve_ocp_mpcc(tr)             # the δ loop relaxes the new pairs with the others
    fesd = get_fesd(tr.model)                # element lengths, boundaries, results in FESD time

On a fixed grid a switch of the active set falls inside an element, where one polynomial cannot follow the
kink: the error is O(h) whatever the order.  FESD makes the grid part of the solution:

1. **Element lengths** ``h_e`` are variables, ``(1 − γ) ĥ_e ≤ h_e ≤ (1 + γ) ĥ_e`` around the nominal ĥ_e
   (0 < γ < 1), and their sum is fixed — over the horizon, or over each group of ``elements_per_group``
   consecutive elements (the control intervals of held controls, so the control grid stays where it was).
   With a free final time see *Free final time* below.
   Each element is stretched by s_e = h_e/ĥ_e: every derivative in the model's rows (not in the
   discretisation's own rows, which define it on the nominal grid) becomes (ĥ_e/h_e)·dx/dt̂, and every term of
   the running cost (the transcription's ``running_cost``; a pyomo.dae ``Integral`` over time) is scaled by
   s_e.  Functions of the time itself are still evaluated at the nominal times: FESD is for autonomous
   dynamics (as nosnoc's).
2. **Switch detection** by cross complementarity: within an element the pairs already hold between all of
   its points (``cc_cross`` of a transcription with ncp > 1), and here ``G(e, j) ⊥ H(e − 1, end)`` for every
   point j of element e: the pair's second side at the boundary an element starts from.  With θ ⊥ λ of
   Stewart's form, a mode active in element e must have λ = 0 at its left boundary, so a mode can only
   change where two elements meet — and since h is free, the boundary moves onto the switch.
3. **Step equilibration** (``step_equilibration=``): the lengths h are not determined where nothing
   switches, so a term in the objective picks them.  Default ``"l2_relaxed_scaled"``, nosnoc's default:
   ρ·ν_e/(ν_e + σ)·((h_e − h_{e−1})/ĥ)² between neighbours of a group (nosnoc's tanh(ν_e/σ) as a rational
   function: no exponential to overflow in AMPL's derivative), with ν_e = Π_i η_{e,i} and
   η_{e,i} = ΣG_i(e−1)·ΣG_i(e) + ΣH_i(e−1)·ΣH_i(e) (sums over the elements' points, H's including the
   boundary it starts from): η_{e,i} = 0 exactly when pair i changes its active side between e−1 and e, so
   neighbours are pushed to equal lengths except across a switch.  ``"l2_relaxed"`` drops the saturation,
   ``"heuristic_delta"`` is ρ·Σ((h_e − h_{e−1})/ĥ)² (it also pulls at switches), ``"heuristic_mean"``
   ρ·Σ((h_e − ĥ_e)/ĥ)², ``"none"`` adds nothing.  Unlike nosnoc the differences are divided by the nominal
   length ĥ, so ρ is unit-free (nosnoc's ρ_h = 1 on seconds² is ~1e-6 on the 0.08 s motor).

**Free final time.**  A time-scaled model (``OCP(tf=(lb, ub))``: τ ∈ [0, 1], t = t_f·τ, dx/dτ = t_f·f, the
running cost t_f·L over τ; or a pyomo.dae model written that way, ``time_scale=`` its t_f) keeps its lengths
h_e in τ: fractions of the unit horizon, Σh = 1 (per group: the group's nominal share), and t_f multiplies
them — element e lasts t_f·h_e.  The other choice, lengths H_e in seconds with ΣH = t_f, is the same set of
trajectories (H_e = t_f·h_e) but makes the bounds (1 ± γ)·t_f·ĥ_e and the sum rows bilinear in t_f and puts
t_f into every stretched derivative; in τ the transcription's rows keep their t_f·f, the stretch ĥ_e/h_e is the
one above, and the bounds and sums stay linear.  Switch detection is unchanged (it reads no length), and the
step equilibration's differences (h_e − h_{e−1})/ĥ are the same number in τ and in seconds, so ρ keeps its
meaning.  Results are reported in physical time: :attr:`Fesd.boundaries` end at t_f, :meth:`Fesd.retime`
indexes a result by t_f·τ (its ``tau`` column the FESD τ).  A term of the running cost that reads no point
(t_f·L with an L free of the variables at the points) is left as it is: its density is the same in every
element, so its quadrature Σ_e ĥ_e·w·L equals Σ_e h_e·w·L.  ``heuristic_mean`` pulls the grid to the nominal
one, and with a free t_f that pulls t_f to where a switch falls on a nominal boundary: prefer the default.
Group boundaries (``elements_per_group``) are fixed fractions of τ, so a switch lying on one ties t_f to it.

A switch is only seen by a pair whose element's last point is its right end: Radau (any ncp) and implicit
Euler; Legendre and explicit Euler are refused.  The new components go on one block (``_robocop_fesd``):
``h``, ``horizon`` (the sums), ``cross_boundary`` (a pyomo.mpec Complementarity), ``equilibration`` (an
Expression added to the active objective).  The record (:class:`Fesd`) is kept in the model's private data:
``get_fesd(model)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pyomo.environ as pe
from pyomo.common.config import In
from pyomo.common.modeling import unique_component_name
from pyomo.core.base.transformation import Transformation, TransformationFactory
from pyomo.core.expr.visitor import identify_variables, replace_expressions
from pyomo.mpec import Complementarity, complements

from pyomo_robocop.errors import RobocopError
from pyomo_robocop.model.grid import time_scale
from pyomo_robocop.transform.compact import get_compact
from pyomo_robocop.transform.config import config_from_table
from pyomo_robocop.transform.fesd_layout import Layout, read_layout, side_value
from pyomo_robocop.transform.fesd_sums import add_summed_pairs, lifted_indicators

STEP_EQUILIBRATION = ("l2_relaxed_scaled", "l2_relaxed", "heuristic_delta", "heuristic_mean", "none")
CROSS_COMPLEMENTARITY = ("pairs", "sum")


class FesdError(RobocopError, ValueError):
    """robocop.fesd cannot be applied to this model as it is; the message says what to change."""


def _gamma(value: Any) -> float:
    gamma = float(value)
    if not 0.0 < gamma < 1.0:
        raise ValueError(f"gamma = {value!r} must lie in (0, 1): h_e ∈ [(1 − γ)ĥ_e, (1 + γ)ĥ_e] keeps h_e > 0")
    return gamma


def _positive(value: Any) -> float:
    number = float(value)
    if not (math.isfinite(number) and number > 0):
        raise ValueError(f"{value!r} must be a finite number > 0")
    return number


def _group_size(value: Any) -> int | None:
    if value is None:
        return None
    if isinstance(value, bool) or int(value) != value or int(value) < 1:
        raise ValueError(f"elements_per_group = {value!r} must be a whole number ≥ 1 (or None: the horizon)")
    return int(value)


def _optional(value: Any) -> Any:
    return value


CONFIG = config_from_table(
    "robocop.fesd",
    [
        ("gamma", 0.9, _gamma, "element lengths h_e ∈ [(1 − γ)ĥ_e, (1 + γ)ĥ_e], 0 < γ < 1"),
        ("elements_per_group", None, _group_size, "Σh fixed over groups of this many elements (None: horizon)"),
        ("step_equilibration", "l2_relaxed_scaled", In(STEP_EQUILIBRATION), "the term that picks free h"),
        ("rho", 1.0, _positive, "weight ρ of the step-equilibration term (unit-free, module docstring)"),
        ("sigma", 0.1, _positive, "σ of l2_relaxed_scaled: ν/(ν + σ)"),
        (
            "cross_complementarity",
            "pairs",
            In(CROSS_COMPLEMENTARITY),
            "one pair per two points, or G(e, j) ⊥ ΣH(e) (nosnoc's summed form; robocop.transform.fesd_sums)",
        ),
        ("time", None, _optional, "the ContinuousSet of a pyomo.dae model (default: its only one)"),
        (
            "time_scale",
            None,
            _optional,
            "t_f of a time-scaled model (a scalar Var or its name; t = t_f·τ); default: the recorded free t_f",
        ),
        ("running_cost", None, _optional, "Expressions integrated over time (default: running_cost / Integrals)"),
        ("block_name", "_robocop_fesd", str, "name of the block the new components go on"),
    ],
)


@dataclass
class Fesd:
    """What ``robocop.fesd`` added: ``block`` (with ``h``), the nominal boundaries ``nominal`` t̂_0 … t̂_T (the
    model's own time: τ for a free final time), the element groups whose lengths sum to their nominal span and,
    for a time-scaled model, ``scale``: the variable t_f with physical time t = t_f·τ (None: the model's time
    is physical)."""

    block: Any
    nominal: np.ndarray
    groups: list[list[int]]
    step_equilibration: str
    scale: Any = None

    @property
    def time_scale(self) -> float:
        """t_f at the model's current point (physical time = t_f·τ); 1 for a model in physical time."""
        return 1.0 if self.scale is None else float(pe.value(self.scale))

    @property
    def h(self) -> np.ndarray:
        """The element lengths h_e in the model's own time (fractions of the unit horizon for a free t_f)."""
        return np.array([pe.value(self.block.h[e]) for e in range(len(self.nominal) - 1)])

    @property
    def lengths(self) -> np.ndarray:
        """The element lengths in physical time at the model's current point: t_f·h_e (h_e for a fixed time)."""
        return self.time_scale * self.h

    @property
    def boundaries(self) -> np.ndarray:
        """t_0 … t_T of the current point in physical time (the last is t_f for a free final time)."""
        return self.time_scale * self._model_boundaries()

    def _model_boundaries(self) -> np.ndarray:
        return self.nominal[0] + np.concatenate(([0.0], np.cumsum(self.h)))

    def _model_time(self, nominal_time: Any, element: Any) -> np.ndarray:
        t, e = np.asarray(nominal_time, dtype=float), np.asarray(element, dtype=int)
        stretch = self.h / np.diff(self.nominal)
        return self._model_boundaries()[e] + (t - self.nominal[e]) * stretch[e]

    def time_of(self, nominal_time: Any, element: Any) -> np.ndarray:
        """The FESD time (physical) of points given by their nominal time in the model's own time and their
        element (arrays of equal length)."""
        return self.time_scale * self._model_time(nominal_time, element)

    def retime(self, result: Any) -> Any:
        """``result`` (of this model) in FESD time, in place: every frame with an ``element`` column indexed by
        the points' physical FESD times — of a time-scaled model's result (indexed by t_f·τ̂, with a column
        ``tau``: :class:`~pyomo_robocop.ocp.adapter.FreeTimeTranscription`) by t_f·τ with ``tau`` the FESD τ —
        and the derivatives as rates in that time (divided by each element's stretch h_e/ĥ_e).  A second call
        changes nothing."""
        if result.info.get("fesd_retimed"):
            return result
        stretch = self.h / np.diff(self.nominal)
        frames = [getattr(result, name, None) for name in getattr(result, "__dataclass_fields__", vars(result))]
        for frame in [*frames, result.info.get("slacks")]:
            if not (hasattr(frame, "columns") and "element" in frame.columns):
                continue
            element = frame["element"].to_numpy()
            scaled = "tau" in frame.columns
            nominal = frame["tau"].to_numpy() if scaled else frame.index.to_numpy()
            model_time = self._model_time(nominal, element)
            if scaled:
                frame["tau"] = model_time
            frame.index = type(frame.index)(self.time_scale * model_time, name=frame.index.name)
            if frame is result.derivatives:
                rates = [c for c in frame.columns if c not in ("tau", "element", "point")]
                frame[rates] = frame[rates].to_numpy() / stretch[element][:, None]
        result.info["fesd_retimed"] = True
        return result

    def equilibration_value(self) -> float:
        return float(pe.value(self.block.equilibration))


class _PrivateData:
    def __init__(self) -> None:
        self.record: Fesd | None = None


pe.Block.register_private_data_initializer(_PrivateData)


def get_fesd(model: pe.Block) -> Fesd | None:
    """The record of ``robocop.fesd`` on ``model``, or None if it was not applied."""
    return model.private_data().record


@TransformationFactory.register(
    "robocop.fesd", doc="Finite elements with switch detection: free element lengths, cross complementarity"
)
class FiniteElementsWithSwitchDetection(Transformation):
    """``robocop.fesd`` (module docstring)."""

    CONFIG = CONFIG

    def _apply_to(self, model: pe.Block, **kwds: Any) -> None:
        try:
            config = self.CONFIG(kwds.pop("options", {}))
            config.set_value(kwds)
        except ValueError as err:  # a domain's message, as a package error naming the option
            raise FesdError(f"robocop.fesd: {' '.join(str(err).split())}") from None
        if get_fesd(model) is not None:
            raise FesdError(f"robocop.fesd was already applied to {model.name}")
        if get_compact(model) is not None:
            raise FesdError(f"robocop.fesd must come before robocop.compact, which {model.name} was given")
        layout = read_layout(model, config.time, config.running_cost, FesdError)
        scale = _time_scale(model, config.time_scale, layout)
        groups = _groups(len(layout.nominal) - 1, config.elements_per_group)
        blk = pe.Block()
        model.add_component(unique_component_name(model, config.block_name), blk)
        _add_lengths(blk, layout, groups, config.gamma)
        _stretch(layout, blk)
        if config.cross_complementarity == "sum":
            add_summed_pairs(blk, layout)
        else:
            _add_cross_pairs(blk, layout)
        _add_equilibration(model, blk, layout, groups, config)
        model.private_data().record = Fesd(blk, layout.nominal, groups, config.step_equilibration, scale)


def _time_scale(model: pe.Block, given: Any, layout: Layout) -> Any:
    """t_f of a time-scaled model (t = t_f·τ): ``given`` (a scalar Var or its name), else the free final time
    the package's transcription recorded; None for a model in physical time."""
    ocp = model.component("ocp")
    recorded = time_scale(ocp) if isinstance(ocp, pe.Block) else None
    if given is None:
        var = recorded
    else:
        var = model.find_component(given) if isinstance(given, str) else given
        if var is None or isinstance(var, pe.Component) and var.is_indexed() or not _is_var(var):
            raise FesdError(f"time_scale={given!r} is not a scalar Var of {model.name}")
        if recorded is not None and var is not recorded:
            raise FesdError(
                f"time_scale={var.name}: {model.name}'s time is already scaled by its free final time "
                f"{recorded.name}; leave time_scale unset"
            )
    if var is None:
        return None
    low = var.value if var.fixed else var.lb
    if low is None or not low > 0:
        raise FesdError(
            f"time_scale {var.name} needs a positive lower bound (it has {low}): the element lengths are "
            "t_f·h_e and must stay > 0 — bound it, e.g. tf=(lb, ub) with lb > 0"
        )
    if not any(any(v is var for v in identify_variables(row.body)) for row in layout.rows):
        raise FesdError(
            f"time_scale {var.name} appears in none of the rows with a derivative: it does not scale the "
            "dynamics (dx/dτ = t_f·f(x, u)) — give the variable that does, or none for a model in physical time"
        )
    return var


def _is_var(obj: Any) -> bool:
    return getattr(obj, "is_variable_type", lambda: False)()


def _groups(n_elements: int, size: int | None) -> list[list[int]]:
    if size is None:
        return [list(range(n_elements))]
    if n_elements % size:
        raise FesdError(f"elements_per_group = {size} does not divide the {n_elements} elements")
    return [list(range(g, g + size)) for g in range(0, n_elements, size)]


def _add_lengths(blk: pe.Block, layout: Layout, groups: list[list[int]], gamma: float) -> None:
    """h_e within [(1 − γ)ĥ_e, (1 + γ)ĥ_e], Σ_group h = Σ_group ĥ."""
    nominal = np.diff(layout.nominal)
    elements = range(len(nominal))
    blk.h = pe.Var(
        elements,
        bounds=lambda b, e: ((1 - gamma) * nominal[e], (1 + gamma) * nominal[e]),
        initialize=lambda b, e: float(nominal[e]),
    )
    blk.horizon = pe.Constraint(
        range(len(groups)), rule=lambda b, g: sum(b.h[e] for e in groups[g]) == float(nominal[groups[g]].sum())
    )


def _stretch(layout: Layout, blk: pe.Block) -> None:
    """Derivatives in the model's rows → (ĥ_e/h_e)·derivative; running-cost terms → (h_e/ĥ_e)·term."""
    nominal = np.diff(layout.nominal)
    substitute = {id(var): var * (float(nominal[e]) / blk.h[e]) for var, e in layout.derivatives}
    for con in layout.rows:
        con.set_value(replace_expressions(con.expr, substitute, remove_named_expressions=False))
    for expression, terms in layout.running_cost:
        # a term that reads no point (e = None: t_f·L with L free of the states, e.g. 0·t_f) has the same
        # density in every element: its quadrature Σ_e ĥ_e·w·L = L·Σĥ equals L·Σh, the lengths keep their sums
        scaled = [term if e is None else term * (blk.h[e] / float(nominal[e])) for term, e in terms]
        expression.set_value(sum(scaled))


def _add_cross_pairs(blk: pe.Block, layout: Layout) -> None:
    """G(e, j) ⊥ H(e − 1, end) for each pair, every point j of element e ≥ 1."""
    table = {}
    for points in layout.pairs.values():
        for e in range(1, len(points)):
            if not points[e] or not points[e - 1]:
                continue
            last = points[e - 1][-1]
            for point in points[e]:
                table[len(table)] = (point[0], last[1])
    if not table:
        raise FesdError("no two neighbouring elements both hold a complementarity pair: nothing to detect")
    blk.cross_boundary = Complementarity(list(table), rule=lambda b, i: complements(*table[i]))


def _add_equilibration(model: pe.Block, blk: pe.Block, layout: Layout, groups: list, config: Any) -> None:
    nominal = np.diff(layout.nominal)
    mode, rho = config.step_equilibration, config.rho
    inner = [e for group in groups for e in group[1:]] if mode not in ("heuristic_mean", "none") else []
    if config.cross_complementarity == "sum":
        indicator = lifted_indicators(blk, inner, mode, config.sigma)
    else:
        indicator = {e: _switch_indicator(layout, e, mode, config.sigma) for e in inner}
    terms = []
    for group in groups:
        for e in group:
            scale = float(nominal[e])
            if mode == "heuristic_mean":
                terms.append(rho * ((blk.h[e] - scale) / scale) ** 2)
            elif e in indicator:
                terms.append(rho * indicator[e] * ((blk.h[e] - blk.h[e - 1]) / scale) ** 2)
    blk.equilibration = pe.Expression(expr=sum(terms) if terms else 0.0)
    objectives = list(model.component_data_objects(pe.Objective, active=True, descend_into=True))
    if len(objectives) != 1:
        raise FesdError(f"{model.name} has {len(objectives)} active objectives; robocop.fesd needs exactly one")
    objective = objectives[0]
    objective.set_value(
        objective.expr + (blk.equilibration if objective.sense == pe.minimize else -blk.equilibration)
    )


def _switch_indicator(layout: Layout, e: int, mode: str, sigma: float) -> Any:
    """1 for heuristic_delta; else ν_e/(ν_e + σ) (scaled) or ν_e, ν_e = Π_i η_{e,i} (module docstring)."""
    if mode == "heuristic_delta":
        return 1.0
    nu = 1.0
    for points in layout.pairs.values():
        if not points[e] or not points[e - 1]:
            continue
        sums = [_sides(points, k) for k in (e - 1, e)]
        nu = nu * (sums[0][0] * sums[1][0] + sums[0][1] * sums[1][1])
    # ν/(ν + σ), not nosnoc's tanh(ν/σ): the same 0 at a switch and → 1 away from one (ν ≥ 0), but no exp in
    # the derivative — AMPL's tanh′ overflowed on the cart-pole, where the λ's reach ~10 and ν/σ ≫ 700
    return nu / (nu + sigma) if mode == "l2_relaxed_scaled" else nu


def _sides(points: list, e: int) -> tuple[Any, Any]:
    """(ΣG, ΣH) over element e's points, H's sum with the previous element's last point."""
    G = sum(side_value(p[0]) for p in points[e])
    H = sum(side_value(p[1]) for p in points[e])
    if e > 0 and points[e - 1]:
        H = H + side_value(points[e - 1][-1][1])
    return G, H


__all__: list[str] = ["FesdError", "Fesd", "FiniteElementsWithSwitchDetection", "get_fesd", "STEP_EQUILIBRATION"]
