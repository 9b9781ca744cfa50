"""The cases of a sweep: one parameter dict each, a stable key per case, and an order for warm starts.

A case is a dict of keyword arguments for the user's ``make_problem(**case)``.  Its key is a hash of its
canonical JSON (sorted keys, numbers as Python numbers), so a re-run with the same cases finds the ones an
output file already holds.  For warm starts the cases are put in a nearest-neighbour order over their numeric
parameters (each standardised by its spread) and cut into contiguous chunks: one chunk is one task, solved in
order in one worker, each case seeded from the previous one's solution.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Iterable, Mapping
from numbers import Number
from typing import Any

import numpy as np
import pandas as pd

from pyomo_robocop.errors import RobocopError


class SweepError(RobocopError, ValueError):
    """Bad input to :func:`~pyomo_robocop.batch.solve_many`; the message names the entry."""


def as_cases(cases: Any) -> list[dict[str, Any]]:
    """``cases`` (a DataFrame, one row a case, or an iterable of mappings) as a list of plain dicts."""
    if isinstance(cases, pd.DataFrame):
        rows = [{str(k): _plain(v) for k, v in row.items()} for _, row in cases.iterrows()]
    elif isinstance(cases, (str, bytes)) or not isinstance(cases, Iterable):
        raise SweepError(f"cases must be a DataFrame or a sequence of dicts, got {type(cases).__name__}")
    else:
        rows = []
        for i, case in enumerate(cases):
            if not isinstance(case, Mapping):
                raise SweepError(f"cases[{i}] = {case!r} is not a dict of make_problem's keyword arguments")
            bad = [k for k in case if not isinstance(k, str) or not k.isidentifier()]
            if bad:
                raise SweepError(f"cases[{i}]: keys {bad} are not keyword-argument names")
            rows.append({k: _plain(v) for k, v in case.items()})
    if not rows:
        raise SweepError("cases is empty: nothing to solve")
    keys = [case_key(c) for c in rows]
    seen: dict[str, int] = {}
    for i, key in enumerate(keys):
        if key in seen:
            raise SweepError(f"cases[{i}] repeats cases[{seen[key]}] ({rows[i]}); each case is solved once")
        seen[key] = i
    return rows


def _plain(value: Any) -> Any:
    """numpy scalars as Python numbers (so keys, tables and pickles do not depend on the dtype)."""
    if isinstance(value, np.generic):
        return value.item()
    return value


def case_key(case: Mapping[str, Any]) -> str:
    """A stable 16-hex-digit key of ``case`` (the same dict gives the same key in every process and run)."""
    try:
        text = json.dumps(case, sort_keys=True, allow_nan=True, default=repr)
    except TypeError as err:
        raise SweepError(f"case {case!r} cannot be keyed: {err}") from None
    return hashlib.sha1(text.encode()).hexdigest()[:16]


def neighbour_order(cases: list[dict[str, Any]]) -> list[int]:
    """Indices of ``cases`` in a greedy nearest-neighbour path over their numeric parameters (standardised),
    starting from the first case; non-numeric parameters must match exactly to count as near (else +∞)."""
    numeric = [k for k in cases[0] if all(_is_number(c.get(k)) for c in cases)]
    if not numeric:
        return list(range(len(cases)))
    points = np.array([[float(c[k]) for k in numeric] for c in cases])
    spread = points.std(axis=0)
    points = points / np.where(spread > 0, spread, 1.0)
    other = [tuple(sorted((k, repr(v)) for k, v in c.items() if k not in numeric)) for c in cases]
    order, left = [0], set(range(1, len(cases)))
    while left:
        here = order[-1]
        candidates = sorted(left)
        distances = np.linalg.norm(points[candidates] - points[here], axis=1)
        distances += np.array([0.0 if other[j] == other[here] else math.inf for j in candidates])
        nxt = candidates[int(np.argmin(distances))]
        order.append(nxt)
        left.remove(nxt)
    return order


def _is_number(value: Any) -> bool:
    return isinstance(value, Number) and not isinstance(value, bool) and math.isfinite(float(value))


def chunks(order: list[int], n_chunks: int) -> list[list[int]]:
    """``order`` cut into ``n_chunks`` contiguous pieces of (nearly) equal length, none empty."""
    n_chunks = max(1, min(n_chunks, len(order)))
    bounds = np.linspace(0, len(order), n_chunks + 1).round().astype(int)
    return [order[a:b] for a, b in zip(bounds[:-1], bounds[1:]) if b > a]
