"""The one seam between pyomo-robocop and Pyomo's private names.

Every use of a name that Pyomo does not document as public (NL-writer internals, ``ContinuousSet`` finite-element
lists, component rules, ...) lives in this module, one small function per use, each with a test in
``tests/test_pyomo_compat.py``. A Pyomo upgrade that renames one of them breaks this file and its test, not the
package. Nothing else in ``pyomo_robocop`` may reach into ``pyomo`` through an underscore name.
"""

from collections.abc import Callable
from typing import Any

# -- runner (solve/nl_source.py, solve/nl_cache.py): NL writer and .sol loading ----------------------------------


def nl_symbol_map(writer: Any, info: Any) -> Any:
    """The ``SymbolMap`` (``v0``/``c0``/``o0`` labels → components) that ``NLWriter.__call__`` builds for the
    legacy ``.sol`` readers, from the ``NLWriterInfo`` of ``writer.write``."""
    return writer._generate_symbol_map(info)


def load_sol_results(model: Any, results: Any, symbol_map: Any) -> None:
    """Load ``results`` (read from a ``.sol`` by ``ReaderFactory(ResultsFormat.sol)``) into ``model`` through the
    writer's ``symbol_map``, as ``SolverFactory(...).solve(load_solutions=False)`` + ``model.solutions.load_from``
    do (a sub-block gets the ``solutions`` attribute ``Block.write`` would give it)."""
    if not hasattr(model, "solutions"):
        from pyomo.core.base.PyomoModel import ModelSolutions

        model.solutions = ModelSolutions(model)
    results._smap = symbol_map
    model.solutions.load_from(results)


def component_map(keys: list, values: list) -> Any:
    """A ``ComponentMap`` of ``keys`` → ``values`` filled in one go (its item-by-item ``update`` costs a few µs
    per key: a run's start point, taken at every solve, has one per variable)."""
    from pyomo.common.collections import ComponentMap

    out = ComponentMap()
    fill_map(out, zip(keys, values))
    return out


def fill_map(cmap: Any, items: Any) -> None:
    """Add ``(key, value)`` tuples to a ``ComponentMap`` or a ``Suffix`` in one go, as item-by-item assignment
    would (keys: component *data*, e.g. rows and variables — a ``Suffix`` expands an indexed component key,
    which this does not; loading a solve's multipliers fills one entry per row and variable).  When the map
    hashes every key's class by ``id`` (as it does variables) or by the key itself (as it does rows), the keys
    are hashed in one C-level pass (1.4 µs → 0.45 µs an entry)."""
    from itertools import repeat
    from operator import itemgetter

    from pyomo.common.collections._hasher import _HashKey
    from pyomo.common.collections.component_map import hasher

    items = items if items.__class__ is list else list(items)
    keys = list(map(itemgetter(0), items))
    dispatch = type(hasher)
    ways = set()
    for cls in set(map(type, keys)):
        if hasher[cls] not in (dispatch._unhashable, dispatch._hashable):
            hasher[cls](next(k for k in keys if type(k) is cls))  # resolves a class met for the first time
        ways.add(hasher[cls])
    if ways <= {dispatch._unhashable}:
        cmap._dict.update(zip(zip(repeat(_HashKey), map(id, keys)), items))
    elif ways == {dispatch._hashable}:
        cmap._dict.update(zip(keys, items))
    else:
        cmap._dict.update((hasher[k.__class__](k), (k, v)) for k, v in items)


def load_values(variables: list, values: list) -> None:
    """``var.set_value(value, skip_validation=True)`` for each pair, in one C-level pass per attribute
    (``values``: Python floats, as a solver's point; ~1 µs a variable item by item, and a re-solve loads every
    variable).  Each variable is marked current as ``set_value`` marks it; while Pyomo's stale flag is in its
    "delayed" mode (just after a solution was loaded) the variables are set one by one, as its rule depends
    on their order."""
    from collections import deque
    from itertools import repeat

    from pyomo.core.staleflag import StaleFlagManager

    if getattr(StaleFlagManager.get_flag, "__func__", None) is not type(StaleFlagManager)._get_flag:
        for var, value in zip(variables, values):
            var.set_value(value, skip_validation=True)
        return
    deque(map(setattr, variables, repeat("_value"), values), 0)
    deque(map(setattr, variables, repeat("_stale"), repeat(StaleFlagManager.get_flag(0))), 0)


