"""Reading a discretised model for ``robocop.fesd``: its elements, derivatives, running cost and pairs per point.

Two layouts are read: the package's direct transcription (``ocp.x[e, k, i]``, ``ocp.dxdt``, rows ``ocp.deriv``;
the grid from :func:`pyomo_robocop.model.grid.element_grid`) and a pyomo.dae model (the package's
``method="pyomo.dae"`` transcription, or any model :func:`pyomo_robocop.discretize` discretised): variables
indexed by the ContinuousSet, ``DerivativeVar`` s and their ``<name>_disc_eq`` rows.  A *point* is ``(e, k)``
(direct) or a time (pyomo.dae); a point belongs to the element whose interval (t̂_e, t̂_{e+1}] holds it (the
first point to element 0), so Radau's last point is its element's right end.
"""

from __future__ import annotations

import bisect
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pyomo.environ as pe
from pyomo.core.expr.numeric_expr import SumExpression
from pyomo.core.expr.numvalue import native_numeric_types
from pyomo.core.expr.relational_expr import InequalityExpression
from pyomo.core.expr.visitor import identify_variables
from pyomo.dae import ContinuousSet, DerivativeVar, Integral
from pyomo.mpec import Complementarity

from pyomo_robocop._pyomo_compat import complementarity_arguments
from pyomo_robocop.model.grid import element_grid
from pyomo_robocop.model.time_sets import index_position, only_continuous_set

SUPPORTED = {
    "radau": "Radau",
    "implicit_euler": "implicit Euler",
    "LAGRANGE-RADAU": "Radau",
    "BACKWARD": "BACKWARD",
}


@dataclass
class Layout:
    """``nominal`` t̂_0 … t̂_T; ``derivatives`` (var, element); ``rows`` the constraints that use them (not the
    discretisation's); ``running_cost`` (Expression, [(term, element)]); ``pairs`` {pair key: per element the
    points' (G argument, H argument), in time order}; ``conditions`` the Complementarity data read into
    ``pairs`` and the cross pairs inside one element (``cc_cross``), which a summed form replaces."""

    nominal: np.ndarray
    derivatives: list[tuple[Any, int]] = field(default_factory=list)
    rows: list[Any] = field(default_factory=list)
    running_cost: list[tuple[Any, list[tuple[Any, int | None]]]] = field(default_factory=list)
    pairs: dict[tuple, list[list[tuple[Any, Any]]]] = field(default_factory=dict)
    conditions: list[Any] = field(default_factory=list)


def read_layout(model: pe.Block, time: Any, running_cost: Any, error: type[Exception]) -> Layout:
    """The :class:`Layout` of ``model``; ``error`` for a model robocop.fesd cannot handle (names the fix)."""
    ocp = model.component("ocp")
    grid = element_grid(ocp) if isinstance(ocp, pe.Block) else None
    direct = grid is not None and ocp.component("deriv") is not None and time is None
    if direct:
        _check_scheme(grid.scheme, error)
        layout = Layout(np.asarray(grid.times, dtype=float))
        point_of = _direct_points(ocp)
        layout.derivatives = [(ocp.dxdt[idx], idx[0]) for idx in ocp.dxdt]
        skip = {id(ocp.deriv)}
        costs = [ocp.running_cost] if running_cost is None else _components(model, running_cost, error)
    else:
        tset = _time_set(model, time, error)
        info = tset.get_discretization_info()
        _check_scheme(info.get("scheme"), error)
        layout = Layout(np.array(sorted(tset.get_finite_elements()), dtype=float))
        point_of = _dae_points(model, tset)
        skip = _dae_derivatives(model, tset, layout, error)
        own = [ocp.running_cost] if grid is not None and ocp.component("running_cost") is not None else None
        costs = own or _integrals(model, tset) if running_cost is None else _components(model, running_cost, error)
    element = _element_rule(layout.nominal, direct)
    layout.rows = _rows(model, layout.derivatives, skip)
    layout.running_cost = [(c, _split_terms(c, point_of, element, error)) for c in costs]
    layout.pairs = _pairs(model, point_of, element, len(layout.nominal) - 1, layout.conditions)
    if not layout.pairs:
        raise error(f"{model.name} has no complementarity pair at its points: robocop.fesd detects their switches")
    return layout


def _check_scheme(scheme: Any, error: type[Exception]) -> None:
    if scheme not in SUPPORTED:
        raise error(
            f"robocop.fesd needs each element's last point at its right end (Radau, implicit Euler / pyomo.dae "
            f"BACKWARD); the model is discretised with {scheme!r} — transcribe with scheme='radau'"
        )


def _time_set(model: pe.Block, time: Any, error: type[Exception]) -> ContinuousSet:
    tset = model.find_component(time) if isinstance(time, str) else time
    if tset is None:
        tset = only_continuous_set(model, error, "time")
    if not isinstance(tset, ContinuousSet) or not tset.get_discretization_info():
        raise error(f"time={time!r}: robocop.fesd needs a discretised ContinuousSet (apply it after discretize)")
    return tset


def _components(model: pe.Block, given: Any, error: type[Exception]) -> list[Any]:
    items = [given] if isinstance(given, str) or not isinstance(given, Iterable) else list(given)
    out = []
    for item in items:
        comp = model.find_component(item) if isinstance(item, str) else item
        if comp is None or comp.ctype is not pe.Expression or comp.is_indexed():
            raise error(f"running_cost: {item!r} is not a scalar Expression of {model.name}")
        out.append(comp)
    return out


