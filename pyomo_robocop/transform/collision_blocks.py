"""Collision avoidance between convex polytopes: the closest-point KKT blocks of the paper (the core of
``robocop.collision``).

Objects are convex polytopes ``conv(V_i)`` given by vertex matrices ``V_i`` (2 × n or 3 × n, one vertex per
column; entries numbers or Pyomo expressions of the model's variables).  For a pair (i, j) at one
discretisation point the block states that ``(α¹, α²)`` solves the closest-point QP
``min ½‖V_i α¹ − V_j α²‖²`` over the two simplices — through its KKT conditions, which for this convex QP
are necessary and sufficient — and keeps the closest points apart.  With ``d = V_i α¹ − V_j α²``:

==================  =====================================================================  ===========
``stationarity``    ``V_i[:, k]ᵀ d − ν¹_k + λ₁ = 0``  (k < n1),  ``−V_j[:, l]ᵀ d − ν²_l + λ₂ = 0``  n1 + n2 rows
``simplex``         ``Σ α¹ = 1``,  ``Σ α² = 1``                                            2 rows
``separation``      ``sqrt(dᵀd + ε²) − sqrt(ε_ij² + ε²) − s = 0``,  ``s ≥ 0``             1 row
``cc``              ``0 ≤ α ⟂ ν ≥ 0`` as pyomo.mpec ``Complementarity``                    n1 + n2 pairs
==================  =====================================================================  ===========

Variables per pair and point: α¹, α², ν¹, ν² ≥ 0, λ₁, λ₂ free, the slack s ≥ 0 — ``2 n1 + 2 n2 + 3``
(``slack=False`` writes the separation as the inequality ``sqrt(dᵀd + ε²) ≥ sqrt(ε_ij² + ε²)`` and drops s:
``2 n1 + 2 n2 + 2``, the paper's count).  Rows ``n1 + n2 + 3``.  These are PyRoboCOP's sizes and rows
(spec §4; the paper's β is our λ).  The complementarity pairs are relaxed by ``robocop.complementarity``
together with any other pairs of the model (the same δ, the same loop).

**ε.**  ``separation`` ε_ij (default 0.02) is the minimum distance between the closest points, ``smoothing``
ε (default 0.01) makes the row differentiable at d = 0.  PyRoboCOP's row ``sqrt(dᵀd + ε_ref) − sqrt(5 ε_ref)``
with its constant ``ε_ref = 1e-4`` is exactly this row with ε = sqrt(ε_ref) = 0.01 and ε_ij = 2 ε = 0.02, so the
defaults reproduce the reference.

**Start values** (``start=``): ``"projection"`` (default) — α from the exact closest points at the model's
current values (numpy, :func:`pyomo_robocop.geometry.closest_points`), ν, λ from the stationarity rows
(ν ⟂ α holds), s from the separation row (0 when the guess is too close): every row holds wherever the
initial guess keeps the objects apart.  ``"uniform"`` — α = 1/n, ν, λ from stationarity.  ``"zeros"`` —
everything 0, the reference's start (violates Σα = 1).

**Where.**  :func:`add_collision_blocks` works on any block and any list of point keys; the adapters of
:mod:`pyomo_robocop.transform.collision` apply it to a pyomo.dae model at every point of its (discretised)
ContinuousSet (``TransformationFactory("robocop.collision")``) and to a PyRoboCOP user class at every
collocation point of a :class:`~pyomo_robocop.model.transcription.Transcription` (:func:`add_user_objects`).
Everything lands on one block (``collision``), indexed ``[*point_key, pair, ...]`` — a prefix that names the
point, so per-element grouping and h_t-weights of the complementarity machinery find the element.  What was
created is a :class:`~pyomo_robocop.transform.collision_records.CollisionAvoidance` record, kept in the
block's private data (:func:`~pyomo_robocop.transform.collision_records.get_collision`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Hashable, Mapping, Sequence
from typing import Any

import numpy as np
import pyomo.environ as pe
from pyomo.core.expr.numvalue import native_numeric_types
from pyomo.mpec import Complementarity, complements

from pyomo_robocop.errors import RobocopError
from pyomo_robocop.geometry import GeometryError, as_vertex_matrix, check_vertices, closest_points, kkt_multipliers
from pyomo_robocop.model.symbolic import Sym
from pyomo_robocop.transform.collision_records import (
    CollisionAvoidance,
    ObjectInfo,
    PairInfo,
    add_record,
    numeric,
    point_index,
)

STARTS = ("projection", "uniform", "zeros")
DEFAULT_SEPARATION = 0.02  # ε_ij: PyRoboCOP's 2·sqrt(1e-4)
DEFAULT_SMOOTHING = 0.01  # ε:    PyRoboCOP's sqrt(1e-4)


class CollisionError(RobocopError, ValueError):
    """Objects or options the collision blocks cannot be built from; the message names the object or pair."""


# -- vertex entries ---------------------------------------------------------------------------------------
def _raw(entry: Any) -> Any:
    """Pyomo expression or float behind one vertex entry (Sym, numpy scalar, number, expression)."""
    if isinstance(entry, Sym):
        entry = entry.expr
    if isinstance(entry, np.ndarray) and entry.size == 1:
        entry = entry.reshape(-1)[0]
        if isinstance(entry, Sym):
            entry = entry.expr
    if isinstance(entry, np.generic):
        entry = entry.item()
    if entry is None:
        return None
    if entry.__class__ in native_numeric_types or isinstance(entry, (int, float)):
        return float(entry)
    if not hasattr(entry, "is_expression_type") and not hasattr(entry, "is_potentially_variable"):
        raise TypeError(f"a vertex coordinate must be a number or a Pyomo expression, got {type(entry).__name__}")
    if not entry.is_potentially_variable():
        return float(pe.value(entry))
    return entry


def is_constant(entry: Any) -> bool:
    return isinstance(entry, float) or entry.is_fixed()


def vertex_array(V: Any, what: str, n_expected: int | None) -> np.ndarray:
    """(dim, n) object array of floats/expressions from a user vertex matrix; checks the shape."""
    try:
        arr = as_vertex_matrix(np.array(V, dtype=object))
    except Exception as err:  # ragged lists and the like
        raise CollisionError(f"{what}: cannot read the vertex matrix ({err})") from None
    if arr.ndim != 2 or arr.shape[0] not in (2, 3) or arr.shape[1] < 1:
        raise CollisionError(
            f"{what}: the vertex matrix must be (2, n) or (3, n), one vertex per column; got shape {arr.shape}"
        )
    if n_expected is not None and arr.shape[1] != n_expected:
        raise CollisionError(f"{what}: {arr.shape[1]} vertices, but {n_expected} were declared")
    out = np.empty(arr.shape, dtype=object)
    for idx, entry in np.ndenumerate(arr):
        try:
            value = _raw(entry)
        except TypeError as err:
            raise CollisionError(f"{what}: entry {idx}: {err}") from None
        if value is None:
            raise CollisionError(f"{what}: entry {idx} is not set")
        if isinstance(value, float) and not math.isfinite(value):
            raise CollisionError(f"{what}: vertex {idx[1]} has coordinate {idx[0]} = {value}; must be finite")
        out[idx] = value
    return out


def checked_separation(eps: Any, pair: Any) -> float:
    """ε_ij as a float; raises :class:`CollisionError` unless it is finite and > 0 (``pair`` names it)."""
    eps = float(eps)
    if not (eps > 0 and math.isfinite(eps)):
        raise CollisionError(
            f"separation ε_ij = {eps} for pair {pair} must be a finite number > 0 (the minimum distance "
            "between the objects; 0 would make the row vacuous)"
        )
    return eps


def as_pair(pair: Any) -> tuple[int, int]:
    """``(i, j)`` as two ints; raises :class:`CollisionError` for anything else."""
    try:
        i, j = (int(v) for v in pair)
    except (TypeError, ValueError):
        raise CollisionError(f"pair {pair!r} must be two object indices (i, j)") from None
    return i, j


def _separations(
    value: float | Mapping | None, pairs: list[tuple[int, int]]
) -> dict[tuple[int, int], float | None]:
    if value is None:
        return {pair: None for pair in pairs}
    if not isinstance(value, Mapping):
        return {pair: checked_separation(value, pair) for pair in pairs}
    out = {}
    for i, j in pairs:
        eps = value.get((i, j), value.get((j, i)))
        if eps is None:
            raise CollisionError(f"separation: no value for pair ({i}, {j}); give one for every modelled pair")
        out[i, j] = checked_separation(eps, (i, j))
    return out


# -- the blocks -----------------------------------------------------------------------------------------
def add_collision_blocks(
    block: pe.Block,
    points: Sequence[Hashable],
    objects: Sequence[Any],
    pairs: Sequence[tuple[int, int]] | None = None,
    *,
    separation: float | Mapping[tuple[int, int], float] = DEFAULT_SEPARATION,
    smoothing: float = DEFAULT_SMOOTHING,
    slack: bool = True,
    start: str = "projection",
    names: Sequence[str] | None = None,
    name: str = "collision",
) -> CollisionAvoidance:
    """Add the closest-point KKT block of every pair at every point (module docstring).

    ``block``: where the new block ``name`` goes (any Pyomo block); ``points``: hashable point keys (a
    time, an ``(element, k)`` tuple …); ``objects``: per object either a numeric (dim, n) array — a static
    object — or a callable ``key -> (dim, n)`` array of numbers/expressions — a moving object;
    ``pairs``: the pairs (i, j) to model, default every i < j with at least one moving object;
    ``separation``: ε_ij, one number or ``{(i, j): ε_ij}``; ``smoothing``: ε; ``slack``: the reference's
    equality-with-slack form (True) or an inequality (False); ``start``: ``"projection"``, ``"uniform"``
    or ``"zeros"``.  Returns the :class:`CollisionAvoidance` record (also appended to
    ``get_collision(block)``).  Raises :class:`CollisionError` on bad input.
    """
    if start not in STARTS:
        raise CollisionError(f"start={start!r} is not one of {', '.join(STARTS)}")
    if not (isinstance(smoothing, (int, float)) and smoothing > 0 and math.isfinite(smoothing)):
        raise CollisionError(
            f"smoothing ε = {smoothing!r} must be a finite number > 0 (it keeps sqrt(dᵀd + ε²) differentiable "
            "at d = 0; the reference uses 0.01)"
        )
    points = list(points)
    if not points:
        raise CollisionError("no discretisation points given")
    if len(set(points)) != len(points):
        raise CollisionError("the point keys must be distinct")
    if len(objects) < 2:
        raise CollisionError(f"collision avoidance needs at least 2 objects, got {len(objects)}")
    names = [str(n) for n in names] if names is not None else [str(i) for i in range(len(objects))]
    if len(names) != len(objects):
        raise CollisionError(f"{len(names)} names for {len(objects)} objects")

    vertices, infos = _read_objects(objects, names, points)
    if pairs is None:
        pairs = [
            (i, j)
            for i in range(len(objects))
            for j in range(i + 1, len(objects))
            if not (infos[i].static and infos[j].static)
        ]
    pairs = _check_pairs(pairs, infos)
    eps = _separations(separation, pairs)
    _check_static_pairs(vertices, infos, points, eps)
    pair_infos = [
        PairInfo(p, i, j, infos[i].n_vertices, infos[j].n_vertices, eps[i, j]) for p, (i, j) in enumerate(pairs)
    ]
    if block.component(name) is not None:
        raise CollisionError(f"{block.name} already has a component {name!r}; pass another name=")
    b = pe.Block(concrete=True)
    block.add_component(name, b)
    record = CollisionAvoidance(b, infos, pair_infos, points, vertices, float(smoothing), bool(slack), start)
    _build(record)
    _start(record)
    add_record(block, record)
    return record


def _read_objects(
    objects: Sequence[Any], names: list[str], points: list[Hashable]
) -> tuple[list[dict[Hashable, np.ndarray]], list[ObjectInfo]]:
    vertices: list[dict[Hashable, np.ndarray]] = []
    infos: list[ObjectInfo] = []
    for spec, nm in zip(objects, names):
        what = f"object {nm}"
        if callable(spec):
            table = {}
            n = None
            for key in points:
                table[key] = vertex_array(spec(key), f"{what} at point {key}", n)
                n = table[key].shape[1]
                if table[key].shape[0] != next(iter(table.values())).shape[0]:
                    raise CollisionError(f"{what}: the number of rows changes between points")
            static = False  # a callable is a moving object, even where its variables are fixed
        else:
            V = vertex_array(spec, what, None)
            if not all(is_constant(e) for e in V.flat):
                raise CollisionError(
                    f"{what}: a static object's vertex matrix depends on variables; pass a callable "
                    "key -> vertices for a moving object"
                )
            table = {key: V for key in points}
            static = True
        first = table[points[0]]
        values = numeric(first)
        if not np.isnan(values).any():
            try:
                check_vertices(values, f"{what} at point {points[0]}")
            except GeometryError as err:
                raise CollisionError(str(err)) from None
        vertices.append(table)
        infos.append(ObjectInfo(nm, static, first.shape[1], first.shape[0]))
    return vertices, infos


def _check_pairs(pairs: Sequence[tuple[int, int]], infos: list[ObjectInfo]) -> list[tuple[int, int]]:
    out = []
    for pair in pairs:
        i, j = as_pair(pair)
        if not (0 <= i < len(infos) and 0 <= j < len(infos)) or i == j:
            raise CollisionError(f"pair ({i}, {j}) must name two different objects among 0 … {len(infos) - 1}")
        i, j = min(i, j), max(i, j)
        if (i, j) in out:
            raise CollisionError(f"pair ({i}, {j}) is given twice")
        if infos[i].dim != infos[j].dim:
            raise CollisionError(
                f"pair ({infos[i].name}, {infos[j].name}): a {infos[i].dim}-D and a {infos[j].dim}-D vertex "
                "matrix; give both objects the same number of rows"
            )
        out.append((i, j))
    if not out:
        raise CollisionError("no pair to model (every pair of objects is static–static)")
    return out


def _check_static_pairs(
    vertices: list[dict[Hashable, np.ndarray]],
    infos: list[ObjectInfo],
    points: list[Hashable],
    eps: dict[tuple[int, int], float],
) -> None:
    """Static objects must not overlap; a modelled pair with constant vertices at a point (e.g. the fixed
    initial state) must already be ε_ij apart there, or the problem is infeasible."""
    key0 = points[0]
    for i in range(len(infos)):
        for j in range(i + 1, len(infos)):
            if infos[i].static and infos[j].static:
                dist = closest_points(numeric(vertices[i][key0]), numeric(vertices[j][key0])).distance
                if dist <= 1e-12:
                    raise CollisionError(
                        f"static objects {infos[i].name} and {infos[j].name} overlap (distance {dist:.3g}); "
                        "the scene is inconsistent — move or merge them"
                    )
    for (i, j), eps_ij in eps.items():
        if eps_ij is None:
            continue
        for key in points:
            Vi, Vj = vertices[i][key], vertices[j][key]
            if all(is_constant(e) for e in Vi.flat) and all(is_constant(e) for e in Vj.flat):
                dist = closest_points(numeric(Vi), numeric(Vj)).distance
                if dist < eps_ij * (1 - 1e-9):
                    raise CollisionError(
                        f"objects {infos[i].name} and {infos[j].name} are {dist:.6g} apart at point {key}, where "
                        f"their vertices are fixed, but the separation ε_ij is {eps_ij:g}: the problem is "
                        "infeasible (fix the initial state or leave that point out)"
                    )


def _build(record: CollisionAvoidance) -> None:
    """The block's components, in this order: index sets, variables, vertex and d expressions, rows."""
    _add_variables(record)
    coord, live = _add_distance(record)
    _add_rows(record, coord, live)


