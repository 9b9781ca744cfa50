"""Switched (Filippov) dynamics in Stewart's form: the package builds the mode weights and the pairs.

The user gives switching functions ``c(x)`` (n_c of them), a sign matrix ``S`` (one row per mode: the signs
of ``c`` in that mode's region, e.g. ``[[1], [-1]]`` for v > 0 and v < 0) and one right-hand side per mode for
each switched state.  With the indicator ``g(x) = −S·c(x)`` (smallest for the mode whose region holds x), the
dynamics are ``ẋ = Σᵢ θᵢ fᵢ(x)`` with θ the solution of the LP ``min gᵀθ, Σθ = 1, θ ≥ 0``, written by its
KKT conditions:

    g_i(x) − λ_i − μ = 0,   Σ θ_i = 1,   0 ≤ θ_i ⊥ λ_i ≥ 0.

Inside a region one θ is 1; on a surface of discontinuity the θ's mix (Filippov's convex combination: a
sliding mode, e.g. a block held by static friction).  The variables are algebraic variables of the OCP named
``<name>_theta<i>``, ``<name>_lambda<i>``, ``<name>_mu``; the pairs go through the δ loop like any other.

The **step form** (``form="step"``, nosnoc's ``PssMode.STEP``) writes the same regions with one step function
per switching function instead of one weight per mode: α_j ∈ [0, 1] is H(c_j(x)) — 1 where c_j > 0, 0 where
c_j < 0, in between on the surface — by the complementarity conditions of the LP ``min −c_j α_j, 0 ≤ α_j ≤ 1``:

    c_j(x) = λ⁺_j − λ⁻_j,   α_j + β_j = 1,   0 ≤ α_j ⊥ λ⁻_j ≥ 0,   0 ≤ β_j ⊥ λ⁺_j ≥ 0,

and the mode weights are products θ_i = Π_j (α_j if S_ij = 1, β_j if S_ij = −1; 1 if 0).  Variables
``<name>_alpha<j>``, ``<name>_beta<j>``, ``<name>_lambda_p<j>``, ``<name>_lambda_n<j>``; 2·n_c pairs (Stewart: one
per mode), so it pays with many switching functions (2^n_c modes); S must then list every sign pattern
(rows of ±1, no zeros: each region is a full sign pattern of c).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from pyomo_robocop.problem import ProblemError

FORMS = ("stewart", "step")
STARTS = ("balanced", "zero", "uniform")


def add_filippov(
    ocp: Any,
    name: str,
    switching: Callable[[Any], Sequence[Any]],
    signs: Sequence[Sequence[float]],
    dynamics: Mapping[str, Sequence[Callable[[Any], Any]]],
    form: str = "stewart",
    start: str | None = None,
) -> list[str]:
    """Declare the Filippov system on ``ocp`` in Stewart's or the step form (module docstring); returns the
    names of the mode weights θ (Stewart) or of the step functions α (step).  ``start`` the initial guess of
    Stewart's variables (:data:`STARTS`; None: ``"balanced"``, the step form ``"zero"``): ``"balanced"``
    θ = 1/n, λ = n, μ = −n (n modes), ``"zero"`` θ = λ = μ = 0, ``"uniform"`` θ = λ = 1/n, μ = 1 (nosnoc's
    guess, σ0/n with σ0 = 1)."""
    if form not in FORMS:
        raise ProblemError(f"{name}: form={form!r} is not one of {', '.join(FORMS)}")
    start = start or ("zero" if form == "step" else "balanced")
    if start not in STARTS or (form == "step" and start != "zero"):
        raise ProblemError(f"{name}: start={start!r} is not one of {', '.join(STARTS)} (step form: 'zero')")
    S = np.asarray(signs, dtype=float)
    if S.ndim != 2 or S.shape[0] < 2 or not np.isin(S, (-1.0, 0.0, 1.0)).all():
        raise ProblemError(f"{name}: signs must be a -1/0/1 matrix, one row per mode (≥ 2 modes), got {signs!r}")
    n_modes = S.shape[0]
    if not callable(switching):
        raise ProblemError(f"{name}: switching must be a function of v returning the n_c = {S.shape[1]} values")
    states = [s.name for s in ocp._states]
    for state, rhs in dynamics.items():
        if state not in states or state in ocp._dynamics:
            raise ProblemError(f"{name}: {state!r} is not a declared state without a derivative yet")
        if len(rhs) != n_modes or not all(callable(f) for f in rhs):
            raise ProblemError(f"{name}: dynamics[{state!r}] must be {n_modes} functions of v, one per mode")
    if form == "step":
        return _add_step(ocp, name, switching, S, dynamics)
    theta_0, lambda_0, mu_0 = _stewart_start(start, n_modes)
    theta = [ocp.algebraic(f"{name}_theta{i}", lb=0.0, ub=1.0, init=theta_0) for i in range(n_modes)]
    lam = [ocp.algebraic(f"{name}_lambda{i}", lb=0.0, init=lambda_0) for i in range(n_modes)]
    mu = ocp.algebraic(f"{name}_mu", init=mu_0)

    def indicator(v: Any, i: int) -> Any:
        values = _checked_values(name, switching, v, S.shape[1])
        return -sum(S[i, j] * values[j] for j in range(S.shape[1]) if S[i, j])

    ocp.subject_to(lambda v: sum(getattr(v, t) for t in theta) - 1.0)
    for i in range(n_modes):
        ocp.subject_to(lambda v, i=i: indicator(v, i) - getattr(v, lam[i]) - getattr(v, mu))
        ocp.complementarity(theta[i], lam[i])
    for state, rhs in dynamics.items():
        ocp.set_der(state, lambda v, rhs=rhs: sum(getattr(v, t) * f(v) for t, f in zip(theta, rhs)))
    return theta


def _stewart_start(start: str, n_modes: int) -> tuple[float, float, float]:
    """(θ, λ, μ) of a start.  The δ loop's automatic δ0 must start loose (1) when the guess says nothing about
    the active mode: from θ = 1/n, λ = 0 it would start at 1e-4 and, on the friction cart-pole, never leave
    the start point where static friction holds the cart (J = 6471.76 against 1259.95).  "zero" does it by
    biactive pairs (θ = λ = 0), "balanced" by products θ·λ = 1 — with Σθ = 1 and g − λ − μ = 0 holding
    where c(x) = 0, so Ipopt's first solve starts nearer a solution (motor with friction on Radau 2: 76 → 20
    iterations; over the loop, compacted, 294 → 238, the cart-pole's Radau 2 + FESD 442 → 369, the same J;
    ``benchmarks/nonsmooth_layouts.py``); "uniform" is nosnoc's (products 1/n², δ0 1/n² unless given)."""
    n = float(n_modes)
    return {"balanced": (1.0 / n, n, -n), "zero": (0.0, 0.0, 0.0), "uniform": (1.0 / n, 1.0 / n, 1.0)}[start]


