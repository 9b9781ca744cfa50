"""Collision avoidance between convex polytopes, ``robocop.collision``: the adapters around the KKT core.

The core, :func:`~pyomo_robocop.transform.collision_blocks.add_collision_blocks` (block, point keys,
objects), states the closest-point KKT conditions of every pair at every point
(:mod:`~pyomo_robocop.transform.collision_blocks` has the rows and sizes).  Two thin adapters say where:

* ``TransformationFactory("robocop.collision").apply_to(m, objects=[...])`` — at the points of a discretised
  pyomo.dae ``ContinuousSet`` of any model; a moving object is a rule ``(m, t) -> (dim, n)`` vertex matrix;
* :func:`add_user_objects` — a PyRoboCOP user class (``get_objects_info``, ``get_object_vertices``, read by
  :func:`pyomo_robocop.problem.read_objects_info`) at every collocation point of a
  :class:`~pyomo_robocop.model.transcription.Transcription` (``pyomo_robocop.transcribe`` calls it).

What was added is a :class:`~pyomo_robocop.transform.collision_records.CollisionAvoidance` record in the
private data of the block: :func:`get_collision` returns them.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Mapping
from typing import Any

import numpy as np
import pyomo.environ as pe
from pyomo.common.config import Bool, ConfigDict, In, IsInstance, ListOf, PositiveFloat
from pyomo.common.modeling import unique_component_name
from pyomo.core.base.transformation import Transformation, TransformationFactory
from pyomo.dae import ContinuousSet

from pyomo_robocop.model.symbolic import wrap_array
from pyomo_robocop.model.time_sets import only_continuous_set
from pyomo_robocop.problem import ProblemError, object_vertices, read_objects_info
from pyomo_robocop.transform.collision_blocks import (
    DEFAULT_SEPARATION,
    DEFAULT_SMOOTHING,
    STARTS,
    CollisionError,
    add_collision_blocks,
    as_pair,
    checked_separation,
    is_constant,
    vertex_array,
)
from pyomo_robocop.transform.collision_records import (
    CollisionAvoidance,
    ObjectInfo,
    PairInfo,
    get_collision,
    point_index,
)
from pyomo_robocop.transform.config import config_from_table

__all__ = [
    "CollisionAvoidance",
    "CollisionAvoidanceTransformation",
    "CollisionError",
    "ObjectInfo",
    "PairInfo",
    "add_collision_blocks",
    "add_user_objects",
    "element_of",
    "get_collision",
]


# -- PyRoboCOP user classes ---------------------------------------------------------------------------------
def add_user_objects(
    tr: Any,
    *,
    separation: float | Mapping[tuple[int, int], float] = DEFAULT_SEPARATION,
    smoothing: float = DEFAULT_SMOOTHING,
    slack: bool = True,
    start: str = "projection",
    name: str = "collision",
) -> CollisionAvoidance:
    """Collision blocks from a PyRoboCOP user class, at every collocation point of ``tr``.

    Reads ``get_objects_info()`` and calls ``get_object_vertices(verts, ind, x, xdot, y, u)`` with a
    preallocated 3 × n_vertices[ind] object array ``verts`` (zeros) and the point's variables (the user's
    own y), for every pair i < j with at least one dynamic object (spec §4).  Options as for
    :func:`add_collision_blocks`.  Returns the record; the block is ``tr.block.<name>``.  Raises
    :class:`~pyomo_robocop.problem.ProblemError` for a malformed class or scene.
    """
    problem = tr.problem
    n, dynamic, counts = read_objects_info(problem)
    points = tr.collocation_points
    by_key = {pt.key: pt for pt in points}

    def vertices_at(ind: int) -> Callable[[Hashable], np.ndarray]:
        def call(key: Hashable) -> np.ndarray:
            pt = by_key[key]
            x, xdot, y, u = (wrap_array(v) for v in tr.point_vars(pt))
            return object_vertices(problem, ind, counts[ind], x, xdot, y, u, f"t={tr.collocation_time(pt):g}")

        return call

    objects = [
        vertices_at(ind) if dynamic[ind] else _static_object(vertices_at(ind), ind, counts[ind], points)
        for ind in range(n)
    ]
    try:
        return add_collision_blocks(
            tr.block,
            [pt.key for pt in points],
            objects,
            separation=separation,
            smoothing=smoothing,
            slack=slack,
            start=start,
            name=name,
        )
    except CollisionError as err:
        raise ProblemError(f"collision avoidance: {err}") from None


def _static_object(vertices_at: Callable[[Hashable], np.ndarray], ind: int, n: int, points: list) -> np.ndarray:
    """The vertex matrix of an object declared static, read at the first point and checked constant."""
    try:
        V = vertex_array(vertices_at(points[0].key), f"get_object_vertices(ind={ind})", n)
    except CollisionError as err:
        raise ProblemError(str(err)) from None
    if not all(is_constant(e) for e in V.flat):
        raise ProblemError(
            f"object {ind} is declared static in get_objects_info() but its vertices depend on variables; "
            "declare it dynamic"
        )
    return V


def element_of(tr: Any) -> Callable[[Any], int]:
    """``cdata -> finite element`` for every Complementarity of a transcription whose index starts with
    the point key (``tr.block.cc`` and the collision blocks): use as ``group_by`` of ``scholtes_sum`` to sum
    *all* pairs of an element in one row, as PyRoboCOP's compl = 1 does."""
    if tr.method == "direct":
        return lambda cdata: int(point_index(cdata.index())[0])
    element = {pt.key: min(pt.element, tr.sizes.T - 1) for pt in tr.points}
    return lambda cdata: element[point_index(cdata.index())[0]]


