"""Hybrid MPC on pushing: the pusher–slider with sticking/slipping complementarity in receding horizon, against
MuJoCo's contact and friction.

The horizon is ``PlanarPusherSlipping``'s dynamics and pairs on 25 elements of 0.1 s with a running cost
towards the goal pose (``pyomo_robocop.testing.mpc_problems.PusherSliderHorizon``); the plant is MuJoCo's
slider on a table, pushed by a velocity-driven sphere (``pyomo_robocop.testing.pushing_plant``: why a plan of
forces becomes a pusher velocity is in its docstring).  Every 0.1 s the measured pose and contact point become
the horizon's initial state and one ``Resolver`` re-solves it; the pairs are relaxed and tightened inside each
re-solve in one of two ways (``PAIR_HANDLING``):

* ``delta_loop`` — our default δ loop: scholtes per pair, δ from 1 by κ = 0.1 to a residual of 1e-8, polish;
* ``in_run`` — δ following Ipopt's barrier parameter inside one Ipopt run (``preset="pyrobocop_reference"``).

For each it prints the final pose error, the re-solves' latency (median, 95th percentile), fallbacks, the
real-time factor and how often the plan's contact mode (first element: which side of each pair is at its
bound) matched MuJoCo's (relative tangential velocity at the contact below 0.9 mm/s = stick); writes the
slider's paths and the in-run loop's states to ``examples/output/pushing_mpc*.png``.

Measured (8 s to the goal (0.3, 0.1, 0) from the origin, 79 re-solves each, load average 2.7 on 2 cores):

    handling     final error         latency median / p95   fallbacks  real-time factor  modes matched
    in_run       18.5 mm, 0.053 rad  374 ms / 844 ms        0          0.19              64 %
    delta_loop    8.4 mm, 0.080 rad  582 ms / 2464 ms       0          0.09              79 %

Comparable closed-loop accuracy (the δ loop nearer in position, the in-run loop in angle); the in-run handling
is 1.6x faster at the median and 2.9x at the 95th percentile.  Most mismatches are a planned "stick" that
MuJoCo slides ("slip up"): its slider turns less readily than the plan's limit surface (see
``pyomo_robocop.testing.pushing_plant``).  Neither loop ends at the goal: pushing on one face cannot undo
the x overshoot the short horizon (2.5 s) commits to while it steers y.

Run from the repository root: ``python examples/pushing_mpc.py [--duration 8] [--goal 0.3 0.1 0]
[--handling in_run]`` (needs the ``sim`` extra).
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from pyomo_robocop.testing.mpc_problems import PAIR_HANDLING
from pyomo_robocop.testing.pushing_plant import mode_agreement, pose_error, run_pushing_mpc

OUTPUT = Path(__file__).parent / "output"


def report(name: str, out, modes, goal) -> dict:
    final = pose_error(out.trajectory, goal)[-1]
    numbers = {
        "position_error": float(final[0]),
        "angle_error": float(final[1]),
        "latency_median": out.latency(0.5),
        "latency_p95": out.latency(0.95),
        "resolves": len(out.solves),
        "fallbacks": out.fallbacks,
        "real_time_factor": out.real_time_factor,
        "mode_agreement": mode_agreement(modes),
    }
    print(
        f"{name}: final pose error {1e3 * final[0]:.1f} mm, {final[1]:.3f} rad; {len(out.solves)} re-solves, "
        f"latency median {1e3 * numbers['latency_median']:.0f} ms, p95 {1e3 * numbers['latency_p95']:.0f} ms; "
        f"{out.fallbacks} fallbacks; real-time factor {out.real_time_factor:.2f}; plan's mode = MuJoCo's in "
        f"{100 * numbers['mode_agreement']:.0f} % of the samples it pushed"
    )
    print(pd.crosstab(modes["plan"], modes["simulated"]).to_string(), "\n")
    return numbers


def plot_paths(runs: dict, goal, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    for name, (out, _) in runs.items():
        ax.plot(out.trajectory["x"], out.trajectory["y"], label=name)
    ax.plot([goal[0]], [goal[1]], "k*", markersize=12, label="goal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    ax.legend()
    ax.set_title("slider centre in MuJoCo under MPC")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: Sequence[str] | None = None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=8.0, help="simulated seconds (default 8)")
    parser.add_argument("--goal", type=float, nargs=3, default=(0.3, 0.1, 0.0), metavar=("X", "Y", "THETA"))
    parser.add_argument("--handling", choices=sorted(PAIR_HANDLING), action="append")
    parser.add_argument("--plot", type=Path, default=OUTPUT / "pushing_mpc.png")
    args = parser.parse_args(argv)
    goal = tuple(args.goal)
    print(f"machine load (1, 5, 15 min): {os.getloadavg()}")
    runs, numbers = {}, {}
    for name in args.handling or ("in_run", "delta_loop"):
        runs[name] = run_pushing_mpc(goal, args.duration, name)
        numbers[name] = report(name, *runs[name], goal)
    plot_paths(runs, goal, args.plot)
    first = next(iter(runs))
    runs[first][0].plot(args.plot.with_name(args.plot.stem + "_states.png"), title=f"pushing, {first}")
    print(f"plots: {args.plot}, {args.plot.with_name(args.plot.stem + '_states.png')}")
    return runs, numbers


if __name__ == "__main__":
    main()
