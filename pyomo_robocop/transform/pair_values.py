"""The measured pairs' residuals in one pass (:func:`~pyomo_robocop.transform.complementarity.measure`).

:func:`layout` reads the measured pairs once into :class:`MeasuredSides`: the sides that are variables (every
side of a transcribed model's pairs) are read at each measurement in one pass over their stored values, any
other side is evaluated as before (``pe.value``); :func:`pair_residuals` then computes every pair's
min-residual and product with numpy, in the same floating-point operations as the pair-by-pair formulas
(so the same numbers, NaN where a side has no value included): for a pair ``|min(G, H)|`` and ``|G·H|``,
for a boxed pair ``|v - mid(lo, hi, v - g)|`` and ``(v - lo)·max(g, 0) + (hi - v)·max(-g, 0)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import repeat
from typing import Any

import numpy as np
import pyomo.environ as pe
from pyomo.core.base.var import VarData

from pyomo_robocop._pyomo_compat import stored_values


@dataclass
class MeasuredSides:
    """The sides of ``n`` measured pairs (``G`` of each pair, then ``H``), laid out for one pass:
    ``variables`` the sides that are variables, at ``at_variables`` in that order; ``others`` (position,
    expression) for the rest; ``boxed`` the positions of boxed pairs, ``lo``/``hi`` their bounds."""

    n: int
    names: list[str]
    variables: list
    at_variables: np.ndarray
    others: list[tuple[int, Any]]
    boxed: np.ndarray
    lo: np.ndarray
    hi: np.ndarray


def layout(measured: list) -> MeasuredSides:
    """``measured`` (:class:`~pyomo_robocop.transform.complementarity_pairs.MeasuredPair` list) laid out."""
    sides = [p.G for p in measured] + [p.H for p in measured]
    on_var = [isinstance(side, VarData) for side in sides]
    boxed = [i for i, p in enumerate(measured) if p.kind != "pair"]
    return MeasuredSides(
        n=len(measured),
        names=[p.name for p in measured],
        variables=[side for side, var in zip(sides, on_var) if var],
        at_variables=np.flatnonzero(on_var),
        others=[(i, side) for i, (side, var) in enumerate(zip(sides, on_var)) if not var],
        boxed=np.array(boxed, dtype=int),
        lo=np.array([measured[i].lo for i in boxed], dtype=float),
        hi=np.array([measured[i].hi for i in boxed], dtype=float),
    )


def side_values(sides: MeasuredSides) -> np.ndarray:
    """Every side's value at the model's current point (G of each pair, then H; NaN where undefined)."""
    values = np.array(stored_values(sides.variables), dtype=float)
    if not sides.others:
        return values
    out = np.empty(2 * sides.n)
    out[sides.at_variables] = values
    for i, expr in sides.others:
        out[i] = _value(expr)
    return out


def positions(sides: MeasuredSides, index: dict[int, int]) -> np.ndarray | None:
    """Where each side (G of each pair, then H) is in a vector of variable values — ``index`` maps
    ``id(variable)`` to its position there (a solver's point in its file's order, say); None when a side is
    not a variable, or not in that vector."""
    if sides.others:
        return None
    at = np.fromiter(map(index.get, map(id, sides.variables), repeat(-1)), np.int64, len(sides.variables))
    return None if (at < 0).any() else at


def pair_residuals(
    sides: MeasuredSides, values: np.ndarray | None = None
) -> tuple[float, float, list[tuple[str, float, float, float, float]]]:
    """(max min-residual, max product, one (name, G, H, min-residual, product) tuple per pair); both maxima
    are inf when some pair's residual is NaN, both 0 without pairs.  ``values``: the sides' values (G of each
    pair, then H) when the caller has them, else they are read from the model."""
    if not sides.n:
        return 0.0, 0.0, []
    values = side_values(sides) if values is None else np.asarray(values, dtype=float)
    G, H = values[: sides.n], values[sides.n :]
    with np.errstate(all="ignore"):  # inf and NaN propagate as in Python's float arithmetic
        rmin = np.abs(np.where(H < G, H, G))  # min(G, H): G unless H < G
        prod = np.abs(G * H)
        if len(sides.boxed):
            v, g, lo, hi = G[sides.boxed], H[sides.boxed], sides.lo, sides.hi
            mid = v - g
            mid = np.where(mid > lo, mid, lo)  # max(lo, v - g)
            mid = np.where(hi < mid, hi, mid)  # min(., hi)
            rmin[sides.boxed] = np.abs(v - mid)
            up, down = np.where(0.0 > g, 0.0, g), np.where(0.0 > -g, 0.0, -g)  # max(g, 0), max(-g, 0)
            prod[sides.boxed] = np.abs((v - lo) * up + (hi - v) * down)
    rows = list(zip(sides.names, G.tolist(), H.tolist(), rmin.tolist(), prod.tolist()))
    if np.isnan(rmin).any() or np.isnan(prod).any():
        return math.inf, math.inf, rows
    return float(rmin.max()), float(prod.max()), rows


def _value(expr: Any) -> float:
    value = pe.value(expr, exception=False)
    return math.nan if value is None else float(value)
