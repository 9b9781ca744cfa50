"""Hybrid MPC on pushing against MuJoCo (issue 19, case 2): the MJCF pusher–slider behaves as
PlanarPusherSlipping says in its basic modes, and a short closed loop (in-run pair handling) drives the slider
towards the goal, records every re-solve and survives a forced failure by its fallback."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("mujoco")

from pyomo_robocop.testing.contacts import PlanarPusherSlipping  # noqa: E402
from pyomo_robocop.testing.mujoco_models import pusher_slider_maps  # noqa: E402
from pyomo_robocop.testing.pushing_plant import (  # noqa: E402
    PusherSliderPlant,
    pose_error,
    run_pushing_mpc,
    simulated_mode,
)


def push(x0, velocity, seconds=1.0):
    """Hold the pusher's world velocity from the class state ``x0``; (final state, last step's slip, contact)."""
    plant = PusherSliderPlant(PlanarPusherSlipping())
    plant.reset(x0)
    for _ in range(int(round(seconds / 0.1))):
        x = plant.step(velocity, 0.1)
    return x, plant.slip, plant.in_contact


def test_state_map_round_trip_and_reset():
    problem = PlanarPusherSlipping()
    to_mujoco, from_mujoco = pusher_slider_maps(problem)
    x = np.array([0.1, -0.2, 0.7, -0.4])
    assert from_mujoco(*to_mujoco(x)) == pytest.approx(x, abs=1e-12)
    # after the reset's 50 ms of settling the feet have sunk < 0.1 mm and nothing else moved
    assert PusherSliderPlant(problem).reset(x) == pytest.approx(x, abs=1e-6)


def test_push_through_the_face_centre_translates_without_turning():
    x, slip, touching = push([0.0, 0.0, 0.0, 0.0], [0.05, 0.0])
    assert touching and simulated_mode(slip) == "stick"
    # 5 cm of pusher motion: the slider follows (less the servo lag and contact depth, measured 3.0 mm),
    # straight, without turning
    assert 0.046 < x[0] < 0.05
    assert abs(x[1]) < 1e-6 and abs(x[2]) < 1e-6 and abs(x[3]) < 1e-6


@pytest.mark.parametrize("x3", [0.5, -0.5])
def test_push_off_centre_turns_the_way_the_class_says(x3):
    problem = PlanarPusherSlipping()
    x, slip, touching = push([0.0, 0.0, 0.0, x3], [0.05, 0.0])
    # the class: θ̇ = L₂₂ (−p_y f_n + p_x f_t) with f_t = 0 → sign(θ̇) = −sign(p_y) = −sign(x3)
    rhs = np.zeros(6, dtype=object)
    problem.constraint(rhs, 0.0, [0, 0, 0, x3], np.zeros(4), np.zeros(4), [0.5, 0.0], [])
    assert np.sign(x[2]) == np.sign(-rhs[2]) == -np.sign(x3)
    assert 0.1 < abs(x[2]) < 0.5 and touching
    assert x[0] > 0.04


@pytest.mark.parametrize("vy, mode", [(0.05, "slip up"), (-0.05, "slip down")])
def test_push_outside_the_friction_cone_slips(vy, mode):
    """A pusher velocity at 45° to the face normal, beyond the cone (μ = 0.3 ≈ 17°): the pusher slides along
    the face the way it is pushed, x3 moves that way."""
    x, slip, touching = push([0.0, 0.0, 0.0, 0.0], [0.05, vy], seconds=0.5)
    assert touching and simulated_mode(slip) == mode
    assert np.sign(x[3]) == np.sign(vy) and abs(x[3]) > 0.1


@pytest.fixture(scope="module")
def short_loop(ipopt):
    """2.5 s towards the goal (0.3, 0.1, 0) from the origin; a forced failure at t = 1 s (max_iter = 0)."""

    def hook(k, t, resolver, plant):
        resolver.options["max_iter"] = 0 if k == 10 else 3000

    return run_pushing_mpc((0.3, 0.1, 0.0), 2.5, "in_run", on_step=hook)


def test_short_closed_loop_approaches_the_goal(short_loop):
    out, modes = short_loop
    error = pose_error(out.trajectory, (0.3, 0.1, 0.0))[:, 0]
    assert error[0] == pytest.approx(np.hypot(0.3, 0.1))
    assert error[-1] < 0.13  # 0.316 m → measured 0.115 m after 2.5 s (the slider moves ≤ 0.083 m/s)
    assert (np.diff(error[::5]) < 0).all()  # it gets closer every 0.5 s
    assert modes["in_contact"].all() and len(modes) == 25


def test_every_resolve_is_recorded_and_the_forced_failure_falls_back(short_loop):
    out, _ = short_loop
    solves = out.solves
    assert len(solves) == 24
    failed = solves[solves.fallback]
    assert failed.time.tolist() == pytest.approx([1.0]) and out.fallbacks == 1
    assert failed.status.iloc[0] != "optimal"
    assert (solves[~solves.fallback].status == "optimal").all()
    assert (solves.latency > 0).all() and solves.iterations.notna().all()
    # first_plan is the plan solved from x0 (the origin), not the loop's last plan
    assert out.first_plan.states.iloc[0][["x", "y", "theta", "x3"]].to_numpy() == pytest.approx(0, abs=1e-9)


@pytest.mark.slow
def test_pushing_example(ipopt, example_script, tmp_path):
    """The example's 8 s in-run loop: measured 18.5 mm and 0.053 rad from the goal (0.3, 0.1, 0) at the end,
    no fallback; the plan's mode matched MuJoCo's in 64 % of the samples it pushed."""
    runs, numbers = example_script("pushing_mpc").main(["--handling", "in_run", "--plot", str(tmp_path / "p.png")])
    n = numbers["in_run"]
    assert n["position_error"] < 0.05 and n["angle_error"] < 0.15
    assert n["fallbacks"] == 0 and n["resolves"] == 79
    assert 0.3 < n["mode_agreement"] <= 1.0
    assert (tmp_path / "p.png").stat().st_size > 0
