"""A linear motor with guide friction (nosnoc's "motor with friction"), stated with ``OCP.switched``.

The slide (mass m1, velocity v1) is pulled by the coil's Lorentz force K_F·I and a spring to the load; the guide's
Coulomb friction F_R = 2.1 N opposes v1, so the right-hand side switches on the sign of v1 (Stewart's form: two
modes, weights θ, multipliers λ, μ, pairs θᵢ ⟂ λᵢ — :mod:`pyomo_robocop.ocp.switched`).  Minimise ∫u² over
0.08 s on 30 control stages (u piecewise constant, |u| ≤ 5 V), two implicit-Euler elements per stage, from rest
to x(t_f) = (0.01, 0, 0.01, 0, 0).  The problem is :func:`pyomo_robocop.testing.nonsmooth.motor_friction_ocp`.

Measured (implicit Euler, 60 elements): J = 1.1504003 from δ0 = 1e-4, the local optimum the issue records;
from δ0 = 1 (the automatic δ0 of the switched layer's undecided start, and nosnoc's σ0 = 1) the loop ends at
J = 1.1515203, nosnoc's own value — the issue's "1.1504 vs 1.1515" is two local optima, not a tolerance.
The controls re-simulated with scipy's event-detecting ``solve_ivp`` change the sign of v1 at t = 0.03576 s
and 0.05114 s; the grid puts both switches on element boundaries (0.03600, 0.05067 s), final-state error of
the re-simulation 0.373.  Radau with two points and switch detection (``robocop.fesd``, Σh fixed per control
stage, :func:`solve_fesd`; the δ loop compacts the layout, ``robocop.compact``): J = 0.864045, switches
0.035525 and 0.042667 s against the re-simulated 0.035525 and 0.042663 (errors ≤ 5e-6 s), final-state error
0.0138 (nosnoc's FESD on the same settings: 0.110).  On the direct layout (``compact=False``) the loop ends at
another local point: J = 0.853962, switches within 1e-5 s, final-state error 0.0136.

Run: ``python examples/motor_friction.py``.
"""

from __future__ import annotations

import numpy as np

from pyomo_robocop.testing.nonsmooth import (
    MOTOR_STATES,
    MOTOR_TARGET,
    mode_switches,
    motor_friction_ocp,
    motor_rhs,
    resimulate,
    sign_changes,
    stage_controls,
)

STAGES, ELEMENTS_PER_STAGE, TF = 30, 2, 0.08
REFERENCE_J = 1.1504  # issue 21, implicit Euler


def solve(delta0: float | None = 1e-4, **loop):
    """The implicit-Euler solution (Radau, one point per element) from the δ loop's first δ ``delta0``."""
    return motor_friction_ocp(STAGES, ELEMENTS_PER_STAGE, TF).solve(delta0=delta0, progress=False, **loop)


def solve_fesd(ncp: int = 2, **fesd):
    """Radau with ``ncp`` points and switch detection (``robocop.fesd``, Σh fixed per control stage); returns
    (result in FESD time, the FESD record)."""
    import pyomo.environ as pe

    import pyomo_robocop as prc
    from pyomo_robocop.transform.fesd import get_fesd

    tr = motor_friction_ocp(STAGES, ELEMENTS_PER_STAGE, TF).transcribe("radau", ncp)
    pe.TransformationFactory("robocop.fesd").apply_to(tr.model, elements_per_group=ELEMENTS_PER_STAGE, **fesd)
    res = prc.solve_ocp_mpcc(tr, tol=1e-6, progress=False)
    record = get_fesd(tr.model)
    return record.retime(res), record


def check(res, grid=None) -> dict:
    """Re-simulate the controls: switching times of both (s) and the final-state error ‖x(t_f) − x*‖;
    ``grid`` the element boundaries (default the nominal ones; with FESD ``record.boundaries``)."""
    stage_times = np.linspace(0.0, TF, STAGES + 1)
    sim = resimulate(motor_rhs, np.zeros(5), stage_times, stage_controls(res, "u", ELEMENTS_PER_STAGE), 1, [TF])
    grid = np.linspace(0.0, TF, STAGES * ELEMENTS_PER_STAGE + 1) if grid is None else grid
    return {
        "switches (solution)": mode_switches(res, "friction_theta0", grid),
        "switches (re-simulated)": sign_changes(sim),
        "final-state error": float(np.linalg.norm(sim.states[-1] - np.asarray(MOTOR_TARGET))),
    }


def main() -> None:
    res = solve()
    print(f"motor with friction, implicit Euler: {res.status}, J = {res.objective:.7f} (issue 21: {REFERENCE_J})")
    print(res.states[list(MOTOR_STATES)].iloc[-1].round(6).to_dict())
    for key, value in check(res).items():
        print(f"  {key}: {np.round(value, 6)}")
    res, record = solve_fesd()
    J = res.objective - record.equilibration_value()
    print(f"Radau 2 with FESD: {res.status}, J = {J:.6f}")
    for key, value in check(res, record.boundaries).items():
        print(f"  {key}: {np.round(value, 6)}")


if __name__ == "__main__":
    main()
