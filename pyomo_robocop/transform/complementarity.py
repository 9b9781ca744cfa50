"""Relax pyomo.mpec ``Complementarity`` conditions into plain NLP rows: ``robocop.complementarity``.

Use it like Pyomo's own transformations::

    TransformationFactory("robocop.complementarity").apply_to(m, relaxation="scholtes", delta=1.0)
    relax = get_relaxation(m)            # what was created, the measured pairs, the mutable δ
    relax.delta.set_value(1e-3)          # tighten without rebuilding the model

It works on any model holding ``Complementarity`` components (hand-written ones included); the
components are deactivated and the rows, variables and the Param ``delta`` are put on one new block
(``_robocop_cc`` unless ``block_name`` says otherwise; a free variant of the name if it is taken).  The record
of what was created lives in the model's Pyomo private data (``Block.private_data``).  The transformation is
atomic: when any condition cannot be relaxed it raises and leaves the model exactly as it was.

**Pairs.**  Each condition becomes one or more pairs ``0 ≤ G ⊥ H ≥ 0``, read with pyomo.mpec's meaning:

* two one-sided arguments, ``complements(a >= l1, b >= l2)`` (or ``<=`` with an upper bound):
  ``G = a - l1`` (or ``u1 - a``), ``H`` likewise;
* mixed complementarity, ``complements(l <= v <= u, g)`` with ``g`` free: ``v`` stays in ``[l, u]``,
  ``g = g⁺ - g⁻`` is split with two new variables ``g⁺, g⁻ ≥ 0`` and the pairs are
  ``(v - l) ⊥ g⁺`` and ``(u - v) ⊥ g⁻``;
* ``complements(v, g)`` with no bound written: the variable's own bounds are used (GAMS/AMPL
  convention; two finite bounds → mixed complementarity, one → an ordinary pair);
* an equality argument makes the condition that equality (pyomo.mpec's rule).

A side that is an affine function of one variable (``y[a] >= lb``, ``2*x - 1 >= 0``) is kept as that
variable, whose bound is tightened to the side's bound where needed; only other expression sides get an
auxiliary variable ``s ≥ 0`` and a row ``s == expression``.  The recorded *measured* pairs always use the
original expressions, so the residual is the true one, not the auxiliaries'.

**Relaxations** (``relaxation=``) and the normalisation of δ.  One δ means "products of size δ": every
relaxed set has the diagonal point ``G = H = √δ`` on its boundary, and the penalty methods charge one
objective unit for a product of size δ:

=====================  ==========================================================================
``scholtes``           ``G·H ≤ δ`` per pair — the paper's (i) (PyRoboCOP ``compl=0``)
``scholtes_sum``       ``Σ_group G·H ≤ n_group·δ`` — the paper's (ii) (``compl=1``); groups are the
                       finite elements for transcribed models (``group_by``); PyRoboCOP's right-hand
                       side ``n_cc²·δ_ref`` is our δ = ``n_cc·δ_ref``
``penalty``            objective ``+ Σ w·G·H / δ``, no rows — the paper's (v) (``compl=2``, weight w = h_t)
``scholtes_equality``  ``G·H = δ`` (smoothing: the pair is held on the hyperbola)
``fischer_burmeister`` ``G + H - sqrt(G² + H² + 2δ) = 0`` (smoothed FB; its zero set is ``G·H = δ``)
``kanzow_schwartz``    ``φ_KS(G, H; t) ≤ 0`` with ``t = √δ``: ``(G-t)(H-t)`` if ``G+H ≥ 2t``, else
                       ``-½((G-t)² + (H-t)²)`` — the L-shaped set ``G ≤ t or H ≤ t``
``elastic_l1``         ``G·H ≤ s_i``, ``s_i ≥ 0``, objective ``+ Σ w·s_i / δ`` (ℓ1 elastic mode)
``elastic_linf``       ``G·H ≤ ζ``, ``ζ ≥ 0``, objective ``+ ζ / δ`` (ℓ∞ elastic mode, one slack)
=====================  ==========================================================================

The paper's (iii)/(iv) — δ following Ipopt's barrier parameter inside one run — need the barrier parameter
during the run, which a stock AMPL executable does not give out: :func:`pyomo_robocop.solve.mpcc.solve_mpcc`
runs them in one solve with the executable ``make`` builds (``rule="barrier_in_run"``: the Param δ is
replaced for that solve by an AMPL function of Ipopt's μ, :mod:`pyomo_robocop.solve.in_run`), or replaces
them by an outer sequence of solves (``rule="barrier"``) with another executable.  With several
collocation points every pair present in the model is relaxed where it is (a transcription with ncp > 1
has a pair at every point and cross pairs between the points of an element, ``cc_cross``).
``delta`` is a mutable Param: it enters the rows as a constant, so changing it rewrites only the bounds
of the relaxed rows (the penalty forms carry ``1/δ`` as an objective coefficient).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import pyomo.environ as pe
from pyomo.common.config import ConfigDict, ConfigValue, In
from pyomo.common.modeling import unique_component_name
from pyomo.core.base.transformation import Transformation, TransformationFactory
from pyomo.mpec import Complementarity

from pyomo_robocop.transform.complementarity_pairs import (  # noqa: F401  (MeasuredPair, RelaxedPair, Side: the record's types)
    ComplementarityError,
    MeasuredPair,
    PairBuilder,
    RelaxedPair,
    Side,
)
from pyomo_robocop.transform.pair_values import MeasuredSides, layout, pair_residuals

RELAXATIONS = (
    "scholtes",
    "scholtes_sum",
    "penalty",
    "scholtes_equality",
    "fischer_burmeister",
    "kanzow_schwartz",
    "elastic_l1",
    "elastic_linf",
)
PENALTY_RELAXATIONS = ("penalty", "elastic_l1", "elastic_linf")
DELTA_IN_BOUNDS = ("scholtes", "scholtes_sum", "scholtes_equality")  # rows body - k·δ ≤/= 0
GROUPINGS = ("index_prefix", "component", "all")


@dataclass
class Relaxation:
    """What :class:`ComplementarityRelaxation` created (``get_relaxation(model)`` returns it)."""

    relaxation: str
    block: pe.Block
    measured: list[MeasuredPair] = field(default_factory=list)
    relaxed: list[RelaxedPair] = field(default_factory=list)
    components: list[Any] = field(default_factory=list)  # the deactivated Complementarity components
    bound_changes: list[tuple[Any, str, float | None]] = field(default_factory=list)  # (var, lb/ub, old)
    original_objective: Any = None
    # δ enters the rows ``block.relax`` only as a constant (so only their bounds in a .nl file) and nothing else
    delta_in_bounds: bool = False
    _sides: MeasuredSides | None = field(default=None, init=False, repr=False, compare=False)

    @property
    def delta(self) -> Any:
        """The mutable Param δ."""
        return self.block.delta

    @property
    def n_pairs(self) -> int:
        return len(self.measured)

    def measured_sides(self) -> MeasuredSides:
        """The measured pairs laid out for :func:`measure` (made once; again if pairs were added)."""
        if self._sides is None or self._sides.n != len(self.measured):
            self._sides = layout(self.measured)
        return self._sides


# -- options: each checked by its domain when apply_to is called -------------------------------------------
def _delta(value: Any) -> float:
    delta = float(value)
    if not (math.isfinite(delta) and delta >= 0):
        raise ValueError(f"delta = {value} must be a finite number >= 0")
    return delta


def _group_by(value: Any) -> Any:
    if callable(value) or value in GROUPINGS:
        return value
    raise ValueError(
        f"group_by = {value!r}: use one of {GROUPINGS} or a callable(ComplementarityData) -> hashable"
    )


def _weights(value: Any) -> Any:
    if value is None or callable(value):
        return value
    raise ValueError(f"weights = {value!r}: use None (every weight 1) or a callable(ComplementarityData) -> float")


def _block_name(value: Any) -> str:
    if isinstance(value, str) and value.isidentifier():
        return value
    raise ValueError(f"block_name = {value!r} must be a Python identifier")


def _config() -> ConfigDict:
    config = ConfigDict("robocop.complementarity")
    config.declare(
        "relaxation",
        ConfigValue(
            default="scholtes",
            domain=In(RELAXATIONS),
            description="How each pair 0 ≤ G ⊥ H ≥ 0 is relaxed",
            doc="One of " + ", ".join(RELAXATIONS) + " (module docstring).",
        ),
    )
    config.declare(
        "delta",
        ConfigValue(
            default=1.0,
            domain=_delta,
            description="Initial relaxation value δ (finite, ≥ 0), held in the mutable Param `delta`",
        ),
    )
    config.declare(
        "group_by",
        ConfigValue(
            default="index_prefix",
            domain=_group_by,
            description="Groups for scholtes_sum: 'index_prefix' (all index entries but the last), "
            "'component', 'all', or a callable(ComplementarityData) -> hashable",
        ),
    )
    config.declare(
        "weights",
        ConfigValue(
            default=None,
            domain=_weights,
            description="Per-pair weight w of the penalty forms: None (1) or a "
            "callable(ComplementarityData) -> float",
        ),
    )
    config.declare(
        "block_name",
        ConfigValue(
            default="_robocop_cc",
            domain=_block_name,
            description="Name of the block that holds the rows (a free variant of it if taken)",
        ),
    )
    return config


def _read_options(template: ConfigDict, kwds: dict) -> ConfigDict:
    """The options of one apply_to call; a bad name or value is a ComplementarityError naming it."""
    given = {**kwds.pop("options", {}), **kwds}
    unknown = sorted(set(given) - set(template.keys()))
    if unknown:
        raise ComplementarityError(
            f"robocop.complementarity has no option {', '.join(map(repr, unknown))}; "
            f"its options are {', '.join(template.keys())}"
        )
    config = template()
    for key, value in given.items():
        try:
            config[key] = value
        except ValueError as err:  # Pyomo's message ends "Error: <what the domain said>"
            reason = str(err).rsplit("Error: ", 1)[-1]
            raise ComplementarityError(f"robocop.complementarity option '{key}' = {value!r}: {reason}") from None
    return config


# -- the record, in the model's Pyomo private data -----------------------------------------------------------
class _PrivateData:
    """What robocop.complementarity keeps in a block's private data: the Relaxation record (or None)."""

    def __init__(self) -> None:
        self.relaxation: Relaxation | None = None


