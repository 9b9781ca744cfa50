"""Minimum-time double integrator with the OCP verbs: a free final time, bang-bang control (issue 17 item 2).

Model (SI units): position x, speed v, acceleration u with |u| ≤ 1; from rest at x = 0 to rest at x = 1 in the
least time t_f.  The optimum is bang-bang: full acceleration, then full braking, t_f = 2 (switch at t = 1).
With the speed bounded, |v| ≤ 0.8, it accelerates for 0.8 s, cruises 0.45 s and brakes for 0.8 s:
t_f = 1/0.8 + 0.8 = 2.05.

The discretised problem (Radau with one point, i.e. implicit Euler, on T elements of width t_f/T) reaches these
values exactly when every switch falls on an element boundary: T even for t_f = 2, T a multiple of 41 for
2.05 (0.8 : 0.45 : 0.8 = 16 : 9 : 16 elements); the default T = 82 does both, and the remaining error is
Ipopt's tolerance (≈ 4e-6 relative at tol = 1e-6, 6e-9 at tol = 1e-10).  On another T the error is O(1/T).

The problem, stated with the OCP verbs, is ``pyomo_robocop.testing.ocps.double_integrator`` (also written
out in docs/guide/free-final-time.md).  Run from the repository root:
``python examples/min_time_double_integrator.py``.
"""

from __future__ import annotations

from pyomo_robocop.testing.ocps import double_integrator  # the OCP verbs: state, control, set_der, ...

EXACT = {None: 2.0, 0.8: 1 / 0.8 + 0.8}  # t_f for the speed bound None (none) and 0.8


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