def var_values(items: list) -> list | None:
    """``[v.value for v in items]`` read from the stored values in one C-level pass when every item is a
    variable (``VarData``; the property costs ~0.1 µs an item, a result takes every trajectory value at
    every solve); None when some item is not (an expression, a number)."""
    from pyomo.core.base.var import VarData

    if not all(issubclass(cls, VarData) for cls in set(map(type, items))):
        return None
    return stored_values(items)


def stored_values(variables: list) -> list:
    """``[v.value for v in variables]`` in one C-level pass, for a list known to hold variables only
    (``VarData``: listed by ``component_data_objects(Var)``, or checked once when the list was made) — the
    check of :func:`var_values` is a pass of its own (the δ loop saves every variable's value and reads the
    measured pairs' sides at every step)."""
    from operator import attrgetter

    return list(map(attrgetter("_value"), variables))


def var_bound_lists(variables: list) -> tuple[list, list]:
    """The variables' lower and upper bounds (None for none), as ``VarData.bounds`` gives them — read straight
    from the stored bounds where they are plain finite numbers or None on the ``Reals`` domain (``bounds``
    resolves domain and expression bounds at ~2 µs a variable; a live re-solve reads every variable's): when
    all of them are, in C-level passes, else variable by variable."""
    from functools import partial
    from math import isfinite
    from operator import attrgetter, is_not

    from pyomo.core.base.set import Reals

    lower, upper = list(map(attrgetter("_lb"), variables)), list(map(attrgetter("_ub"), variables))
    domains = set(map(id, map(attrgetter("_domain"), variables)))
    if domains <= {id(Reals)} and set(map(type, lower)).union(map(type, upper)) <= _PLAIN_BOUND:
        given = partial(is_not, None)
        if all(map(isfinite, filter(given, lower))) and all(map(isfinite, filter(given, upper))):
            return lower, upper
    for i, v in enumerate(variables):
        lb, ub = v._lb, v._ub
        if not (
            v._domain is Reals
            and (lb is None or (lb.__class__ in _FLOAT_INT and isfinite(lb)))
            and (ub is None or (ub.__class__ in _FLOAT_INT and isfinite(ub)))
        ):
            lower[i], upper[i] = v.bounds
    return lower, upper


_FLOAT_INT = (float, int)
_PLAIN_BOUND = {*_FLOAT_INT, type(None)}


def copy_map(source: Any, target: Any) -> None:
    """Make the ``ComponentMap`` / ``Suffix`` ``target`` hold exactly the entries of ``source``, as clearing it
    and assigning each item of ``source`` would (one C-level dict copy: a re-solve carries every bound
    multiplier Ipopt returned into the next start)."""
    target._dict.clear()
    target._dict.update(source._dict)


def var_states(variables: list) -> tuple[tuple, tuple, tuple]:
    """(fixed flags, domains' ids, the fixed variables' values) of ``variables``, as ``v.fixed``, ``id(v.domain)``
    and ``v.value`` give them — read from the stored attributes in one pass each (the properties cost ~1 µs a
    variable; the ``.nl`` cache takes this at every solve to see that no variable was fixed, freed or retyped)."""
    from operator import attrgetter

    fixed = tuple(map(attrgetter("_fixed"), variables))
    domains = tuple(map(id, map(attrgetter("_domain"), variables)))
    values = tuple(v._value for v, f in zip(variables, fixed) if f)
    return fixed, domains, values


def rows_in_model(rows: list) -> list[bool]:
    """For each constraint data of ``rows``: whether it is active and its component still in a block, as
    ``row.active and row.parent_block() is not None`` says — the flags read in one pass and each component's
    parent looked up once (the δ loop and a re-solve check every carried dual: ~2 µs a row item by item).
    The components are first told apart by runs of equal references (a list of rows holds each component's
    rows together): when all of them are in a block, two C-level passes give the flags."""
    from itertools import groupby
    from operator import attrgetter

    component, active = attrgetter("_component"), attrgetter("_active")
    if all(map(_held, (ref for ref, _ in groupby(map(component, rows))))):
        return list(map(active, rows))
    refs = list(map(component, rows))
    held = {key: _held(ref) for key, ref in dict(zip(map(id, refs), refs)).items()}
    return [on and held[key] for on, key in zip(map(active, rows), map(id, refs))]


