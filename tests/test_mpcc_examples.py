"""The complementarity examples under examples/, solved end to end (pushing with slipping, spec §6.8)."""

from __future__ import annotations

import pytest

from pyomo_robocop.testing.contacts import SLIPPING_REFERENCE, PlanarPusherSlipping

# Our default loop (scholtes per pair, δ ×0.1 from 1, polish) ends in a local optimum of this nonconvex MPCC
# that the linear solver's rounding picks: J = 10.674124052 with Debian 12's MUMPS 5.5.1, 10.654609452 with
# MUMPS 5.7.3 (the same .nl files, measured here).  So the value is asserted to 1 % of the reference's
# 10.59652327 (those two are 0.73 % and 0.55 % above it) and the point by its properties: optimal status,
# residual ≤ 1e-8, S-stationary, the goal orientation reached.
DEFAULT_OBJECTIVE_REL_TOL = 1e-2


@pytest.fixture(scope="module")
def pushing_slipping(example_script):
    """examples/pushing_slipping.py: solve_default, solve_reference."""
    return example_script("pushing_slipping")


@pytest.fixture(scope="module")
def slipping_default(pushing_slipping):
    return pushing_slipping.solve_default()


def test_pushing_slipping_default_loop_is_optimal_with_small_residual(slipping_default):
    res = slipping_default
    assert res.status == "optimal", res.message
    assert res.info["residual"] <= 1e-8
    assert res.info["certificate"].stationarity == "S"
    reference = SLIPPING_REFERENCE["objective"]
    assert res.objective == pytest.approx(reference, rel=DEFAULT_OBJECTIVE_REL_TOL)
    assert res.final_state[2] == pytest.approx(3.14159265, abs=1e-7)


def test_pushing_slipping_first_step_restores_feasibility_in_one_go(slipping_default):
    """Issue 18: the zero guess decides no pair (and misses the goal by π), so the first relaxed step's restoration
    phase goes on until the infeasibility is down to a tenth (solve/first_step.py).  Measured: 113 iterations in
    the first step (281 with Ipopt's own 0.9), 282 in the loop (449; the one-run reference settings take 155)."""
    iterations = slipping_default.info["mpcc"].trace["iterations"]
    assert iterations.iloc[0] <= 150
    assert iterations.sum() <= 330


@pytest.fixture(scope="module")
def slipping_reference(in_run_ipopt, pushing_slipping):
    return pushing_slipping.solve_reference()


def test_pushing_slipping_reference_settings_run(slipping_reference):
    """The reference's compl = 1 with δ following μ inside one run: what it must reach whatever the optimum."""
    res = slipping_reference
    assert res.info["rule"] == "barrier_in_run"
    assert res.status == "relaxed", res.message  # the relaxed problem solved, δ on its floor
    n_cc = PlanarPusherSlipping().n_cc
    path = res.info["mpcc"].delta_path
    assert path["delta"].iloc[0] == pytest.approx(n_cc * 0.1)  # δ_ref = min(1, μ0 = 0.1) before any callback
    assert res.info["delta"] == pytest.approx(n_cc * 1e-6)  # δ_ref on the floor 1e-6 (α = n_cc)
    # each element's Σ φ ≤ n_cc·δ = n_cc²·1e-6 (+ Ipopt's bound relaxation 1e-8), so each product is too
    assert res.info["mpcc"].residual.product <= n_cc**2 * 1e-6 + 1e-8
    assert res.final_state[2] == pytest.approx(3.14159265, abs=1e-7)


def test_pushing_slipping_reference_settings_objective(slipping_reference):
    """Spec §6.8 / Appendix A: J = 10.59652327, final x3 = 0.44760793, 156 iterations.  Measured: rel. diff
    1.2e-10, x3 = 0.447607927, 155 iterations (δ applied at objective evaluations too; without them the run
    ends at another local optimum, J = 10.6047, x3 = 3.7e-6)."""
    res = slipping_reference
    assert res.objective == pytest.approx(SLIPPING_REFERENCE["objective"], rel=1e-4)
    assert res.final_state[3] == pytest.approx(SLIPPING_REFERENCE["final_x3"], abs=1e-4)
    assert res.iterations == pytest.approx(SLIPPING_REFERENCE["iterations"], rel=0.05)


def test_pushing_slipping_second_goal_sticks_and_slips(pushing_slipping):
    """The paper's second goal (0, 0.5, π): the default loop reaches it with contact slip in some elements and
    sticking in others, slip only on the friction-cone edge of its direction, f_n ≤ 0.5.  Measured: J =
    15.5870910 (optimal, S-stationary), 51 sliding and 49 sticking elements; no reference value exists for
    this goal, so J is checked to 1 % of our own measurement (the local optimum is the linear solver's pick,
    as for the first goal)."""
    res = pushing_slipping.solve_default((0.0, 0.5), progress=False)
    assert res.status == "optimal", res.message
    assert res.info["residual"] <= 1e-8
    assert res.final_state[:3] == pytest.approx([0.0, 0.5, 3.14159265], abs=1e-7)
    assert res.objective == pytest.approx(15.5870910, rel=1e-2)
    y, u = res.algebraic, res.controls
    assert u["u0"].max() <= 0.5 + 1e-8  # f_n ≤ 0.5
    sliding = (y["y2"] > 1e-6) | (y["y3"] > 1e-6)  # ṗ_y = hl·(y2 - y3) + … ≠ 0 only here
    assert sliding.sum() >= 10 and (~sliding).sum() >= 10
    # y1 ⊥ y2, y0 ⊥ y3: slipping one way only on the matching edge of the cone
    assert (y.loc[y["y2"] > 1e-6, "y1"].abs() <= 1e-6).all()
    assert (y.loc[y["y3"] > 1e-6, "y0"].abs() <= 1e-6).all()
