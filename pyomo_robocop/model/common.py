"""Common subexpressions of one user call, shared through named Expressions (defined variables in the ``.nl``).

A user class computes a residual vector in one call and reuses intermediate results (``s2 = np.sin(th2)``
enters three Coriolis terms, ``det`` and ``M12`` both accelerations).  In Pyomo's expression tree those are the
*same* node objects, but the NL writer writes a node out wherever it is referenced, so ASL evaluates it — and
propagates its derivatives — once per reference.  CasADi evaluates the same user code as a graph, each node
once.  Here every nonlinear node of more than one operation that one call references more than once becomes
an entry of an indexed ``pyo.Expression``; Pyomo's NL writer exports named expressions as defined variables,
which ASL evaluates once per point and differentiates by the chain rule.

Values are unchanged (the same operations on the same operands); derivatives are mathematically equal but
summed in another order, so they differ in the last bits — and on a nonconvex problem Ipopt's path can then
take another number of iterations, or fail where it succeeded.  That is why ``transcribe`` leaves it off by
default: the direct layout is there to take the reference's path.  Measured (``benchmarks/
common_subexpressions.py``): on the acrobot ASL's time per constraint evaluation fell 2.4×, per Hessian 1.8×,
the function evaluations of whole solves ~2×; the build costs a walk of the residual trees (a few ms per
10⁴ nodes) and a rebuild where something is named.  Worth it where function evaluations are a large part
of the solve (many iterations or line-search trials on residuals with reused intermediate results).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import pyomo.environ as pe
from pyomo.core.expr.numvalue import native_types


def _variable(arg: Any) -> bool:
    """True if ``arg`` may depend on a variable (a number, a Param or a constant expression does not)."""
    return type(arg) not in native_types and arg.is_potentially_variable()


_KIND: dict[type, int] = {}  # node class -> 0 leaf (number, Var, Param, named expression), 1 expression node


def _kind(node: Any) -> int:
    cls = node.__class__
    kind = _KIND.get(cls)
    if kind is None:
        kind = int(cls not in native_types and node.is_expression_type() and not node.is_named_expression_type())
        _KIND[cls] = kind
    return kind


def _worth_naming(node: Any) -> bool:
    """A shared node is named if it depends on a variable, is nonlinear and is more than one operation: a
    defined variable costs ASL about as much bookkeeping as evaluating one operation again."""
    if not _variable(node) or all(_kind(a) == 0 for a in node.args):
        return False
    degree = node.polynomial_degree()
    return degree is None or degree > 1


def shared_subexpressions(roots: Sequence[Any]) -> list[Any]:
    """The nodes under ``roots`` worth naming (:func:`_worth_naming`) that are referenced more than once,
    counting every parent and every root.  Numbers, Vars, Params and named expressions are leaves."""
    refs: dict[int, int] = {}
    twice: list[Any] = []
    stack = list(roots)
    while stack:
        node = stack.pop()
        if not _kind(node):
            continue
        key = id(node)
        count = refs.get(key, 0)
        refs[key] = count + 1
        if count == 0:
            stack.extend(node.args)
        elif count == 1:
            twice.append(node)
    return [n for n in twice if _worth_naming(n)]


def name_shared(roots: Sequence[Any], shared: Sequence[Any], names: Any, start: int) -> list[Any]:
    """``roots`` rebuilt with each node of ``shared`` replaced by an entry ``names[start]``,
    ``names[start + 1]`` … whose body is that node (itself rebuilt: an entry may refer to earlier ones).

    ``names``: an indexed ``pyo.Expression`` whose entries ``start … start + len(shared) - 1`` exist.
    """
    targets = {id(n) for n in shared}
    replaced: dict[int, Any] = {}
    index = start
    # post-order, each node once: an entry's body is rebuilt before the entry replaces it
    stack: list[tuple[Any, bool]] = [(r, False) for r in reversed(roots)]
    seen: set[int] = set()
    while stack:
        node, children_done = stack.pop()
        if not children_done:
            if _kind(node) and id(node) not in seen:
                seen.add(id(node))
                stack.append((node, True))
                stack.extend((a, False) for a in reversed(node.args))
            continue
        args = node.args
        new_args = [replaced.get(id(a), a) for a in args]
        new = (
            node.create_node_with_local_data(new_args) if any(n is not a for n, a in zip(new_args, args)) else node
        )
        if id(node) in targets:
            names[index].set_value(new)
            new = names[index]
            index += 1
        if new is not node:
            replaced[id(node)] = new
    return [replaced.get(id(r), r) for r in roots]


def share_calls(block: pe.Block, name: str, calls: Sequence[Sequence[Any]]) -> list[list[Any]]:
    """Each call's expressions (one list per user call) with the nonlinear nodes it references more than once
    moved into ``block.<name>[0 … n-1]`` (an indexed ``pyo.Expression``, created only if n > 0)."""
    found = [shared_subexpressions(exprs) for exprs in calls]
    total = sum(len(shared) for shared in found)
    if total == 0:
        return [list(exprs) for exprs in calls]
    names = pe.Expression(range(total))
    block.add_component(name, names)
    out, start = [], 0
    for exprs, shared in zip(calls, found):
        out.append(name_shared(exprs, shared, names, start) if shared else list(exprs))
        start += len(shared)
    return out
