"""Transformations of Pyomo models; importing this package registers them with TransformationFactory."""

from pyomo_robocop.transform.complementarity import (
    RELAXATIONS,
    ComplementarityError,
    ComplementarityRelaxation,
    get_relaxation,
    measure,
)

__all__ = ["RELAXATIONS", "ComplementarityError", "ComplementarityRelaxation", "get_relaxation", "measure"]