# -- option domains (a bad option fails at apply_to, naming the option) ------------------------------------
def _pairs(value: Any) -> list[tuple[int, int]]:
    return [as_pair(pair) for pair in value]


def _separation(value: Any) -> float | dict[tuple[int, int], float]:
    if isinstance(value, Mapping):
        return {as_pair(pair): checked_separation(eps, pair) for pair, eps in value.items()}
    return checked_separation(value, "(every pair)")


def _points(value: Any) -> str | list[float]:
    if isinstance(value, str):
        if value not in ("all", "exclude_first"):
            raise CollisionError(f"points={value!r}: use 'all', 'exclude_first' or a list of times")
        return value
    return [float(t) for t in value]


#: (name, default, domain, description) of every option of robocop.collision
OPTIONS = (
    ("objects", None, list, "Per object: a numeric (dim, n) vertex array (static) or a rule (model, t) -> array"),
    ("pairs", None, _pairs, "Pairs (i, j); default all with a moving object"),
    ("separation", DEFAULT_SEPARATION, _separation, "ε_ij > 0: a number or a dict {(i, j): ε_ij}"),
    ("smoothing", DEFAULT_SMOOTHING, PositiveFloat, "ε of sqrt(dᵀd + ε²)"),
    ("slack", True, Bool, "separation as equality with slack"),
    ("start", "projection", In(STARTS), "start values"),
    ("time", None, IsInstance(ContinuousSet), "the ContinuousSet (default: the model's only one)"),
    (
        "points",
        "all",
        _points,
        "'all' points of the ContinuousSet, 'exclude_first' (e.g. a fixed initial state), or a list of its values",
    ),
    ("names", None, ListOf(str), "object names for messages and reports"),
    ("block_name", "collision", str, "name of the new block (made unique if it is taken)"),
)


def _config() -> ConfigDict:
    return config_from_table("robocop.collision", OPTIONS)


# -- the transformation -----------------------------------------------------------------------------------
@TransformationFactory.register(
    "robocop.collision",
    doc="Add polytope closest-point KKT blocks (collision avoidance) at the points of a discretised ContinuousSet",
)
class CollisionAvoidanceTransformation(Transformation):
    """``TransformationFactory("robocop.collision").apply_to(m, objects=[V_static, rule], separation=0.02)``.

    ``rule(m, t)`` returns the (dim, n) vertex matrix of a moving object at time ``t`` (numbers and
    Pyomo expressions of ``m``'s variables at t).  The model must already be discretised (pyomo.dae).
    The record is ``get_collision(m)[-1]``; the block is ``block_name``, or a unique variant of it when
    ``m`` already has a component of that name.
    """

    CONFIG = _config()

    def _apply_to(self, model: pe.Block, **kwds: Any) -> None:
        config = self.CONFIG(kwds.pop("options", {}))
        config.set_value(kwds)
        if not config.objects:
            raise CollisionError("robocop.collision needs objects=[...] (vertex arrays or rules (model, t))")
        time_set = _time_set(model, config.time)
        objects = [(lambda rule: lambda t: rule(model, t))(o) if callable(o) else o for o in config.objects]
        add_collision_blocks(
            model,
            _chosen_points(time_set, config.points),
            objects,
            config.pairs,
            separation=config.separation,
            smoothing=config.smoothing,
            slack=config.slack,
            start=config.start,
            names=config.names,
            name=unique_component_name(model, config.block_name),
        )


def _time_set(model: pe.Block, time_set: ContinuousSet | None) -> ContinuousSet:
    """The ContinuousSet the blocks go on (the model's only one by default); it must be discretised."""
    if time_set is None:
        time_set = only_continuous_set(model, CollisionError, "time")
    if not time_set.get_discretization_info():
        raise CollisionError(
            f"{time_set.name} is not discretised: apply dae.collocation or dae.finite_difference first (the "
            "blocks are added at the discretisation points)"
        )
    return time_set


def _chosen_points(time_set: ContinuousSet, points: str | list[float]) -> list[float]:
    values = list(time_set)
    if points == "all":
        return values
    if points == "exclude_first":
        return values[1:]
    chosen = []
    for t in points:
        near = time_set.find_nearest_index(t, tolerance=1e-9)
        if near is None:
            raise CollisionError(f"point {t} is not a point of {time_set.name}")
        chosen.append(time_set.at(near))
    return chosen
