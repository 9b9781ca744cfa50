"""Minimum-time double integrator with the OCP verbs: a free final time, bang-bang control (issue 17 item 2).

Model (SI units): position x, speed v, acceleration u with |u| ≤ 1; from rest at x = 0 to rest at x = 1 in the
least time t_f.  The optimum is bang-bang: full acceleration, then full braking, t_f = 2 (switch at t = 1).
With the speed bounded, |v| ≤ 0.8, it accelerates for 0.8 s, cruises 0.45 s and brakes for 0.8 s:
t_f = 1/0.8 + 0.8 = 2.05.

The discretised problem (Radau with one point, i.e. implicit Euler, on T elements of width t_f/T) reaches these
values exactly when every switch falls on an element boundary: T even for t_f = 2, T a multiple of 41 for
2.05 (0.8 : 0.45 : 0.8 = 16 : 9 : 16 elements); the default T = 82 does both, and the remaining error is
Ipopt's tolerance (≈ 4e-6 relative at tol = 1e-6, 6e-9 at tol = 1e-10).  On another T the error is O(1/T).

Run from the repository root: ``python examples/min_time_double_integrator.py``.
"""

from __future__ import annotations

import numpy as np

import pyomo_robocop as prc

EXACT = {None: 2.0, 0.8: 1 / 0.8 + 0.8}  # t_f for the speed bound None (none) and 0.8


def double_integrator(T: int = 82, vmax: float | None = None) -> prc.OCP:
    """The minimum-time problem on T elements, with |v| ≤ vmax when given."""
    speed = np.inf if vmax is None else vmax
    ocp = prc.OCP(T=T, tf=(0.1, 10.0), tf_init=3.0)  # t_f is a decision in [0.1, 10], guess 3
    ocp.state("x", start=0.0, end=1.0, init=lambda t: t / 3.0)  # a guess as a function of time
    ocp.state("v", lb=-speed, ub=speed, start=0.0, end=0.0)
    ocp.control("u", lb=-1.0, ub=1.0)
    ocp.set_der("x", lambda v: v.v)
    ocp.set_der("v", lambda v: v.u)
    ocp.add_objective(terminal=lambda v: v.tf)  # minimum time: v.tf is the final time
    return ocp


def main(T: int = 82, options: dict | None = None) -> dict:
    """Solve both cases, print t_f against the closed form; returns ``{vmax: Result}``."""
    results = {}
    for vmax, exact in EXACT.items():
        res = double_integrator(T, vmax).solve(options=options)
        tf = res.parameters["tf"]
        bound = "none" if vmax is None else f"{vmax}"
        print(
            f"|v| <= {bound:>4}: {res.status:8s} t_f = {tf:.9f}  (exact {exact:.9f}, rel. error "
            f"{abs(tf - exact) / exact:.1e}, {res.iterations} Ipopt iterations)"
        )
        results[vmax] = res
    return results


if __name__ == "__main__":
    main()