def _add_variables(record: CollisionAvoidance) -> None:
    b, pairs, points = record.block, record.pairs, record.points
    dim = record.objects[pairs[0].i].dim
    vertex_idx = [(*point_index(k), p.p, v) for k in points for p in pairs for v in range(p.n1 + p.n2)]
    side_idx = [(*point_index(k), p.p, s) for k in points for p in pairs for s in (0, 1)]
    pair_idx = [(*point_index(k), p.p) for k in points for p in pairs]
    sep_idx = [(*point_index(k), p.p) for k in points for p in pairs if p.separation is not None]
    b.alpha_index = pe.Set(initialize=vertex_idx, ordered=True, dimen=None)
    b.side_index = pe.Set(initialize=side_idx, ordered=True, dimen=None)
    b.pair_index = pe.Set(initialize=pair_idx, ordered=True, dimen=None)
    b.separation_index = pe.Set(initialize=sep_idx, ordered=True, dimen=None)
    b.dims = pe.RangeSet(0, dim - 1)
    b.alpha = pe.Var(b.alpha_index, domain=pe.NonNegativeReals, initialize=0.0)
    b.nu = pe.Var(b.alpha_index, domain=pe.NonNegativeReals, initialize=0.0)
    b.lam = pe.Var(b.side_index, initialize=0.0)
    if record.slack:
        b.slack = pe.Var(b.separation_index, domain=pe.NonNegativeReals, initialize=0.0)


