"""Discretise a pyomo.dae model whose ``Complementarity`` conditions are indexed by a ``ContinuousSet``.

pyomo.dae's ``dae.collocation`` / ``dae.finite_difference`` refuse a pyomo.mpec ``Complementarity`` indexed by
the set they discretise ("... indexed by a ContinuousSet ... not currently supported"), yet that is how a
pyomo.dae user writes a contact: ``m.contact = Complementarity(m.t, rule=lambda m, t: complements(m.z[t] >= 0,
m.lam[t] >= 0))``.  :func:`discretize` applies the pyomo.dae transformation with those components set aside,
then places each again, from its own rule, at the discretisation points:

* ``pairs_at="collocation"`` (default): at every point of the discretised set but the first — with Radau
  ``ncp=1`` (or backward differences) exactly the points where the dynamics hold, PyRoboCOP's placement of
  pairs at its collocation points.  The first point is left out because nothing but the initial condition
  holds there (its algebraic values are free in pyomo.dae, and a fixed initial state would make the pair a
  constant).  With ``dae.collocation`` this needs ``ncp=1``: the package's rule for pairs (PyRoboCOP's
  ``ncolloc = 1``), because a pair at interior collocation points forces one polynomial piece to satisfy it
  at several points, where a contact switch inside an element cannot be represented; with ``ncp=1`` every
  point is an element boundary and the collocation point of its element.
* ``pairs_at="points"``: every point, the first included (as pyomo.dae places a ``Constraint``); also ``ncp=1``.
* ``pairs_at="element_boundaries"``: only at the finite-element boundaries but the first (any ``ncp``) — the
  pair holds where the elements meet, and between them only as far as the polynomials allow.

The component keeps its name and its indices (the other index sets stay); its time index is a new ordered
``Set`` of the chosen points (``<name>_points``).  Afterwards the model is ordinary: relax it with
``robocop.complementarity`` or solve it with ``SolverFactory("robocop.mpcc")``.
"""

from __future__ import annotations

from typing import Any

import pyomo.environ as pe
from pyomo.common.modeling import unique_component_name
from pyomo.dae import ContinuousSet
from pyomo.mpec import Complementarity

from pyomo_robocop._pyomo_compat import complementarity_rule
from pyomo_robocop.model.time_sets import only_continuous_set, set_position
from pyomo_robocop.transform.complementarity_pairs import ComplementarityError

PAIRS_AT = ("collocation", "points", "element_boundaries")
DAE_TRANSFORMATIONS = ("dae.collocation", "dae.finite_difference")


def _set_aside(model: pe.Block, time_set: ContinuousSet) -> list[dict[str, Any]]:
    """Remove every Complementarity indexed by ``time_set`` from its block; returns what rebuilds each."""
    kept = []
    for comp in list(model.component_objects(Complementarity, descend_into=True)):
        pos = set_position(comp, time_set)
        if pos is None:
            continue
        rule = complementarity_rule(comp)
        if rule is None:
            raise ComplementarityError(
                f"{comp.name} is indexed by {time_set.name} but has no rule=: write it with a rule, so that it "
                "can be placed at the discretisation points"
            )
        sets = list(comp.index_set().subsets())
        kept.append(
            {"name": comp.local_name, "block": comp.parent_block(), "rule": rule, "sets": sets, "pos": pos}
        )
    for item in kept:
        item["block"].del_component(item["name"])
    return kept


def _chosen_points(time_set: ContinuousSet, pairs_at: str) -> list[float]:
    if pairs_at == "points":
        return list(time_set)
    if pairs_at == "collocation":
        return list(time_set)[1:]
    return list(time_set.get_finite_elements())[1:]


def _place(item: dict[str, Any], points: list[float]) -> None:
    """Build the set-aside component again, its time index the chosen points."""
    block, name, rule, pos = item["block"], item["name"], item["rule"], item["pos"]
    points_set = pe.Set(initialize=points, ordered=True)
    block.add_component(unique_component_name(block, f"{name}_points"), points_set)
    sets = list(item["sets"])
    sets[pos] = points_set
    block.add_component(name, Complementarity(*sets, rule=lambda b, *index: rule(b, index)))


def discretize(
    model: pe.Block,
    transformation: str = "dae.collocation",
    *,
    wrt: ContinuousSet | None = None,
    pairs_at: str = "collocation",
    **options: Any,
) -> list[Any]:
    """Apply ``TransformationFactory(transformation).apply_to(model, wrt=wrt, **options)`` with the
    Complementarity components indexed by ``wrt`` placed afterwards at its points (module docstring).

    ``wrt``: the ContinuousSet (default: the model's only one); ``pairs_at``: ``"collocation"``,
    ``"points"`` or ``"element_boundaries"``; ``options``: the pyomo.dae transformation's (``nfe``,
    ``ncp``, ``scheme`` ...).
    Returns the new Complementarity components.  Raises :class:`ComplementarityError`, before anything
    changes, for pairs at every point with ``dae.collocation`` and ``ncp > 1``, or a component without a rule."""
    if transformation not in DAE_TRANSFORMATIONS:
        raise ComplementarityError(
            f"transformation={transformation!r}: use one of {', '.join(DAE_TRANSFORMATIONS)}"
        )
    if pairs_at not in PAIRS_AT:
        raise ComplementarityError(f"pairs_at={pairs_at!r}: use one of {', '.join(PAIRS_AT)}")
    if wrt is None:
        wrt = only_continuous_set(model, ComplementarityError, "wrt")
    ncp = int(options.get("ncp", 1))
    if transformation == "dae.collocation" and pairs_at != "element_boundaries" and ncp > 1:
        raise ComplementarityError(
            f"complementarity pairs at every point need ncp=1 (got ncp={ncp}): a pair at interior collocation "
            "points cannot represent a contact switch inside an element; use ncp=1, or pairs_at="
            "'element_boundaries'"
        )
    kept = _set_aside(model, wrt)
    pe.TransformationFactory(transformation).apply_to(model, wrt=wrt, **options)
    points = _chosen_points(wrt, pairs_at)
    for item in kept:
        _place(item, points)
    return [item["block"].component(item["name"]) for item in kept]
