"""Model-predictive control against MuJoCo (issue 19): the closed loop balances, rejects a push and survives
a failed re-solve by its fallback; the full swing-up is the example (slow)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("mujoco")

from pyomo_robocop.control import MpcError, MujocoPlant, run_mpc  # noqa: E402
from pyomo_robocop.testing.mpc_problems import cartpole_horizon, upright_error  # noqa: E402
from pyomo_robocop.testing.mujoco_models import cartpole_maps, cartpole_mjcf  # noqa: E402
from pyomo_robocop.testing.smooth import CartPole  # noqa: E402


def plant() -> MujocoPlant:
    return MujocoPlant(cartpole_mjcf(CartPole()), *cartpole_maps())


@pytest.fixture(scope="module")
def balance(ipopt):
    """From 0.3 rad off upright at rest: a push at t = 1.5 s (θ̇ += 1.5 rad/s), a forced failure at t = 2 s
    (max_iter = 0 for that one re-solve), 3.5 s of MuJoCo time."""

    def hook(k, t, resolver, sim):
        if k == 30:
            sim.push([0.0, 1.5])
        resolver.options["max_iter"] = 0 if k == 40 else 3000

    solver = cartpole_horizon(swing_up=False).solver(options={"tol": 1e-6})
    return run_mpc(solver, plant(), [0.0, np.pi - 0.3, 0.0, 0.0], 3.5, on_step=hook)


def test_balances_and_rejects_the_push(balance):
    t = balance.trajectory.index.to_numpy()
    err = upright_error(balance.trajectory["theta"].to_numpy())
    assert err[(t >= 1.0) & (t < 1.5)].max() < 0.05  # caught before the push
    assert err[(t > 1.5) & (t < 2.5)].max() > 0.1  # the push is felt ...
    assert err[t >= 3.0].max() < 0.05  # ... and rejected
    assert abs(balance.trajectory["p"].iloc[-1]) < 0.5


def test_every_resolve_is_recorded_and_the_forced_failure_falls_back(balance):
    solves = balance.solves
    assert len(solves) == 69 and balance.fallbacks == 1
    failed = solves[solves.fallback]
    assert failed.time.tolist() == pytest.approx([2.0]) and failed.status.tolist() == ["max_iterations"]
    assert (solves[~solves.fallback].status == "optimal").all()
    # the fallback applied the previous plan's next control, not a zero or a stale first control
    k = int(np.flatnonzero(np.isclose(balance.trajectory.index, 2.0))[0])
    assert balance.trajectory["u:f"].iloc[k] != 0.0
    assert (solves.latency > 0).all() and solves.iterations.notna().all()


def test_plot_and_real_time_factor(balance, tmp_path):
    balance.plot(tmp_path / "mpc.png")
    assert (tmp_path / "mpc.png").stat().st_size > 0
    assert balance.real_time_factor > 0
    assert list(balance.trajectory.columns) == ["p", "theta", "pdot", "thetadot", "u:f"]


def test_bad_input(ipopt):
    solver = cartpole_horizon(T=10, swing_up=False).solver()
    with pytest.raises(MpcError, match="whole number of elements"):
        run_mpc(solver, plant(), [0.0, np.pi, 0.0, 0.0], 1.0, sample_time=0.07)
    failing = cartpole_horizon(T=10, swing_up=False).solver(options={"max_iter": 0})
    with pytest.raises(MpcError, match="the first plan"):
        run_mpc(failing, plant(), [0.0, np.pi - 0.5, 0.0, 0.0], 1.0)


@pytest.mark.slow
def test_swing_up_example(ipopt, example_script, tmp_path):
    """The example: hanging rest → upright ≤ 5 s, held ±0.05 rad for 2 s, a push at 5 s rejected."""
    out, numbers = example_script("cartpole_mpc").main(["--plot", str(tmp_path / "cp.png")])
    assert numbers["upright_at"] <= 5.0
    assert numbers["held_before_push"] <= 0.05 and numbers["last_2s_max"] <= 0.05
    assert numbers["after_push_max"] > 0.1 and out.fallbacks == 0