def _add_distance(record: CollisionAvoidance) -> tuple[Callable[[int, Hashable, int, int], Any], dict]:
    """Named expressions ``vertex`` (moving coordinates) and ``d = V_i α¹ − V_j α²``; returns the coordinate
    lookup ``coord(obj, key, c, v)`` and, per (point, pair), the coordinates in which d is not identically 0."""
    b, pairs, points = record.block, record.pairs, record.points
    dim = record.objects[pairs[0].i].dim
    # named expressions for moving vertex coordinates: shared by d and the stationarity rows of every pair
    coord_idx, coord_expr = [], {}
    for obj, table in enumerate(record.vertices):
        if record.objects[obj].static:
            continue
        for k in points:
            V = table[k]
            for (c, v), entry in np.ndenumerate(V):
                if not isinstance(entry, float):
                    index = (*point_index(k), obj, c, v)
                    coord_idx.append(index)
                    coord_expr[index] = entry
    b.coord_index = pe.Set(initialize=coord_idx, dimen=None, ordered=True)
    b.vertex = pe.Expression(b.coord_index, rule=lambda blk, *i: coord_expr[i])

    def coord(obj: int, key: Hashable, c: int, v: int) -> Any:
        entry = record.vertices[obj][key][c, v]
        return entry if isinstance(entry, float) else b.vertex[(*point_index(key), obj, c, v)]

    d_expr = {}
    for key in points:
        for pair in pairs:
            for c in range(dim):
                terms = []
                for v in range(pair.n1):
                    a = coord(pair.i, key, c, v)
                    if not (isinstance(a, float) and a == 0.0):
                        terms.append(a * b.alpha[(*point_index(key), pair.p, v)])
                for v in range(pair.n2):
                    a = coord(pair.j, key, c, v)
                    if not (isinstance(a, float) and a == 0.0):
                        terms.append(-a * b.alpha[(*point_index(key), pair.p, pair.n1 + v)])
                d_expr[(*point_index(key), pair.p, c)] = sum(terms) if terms else 0.0
    d_idx = list(d_expr)
    b.d_index = pe.Set(initialize=d_idx, dimen=None, ordered=True)
    b.d = pe.Expression(b.d_index, rule=lambda blk, *i: d_expr[i])
    # coordinates in which d is identically 0 (the z-row of planar scenes) drop out of every row
    live = {
        (*point_index(key), pair.p): [
            c for c in range(dim) if not _is_zero(d_expr[(*point_index(key), pair.p, c)])
        ]
        for key in points
        for pair in pairs
    }
    return coord, live


