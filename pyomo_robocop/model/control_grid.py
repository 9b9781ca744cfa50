"""Piecewise-constant controls on a grid coarser than the elements: ``hold_controls``.

A control held over ``m`` elements takes one value per *control interval* — elements ``[c·m, (c+1)·m)``,
the last interval shorter when ``m`` does not divide ``T`` — at every collocation point of the interval, as a
zero-order hold of a sampled controller does (nosnoc's control stages of several finite elements).  The rows
``u(p) = u(p₀)``, p₀ the interval's first collocation point, go on the block as ``control_hold``; everything
else (the grid, the dynamics, the Result's frames) stays as it was.
"""

from __future__ import annotations

from collections.abc import Mapping
from numbers import Integral
from typing import Any

import pyomo.environ as pe

from pyomo_robocop.problem import ProblemError


def hold_controls(tr: Any, elements: Mapping[int, int] | int) -> None:
    """Hold control ``j`` constant over ``elements[j]`` elements (an int: every control); 1 leaves it free."""
    n_u = tr.sizes.n_u
    holds = dict(elements) if isinstance(elements, Mapping) else {j: elements for j in range(n_u)}
    names = tr.data.names["u"]
    for j, m in holds.items():
        if not (isinstance(j, Integral) and 0 <= j < n_u):
            raise ProblemError(f"hold_controls: {j!r} is not a control index (0 … {n_u - 1})")
        if isinstance(m, bool) or not isinstance(m, Integral) or m < 1:
            raise ProblemError(f"hold_controls: {names[j]!r} held over {m!r} elements; give an integer ≥ 1")
    if tr.block.component("control_hold") is not None:
        raise ProblemError("hold_controls: this transcription's controls are already held (control_hold exists)")
    first: dict[tuple[int, int], Any] = {}
    rows = []
    for pt in tr.collocation_points:
        controls = tr.point_vars(pt)[3]
        for j, m in holds.items():
            if m == 1:
                continue
            interval = (j, min(pt.element, tr.sizes.T - 1) // m)
            if interval not in first:
                first[interval] = controls[j]
            else:
                rows.append((controls[j], first[interval]))
    if rows:
        tr.block.control_hold = pe.Constraint(range(len(rows)), rule=lambda b, i: rows[i][0] == rows[i][1])
