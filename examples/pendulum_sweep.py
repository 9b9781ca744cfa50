"""A sweep of pendulum swing-ups over a grid of initial angles and velocities, on a Dask LocalCluster.

Each case is the swing-up of ``examples/pendulum.py`` (40 elements over 6 s) from another initial state
(θ₀, ω₀); ``prc.solve_many`` sends the cases to 2 worker processes, streams each finished row into a Parquet
folder (a re-run with the same output skips what is there) and returns the table.  The plot shows the optimal
cost over the grid, with the cases that did not end ``optimal`` marked.

Run from the repository root: ``python examples/pendulum_sweep.py [--grid 15] [--workers 2] [--serial]``
(``--grid 15`` is 225 cases; needs the ``distributed`` extra: ``pip install 'pyomo-robocop[distributed]'``).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

import pyomo_robocop as prc
from pyomo_robocop.testing.sweeps import pendulum_from

OUTPUT = Path(__file__).parent / "output"


def grid(n: int) -> pd.DataFrame:
    """n × n cases: θ₀ ∈ [−π/2, π/2], ω₀ ∈ [−2, 2] rad/s."""
    theta, omega = np.meshgrid(np.linspace(-np.pi / 2, np.pi / 2, n), np.linspace(-2.0, 2.0, n), indexing="ij")
    return pd.DataFrame({"theta0": theta.ravel(), "omega0": omega.ravel()})


def run(cases: pd.DataFrame, workers: int, serial: bool, output: Path | None) -> tuple[pd.DataFrame, float]:
    """The sweep's table and its wall time (a cluster's start-up not included; it is printed)."""
    if serial:
        start = time.perf_counter()
        return prc.solve_many(pendulum_from, cases, output=output, keep_results=False), time.perf_counter() - start
    from distributed import Client, LocalCluster

    begin = time.perf_counter()
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, dashboard_address=None)
    with cluster, Client(cluster) as c:
        print(f"LocalCluster with {workers} worker processes up in {time.perf_counter() - begin:.1f} s")
        start = time.perf_counter()
        table = prc.solve_many(pendulum_from, cases, client=c, output=output, keep_results=False)
        return table, time.perf_counter() - start


def plot(table: pd.DataFrame, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 5.5))
    good = table[table.status == "optimal"]
    points = ax.scatter(good.theta0, good.omega0, c=good.objective, cmap="viridis", s=60, marker="s")
    fig.colorbar(points, ax=ax, label="optimal cost J")
    bad = table[table.status != "optimal"]
    if len(bad):
        ax.scatter(bad.theta0, bad.omega0, c="red", marker="x", s=50, label="not optimal")
        ax.legend(loc="upper right")
    ax.set_xlabel("initial angle θ₀ [rad]")
    ax.set_ylabel("initial velocity ω₀ [rad/s]")
    ax.set_title(f"pendulum swing-up from {len(table)} initial states")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: Sequence[str] | None = None) -> pd.DataFrame:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grid", type=int, default=15, help="cases per axis (default 15: 225 cases)")
    parser.add_argument("--workers", type=int, default=2, help="Dask worker processes (default 2)")
    parser.add_argument("--serial", action="store_true", help="solve in this process instead of on Dask")
    parser.add_argument("--output", type=Path, default=OUTPUT / "pendulum_sweep.parquet")
    args = parser.parse_args(argv)
    table, seconds = run(grid(args.grid), args.workers, args.serial, args.output)
    counts = table.status.value_counts().to_dict()
    print(f"{len(table)} cases in {seconds:.1f} s ({len(table) / seconds:.1f} cases/s): {counts}")
    print(table.groupby("status").objective.describe()[["count", "min", "mean", "max"]])
    plot(table, args.output.with_suffix(".png"))
    print(f"table: {args.output}  plot: {args.output.with_suffix('.png')}")
    return table


if __name__ == "__main__":
    main()