def _add_rows(record: CollisionAvoidance, coord: Callable, live: dict) -> None:
    """Stationarity, simplex and separation rows and the α ⟂ ν pairs (module docstring)."""
    b = record.block
    by_p = {pair.p: pair for pair in record.pairs}

    def stationarity(blk, *index):
        *key, p, v = index
        pair = by_p[p]
        kk = _unkey(key)
        if v < pair.n1:
            obj, col, sign, side = pair.i, v, 1.0, 0
        else:
            obj, col, sign, side = pair.j, v - pair.n1, -1.0, 1
        grad = sum(coord(obj, kk, c, col) * b.d[(*key, p, c)] for c in live[(*key, p)])
        return sign * grad - b.nu[index] + b.lam[(*key, p, side)] == 0

    def simplex(blk, *index):
        *key, p, side = index
        pair = by_p[p]
        rng = range(pair.n1) if side == 0 else range(pair.n1, pair.n1 + pair.n2)
        return sum(b.alpha[(*key, p, v)] for v in rng) == 1

    eps2 = record.smoothing**2

    def separation(blk, *index):
        *key, p = index
        sq = sum(b.d[(*key, p, c)] ** 2 for c in live[(*key, p)])
        bound = math.sqrt(by_p[p].separation ** 2 + eps2)
        if record.slack:
            return pe.sqrt(sq + eps2) - bound - b.slack[index] == 0
        return pe.sqrt(sq + eps2) - bound >= 0

    b.stationarity = pe.Constraint(b.alpha_index, rule=stationarity)
    b.simplex = pe.Constraint(b.side_index, rule=simplex)
    b.separation = pe.Constraint(b.separation_index, rule=separation)
    b.cc = Complementarity(b.alpha_index, rule=lambda blk, *i: complements(b.alpha[i] >= 0, b.nu[i] >= 0))


