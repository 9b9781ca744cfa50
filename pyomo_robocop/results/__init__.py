"""Results: trajectories as DataFrames, plots, disk IO."""

from pyomo_robocop.results.result import Result

__all__ = ["Result"]
