"""Cart-pole swing-up and balance by model-predictive control, against a MuJoCo simulation of the cart-pole.

The horizon is 40 elements of 0.05 s (``pyomo_robocop.testing.mpc_problems.cartpole_horizon``: the dynamics of
``examples/cartpole.py``, a cost indifferent to which way up the pole is counted); the plant is MuJoCo's
cart-pole built from the same parameters (``pyomo_robocop.testing.mujoco_models``).  Every 0.05 s the measured
state becomes the horizon's initial state, one ``Resolver`` re-solves it warm-started from the previous plan
shifted by one sample (no Pyomo component rebuilt, the ``.nl`` only re-valued) and the first control is held
for the sample.  Mid-run (t = ``--push-at``) the pole is pushed (θ̇ += ``--push`` rad/s); the controller must
bring it back.  Prints the time to reach upright (±0.05 rad), the largest error over the last 2 s, the solves'
latency and the real-time factor; writes ``examples/output/cartpole_mpc.png``.

Run from the repository root: ``python examples/cartpole_mpc.py [--duration 8] [--push 1.5] [--push-at 5]``
(needs the ``sim`` extra: ``pip install 'pyomo-robocop[sim]'``).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from pyomo_robocop.control import MujocoPlant, run_mpc
from pyomo_robocop.testing.mpc_problems import cartpole_horizon, upright_error
from pyomo_robocop.testing.mujoco_models import cartpole_maps, cartpole_mjcf
from pyomo_robocop.testing.smooth import CartPole

OUTPUT = Path(__file__).parent / "output"
UPRIGHT = 0.05  # rad


def run(duration: float, push: float, push_at: float, x0=(0.0, 0.0, 0.0, 0.0), swing_up: bool = True):
    """The closed loop; returns the MpcResult."""
    plant = MujocoPlant(cartpole_mjcf(CartPole()), *cartpole_maps())
    solver = cartpole_horizon(swing_up=swing_up).solver(options={"tol": 1e-6})
    push_step = int(round(push_at / 0.05))

    def disturb(k, t, resolver, plant):
        if k == push_step and push:
            plant.push([0.0, push])

    return run_mpc(solver, plant, list(x0), duration, on_step=disturb)


def report(out, push_at: float) -> dict:
    t = out.trajectory.index.to_numpy()
    err = upright_error(out.trajectory["theta"].to_numpy())
    within = np.flatnonzero(err <= UPRIGHT)
    reached = float(t[within[0]]) if len(within) else float("nan")
    before_push = err[(t >= push_at - 2.0) & (t < push_at)]
    last = err[t >= t[-1] - 2.0]
    numbers = {
        "upright_at": reached,
        "held_before_push": float(before_push.max()) if len(before_push) else float("nan"),
        "after_push_max": float(err[t >= push_at].max()) if (t >= push_at).any() else float("nan"),
        "last_2s_max": float(last.max()),
        "latency_median": out.latency(0.5),
        "latency_p95": out.latency(0.95),
        "fallbacks": out.fallbacks,
        "real_time_factor": out.real_time_factor,
    }
    print(
        f"upright (±{UPRIGHT} rad) at t = {reached:.2f} s; largest error in the 2 s before the push "
        f"{numbers['held_before_push']:.4f} rad, after the push {numbers['after_push_max']:.3f} rad, over the "
        f"last 2 s {numbers['last_2s_max']:.4f} rad\n{len(out.solves)} re-solves: latency median "
        f"{1e3 * numbers['latency_median']:.1f} ms, 95th percentile {1e3 * numbers['latency_p95']:.1f} ms; "
        f"{out.fallbacks} fallbacks; real-time factor {out.real_time_factor:.2f}"
    )
    return numbers


def main(argv: Sequence[str] | None = None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=8.0, help="simulated seconds (default 8)")
    parser.add_argument("--push", type=float, default=1.5, help="θ̇ added by the push, rad/s (default 1.5)")
    parser.add_argument("--push-at", type=float, default=5.0, help="time of the push, s (default 5)")
    parser.add_argument("--plot", type=Path, default=OUTPUT / "cartpole_mpc.png")
    args = parser.parse_args(argv)
    out = run(args.duration, args.push, args.push_at)
    numbers = report(out, args.push_at)
    out.plot(args.plot, title="cart-pole in MuJoCo")
    print(f"plot: {args.plot}")
    return out, numbers


if __name__ == "__main__":
    main()