def _unkey(key: list) -> Hashable:
    return key[0] if len(key) == 1 else tuple(key)


def _is_zero(expr: Any) -> bool:
    return isinstance(expr, (int, float)) and expr == 0


def _start(record: CollisionAvoidance) -> None:
    """Start values (module docstring)."""
    b = record.block
    if record.start == "zeros":
        return
    eps2 = record.smoothing**2
    missing = 0
    for key in record.points:
        k = point_index(key)
        for pair in record.pairs:
            Vi = record.vertex_values(pair.i, key)
            Vj = record.vertex_values(pair.j, key)
            if np.isnan(Vi).any() or np.isnan(Vj).any():
                missing += 1
                a1, a2 = np.full(pair.n1, 1 / pair.n1), np.full(pair.n2, 1 / pair.n2)
                nu1, nu2, l1, l2 = np.zeros(pair.n1), np.zeros(pair.n2), 0.0, 0.0
                dist = 0.0
            else:
                if record.start == "projection":
                    cp = closest_points(Vi, Vj)
                    a1, a2 = cp.alpha1, cp.alpha2
                else:
                    a1, a2 = np.full(pair.n1, 1 / pair.n1), np.full(pair.n2, 1 / pair.n2)
                nu1, nu2, l1, l2 = kkt_multipliers(Vi, Vj, a1, a2)
                dist = float(np.linalg.norm(Vi @ a1 - Vj @ a2))
            for v in range(pair.n1):
                b.alpha[(*k, pair.p, v)].set_value(float(a1[v]))
                b.nu[(*k, pair.p, v)].set_value(float(nu1[v]))
            for v in range(pair.n2):
                b.alpha[(*k, pair.p, pair.n1 + v)].set_value(float(a2[v]))
                b.nu[(*k, pair.p, pair.n1 + v)].set_value(float(nu2[v]))
            b.lam[(*k, pair.p, 0)].set_value(l1)
            b.lam[(*k, pair.p, 1)].set_value(l2)
            if record.slack and pair.separation is not None:
                gap = math.sqrt(dist**2 + eps2) - math.sqrt(pair.separation**2 + eps2)
                b.slack[(*k, pair.p)].set_value(max(gap, 0.0))
    if missing:
        record.start_notes.append(
            f"{missing} (point, pair) blocks had variables without values; started them at uniform α, ν = λ = 0"
        )
