"""The value segments of a text ``.nl`` file, line by line as Pyomo's NL writer formats them.

Helpers of :class:`~pyomo_robocop.solve.nl_cache.NlCache` ("Writing .nl files", D. M. Gay): the ``r`` and ``b``
lines of a row's or variable's bounds and back, and the rows whose constant follows the relaxation parameter δ.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pyomo.environ as pe
from pyomo.core.expr import NegationExpression, ProductExpression, SumExpression
from pyomo.core.expr.numvalue import native_numeric_types


class Changed(Exception):
    """Something other than values changed since the cached write: write the whole file."""


def bound_line(lb: Any, ub: Any, const: float | None = None) -> str:
    """One ``r`` line for a row ``lb ≤ body + const ≤ ub`` (or, with ``const`` None, one ``b`` line for a
    variable ``lb ≤ v ≤ ub``), as the writer emits it: type code, then the finite bounds."""
    if const is not None:
        lb = None if lb is None else lb - const
        ub = None if ub is None else ub - const
    if lb == ub:
        return "3" if lb is None else f"4 {lb!s}"
    if lb is None:
        return f"1 {ub!s}"
    if ub is None:
        return f"2 {lb!s}"
    return f"0 {lb!s} {ub!s}"


def line_bounds(line: str) -> tuple[float, float]:
    """(lower, upper) of one ``r`` line, ±inf for none (the inverse of :func:`bound_line`)."""
    parts = line.split()
    kind = parts[0]
    if kind == "0":
        return float(parts[1]), float(parts[2])
    if kind == "1":
        return -math.inf, float(parts[1])
    if kind == "2":
        return float(parts[1]), math.inf
    if kind == "3":
        return -math.inf, math.inf
    if kind == "4":
        return float(parts[1]), float(parts[1])
    raise Changed(f"a row of bound type {kind} (a complementarity row)")


def skip_lines(text: str, pos: int, n: int) -> int:
    for _ in range(n):
        pos = text.index("\n", pos) + 1
    return pos


class BoundRow:
    """A row whose constant — and so its ``r`` line — follows δ.

    The writer's constant of a sum is the running sum, in argument order, of its arguments' constants
    (``AMPLRepn.append``).  The relaxation's products contribute none (``Relaxation.delta_in_bounds``), so
    the constant is the sum of the constant arguments (``-δ``, ``-n·δ``), evaluated without walking the
    products; a row whose body is not a sum is walked by the writer's visitor at every write.  The cached
    write's re-rendering checks the result against the writer's own lines.
    """

    def __init__(self, index: int, con: Any):
        self.index, self.con = index, con
        lb, body, ub = con.to_bounded_expression()
        constant = all(b is None or b.__class__ in native_numeric_types for b in (lb, ub))
        self.bounds = con.to_bounded_expression(True)[::2] if constant else None
        self.terms = None
        if isinstance(body, SumExpression):
            self.terms = [
                a for a in body.args if a.__class__ in native_numeric_types or not a.is_potentially_variable()
            ]

    def line(self, visitor: Any) -> str:
        """The row's ``r`` line at the current values."""
        return bound_line(*self._parts(visitor))

    def bounds_now(self, visitor: Any) -> tuple[str, float, float]:
        """(the ``r`` line's type code, lower, upper) at the current values, as numbers (±inf for none) —
        the numbers :meth:`line` writes, without the text."""
        lb, ub, const = self._parts(visitor)
        lb = None if lb is None else lb - const
        ub = None if ub is None else ub - const
        kind = ("3" if lb is None else "4") if lb == ub else "1" if lb is None else "2" if ub is None else "0"
        return kind, -math.inf if lb is None else lb, math.inf if ub is None else ub

    def _parts(self, visitor: Any) -> tuple[Any, Any, float]:
        if self.terms is None:
            lb, body, ub = self.con.to_bounded_expression(True)
            return lb, ub, visitor.walk_expression((body, self.con, 0, 1)).const
        lb, ub = self.bounds or self.con.to_bounded_expression(True)[::2]
        return lb, ub, sum_values(self.terms)


def sum_values(terms: list) -> float:
    total = 0  # the writer's AMPLRepn starts its constant at 0 and adds in argument order
    for term in terms:
        total += constant_value(term)
    return total


def constant_value(term: Any) -> Any:
    """The value of a constant term (numbers, mutable Params, and their negations and products), as Pyomo's
    expression evaluation computes it (``-a``, ``a * b``) without its visitor; anything else by ``pe.value``."""
    cls = term.__class__
    if cls in native_numeric_types:
        return term
    if isinstance(term, NegationExpression):  # also NPV_NegationExpression, what -δ is
        return -constant_value(term.args[0])
    if isinstance(term, ProductExpression):  # also MonomialTermExpression and NPV_ProductExpression
        a, b = term.args
        return constant_value(a) * constant_value(b)
    if not term.is_expression_type():
        return term.value
    return pe.value(term)


class DeltaRows:
    """The rows of :class:`BoundRow` whose constant is one term ``-δ``, ``c·δ`` or ``-(c·δ)`` (the scholtes
    relaxations' rows; ``c`` a number) and whose bounds are numbers, as arrays: their bounds at a new δ in one
    pass, the very numbers :meth:`BoundRow.bounds_now` gives (``0 + term`` is the term; IEEE operations are
    the same in numpy), without the ~3 µs per row of evaluating each term.  :meth:`of` gives None when some
    row has another form."""

    def __init__(self, index: list[int], lb: list[float], ub: list[float], mult: list[float], negate: list[bool]):
        self.index = np.array(index, dtype=np.int64)
        self.lb, self.ub = np.array(lb, dtype=float), np.array(ub, dtype=float)
        self.mult, self.negate = np.array(mult, dtype=float), np.array(negate, dtype=bool)

    @classmethod
    def of(cls, rows: list[BoundRow], delta: Any) -> DeltaRows | None:
        index, lb, ub, mult, negate = [], [], [], [], []
        for row in rows:
            if row.bounds is None or row.terms is None or len(row.terms) != 1:
                return None
            form = _delta_term(row.terms[0], delta)
            if form is None:
                return None
            low, up = row.bounds
            index.append(row.index)
            lb.append(-math.inf if low is None else float(low))
            ub.append(math.inf if up is None else float(up))
            mult.append(form[0])
            negate.append(form[1])
        return cls(index, lb, ub, mult, negate)

    def bounds_at(self, delta: float) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) of the rows' ``r`` lines at ``delta`` (±inf for none)."""
        const = self.mult * delta
        const[self.negate] = -const[self.negate]
        return self.lb - const, self.ub - const


def _delta_term(term: Any, delta: Any) -> tuple[float, bool] | None:
    """(c, negated) when ``term`` is ``-δ`` (1, True), ``c·δ`` (c, False) or ``-(c·δ)`` (c, True)."""
    negated = isinstance(term, NegationExpression)
    inner = term.args[0] if negated else term
    if inner is delta:
        return (1.0, True) if negated else None
    if isinstance(inner, ProductExpression):
        c, p = inner.args
        if p is delta and c.__class__ in native_numeric_types:
            return float(c), negated
    return None