pe.Block.register_private_data_initializer(_PrivateData)


def _private(model: pe.Block) -> _PrivateData:
    return model.private_data()


def get_relaxation(model: pe.Block) -> Relaxation | None:
    """The :class:`Relaxation` record the transformation left on ``model`` (None if not transformed)."""
    return _private(model).relaxation


# -- the transformation ---------------------------------------------------------------------------------------
@TransformationFactory.register(
    "robocop.complementarity",
    doc="Relax pyomo.mpec Complementarity conditions into NLP rows with a mutable relaxation value delta",
)
class ComplementarityRelaxation(Transformation):
    """Replace every active ``Complementarity`` by a relaxed NLP formulation (module docstring)."""

    CONFIG = _config()

    def _apply_to(self, model: pe.Block, **kwds: Any) -> None:
        config = _read_options(self.CONFIG, kwds)
        if get_relaxation(model) is not None:
            raise ComplementarityError(
                f"{model.name} was already transformed by robocop.complementarity; change "
                "get_relaxation(model).delta instead of transforming again"
            )
        block = pe.Block(concrete=True)
        model.add_component(unique_component_name(model, config.block_name), block)
        record = Relaxation(config.relaxation, block)
        try:
            _build(model, record, config)
        except BaseException:
            _undo(model, record)
            raise
        # nothing below can fail: the model changes only once every condition was read and relaxed
        for comp in record.components:
            comp.deactivate()
        if record.original_objective is not None:
            record.original_objective.deactivate()
        _private(model).relaxation = record