def _checked_values(name: str, switching: Callable, v: Any, n_c: int) -> list:
    values = list(switching(v))
    if len(values) != n_c:
        raise ProblemError(f"{name}: switching(v) gave {len(values)} values; signs has {n_c} columns")
    return values


def _add_step(ocp: Any, name: str, switching: Callable, S: np.ndarray, dynamics: Mapping) -> list[str]:
    """The step form (module docstring); returns the α names."""
    n_modes, n_c = S.shape
    if (S == 0).any() or len({tuple(row) for row in S}) != n_modes:
        raise ProblemError(f"{name}: the step form needs each row of signs a distinct ±1 pattern (no zeros)")
    # α = β = λ± = 0 at the start: undecided, so the δ loop starts loose (as for Stewart's θ, λ)
    alpha = [ocp.algebraic(f"{name}_alpha{j}", lb=0.0, ub=1.0) for j in range(n_c)]
    beta = [ocp.algebraic(f"{name}_beta{j}", lb=0.0, ub=1.0) for j in range(n_c)]
    plus = [ocp.algebraic(f"{name}_lambda_p{j}", lb=0.0) for j in range(n_c)]
    minus = [ocp.algebraic(f"{name}_lambda_n{j}", lb=0.0) for j in range(n_c)]
    for j in range(n_c):
        ocp.subject_to(
            lambda v, j=j: _checked_values(name, switching, v, n_c)[j] - getattr(v, plus[j]) + getattr(v, minus[j])
        )
        ocp.subject_to(lambda v, j=j: getattr(v, alpha[j]) + getattr(v, beta[j]) - 1.0)
        ocp.complementarity(alpha[j], minus[j])
        ocp.complementarity(beta[j], plus[j])

    def weight(v: Any, i: int) -> Any:
        factors = [getattr(v, alpha[j] if S[i, j] > 0 else beta[j]) for j in range(n_c)]
        product = factors[0]
        for f in factors[1:]:
            product = product * f
        return product

    for state, rhs in dynamics.items():
        ocp.set_der(state, lambda v, rhs=rhs: sum(weight(v, i) * f(v) for i, f in enumerate(rhs)))
    return alpha
