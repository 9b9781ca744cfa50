"""The δ loop's first step: a δ0 read from the start point, and looser retries when that step fails.

**δ0 from the data** (``delta0=None`` or ``"auto"`` with ``rule`` linear, superlinear or a callable; the
barrier rules keep their own 0.1 and 1).  Each pair ``G ⊥ H`` says, at the start point, which δ it asks for:

* both sides away from 0 (``|G|, |H| > biactive_tol``): its own product ``G·H`` — a first relaxed problem
  that contains the start point, and no looser;
* one side 0, the other not (strictly complementary: the guess says which side is active): 0 — the
  relaxation should not reopen what the guess already decided (a δ far above the products the pair really
  takes lets a contact force act across a gap: a hopping mass "levitates");
* both sides 0, or a side without a value (biactive: the guess does not say which side is active): the top
  of the range — the relaxation lets the pair settle before it must choose.

The relaxation has one δ for all pairs, so δ0 = the largest ask, clipped to ``delta0_range`` = [1e-4, 1]
by default: one undecided pair makes the start loose.  A start of zeros (every pair biactive) thus keeps the
former default δ0 = 1; a consistent guess (every pair strictly complementary, e.g. a hop) starts at 1e-4.

**Retries.**  When the first relaxed solve fails (Ipopt infeasible, an iteration limit ...), it is run again
from the start point with δ ← min(100·δ, top of the range), at most ``first_retries`` times (default 2), each
logged on ``pyomo_robocop.mpcc`` (INFO; DEBUG with ``progress=False``) and named in the result's message;
a first step at the top of the range is not retried.

**A start that says nothing** (``first_infeasibility_reduction``, default 0.1).  When δ0 is read from the start
point and every pair is undecided there (a start of zeros), the guess carries neither contacts nor, typically,
a feasible trajectory; if Ipopt's first step then calls its feasibility restoration phase, that phase goes on
until the infeasibility is down to this fraction (``required_infeasibility_reduction``; Ipopt's own 0.9 returns
after a tenth's progress, and from such a start the filter line search then crawls and calls restoration again
and again: pushing with slipping from its zero guess took 281 iterations in its first step, 113 this way, the
loop 449 → 282).  A first step that never enters restoration runs exactly as before (the soft-wall pendulum,
the cart-pole with friction, the FESD block), and so does every start that decides a pair or has δ0 given
(there the same option made the block against the wall from rest 151 → 211).  Also measured and not taken:
starting the step *in* restoration (``start_with_resto``) — pushing with slipping 234 iterations, but the
cart-pole with friction 379 → 420, a FESD problem no longer certified.  ``0.9`` (Ipopt's own value) turns it
off; options given for the step (``options``, ``step_options``) win.  Nor does it apply to a loop whose later
steps start from the point only (``warm_start="primal"``, the switched-system and FESD models): there the motor
with friction on Radau 2 + FESD took 705 iterations with it, 529 without (the first step 88 against 73, the
next 366 against 205; the same J), and the cart-pole with friction and the motor on Radau 2 were unchanged.
"""

from __future__ import annotations

import logging
import math

from pyomo.common.config import ConfigDict

from pyomo_robocop.transform.complementarity import Relaxation, measure

logger = logging.getLogger("pyomo_robocop.mpcc")

RETRY_FACTOR = 100.0  # a failed first step is retried at RETRY_FACTOR·δ
AUTO_RULES = ("linear", "superlinear")


def pair_ask(G: float, H: float, tol: float) -> float:
    """The δ one pair asks for at the start point (module docstring): its product, 0, or ``inf`` for an
    undecided pair (biactive, or a side without a value)."""
    if math.isnan(G) or math.isnan(H):
        return math.inf
    g_zero, h_zero = abs(G) <= tol, abs(H) <= tol
    if g_zero and h_zero:
        return math.inf
    if g_zero or h_zero:
        return 0.0
    return max(G * H, 0.0)


