"""Transformations of Pyomo models; importing this package registers them with TransformationFactory."""

from pyomo_robocop.transform.collision import (
    CollisionError,
    add_collision_blocks,
    add_user_objects,
    get_collision,
)
from pyomo_robocop.transform.compact import CompactError, CompactLayout, get_compact, restore_eliminated
from pyomo_robocop.transform.complementarity import (
    RELAXATIONS,
    ComplementarityError,
    ComplementarityRelaxation,
    get_relaxation,
    measure,
)
from pyomo_robocop.transform.dae_pairs import discretize
from pyomo_robocop.transform.fesd import Fesd, FesdError, FiniteElementsWithSwitchDetection, get_fesd
from pyomo_robocop.transform.mode_sequence import ModeSequence, ModeSequenceTransformation, get_mode_sequence

__all__ = [
    "CollisionError",
    "CompactError",
    "CompactLayout",
    "get_compact",
    "restore_eliminated",
    "RELAXATIONS",
    "discretize",
    "Fesd",
    "FesdError",
    "FiniteElementsWithSwitchDetection",
    "get_fesd",
    "add_collision_blocks",
    "add_user_objects",
    "get_collision",
    "ComplementarityError",
    "ComplementarityRelaxation",
    "ModeSequence",
    "ModeSequenceTransformation",
    "get_mode_sequence",
    "get_relaxation",
    "measure",
]