def _held(ref: Any) -> bool:
    """Whether the component behind a component data's ``_component`` reference is still in a block."""
    comp = None if ref is None else ref()
    return comp is not None and comp._parent is not None and comp._parent() is not None


def row_states(block: Any) -> tuple:
    """Per constraint component of ``block`` and its active sub-blocks (``component_objects(Constraint,
    active=True)`` order): the ids of its rows, their active flags and the ids of their expressions, in the
    component's storage order, read from the stored attributes in one C-level pass each (the ``.nl`` cache
    compares this at every solve to see that no row was added, removed, (de)activated or given a new
    expression; ``values()`` walks the index set, ~0.3 µs a row, the storage ~0.01 µs)."""
    from operator import attrgetter

    from pyomo.core.base.constraint import Constraint

    active, expr = attrgetter("_active"), attrgetter("_expr")
    out = []
    for comp in block.component_objects(Constraint, active=True, descend_into=True):
        rows = list(comp._data.values())
        out.append((tuple(map(id, rows)), tuple(map(active, rows)), tuple(map(id, map(expr, rows)))))
    return tuple(out)


def ampl_repn_visitor(export_defined_variables: bool, sorter: Any) -> Any:
    """A fresh ``AMPLRepnVisitor`` as the NL writer makes one (its constructor takes the writer's private state
    positionally: subexpression cache, external functions, var map, used named expressions, symbolic labels)."""
    from pyomo.repn.ampl import AMPLRepnVisitor

    return AMPLRepnVisitor({}, {}, {}, set(), False, export_defined_variables, sorter)


# -- mode sequences (area: modes) ---------------------------------------------------------------------------------
def set_finite_elements(time_set: Any, boundaries: list[float]) -> None:
    """Make ``boundaries`` (points of ``time_set``) its finite-element boundaries before ``dae.collocation``.

    pyomo.dae keeps them in ``ContinuousSet._fe``, which it fills itself only when it places the elements; when
    the points are already there (``len(set) - 1 >= nfe``) it keeps the stale list of the construction.
    """
    time_set._fe = list(boundaries)
    time_set.set_changed(True)


def complementarity_rule(component: Any) -> Callable[[Any, tuple], Any] | None:
    """``rule(parent_block, index_tuple) -> (expr1, expr2)`` of a pyomo.mpec ``Complementarity`` (None without
    a rule), to place the pair at points added after its construction."""
    return getattr(component, "_init_rule", None)


def integral_integrand(integral: Any) -> Callable[[Any, Any], Any] | None:
    """The user's integrand ``rule(model, t)`` of a pyomo.dae ``Integral`` over one ContinuousSet, or None.

    ``Integral`` keeps only its trapezoid rule, built by ``rule_wrapper``, which generates a function whose
    globals hold the user's integrand as ``rule``.
    """
    wrapped = getattr(getattr(integral, "_rule", None), "_fcn", None)
    integrand = getattr(wrapped, "__globals__", {}).get("rule")
    return integrand if callable(integrand) else None


# -- complementarity (robocop.complementarity) ----------------------------------------------------------------
def complementarity_arguments(cdata: Any) -> tuple:
    """The two arguments of a pyomo.mpec ``ComplementarityData`` as written in ``complements(a, b)``.

    Pyomo keeps them in the private ``_args``; its public ``to_standard_form()`` rewrites the condition's own
    block instead, which a transformation that must leave the model untouched on error cannot use."""
    return tuple(cdata._args)


# -- learned models (learned.compiled) ------------------------------------------------------------------------
def external_call_target(expr: Any) -> tuple[Any, str, str]:
    """(the ExternalFunction component, its library path, its function name) of an AMPL external-function call
    expression; Pyomo keeps them in the private ``_fcn``, ``_library`` and ``_function``."""
    fcn = expr._fcn
    return fcn, fcn._library, fcn._function
