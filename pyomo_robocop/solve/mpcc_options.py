"""The MPCC solver's options, declared once: a ``ConfigDict`` with a domain for every value, and presets.

``mpcc_options(preset=None, **options)`` returns the checked options (a bad value fails here, before the
model is touched); :data:`PRESETS` names whole recipes, e.g. ``"pyrobocop_reference"`` — the reference
mains' settings, PyRoboCOP's ``compladapt = 1``: δ following Ipopt's barrier parameter inside one run where
the executable can, else the outer-sequence emulation (:func:`outer_emulation`).  Ipopt's ``options`` are
merged, not replaced: :data:`DEFAULT_IPOPT` ← the preset's ← the caller's.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from typing import Any

from pyomo.common.config import Bool, ConfigDict, ConfigValue, In, NonNegativeInt

from pyomo_robocop.errors import RobocopError
from pyomo_robocop.solve.executable import IpoptExecutable, find_ipopt
from pyomo_robocop.solve.in_run import delta_library
from pyomo_robocop.solve.warm_start import WARM_STARTS
from pyomo_robocop.transform.complementarity import RELAXATIONS

RULES = ("linear", "superlinear", "barrier", "barrier_in_run")
STOPS = ("residual", "delta_floor")
TOL_MEASURES = ("both", "product")
PROGRESS_AFTER = 3.0  # seconds: with progress=None a line per outer step once the loop has run this long

DEFAULT_IPOPT = {"tol": 1e-8, "bound_relax_factor": 0.0, "max_iter": 3000}
# the reference mains' Ipopt options (spec §3.4): tol 1e-6 only, so Ipopt's default bound_relax_factor 1e-8
REFERENCE_IPOPT = {"tol": 1e-6, "bound_relax_factor": 1e-8}

# nosnoc 0.2's Ipopt settings for its NLPs (besides tol = comp_tol/100 and bound_relax_factor 0, as ours)
NOSNOC_IPOPT = {
    "mu_strategy": "adaptive",
    "mu_oracle": "quality-function",
    "warm_start_init_point": "no",
    "mu_init": 0.1,
    "bound_push": 0.01,  # Ipopt's defaults, as nosnoc's (warm_start="primal" would scale them with δ)
    "bound_frac": 0.01,
}

PRESETS: dict[str, dict[str, Any]] = {
    # PyRoboCOP's compl = 1 / compladapt = 1 mains: δ = delta_scale·max(1e-6, min(δ, μ)) from δ = 1, one run to
    # Ipopt's own end, no polishing; set delta_scale (α, e.g. n_cc for scholtes_sum) and delta_min as needed
    "pyrobocop_reference": {
        "rule": "barrier_in_run",
        "delta0": 1.0,
        "delta_min": 1e-6,
        "delta_scale": 1.0,
        "delta_on_objective": True,
        "in_run_fallback": True,
        "polish": False,
        "options": REFERENCE_IPOPT,
    },
    # nosnoc 0.2's homotopy: σ from 1 by ×0.1, each NLP started from the last point only (no multipliers,
    # Ipopt's own mu_init 0.1, adaptive barrier update), stop when max G·H ≤ tol (its comp_tol), no polishing
    "nosnoc": {
        "rule": "linear",
        "kappa": 0.1,
        "delta0": 1.0,
        "tol_measure": "product",
        "polish": False,
        "warm_start": "primal",
        # the direct layout the recipe was measured on: with robocop.compact its FESD runs took twice the
        # iterations, and the motor's lost its second switch (benchmarks/nonsmooth_layouts.py's notes)
        "compact": False,
        "options": NOSNOC_IPOPT,
    },
}


class MpccOptionsError(RobocopError, ValueError):
    """An option of the MPCC solver that is unknown or outside its domain; the message names it."""


# -- domains: each returns the value to store or raises ValueError with the reason --------------------------
def _relaxation(value: Any) -> str | None:
    return None if value is None else In(RELAXATIONS)(value)


def _rule(value: Any) -> Any:
    if callable(value):
        return value
    if value not in RULES:
        raise ValueError(f"rule={value!r} is not one of {', '.join(RULES)} (or a callable delta -> delta)")
    return value


def _number(name: str, accept: Callable[[float], bool], what: str) -> Callable[[Any], float]:
    """A domain: the value as a float when ``accept`` holds for it, else ValueError "... must be ``what``"."""

    def domain(value: Any) -> float:
        number = float(value)
        if not accept(number):
            raise ValueError(f"{value!r} must be {what}")
        return number

    domain.__name__ = name
    return domain


_positive_finite = _number("positive_finite", lambda x: math.isfinite(x) and x > 0, "a finite number > 0")
_non_negative_finite = _number("non_negative_finite", lambda x: math.isfinite(x) and x >= 0, "finite and >= 0")
_open_unit = _number("open_unit_interval", lambda x: 0 < x < 1, "in (0, 1)")
_below_one = _number("unit_interval_below_one", lambda x: 0 <= x < 1, "in [0, 1)")
_above_one = _number("above_one", lambda x: math.isfinite(x) and x > 1, "a finite number > 1")


def _optional_positive_finite(value: Any) -> float | None:
    return None if value is None else _positive_finite(value)


def _delta0(value: Any) -> float | str | None:
    if value is None or value == "auto":
        return value
    return _positive_finite(value)


def _delta_range(value: Any) -> tuple[float, float]:
    lo, hi = (_positive_finite(v) for v in value)
    if lo > hi:
        raise ValueError(f"{value!r} must be (low, high) with low <= high")
    return lo, hi


def _optional_bool(value: Any) -> bool | None:
    return None if value is None else Bool(value)


def _auto_or_bool(value: Any) -> str | bool:
    return "auto" if value == "auto" else Bool(value)


def _ipopt_options(value: Any) -> dict[str, Any]:
    options = dict(value or {})
    bad = [key for key in options if not isinstance(key, str)]
    if bad:
        raise ValueError(f"Ipopt option names must be strings, got {bad}")
    return options


def _optional_callable(value: Any) -> Callable | None:
    if value is not None and not callable(value):
        raise ValueError(f"{value!r} is not callable")
    return value


def _nl_cache(value: Any) -> Any:
    """True/False, or an :class:`~pyomo_robocop.solve.nl_cache.NlCache` of the model kept across calls (a
    resolver's: its live ipopt process then serves every re-solve)."""
    from pyomo_robocop.solve.nl_cache import NlCache

    return value if isinstance(value, NlCache) else Bool(value)


def _executable(value: Any) -> IpoptExecutable | None:
    if value is not None and not isinstance(value, IpoptExecutable):
        raise ValueError(f"{value!r} is not an IpoptExecutable (see pyomo_robocop.find_ipopt)")
    return value


def _declare_delta(config: ConfigDict) -> None:
    add = config.declare
    add("relaxation", ConfigValue(None, _relaxation, "relaxation of robocop.complementarity (default scholtes)"))
    add("rule", ConfigValue("linear", _rule, "δ rule: linear, superlinear, barrier, barrier_in_run or δ -> δ"))
    add("kappa", ConfigValue(0.1, _open_unit, "linear factor κ in (0, 1): δ ← κδ"))
    add("theta", ConfigValue(1.5, _above_one, "superlinear exponent θ > 1: δ ← min(κδ, δ^θ)"))
    add(
        "delta0",
        ConfigValue(
            None, _delta0, "first δ: a number, or None/'auto' = from the start point (solve/first_step.py)"
        ),
    )
    add("delta0_range", ConfigValue((1e-4, 1.0), _delta_range, "(low, high): where the automatic δ0 is clipped"))
    add("first_retries", ConfigValue(2, NonNegativeInt, "retries of a failed first step at 100·δ (≤ high)"))
    add(
        "first_infeasibility_reduction",
        ConfigValue(
            0.1,
            _below_one,
            "δ0 from a start deciding no pair: the first step's restoration ends at this fraction (0.9: Ipopt's)",
        ),
    )
    add("delta_min", ConfigValue(1e-16, _non_negative_finite, "δ floor"))
    add("delta_scale", ConfigValue(1.0, _positive_finite, "barrier_in_run: α in δ ← α·max(δ_min, min(δ, μ))"))
    add("delta_on_objective", ConfigValue(True, Bool, "barrier_in_run: apply the rule at objective evaluations"))
    add("in_run_fallback", ConfigValue(False, Bool, "barrier_in_run on an executable that cannot: emulate"))


def _declare_stop(config: ConfigDict) -> None:
    add = config.declare
    add("tol", ConfigValue(1e-8, _positive_finite, "complementarity residual tolerance"))
    add(
        "tol_measure",
        ConfigValue(
            "both", In(TOL_MEASURES), "what tol bounds: both max|min(G, H)| and max G·H, or the product only"
        ),
    )
    add("stop", ConfigValue("residual", In(STOPS), "stop on the residual, or at the δ floor"))
    add("max_outer", ConfigValue(40, NonNegativeInt, "outer steps at most"))
    add("max_time", ConfigValue(None, _optional_positive_finite, "wall-clock seconds for the whole solve"))
    add("max_backoffs", ConfigValue(2, NonNegativeInt, "retries with smaller δ steps after a failed step"))
    add("polish", ConfigValue(True, Bool, "solve the tightened NLP (δ = 0, active set fixed) at the end"))
    add("biactive_tol", ConfigValue(1e-6, _positive_finite, "a pair is biactive when both sides are below"))
    add("mu_init_factor", ConfigValue(1.0, _positive_finite, "warm-started steps: mu_init = factor·δ"))
    add(
        "warm_start",
        ConfigValue("auto", In(WARM_STARTS), "between steps: multipliers, primal (the point only) or auto"),
    )


def _declare_run(config: ConfigDict) -> None:
    add = config.declare
    add("options", ConfigValue({}, _ipopt_options, "Ipopt options, over DEFAULT_IPOPT (and the preset's)"))
    add("step_options", ConfigValue(None, _optional_callable, "callable δ -> dict of Ipopt options for a step"))
    add("transform_options", ConfigValue({}, _ipopt_options, "robocop.complementarity options (group_by, ...)"))
    add("executable", ConfigValue(None, _executable, "the ipopt executable (default find_ipopt())"))
    add(
        "progress", ConfigValue(None, _optional_bool, f"per-step line: True, False, None after {PROGRESS_AFTER} s")
    )
    add("tee", ConfigValue(False, Bool, "log each Ipopt run's output (INFO, after the run)"))
    add(
        "compact",
        ConfigValue(
            "auto", _auto_or_bool, "solve_ocp_mpcc: robocop.compact first (auto: switched/FESD, direct layout)"
        ),
    )
    add(
        "nl_cache",
        ConfigValue(
            True, _nl_cache, "write the .nl once, later only its values (δ in bounds only); or an NlCache to keep"
        ),
    )
    add(
        "persistent",
        ConfigValue(
            True, Bool, "with nl_cache: solve every step in one live ipopt process (robocop-ipopt-server)"
        ),
    )


def _build_config() -> ConfigDict:
    config = ConfigDict("robocop.mpcc")
    _declare_delta(config)
    _declare_stop(config)
    _declare_run(config)
    return config


CONFIG = _build_config()


def mpcc_options(preset: str | None = None, **options: Any) -> ConfigDict:
    """The checked options: :data:`CONFIG`'s defaults ← ``preset`` (a name in :data:`PRESETS`) ← ``options``.

    Raises :class:`MpccOptionsError` naming the option for an unknown name or a value outside its domain."""
    config = CONFIG()
    layers = [options]
    if preset is not None:
        if preset not in PRESETS:
            raise MpccOptionsError(f"preset={preset!r} is not one of {', '.join(PRESETS)}")
        layers.insert(0, PRESETS[preset])
    try:
        for layer in layers:
            layer = _no_none(layer)
            ipopt = layer.pop("options", None)
            config.set_value(layer)
            if ipopt:
                config.options = {**config.options, **_ipopt_options(ipopt)}
    except ValueError as err:
        known = ", ".join(CONFIG.keys())
        raise MpccOptionsError(f"{' '.join(str(err).split())} (the options: {known})") from None
    return config


def _no_none(layer: dict[str, Any]) -> dict[str, Any]:
    """``layer`` with None for a dict option read as empty; None for an option whose default is not None is an
    error (Pyomo's ConfigValue passes None by its domain)."""
    out = {}
    for key, value in layer.items():
        if value is None and key in ("options", "transform_options"):
            value = {}
        elif value is None and key in CONFIG and CONFIG.get(key).value() is not None:
            default = CONFIG.get(key).value()
            raise ValueError(f"invalid value for configuration {key!r}: None (default {default!r})")
        out[key] = value
    return out


def within_tol(res: Any, config: ConfigDict) -> bool:
    """Whether the residual ``res`` (a :class:`~pyomo_robocop.transform.complementarity.Residual`) is within
    ``tol``: with ``tol_measure="both"`` (default) max |min(G, H)| and max G·H both, with ``"product"`` max G·H
    only — nosnoc's ``comp_tol`` test, which a relaxed solve at δ = tol already meets (Scholtes: G·H ≤ δ)
    while max |min(G, H)| is still ~√δ·(the other side)."""
    if config.tol_measure == "product":
        return res.product <= config.tol
    return res <= config.tol


def first_delta(config: ConfigDict) -> float:
    """δ of the first step without a start point to read: ``delta0`` when it is a number, else 1 (0.1 for
    ``rule="barrier"``), never below the floor (the outer loop reads the start point:
    :func:`~pyomo_robocop.solve.first_step.start_delta`)."""
    given = config.delta0 if isinstance(config.delta0, float) else None
    delta = given if given is not None else (0.1 if config.rule == "barrier" else 1.0)
    return max(delta, config.delta_min)


def outer_emulation(scale: float, floor: float) -> dict[str, Any]:
    """Options that emulate ``δ ← scale·max(floor, min(δ, μ))`` by an outer sequence of warm-started solves:
    Ipopt's monotone barrier update applied to δ/``scale``, from ``scale``·0.1 down to ``scale``·``floor``
    with ``mu_init`` = δ/``scale``, stopping at the floor (it ends elsewhere than the in-run rule on
    nonconvex problems)."""

    def rule(delta: float) -> float:
        d = delta / scale
        return scale * max(floor, min(0.2 * d, d**1.5))

    return {
        "rule": rule if scale != 1.0 else "barrier",
        "delta0": 0.1 * scale,
        "delta_min": floor * scale,
        "stop": "delta_floor",
        "mu_init_factor": 1.0 / scale,
    }


def resolve_fallback(config: ConfigDict, exe: IpoptExecutable) -> ConfigDict:
    """``config`` itself, or — for ``rule="barrier_in_run"`` with ``in_run_fallback`` on an executable that
    cannot follow μ inside a run — a copy with :func:`outer_emulation` of its ``delta_scale`` and ``delta_min``."""
    if config.rule != "barrier_in_run" or not config.in_run_fallback or delta_library(exe) is not None:
        return config
    emulated = config()
    emulated.set_value(outer_emulation(config.delta_scale, config.delta_min))
    return emulated


def compladapt_loop(
    scale: float = 1.0,
    floor: float = 1e-6,
    executable: IpoptExecutable | None = None,
    on_objective: bool = True,
) -> dict:
    """Deprecated: use ``preset="pyrobocop_reference"`` (with ``delta_scale=scale``, ``delta_min=floor``).

    :func:`~pyomo_robocop.solve.mpcc.solve_mpcc` keywords for PyRoboCOP's ``compladapt = 1``: the in-run rule
    where ``executable`` can follow μ, else :func:`outer_emulation`."""
    warnings.warn(
        "compladapt_loop() is deprecated: pass preset='pyrobocop_reference' (delta_scale=..., delta_min=...)",
        DeprecationWarning,
        stacklevel=2,
    )
    if delta_library(executable or find_ipopt()) is not None:
        return {
            "rule": "barrier_in_run",
            "delta_scale": scale,
            "delta_min": floor,
            "delta0": 1.0,
            "delta_on_objective": on_objective,
        }
    return outer_emulation(scale, floor)
