"""Closed loops: a MuJoCo simulation as the plant (:mod:`~pyomo_robocop.control.plant`) and model-predictive
control on one re-solved model (:mod:`~pyomo_robocop.control.mpc`)."""

from pyomo_robocop.control.mpc import MpcError, MpcResult, run_mpc
from pyomo_robocop.control.plant import MujocoPlant, PlantError

__all__ = ["MpcError", "MpcResult", "MujocoPlant", "PlantError", "run_mpc"]
