"""Circular maze: our simulator, the shipped GP one-step models and the learned-model OCP.

Tolerances: the Pyomo plan must equal a numpy rollout of the same learned map to 1e-7 rad (both evaluate
the same GP; Ipopt tol 1e-6 leaves the dynamics rows satisfied to ~1e-9).  The shipped GPs must predict
the simulator's acceleration on fresh exploration data with a median error below 3 % of its spread
(observed 1 %) and an RMS error below 25 % (observed 3-17 %: the errors are heavy-tailed, large only where
the marble runs fast at the edge of the explored range).
The open-loop check asserts the property that matters: the simulated marble reaches the gate window.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

MAZE = Path(__file__).resolve().parents[1] / "examples" / "maze"
sys.path.insert(0, str(MAZE))

import maze  # noqa: E402
import simulator as sim  # noqa: E402
from train import features  # noqa: E402


def test_shipped_models_are_small_and_load():
    total = sum((MAZE / f"gp_ring{r}.npz").stat().st_size for r in range(1, 5))
    assert total < 1_000_000
    for r in range(1, 5):
        gp, servo = maze.load_model(r)
        assert gp.n_inputs == 5 and servo.shape == (2, 2, 3)


def test_level_plate_keeps_the_marble_at_rest_and_tilt_rolls_it_downhill():
    x = sim.step(np.array([0.3, 0, 0, 0, 0, 0.0]), np.zeros(2), sim.RINGS[1])
    np.testing.assert_allclose(x, [0.3, 0, 0, 0, 0, 0], atol=1e-15)
    # β > 0 tips the plate about x: gravity pulls towards -y in plate coordinates; at θ = 0 that is -tangent
    g_t, g_r = sim.gravity_components(0.0, 0.05, 0.0)
    assert g_t == pytest.approx(-9.81 * math.sin(0.05)) and g_r == pytest.approx(0.0, abs=1e-15)
    roll = sim.simulate([0.0, 0, 0, 0, 0, 0], np.tile([0.05, 0.0], (30, 1)), 1)
    assert roll.states[-1, 0] < -0.05


def test_barrier_is_never_crossed():
    ring = sim.RINGS[2]  # barrier at π
    roll = sim.simulate([2.8, 3.0, 0, 0, 0, 0], np.zeros((60, 2)), ring)
    assert (roll.states[:, 0] < math.pi).all()


@pytest.mark.parametrize("ring", [1, 4])
def test_shipped_gp_predicts_fresh_simulator_data(ring):
    gp, servo = maze.load_model(ring)
    X, U, Xn = sim.explore(ring, 20, np.random.default_rng(12345))
    acc = (Xn[:, 1] - X[:, 1]) / sim.H
    err = gp.predict(features(X, U, servo)) - acc
    assert np.median(np.abs(err)) < 0.03 * acc.std()
    assert np.sqrt(np.mean(err**2)) < 0.25 * acc.std()
    np.testing.assert_allclose(Xn[:, 2] - (X[:, 2:4] @ servo[0, 0, :2] + U[:, 0] * servo[0, 0, 2]), 0, atol=1e-9)


@pytest.fixture(scope="module")
def ring1(ipopt):
    return maze.solve_ring(1)


def test_ring1_plan_is_the_learned_model_and_reaches_the_gate(ring1):
    res = ring1.result
    assert res.status == "optimal", res.message
    problem = maze.MazeGP(1)
    rollout = maze.predict_numpy(problem, problem.initialcondition(), ring1.controls)
    np.testing.assert_allclose(ring1.planned, rollout, atol=1e-7)
    assert np.abs(ring1.controls).max() <= 0.1 + 1e-8
    assert ring1.planned_gate_error < 0.01  # the plan ends at the gate (J weighs (θ - θ*)²)


def test_ring1_open_loop_in_the_simulator_reaches_the_gate_window(ring1):
    ol = ring1.open_loop
    assert ol.captured_at is not None  # within the gate half-width with the plate tipping inwards
    assert ol.min_gate_distance <= sim.RINGS[1].gate_half_width
    assert ring1.final_gate_error < 2 * sim.RINGS[1].gate_half_width