def _build(model: pe.Block, record: Relaxation, config: ConfigDict) -> None:
    """Every active condition read into pairs on ``record.block``, then relaxed; no original component is
    deactivated here (the caller does, after success)."""
    block = record.block
    block.delta = pe.Param(mutable=True, initialize=config.delta, within=pe.NonNegativeReals)
    block.aux = pe.VarList(bounds=(0, None))
    block.aux_def = pe.ConstraintList()
    block.equalities = pe.ConstraintList()
    builder = PairBuilder(
        record, lambda cdata: _group(config.group_by, cdata), lambda c: _weight(config.weights, c)
    )
    for comp in list(model.component_objects(Complementarity, active=True, descend_into=True)):
        for cdata in comp.values():
            if cdata.active:
                builder.add(cdata)
        record.components.append(comp)
    _relax(model, record, config.relaxation)


def _undo(model: pe.Block, record: Relaxation) -> None:
    """Take back what a failed apply_to added: tightened bounds and the new block."""
    restore_bounds(record)
    record.bound_changes.clear()
    model.del_component(record.block)


def _group(rule: Any, cdata: Any) -> Any:
    comp = cdata.parent_component()
    if callable(rule):
        return rule(cdata)
    if rule == "all":
        return None
    if rule == "component":
        return comp.name
    index = cdata.index()  # "index_prefix"
    if isinstance(index, tuple) and len(index) > 1:
        return (comp.name, index[:-1])
    return comp.name


