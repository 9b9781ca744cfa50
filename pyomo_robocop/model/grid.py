"""The element grid a transcription was built on (scheme, points per element, nominal element boundaries), kept
in the block's Pyomo private data so that a transformation can read it from the model alone (``robocop.fesd``
on the direct layout, whose rows carry the element widths only as constants); and, for a time-scaled model (a
free final time: t = t_f·τ), the variable t_f that scales its time."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pyomo.environ as pe


@dataclass(frozen=True)
class ElementGrid:
    """``scheme`` ("radau", "legendre", "implicit_euler", "explicit_euler"), ``ncp`` points per element,
    ``times`` the nominal boundaries t_0 … t_T (the model's own time unit: τ for a free final time)."""

    scheme: str
    ncp: int
    times: np.ndarray


class _GridData:
    def __init__(self) -> None:
        self.grid: ElementGrid | None = None
        self.time_scale: Any = None


pe.Block.register_private_data_initializer(_GridData)


def set_element_grid(block: pe.Block, scheme: str, ncp: int, times: np.ndarray) -> None:
    block.private_data().grid = ElementGrid(scheme, int(ncp), np.asarray(times, dtype=float).copy())


def element_grid(block: pe.Block) -> ElementGrid | None:
    """The grid :func:`set_element_grid` recorded on ``block``, or None."""
    return block.private_data().grid


def set_time_scale(block: pe.Block, var: Any) -> None:
    """Record ``var`` (a scalar Var, t_f) as the scale of ``block``'s time: physical time = t_f·τ."""
    block.private_data().time_scale = var


def time_scale(block: pe.Block) -> Any:
    """The variable :func:`set_time_scale` recorded on ``block`` (t_f of a free final time), or None."""
    return block.private_data().time_scale
