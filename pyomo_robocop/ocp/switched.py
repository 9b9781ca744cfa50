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
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from pyomo_robocop.problem import ProblemError


def add_filippov(
    ocp: Any,
    name: str,
    switching: Callable[[Any], Sequence[Any]],
    signs: Sequence[Sequence[float]],
    dynamics: Mapping[str, Sequence[Callable[[Any], Any]]],
) -> list[str]:
    """Declare Stewart's reformulation on ``ocp`` (module docstring); returns the mode weights' names."""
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
    # θ = λ = 0 at the start: the guess does not say which mode is active (a biactive pair), so the δ loop's
    # automatic δ0 starts loose (1); from θ = 1/n, λ = 0 it would start at 1e-4 and, on the friction cart-pole,
    # never leave the start point where static friction holds the cart (J = 6471.76 against 1259.95)
    theta = [ocp.algebraic(f"{name}_theta{i}", lb=0.0, ub=1.0, init=0.0) for i in range(n_modes)]
    lam = [ocp.algebraic(f"{name}_lambda{i}", lb=0.0, init=0.0) for i in range(n_modes)]
    mu = ocp.algebraic(f"{name}_mu")

    def indicator(v: Any, i: int) -> Any:
        values = list(switching(v))
        if len(values) != S.shape[1]:
            raise ProblemError(f"{name}: switching(v) gave {len(values)} values; signs has {S.shape[1]} columns")
        return -sum(S[i, j] * values[j] for j in range(S.shape[1]) if S[i, j])

    ocp.subject_to(lambda v: sum(getattr(v, t) for t in theta) - 1.0)
    for i in range(n_modes):
        ocp.subject_to(lambda v, i=i: indicator(v, i) - getattr(v, lam[i]) - getattr(v, mu))
        ocp.complementarity(theta[i], lam[i])
    for state, rhs in dynamics.items():
        ocp.set_der(state, lambda v, rhs=rhs: sum(getattr(v, t) * f(v) for t, f in zip(theta, rhs)))
    return theta
