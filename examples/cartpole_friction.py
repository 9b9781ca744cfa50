"""A cart-pole with Coulomb friction on the cart (nosnoc's "cart-pole with friction"), through ``OCP.switched``.

Swing the pole up from hanging (p = 1 m) in 5 s; the cart's friction F = 2 N switches on the sign of its velocity
(Stewart's form, :mod:`pyomo_robocop.ocp.switched`).  Costs as nosnoc's example: running
(x − x*)ᵀ diag(10, 100, 1, 1)(x − x*) + u², terminal diag(500, 100, 10, 10), |u| ≤ 30 N, |p| ≤ 5 m; u piecewise
constant on 20 control stages.  The problem is :func:`pyomo_robocop.testing.nonsmooth.cartpole_friction_ocp`.

Measured (implicit Euler, default δ loop): 2 elements per stage (40 elements) J = 1259.952, 4 per stage (80)
J = 770.0484 — issue 21's numbers (nosnoc prints half: its implicit-Euler weight h/2).  First-second
re-simulation error on 40 elements: implicit Euler 2.62, Radau 2 0.157, Radau 2 with FESD 0.150 (nosnoc's
FESD on the same settings 0.147, same metric).  Both need the loose first δ: from δ0 = 1e-4 the loop
never leaves the start point, where static friction holds the cart (J = 6471.76).

Run: ``python examples/cartpole_friction.py [elements per stage]``.
"""

from __future__ import annotations

import sys

import numpy as np

from pyomo_robocop.testing.nonsmooth import (
    CARTPOLE_STATES,
    boundary_states,
    cartpole_friction_ocp,
    cartpole_rhs,
    resimulate,
    stage_controls,
)

STAGES, TF = 20, 5.0
REFERENCE_J = {2: 1259.952, 4: 770.0484}  # issue 21, implicit Euler


def solve(elements_per_stage: int = 2, **loop):
    """The implicit-Euler solution on ``STAGES × elements_per_stage`` elements (the default δ loop)."""
    return cartpole_friction_ocp(STAGES, elements_per_stage, TF).solve(progress=False, **loop)


def first_second_error(res, elements_per_stage: int) -> float:
    """max over the element boundaries t ≤ 1 s of ‖x_sim(t) − x(t)‖₂, x_sim the controls re-simulated (a FESD
    result retimed first: ``get_fesd(model).retime(res)``)."""
    frame = boundary_states(res, CARTPOLE_STATES)
    frame = frame[frame.index <= 1.0 + 1e-9]
    states = frame.to_numpy()
    u = stage_controls(res, "u", elements_per_stage)
    sim = resimulate(cartpole_rhs, states[0], np.linspace(0.0, TF, STAGES + 1), u, 2, frame.index.to_numpy())
    return float(np.linalg.norm(sim.states - states, axis=1).max())


def main(elements_per_stage: int = 2) -> None:
    res = solve(elements_per_stage)
    reference = REFERENCE_J.get(elements_per_stage)
    print(
        f"cart-pole with friction, {STAGES * elements_per_stage} elements: {res.status}, J = {res.objective:.4f} "
        f"(issue 21: {reference}); final θ = {res.states['theta'].iloc[-1]:.4f}"
    )
    print(f"  first-second re-simulation error: {first_second_error(res, elements_per_stage):.4f}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 2)
