"""Transformations of Pyomo models; importing this package registers them with TransformationFactory."""

from pyomo_robocop.transform.complementarity import (
    RELAXATIONS,
    ComplementarityError,
    ComplementarityRelaxation,
    get_relaxation,
    measure,
)
from pyomo_robocop.transform.mode_sequence import ModeSequence, ModeSequenceTransformation, get_mode_sequence

__all__ = [
    "RELAXATIONS",
    "ComplementarityError",
    "ComplementarityRelaxation",
    "ModeSequence",
    "ModeSequenceTransformation",
    "get_mode_sequence",
    "get_relaxation",
    "measure",
]
