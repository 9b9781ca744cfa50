"""Sweep throughput: cases per second serially, on a process pool and on 2 Dask workers, and the engine's
own cost per case (issue 20).

The cases are pendulum swing-ups from a grid of initial states (``pyomo_robocop.testing.sweeps``, 40 elements,
≈ 0.1–0.3 s each).  Serial, pool and Dask sweeps of the same cases alternate ``--repeats`` times in this one
process (the cluster and the pool are started and warmed first, outside the timings); the table gives median
wall times, the speed-up over serial, and two overheads: the engine's own submit → result latency of a task
that does nothing (median of 50), and the sweep's overhead per case, (wall · workers − Σ case seconds) / n —
worker time not spent inside a case.  Writes ``comparisons/results/batch_throughput.md``.

    python benchmarks/batch_throughput.py [--cases 120] [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import numpy as np
from common import RESULTS, md_table

import pyomo_robocop as prc
from pyomo_robocop.testing.sweeps import pendulum_from


def cases(n: int) -> list[dict]:
    side = int(np.ceil(np.sqrt(n)))
    grid = [(a, w) for a in np.linspace(-1.2, 1.2, side) for w in np.linspace(-1.5, 1.5, side)]
    return [{"theta0": float(a), "omega0": float(w)} for a, w in grid[:n]]


def noop() -> int:
    return 0


def latency(client, n: int = 50) -> float:
    times = []
    for _ in range(n):
        start = time.perf_counter()
        client.submit(noop, pure=False).result()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=120)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    from distributed import Client, LocalCluster

    work = cases(args.cases)
    runs: dict[str, list] = {"serial": [], "process pool (2)": [], "Dask LocalCluster (2)": []}
    with (
        LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster,
        Client(cluster) as client,
    ):
        prc.solve_many(pendulum_from, work[:4], client=client)  # warm the workers (imports, ipopt found)
        prc.solve_many(pendulum_from, work[:2])
        engines = {
            "serial": {},
            "process pool (2)": {"executor": "processes", "workers": 2},
            "Dask LocalCluster (2)": {"client": client},
        }
        for _ in range(args.repeats):
            for name, how in engines.items():
                start = time.perf_counter()
                table = prc.solve_many(pendulum_from, work, keep_results=False, **how)
                runs[name].append(
                    (time.perf_counter() - start, table.seconds.sum(), (table.status == "optimal").all())
                )
        noop_latency = latency(client)
    rows, serial_wall = [], statistics.median(w for w, _, _ in runs["serial"])
    for name, samples in runs.items():
        wall = statistics.median(w for w, _, _ in samples)
        busy = statistics.median(b for _, b, _ in samples)
        workers = 1 if name == "serial" else 2
        overhead = (wall * workers - busy) / args.cases
        rows.append(
            {
                "engine": name,
                "wall s (median)": f"{wall:.2f}",
                "cases/s": f"{args.cases / wall:.2f}",
                "× serial": f"{serial_wall / wall:.2f}",
                "mean case s": f"{busy / args.cases:.3f}",
                "overhead per case s": f"{overhead:.4f}",
                "all optimal": all(ok for _, _, ok in samples),
            }
        )
    import pandas as pd

    table = md_table(pd.DataFrame(rows), index=False)
    text = (
        f"# Sweep throughput (benchmarks/batch_throughput.py)\n\n{args.cases} pendulum swing-ups (40 elements), "
        f"{args.repeats} interleaved repeats, medians; machine: {platform.node()}, {os.cpu_count()} CPUs, "
        f"load average at the end {os.getloadavg()[0]:.2f}.\n\n{table}\n\n"
        f"Dask's own submit → result latency of a no-op task: {1e3 * noop_latency:.2f} ms (median of 50).\n"
    )
    print(text)
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "batch_throughput.md").write_text(text)


if __name__ == "__main__":
    main()