def _element_rule(nominal: np.ndarray, direct: bool) -> Any:
    """point → element: (e, k) → e (k = 0 the left state: the previous element's end); a time → the element
    whose (t̂_e, t̂_{e+1}] holds it."""
    if direct:
        return lambda point: point[0] if point[1] > 0 else max(point[0] - 1, 0)
    inner = list(nominal[1:-1])
    return lambda t: bisect.bisect_left(inner, float(t) - 1e-12)


def _direct_points(ocp: pe.Block) -> dict[int, Any]:
    return {id(comp[idx]): idx[:2] for comp in (ocp.x, ocp.dxdt, ocp.y, ocp.u) for idx in comp}


def _dae_points(model: pe.Block, tset: ContinuousSet) -> dict[int, Any]:
    out = {}
    for var in model.component_objects(pe.Var, descend_into=True):
        pos = index_position(var, tset)
        if pos is None:
            continue
        for idx, data in var.items():
            out[id(data)] = (idx if isinstance(idx, tuple) else (idx,))[pos]
    return out


def _dae_derivatives(model: pe.Block, tset: ContinuousSet, layout: Layout, error: type[Exception]) -> set[int]:
    """The derivatives wrt ``tset`` into ``layout.derivatives``; returns the ids of their discretisation rows."""
    skip, inner = set(), list(layout.nominal[1:-1])
    # a discretised DerivativeVar is reclassified as a Var (pyomo.dae): find it by its class
    for dv in model.component_objects(pe.Var, descend_into=True):
        if not isinstance(dv, DerivativeVar):
            continue
        wrt = dv.get_continuousset_list()
        if not any(s is tset for s in wrt):
            continue
        if len(wrt) > 1:
            raise error(f"{dv.name}: robocop.fesd stretches first derivatives in time only")
        pos = index_position(dv, tset)
        for idx, data in dv.items():
            t = (idx if isinstance(idx, tuple) else (idx,))[pos]
            layout.derivatives.append((data, bisect.bisect_left(inner, float(t) - 1e-12)))
        rows = dv.parent_block().component(dv.local_name + "_disc_eq")
        if rows is not None:
            skip.add(id(rows))
    return skip


def _integrals(model: pe.Block, tset: ContinuousSet) -> list[Any]:
    return [i for i in model.component_objects(Integral, descend_into=True) if i.get_continuousset() is tset]


def _rows(model: pe.Block, derivatives: list, skip: set[int]) -> list[Any]:
    ids = {id(var) for var, _ in derivatives}
    rows = []
    for con in model.component_objects(pe.Constraint, active=True, descend_into=True):
        if id(con) in skip:
            continue
        rows.extend(c for c in con.values() if c.active and any(id(v) in ids for v in identify_variables(c.body)))
    return rows


def _split_terms(
    expression: Any, point_of: dict, element: Any, error: type[Exception]
) -> list[tuple[Any, int | None]]:
    """The running cost's terms, each with the element whose points it reads (None: it reads no point)."""
    expr = expression.expr
    terms = list(expr.args) if isinstance(expr, SumExpression) else [expr]
    out = []
    for term in terms:
        points = {point_of[id(v)] for v in identify_variables(term) if id(v) in point_of}
        elements = {element(p) for p in points}
        if not elements:
            out.append((term, None))
            continue
        if len(elements) != 1:
            raise error(
                f"{expression.name}: a term reads points of {len(elements)} elements ({term}); robocop.fesd "
                "scales each term of an integral by its element's length — write the integral as a sum over points"
            )
        out.append((term, elements.pop()))
    return out


def _pairs(model: pe.Block, point_of: dict, element: Any, n_elements: int, conditions: list) -> dict:
    """{(component, j): per element [(G, H) at its points in order]}: the j-th pair a component has at a point;
    conditions whose variables lie at two points (cross pairs) are left out.  ``conditions`` gets the data read
    and the cross pairs whose points lie in one element."""
    found: dict[tuple, list[tuple[Any, Any, Any]]] = {}
    for comp in model.component_objects(Complementarity, active=True, descend_into=True):
        seen: dict[Any, int] = {}
        for cdata in comp.values():
            if not cdata.active:
                continue
            args = complementarity_arguments(cdata)
            points = {point_of[id(v)] for a in args for v in identify_variables(a) if id(v) in point_of}
            if len(points) != 1:
                if len({element(p) for p in points}) == 1:
                    conditions.append(cdata)
                continue
            conditions.append(cdata)
            point = points.pop()
            j = seen[point] = seen.get(point, -1) + 1
            found.setdefault((comp.name, j), []).append((point, args[0], args[1]))
    out = {}
    for key, items in found.items():
        per_element: list[list[tuple[Any, Any]]] = [[] for _ in range(n_elements)]
        for point, G, H in sorted(items, key=lambda item: item[0]):
            per_element[element(point)].append((G, H))
        out[key] = per_element
    return out


def side_value(arg: Any) -> Any:
    """The nonnegative side of a complementarity argument: ``rhs − lhs`` of ``lhs ≤ rhs``; a bare variable
    measured from its finite bound."""
    if isinstance(arg, InequalityExpression):
        return arg.args[1] - arg.args[0]
    if arg.__class__ not in native_numeric_types and arg.is_variable_type():
        return arg - arg.lb if arg.lb is not None else arg.ub - arg
    raise ValueError(f"the complementarity side {arg} is neither an inequality nor a bounded variable")
