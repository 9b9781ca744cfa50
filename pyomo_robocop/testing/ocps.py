"""Test problems stated with the OCP verbs (:class:`~pyomo_robocop.OCP`), for the tests, benchmarks and guide.

pendulum_ocp       the swing-up of ``examples/pendulum.py`` (spec §6.1) with the ω̇ row divided by I
vbp_ocp            VBP example 1 (spec §6.11), one complementarity pair (``VBPExample(1)`` as verbs)
double_integrator  the minimum-time double integrator of ``examples/min_time_double_integrator.py``
"""

from __future__ import annotations

from typing import Any

import numpy as np

from pyomo_robocop.ocp import OCP


def pendulum_ocp(
    T: int = 150,
    tf: float = 7.5,
    theta0: float = 0.0,
    tau_max: float = 10.0,
    damping: float | None = None,
    **init: Any,
) -> OCP:
    """θ̇ = ω, ω̇ = (τ - g sin θ - b ω)/g, L = (θ - π)² + ω² + 0.01 τ², from (θ0, 0) over [0, tf] on T
    elements, |τ| ≤ ``tau_max``; b = 0.01, or with ``damping`` the parameter ``damping`` held at that value
    (lb = ub, a constant a resolver can change); ``init`` the guesses by name (``theta=``, ``omega=``,
    ``tau=``)."""
    ocp = OCP(T=T, tf=tf)
    ocp.state("theta", lb=-2 * np.pi, ub=2 * np.pi, start=theta0, init=init.get("theta", 0.0))
    ocp.state("omega", lb=-10, ub=10, start=0.0, init=init.get("omega", 0.0))
    ocp.control("tau", lb=-tau_max, ub=tau_max, init=init.get("tau", 0.0))
    ocp.set_der("theta", lambda v: v.omega)
    if damping is None:
        ocp.set_der("omega", lambda v: (v.tau - 9.81 * np.sin(v.theta) - 0.01 * v.omega) / 9.81)
    else:
        ocp.parameter("damping", lb=damping, ub=damping, init=damping)
        ocp.set_der("omega", lambda v: (v.tau - 9.81 * np.sin(v.theta) - v.damping * v.omega) / 9.81)
    ocp.add_objective(running=lambda v: (v.theta - np.pi) ** 2 + v.omega**2 + 0.01 * v.tau**2)
    return ocp


def vbp_ocp(T: int = 100, x0: float = 1.0, **horizon: Any) -> OCP:
    """ẋ = 3x - v/2 + 3u, 0 ≤ v ⊥ w ≥ 0 with w = v - 2u, L = x² + u², x(0) = ``x0``; ``horizon`` the
    OCP's ``tf=`` (default 1) and ``tf_init=``."""
    ocp = OCP(T=T, **({"tf": 1.0} | horizon))
    ocp.state("x", start=x0)
    ocp.control("u")
    ocp.algebraic("v", lb=0.0)
    ocp.algebraic("w", lb=0.0)
    ocp.set_der("x", lambda s: 3 * s.x - 0.5 * s.v + 3 * s.u)
    ocp.subject_to(lambda s: s.w - (s.v - 2 * s.u))
    ocp.complementarity("v", "w")
    ocp.add_objective(running=lambda s: s.x**2 + s.u**2)
    return ocp


def double_integrator(T: int = 82, vmax: float | None = None, x0: float = 0.0) -> OCP:
    """Minimum time from rest at ``x0`` to rest at 1 with |u| ≤ 1 (and |v| ≤ ``vmax``); t_f ∈ [0.1, 10],
    guess 3, x guessed as t/3."""
    speed = np.inf if vmax is None else vmax
    ocp = OCP(T=T, tf=(0.1, 10.0), tf_init=3.0)  # t_f is a decision in [0.1, 10], guess 3
    ocp.state("x", start=x0, end=1.0, init=lambda t: t / 3.0)  # a guess as a function of time
    ocp.state("v", lb=-speed, ub=speed, start=0.0, end=0.0)
    ocp.control("u", lb=-1.0, ub=1.0)
    ocp.set_der("x", lambda v: v.v)
    ocp.set_der("v", lambda v: v.u)
    ocp.add_objective(terminal=lambda v: v.tf)  # minimum time: v.tf is the final time
    return ocp