def _weight(rule: Any, cdata: Any) -> float:
    if rule is None:
        return 1.0
    w = float(rule(cdata))
    if not (w > 0 and math.isfinite(w)):
        raise ComplementarityError(f"{cdata.name}: penalty weight {w} must be a finite number > 0")
    return w


# -- the relaxed formulations ---------------------------------------------------------------------------------
def _relax(model: pe.Block, record: Relaxation, relaxation: str) -> None:
    b, pairs = record.block, record.relaxed
    delta = b.delta
    b.pairs = pe.RangeSet(0, len(pairs) - 1) if pairs else pe.Set(initialize=[])

    def product(i: int) -> Any:
        return pairs[i].G.expr * pairs[i].H.expr

    if relaxation == "scholtes":
        b.relax = pe.Constraint(b.pairs, rule=lambda blk, i: product(i) - delta <= 0)
    elif relaxation == "scholtes_equality":
        b.relax = pe.Constraint(b.pairs, rule=lambda blk, i: product(i) - delta == 0)
    elif relaxation == "scholtes_sum":
        _sum_rows(record, product)
    elif relaxation == "fischer_burmeister":

        def fb(blk, i):
            G, H = pairs[i].G.expr, pairs[i].H.expr
            return G + H - pe.sqrt(G**2 + H**2 + 2 * delta) == 0

        b.relax = pe.Constraint(b.pairs, rule=fb)
    elif relaxation == "kanzow_schwartz":
        b.t = pe.Expression(expr=pe.sqrt(delta))

        def ks(blk, i):
            G, H, t = pairs[i].G.expr, pairs[i].H.expr, blk.t
            inside = pe.Expr_if(
                IF=G + H >= 2 * t, THEN=(G - t) * (H - t), ELSE=-0.5 * ((G - t) ** 2 + (H - t) ** 2)
            )
            return inside <= 0

        b.relax = pe.Constraint(b.pairs, rule=ks)
    elif relaxation in PENALTY_RELAXATIONS:
        _penalty(model, record, product)
    else:  # guarded by the ConfigValue domain
        raise ComplementarityError(f"unknown relaxation {relaxation!r}")
    record.delta_in_bounds = relaxation in DELTA_IN_BOUNDS
    if relaxation in ("elastic_l1", "elastic_linf"):
        _start_slacks(record)


def _sum_rows(record: Relaxation, product: Any) -> None:
    """scholtes_sum: one row Σ_group G·H ≤ n_group·δ per group."""
    b = record.block
    groups: dict[Any, list[int]] = {}
    for i, pair in enumerate(record.relaxed):
        groups.setdefault(pair.group, []).append(i)
    keys = list(groups)
    b.groups = pe.RangeSet(0, len(keys) - 1) if keys else pe.Set(initialize=[])
    b.relax = pe.Constraint(
        b.groups,
        rule=lambda blk, g: sum(product(i) for i in groups[keys[g]]) - len(groups[keys[g]]) * b.delta <= 0,
    )
    b.group_keys = keys  # plain attribute: which group each row is


