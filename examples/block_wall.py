"""A block pushed against Coulomb friction to a wall, where it must stop: friction and the wall by complementarity.

A unit block on the floor (μ = 0.3, g = 9.81 m/s²), pushed by F ∈ [-20, 20] N from rest at p = 0 to rest at
the wall p_w = 1 m in t_f = 2 s, J = ∫ F² dt (``pyomo_robocop.testing.contact_problems.BlockWall``; T = 20
Radau elements, ncp = 1).  Friction is the usual stick/slip pair set: v = v⁺ - v⁻, friction f = (a⁻ - a⁺)/2
with a⁺ + a⁻ = 2μmg, v⁺ ⊥ a⁺ and v⁻ ⊥ a⁻ (sliding only on the edge of the friction cone); the wall is the gap
s = p_w - p ⊥ its force λ ≥ 0.  The optimum slides the block and lets friction and the wall stop it.

Measured (Ipopt 3.11.9, MUMPS): default settings from the "push" guess (a steady slide, every pair strictly
complementary, so δ0 = 1e-4): optimal, J = 16.482095589, residual ≤ 1e-8, the block never behind the wall
(p ≤ 1), the wall force used at the end.  From the "rest" guess: optimal, J = 16.518486321 (a nearby local
optimum).  Run from the repository root: ``python examples/block_wall.py``.
"""

from __future__ import annotations

import pyomo_robocop as prc
from pyomo_robocop.testing.contact_problems import BlockWall


def solve(guess: str = "push", T: int = 20, **options):
    """The block from ``guess`` ("push" or "rest") with the default δ loop (``options`` over it)."""
    tr = prc.transcribe(BlockWall(T=T, guess=guess), scheme="radau", ncp=1)
    return prc.solve_ocp_mpcc(tr, progress=False, **options)


def main() -> None:
    for guess in ("push", "rest"):
        res = solve(guess)
        y = res.algebraic
        print(
            f"guess {guess:5s} {res.status:8s} J = {res.objective:.9f}  max p = {res.states['p'].max():.9f}  "
            f"max wall force = {y['wall_force'].max():.3f}  residual {res.info['residual']:.1e}"
        )


if __name__ == "__main__":
    main()
