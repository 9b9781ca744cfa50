"""The time set of a pyomo.dae model, and where it sits in a component's index (shared by ``Result.from_model``,
``discretize`` and ``robocop.collision``)."""

from __future__ import annotations

from typing import Any

import pyomo.environ as pe
from pyomo.dae import ContinuousSet


def only_continuous_set(model: pe.Block, error: type[Exception], option: str) -> ContinuousSet:
    """The model's only ContinuousSet; ``error`` naming the keyword ``option`` that chooses one otherwise."""
    sets = list(model.component_objects(ContinuousSet, descend_into=True))
    if len(sets) != 1:
        names = ", ".join(s.name for s in sets) or "none"
        raise error(f"{model.name} has {len(sets)} ContinuousSets ({names}); pass {option}=<the ContinuousSet>")
    return sets[0]


def set_position(comp: Any, time_set: ContinuousSet) -> int | None:
    """Position of ``time_set`` among ``comp``'s index sets (``index_set().subsets()``); None if absent."""
    if not comp.is_indexed():
        return None
    return next((pos for pos, s in enumerate(comp.index_set().subsets()) if s is time_set), None)


def index_position(comp: Any, time_set: ContinuousSet) -> int | None:
    """Position of the time entry in ``comp``'s (flattened) index tuples; None if ``time_set`` is not an index."""
    if not comp.is_indexed():
        return None
    pos = 0
    for s in comp.index_set().subsets():
        if s is time_set:
            return pos
        pos += s.dimen if isinstance(s.dimen, int) else 1
    return None