def pair_asks(record: Relaxation, config: ConfigDict) -> list[float]:
    """Every pair's ask (:func:`pair_ask`) at the current point, in the record's order."""
    asks = []
    for pair, (_, G, H, _, _) in zip(record.measured, measure(record).per_pair):  # per_pair: same order
        if pair.kind == "mcp" and not math.isnan(G):  # boxed v ⊥ g: v's distance to its nearer bound against g
            G = min(abs(G - pair.lo), abs(pair.hi - G))
        asks.append(pair_ask(G, H, config.biactive_tol))
    return asks


def auto_delta(record: Relaxation, config: ConfigDict) -> tuple[float, str]:
    """δ0 from the start point (module docstring) and one sentence saying how it was chosen."""
    lo, hi = config.delta0_range
    asks = pair_asks(record, config)
    if not asks:
        return hi, f"delta0 = {hi:.3g} (no pairs)"
    biactive = sum(math.isinf(a) for a in asks)
    strict = sum(a == 0.0 for a in asks)
    informative = [a for a in asks if math.isfinite(a)]
    delta = min(hi, max(lo, *asks))
    how = (
        f"delta0 = {delta:.3g} from the start point ({len(asks)} pairs: {biactive} biactive, {strict} strictly "
        f"complementary, largest product {max(informative, default=0.0):.3g}; "
        f"range [{lo:.3g}, {hi:.3g}])"
    )
    return max(delta, config.delta_min), how


def start_delta(record: Relaxation, config: ConfigDict) -> tuple[float, str]:
    """δ of the first step and how it was chosen: ``delta0`` when given as a number, :func:`auto_delta`
    for ``None``/``"auto"`` with the linear, superlinear or a callable rule, else the rule's own default (0.1
    for ``barrier``, 1 for ``barrier_in_run``)."""
    given = config.delta0
    if isinstance(given, float):
        return max(given, config.delta_min), f"delta0 = {given:.3g} (given)"
    if _automatic(config):
        return auto_delta(record, config)
    delta = 0.1 if config.rule == "barrier" else 1.0
    return max(delta, config.delta_min), f"delta0 = {delta:.3g} (rule {config.rule})"


def _automatic(config: ConfigDict) -> bool:
    """Whether δ0 is read from the start point (``delta0`` None or "auto" with an automatic rule)."""
    return not isinstance(config.delta0, float) and (config.rule in AUTO_RULES or callable(config.rule))


def retry_delta(delta: float, retries: int, config: ConfigDict) -> float | None:
    """δ for the next try of a failed first step, or None when no retry is left (``first_retries`` used, or
    δ already at the top of ``delta0_range``)."""
    hi = config.delta0_range[1]
    if retries >= config.first_retries or delta >= hi * (1 - 1e-12):
        return None
    looser = min(hi, RETRY_FACTOR * delta)
    logger.log(
        logging.DEBUG if config.progress is False else logging.INFO,
        "first relaxed step failed at delta=%.3e; retrying from the start point at delta=%.3e",
        delta,
        looser,
    )
    return looser


def cold_options(record: Relaxation, config: ConfigDict) -> tuple[dict, str | None]:
    """Ipopt options for a step without a solved point before it: Ipopt's ``required_infeasibility_reduction``
    = ``first_infeasibility_reduction`` when δ0 is read from a start point that decides no pair (module
    docstring), with a sentence saying so; else none."""
    if not _automatic(config) or config.warm_start == "primal":
        return {}, None
    asks = pair_asks(record, config)
    if not asks or not all(math.isinf(a) for a in asks):
        return {}, None
    reduction = config.first_infeasibility_reduction
    return {"required_infeasibility_reduction": reduction}, (
        f"the start point decides none of the {len(asks)} pairs: a restoration phase of the first step goes on "
        f"until the infeasibility is down to {reduction:.3g} of where it began"
    )