def _penalty(model: pe.Block, record: Relaxation, product: Any) -> None:
    """penalty / elastic_l1 / elastic_linf: a new objective = the model's one + its sign × the penalty; the
    model's objective is recorded in ``record.original_objective`` (deactivated by the caller)."""
    b, pairs, n = record.block, record.relaxed, len(record.relaxed)
    objectives = list(model.component_data_objects(pe.Objective, active=True, descend_into=True))
    if len(objectives) != 1:
        raise ComplementarityError(
            f"relaxation={record.relaxation!r} adds a penalty to the objective, but the model has "
            f"{len(objectives)} active objectives (need exactly one)"
        )
    original = objectives[0]
    sign = 1.0 if original.sense == pe.minimize else -1.0
    if record.relaxation == "penalty":
        b.penalty = pe.Expression(expr=sum(pairs[i].weight * product(i) for i in range(n)) / b.delta)
    elif record.relaxation == "elastic_l1":
        b.slack = pe.Var(b.pairs, bounds=(0, None), initialize=0.0)
        b.relax = pe.Constraint(b.pairs, rule=lambda blk, i: product(i) - blk.slack[i] <= 0)
        b.penalty = pe.Expression(expr=sum(pairs[i].weight * b.slack[i] for i in range(n)) / b.delta)
    else:
        b.slack = pe.Var(bounds=(0, None), initialize=0.0)
        b.relax = pe.Constraint(b.pairs, rule=lambda blk, i: product(i) - blk.slack <= 0)
        b.penalty = pe.Expression(expr=b.slack / b.delta)
    b.original_objective = pe.Expression(expr=original.expr)
    b.objective = pe.Objective(expr=original.expr + sign * b.penalty, sense=original.sense)
    record.original_objective = original


def _start_slacks(record: Relaxation) -> None:
    b = record.block
    for i, pair in enumerate(record.relaxed):
        value = max(0.0, float(pe.value(pair.G.expr * pair.H.expr, exception=False) or 0.0))
        if record.relaxation == "elastic_l1":
            b.slack[i].set_value(value)
        else:
            b.slack.set_value(max(value, b.slack.value or 0.0))


# -- measuring ------------------------------------------------------------------------------------------
@dataclass
class Residual:
    """Complementarity residual at the model's current point.

    ``min_residual`` = max over pairs of |min(G, H)| (for a boxed pair the natural residual
    |v - mid(lo, hi, v - g)|); ``product`` = max |G·H| (boxed: (v - lo)·max(g, 0) + (hi - v)·max(-g, 0));
    ``per_pair`` one (name, G, H, min-residual, product) tuple per measured pair.
    """

    min_residual: float
    product: float
    per_pair: list[tuple[str, float, float, float, float]]

    def __le__(self, tol: float) -> bool:
        return self.min_residual <= tol and self.product <= tol

    @property
    def value(self) -> float:
        return max(self.min_residual, self.product)


def measure(model_or_record: Any, sides_at: Any = None) -> Residual:
    """Measure the complementarity residual of a transformed model at its current point — or, with
    ``sides_at``, at the sides' values given there (each pair's G, then each H: e.g. a solver's point picked
    at :func:`~pyomo_robocop.transform.pair_values.positions` of :meth:`Relaxation.measured_sides`)."""
    record = model_or_record if isinstance(model_or_record, Relaxation) else get_relaxation(model_or_record)
    if record is None:
        raise ComplementarityError(
            "the model was not transformed by robocop.complementarity: apply "
            "TransformationFactory('robocop.complementarity').apply_to(model) first, or solve it with solve_mpcc"
        )
    return Residual(*pair_residuals(record.measured_sides(), sides_at))


def restore_bounds(record: Relaxation) -> None:
    """Undo the bound tightenings the transformation made (for inspection; the model is then unrelaxed)."""
    for var, kind, old in reversed(record.bound_changes):
        (var.setlb if kind == "lb" else var.setub)(old)
