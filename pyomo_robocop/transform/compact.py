"""The direct layout without its defined copies: ``robocop.compact``.

The direct layout (:mod:`pyomo_robocop.model.transcription`) keeps the reference's NLP: the state derivatives
ẋ at the collocation points are variables with a linear row each (``deriv``: ẋ_{e,k} = (1/h_e)·Σ_j D_jk x_{e,j}),
an element's start state is a free copy of the previous element's end (``continuity``; the final state ``xf``
too), and a held control repeats its interval's first value at every point (``control_hold``).  All of them
are affine in other variables.  This transformation substitutes them into every other row, the objective and
the named expressions, and deactivates their rows, so Ipopt works on the NLP without them — for Radau with
held controls the size of nosnoc's integral form (the motor with friction on Radau 2: 2220 → 1230 variables,
1230 those of nosnoc; ``benchmarks/nonsmooth_layouts.py``)::

    tr = ocp.transcribe("radau", ncp=2)
    TransformationFactory("robocop.fesd").apply_to(tr.model, elements_per_group=2)   # if wanted: first
    TransformationFactory("robocop.compact").apply_to(tr.model)
    res = prc.solve_ocp_mpcc(tr)

The same trajectories are feasible and the objective is the same function, but Ipopt's path is not: its
regularisation, scaling and line search see other rows, so a nonconvex problem can take another number of
iterations and, with complementarity pairs, end at another local point (measured: the cart-pole with friction
on implicit Euler, Radau 2 and Radau 3 + FESD the same J, the motor with friction on Radau 2 0.8619 against
0.8544).  Each Ipopt iteration is cheaper (a smaller KKT system).  What the options keep:

* ``derivatives`` (True): ẋ by the collocation polynomial's derivative (the ``deriv`` rows);
* ``starts`` (True): an element's start state (and ``xf``) by the previous element's last state, where that
  start is a free copy — Radau, implicit and explicit Euler; Legendre's start states carry bounds and are kept.
  The final state's bounds move onto the last point (an empty intersection raises);
* ``holds`` (True): a held control by its interval's first value (the ``control_hold`` rows).

Apply it last: after ``robocop.fesd`` (which stretches ẋ and refuses a compacted model), before the δ loop.  The
eliminated variables stay in the model outside the NLP; :func:`restore_eliminated` (called by the δ loop when it
ends) gives them the values of their expressions, so results read them as before.  A complementarity condition
that reads an eliminated variable is refused (the transcription's pairs read algebraic variables only).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import pyomo.environ as pe
from pyomo.common.config import Bool
from pyomo.core.base.transformation import Transformation, TransformationFactory
from pyomo.core.expr.visitor import ExpressionReplacementVisitor, identify_variables
from pyomo.mpec import Complementarity
from pyomo.repn import generate_standard_repn

from pyomo_robocop._pyomo_compat import complementarity_arguments
from pyomo_robocop.errors import RobocopError
from pyomo_robocop.model.grid import element_grid
from pyomo_robocop.transform.complementarity import get_relaxation
from pyomo_robocop.transform.config import config_from_table

FREE_STARTS = ("radau", "implicit_euler", "explicit_euler")

CONFIG = config_from_table(
    "robocop.compact",
    [
        ("derivatives", True, Bool, "substitute ẋ at the collocation points (the deriv rows)"),
        ("starts", True, Bool, "substitute free element start states and xf (the continuity rows)"),
        ("holds", True, Bool, "substitute held controls by their interval's first value (control_hold)"),
    ],
)


class CompactError(RobocopError, ValueError):
    """robocop.compact cannot be applied to this model as it is; the message says why."""


@dataclass
class Compact:
    """What ``robocop.compact`` did: ``eliminated`` (variable, expression) pairs, ``rows`` the deactivated
    defining rows."""

    eliminated: list[tuple[Any, Any]] = field(default_factory=list)
    rows: list[Any] = field(default_factory=list)


class _PrivateData:
    def __init__(self) -> None:
        self.record: Compact | None = None


pe.Block.register_private_data_initializer(_PrivateData)


def get_compact(model: pe.Block) -> Compact | None:
    """The record of ``robocop.compact`` on ``model``, or None if it was not applied."""
    return model.private_data().record


def restore_eliminated(model: pe.Block) -> None:
    """Give every variable ``robocop.compact`` eliminated the value of its expression at the current point."""
    record = get_compact(model)
    for var, expr in record.eliminated if record else ():
        var.set_value(pe.value(expr, exception=False), skip_validation=True)


@TransformationFactory.register("robocop.compact", doc="Substitute the direct layout's defined copies (ẋ, starts)")
class CompactLayout(Transformation):
    """``robocop.compact`` (module docstring)."""

    CONFIG = CONFIG

    def _apply_to(self, model: pe.Block, **kwds: Any) -> None:
        try:
            config = self.CONFIG(kwds.pop("options", {}))
            config.set_value(kwds)
        except ValueError as err:
            raise CompactError(f"robocop.compact: {' '.join(str(err).split())}") from None
        ocp = model.component("ocp")
        grid = element_grid(ocp) if isinstance(ocp, pe.Block) else None
        if grid is None or ocp.component("deriv") is None:
            raise CompactError(f"robocop.compact needs the package's direct layout; {model.name} is not one")
        if get_compact(model) is not None:
            raise CompactError(f"robocop.compact was already applied to {model.name}")
        if get_relaxation(model) is not None:  # its measured pairs would read the eliminated variables' values
            raise CompactError(f"robocop.compact must come before robocop.complementarity, which {model.name} had")
        record, moves = Compact(), []
        starts = _starts(ocp, moves) if config.starts and grid.scheme in FREE_STARTS else {}
        holds = _defined(ocp.component("control_hold"), lambda row: row.expr.args[0]) if config.holds else {}
        sub = {**starts, **holds}
        if config.derivatives:
            defined = _defined(ocp.deriv, lambda row: ocp.dxdt[row.index()])
            # one visitor for all walks: building one costs more than walking a row
            visitor = ExpressionReplacementVisitor(substitute=sub, remove_named_expressions=False)
            sub.update({k: visitor.walk_expression(v) for k, v in defined.items()})
        _check_pairs(model, sub)  # before the model changes: a refused model stays as it was
        for _, last, lb, ub in moves:  # the final state's bounds onto the last point
            last.setlb(lb)
            last.setub(ub)
        _substitute(model, ocp, sub, record, config)
        model.private_data().record = record


def _defined(rows: Any, defined_var: Any) -> dict[int, Any]:
    """{id(var): its expression} solved from each active linear row of ``rows`` for ``defined_var(row)``."""
    out = {}
    for row in rows.values() if rows is not None else ():
        var = defined_var(row)
        if row.active and not var.fixed:
            out[id(var)] = _solve_for(row, var)
    return out


def _solve_for(row: Any, var: Any) -> Any:
    """The expression of ``var`` from the linear equality ``row`` (Σ c_j v_j + c = 0)."""
    repn = generate_standard_repn(row.body - (row.upper if row.upper is not None else 0.0), compute_values=True)
    coefs = {id(v): c for v, c in zip(repn.linear_vars, repn.linear_coefs)}
    if not repn.is_linear() or id(var) not in coefs:
        raise CompactError(f"{row.name}: not a linear row in {var.name}")
    own = coefs[id(var)]
    rest = [(-c / own) * v for v, c in zip(repn.linear_vars, repn.linear_coefs) if v is not var]
    return sum(rest) + (-repn.constant / own)


def _starts(ocp: pe.Block, moves: list) -> dict[int, Any]:
    """{id(start copy): the previous element's last state}; ``moves`` gets (xf[i], its last state) pairs."""
    out = {}
    for row in ocp.continuity.values():
        repn = generate_standard_repn(row.body, compute_values=True)
        nxt, last = repn.linear_vars if len(repn.linear_vars) == 2 else (None, None)
        if nxt is None or sorted(repn.linear_coefs) != [-1.0, 1.0] or nxt.fixed:
            continue
        nxt, last = (nxt, last) if repn.linear_coefs[0] == -1.0 else (last, nxt)
        if nxt.parent_component() is ocp.xf:
            moves.append((nxt, last, *_met_bounds(nxt, last)))
        elif nxt.lb is not None or nxt.ub is not None:
            continue
        out[id(nxt)] = last
    return out


def _met_bounds(final: Any, last: Any) -> tuple[Any, Any]:
    """The intersection of two variables' bounds (None: unbounded); raises when it is empty."""
    lows = [b for b in (final.lb, last.lb) if b is not None]
    highs = [b for b in (final.ub, last.ub) if b is not None]
    lb, ub = (max(lows) if lows else None), (min(highs) if highs else None)
    if lb is not None and ub is not None and lb > ub:
        raise CompactError(f"{final.name}'s bounds [{final.lb}, {final.ub}] do not meet {last.name}'s")
    return lb, ub


def _check_pairs(model: pe.Block, sub: dict[int, Any]) -> None:
    for cdata in model.component_data_objects(Complementarity, active=True, descend_into=True):
        for arg in complementarity_arguments(cdata):
            if any(id(v) in sub for v in identify_variables(arg)):
                raise CompactError(f"{cdata.name} reads a variable robocop.compact would eliminate")


def _substitute(model: pe.Block, ocp: pe.Block, sub: dict[int, Any], record: Compact, config: Any) -> None:
    """Deactivate the defining rows, substitute everywhere else, and record what was eliminated."""
    names = [("deriv", config.derivatives), ("continuity", config.starts), ("control_hold", config.holds)]
    for name, on in names:
        rows = ocp.component(name)
        for row in rows.values() if on and rows is not None else ():
            defined = [v for v in identify_variables(row.body) if id(v) in sub]
            if row.active and defined:
                row.deactivate()
                record.rows.append(row)
    by_id = {id(v): v for v in model.component_data_objects(pe.Var, descend_into=True)}
    record.eliminated = [(by_id[k], expr) for k, expr in sub.items()]
    visitor = ExpressionReplacementVisitor(substitute=sub, remove_named_expressions=False)
    for ctype in (pe.Expression, pe.Constraint, pe.Objective):
        for data in list(model.component_data_objects(ctype, active=True, descend_into=True)):
            if data.expr is not None:
                data.set_value(visitor.walk_expression(data.expr))


__all__ = ["Compact", "CompactError", "CompactLayout", "get_compact", "restore_eliminated"]
