"""A hopping mass (gap ⊥ contact force) solved with the default δ loop, whose first δ comes from the guess.

A unit point mass on the ground, a vertical thrust f ∈ [0, 40] N, gravity 9.81 m/s²; the ground force λ ≥ 0
acts only at contact, z ≥ 0 ⊥ λ ≥ 0.  Reach z = 1 m at t_f = 1 s: J = ∫ 0.01 f² dt + 10 (z(t_f) - 1)²
(``pyomo_robocop.testing.contact_problems.Hopper``; T = 20 Radau elements, ncp = 1).  Standing still costs
J = 10 and is a local minimum of the MPCC (any thrust below g is taken by the ground).

The default loop reads δ0 from the start point (``solve/first_step.py``): the hop guess is strictly
complementary at every pair (no ground force in the air), so δ0 = 1e-4 and the first relaxed problem is already
close to the exact one — it does not let the ground carry the mass across a gap.  With δ0 = 1 (the former
default) the first relaxed solve "levitates": λ·z ≤ 1 lets the ground hold the mass up, and the first step's
objective is far below the final one.

Measured (Ipopt 3.11.9, MUMPS): default settings from the hop guess: optimal, J = 1.0514405855, max z = 1.044,
first step at δ = 1e-4 with J = 1.0513 (no levitation); δ0 = 1: optimal, J = 1.0341491551 (another local
optimum), first step J = 0.376 (levitating: max λ·z = 0.99999995, the bound δ; from δ0 = 1e-4 it is
9.9997e-5).  Run from the repository root: ``python examples/hopper.py``.
"""

from __future__ import annotations

import pyomo_robocop as prc
from pyomo_robocop.testing.contact_problems import Hopper


def solve(guess: str = "hop", T: int = 20, **options):
    """The hopper from ``guess`` ("hop" or "rest") with the default δ loop (``options`` over it)."""
    tr = prc.transcribe(Hopper(T=T, guess=guess), scheme="radau", ncp=1)
    return prc.solve_ocp_mpcc(tr, progress=False, **options)


def levitation(res) -> float:
    """max λ·z over the collocation points: how far the ground force acts across a gap."""
    y = res.algebraic
    return float((y["force"] * y["gap"]).max())


def main() -> None:
    for label, options in (("default (delta0 from the guess)", {}), ("delta0 = 1", {"delta0": 1.0})):
        res = solve(**options)
        first = res.info["trace"].iloc[0]
        print(
            f"{label:32s} {res.status:8s} J = {res.objective:.10f}  max z = {res.states['z'].max():.4f}  "
            f"residual {res.info['residual']:.1e}  first step: delta = {first['delta']:.0e}, "
            f"J = {first['objective']:.4f}"
        )


if __name__ == "__main__":
    main()
