"""Re-solve latency: one model re-solved after a new initial angle (``Resolver``) against a fresh ``OCP`` solve.

    python benchmarks/resolve_latency.py [--repeats 25] [--T 40] [--out comparisons/results]

The 40-element pendulum swing-up (2 s horizon, the OCP verbs) is solved ``--repeats`` times each way,
interleaved in one process, for initial angles θ0 drawn in [-0.5, 0.5] (the same draw for both ways):

* ``fresh``    — ``OCP(...)`` declared, transcribed and solved from its guess (what a user does without a
  resolver);
* ``resolver`` — ``solver.set_initial_state([θ0, 0])`` then ``solver.solve()``: the same Pyomo model, the ``.nl``
  rewritten in its value segments (``NlCache``), warm-started from the last solution with its multipliers.

Each solve's wall time is split as ``build`` (declare + build + discretise; 0 for the resolver),
``nl_write``, ``process`` (the ipopt child: start, ASL read, Ipopt, ``.sol`` write), ``ipopt`` (Ipopt's own
total as it prints it, inside ``process``), ``rest`` (placing the guess, the run's folder, reading the
``.sol``, the multipliers, the Result).  Prints the medians and ``ratio`` = fresh / resolver,
and checks every pair of objectives agrees to 1e-7 (relative).  Writes ``resolve_latency.csv``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from pathlib import Path

import numpy as np
import pandas as pd
from common import RESULTS, md_table

import pyomo_robocop as prc
from pyomo_robocop.testing.ocps import pendulum_ocp


def pendulum(T: int, theta0: float = 0.0) -> prc.OCP:
    return pendulum_ocp(T=T, tf=2.0, theta0=theta0)


def _row(way: str, seconds: float, build: float, res: prc.Result) -> dict:
    t = res.timing
    ipopt = t.get("ipopt_total", t.get("ipopt_cpu", 0.0) + t.get("function_evaluations", 0.0))
    return {
        "way": way,
        "seconds": seconds,
        "build": build,
        "nl_write": t.get("nl_write", 0.0),
        "process": t.get("process", 0.0),
        "ipopt": ipopt,
        "rest": seconds - build - t.get("nl_write", 0.0) - t.get("process", 0.0),
        "iterations": res.iterations,
        "objective": res.objective,
        "nl": res.info.get("nl_write", ""),
    }


def run(T: int, repeats: int) -> pd.DataFrame:
    rng = np.random.default_rng(17)
    solver = pendulum(T).solver()
    solver.solve()  # the first solve writes the .nl in full and is not timed
    rows = []
    for theta0 in rng.uniform(-0.5, 0.5, repeats):
        start = time.perf_counter()
        ocp = pendulum(T, float(theta0))
        declared = time.perf_counter() - start
        fresh = ocp.solve()
        seconds = time.perf_counter() - start
        build = declared + fresh.timing["build"] + fresh.timing["discretise"]
        rows.append(_row("fresh", seconds, build, fresh))
        start = time.perf_counter()
        solver.set_initial_state([float(theta0), 0.0])
        again = solver.solve()
        rows.append(_row("resolver", time.perf_counter() - start, 0.0, again))
        if abs(again.objective - fresh.objective) > 1e-7 * abs(fresh.objective):
            raise AssertionError(f"θ0 = {theta0}: objectives {again.objective} and {fresh.objective} differ")
    return pd.DataFrame(rows)


def main(argv: list[str] | None = None) -> pd.DataFrame:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=25)
    parser.add_argument("--T", type=int, default=40)
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args(argv)
    df = run(args.T, args.repeats)
    medians = df.groupby("way")[
        ["seconds", "build", "nl_write", "process", "ipopt", "rest", "iterations"]
    ].median()
    print(f"pendulum T = {args.T}, {args.repeats} interleaved pairs, load {os.getloadavg()[0]:.2f}; medians (s):")
    print(md_table(medians.round(4)))
    ratio = statistics.median(df[df.way == "fresh"].seconds) / statistics.median(df[df.way == "resolver"].seconds)
    print(f"ratio fresh / resolver = {ratio:.2f}; resolver .nl writes: {sorted(set(df[df.way == 'resolver'].nl))}")
    args.out.mkdir(parents=True, exist_ok=True)
    df.to_csv(args.out / "resolve_latency.csv", index=False)
    return df


if __name__ == "__main__":
    main()
