"""Closed loops: a MuJoCo simulation as the plant (:mod:`~pyomo_robocop.control.plant`)."""

from pyomo_robocop.control.plant import MujocoPlant, PlantError

__all__ = ["MujocoPlant", "PlantError"]
