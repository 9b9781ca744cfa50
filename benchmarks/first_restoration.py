"""The δ loop's first step from a start that says nothing (issue 18 part 1): iterations with and without it.

    python benchmarks/first_restoration.py [--rounds 5] [--out comparisons/results]

Two parts, each interleaved in one process:

* ``examples`` — the default loop of the examples whose problem functions take the loop's options, run four
  ways: ``before`` (``first_infeasibility_reduction=0.9``: Ipopt's own ``required_infeasibility_reduction``),
  ``default`` (a first step from a start that decides no pair lets its restoration phase go on until the
  infeasibility is down to 0.1, ``solve/first_step.py``), ``resto_start`` (such a first step also *starts* in
  restoration, ``start_with_resto``: measured, not taken) and ``slack_push`` (the default plus
  ``options={"warm_start_slack_bound_push": 1e-9}``: the warm-started steps keep the relaxed rows' slacks where
  the previous step left them instead of Ipopt's push of 1e-2·max(1, |bound|), which exceeds δ below 1e-2 —
  measured, not a default).  Per run: iterations of the first step and in all, objective.  Iteration counts do
  not depend on the machine's load.
* ``timing`` — pushing with slipping: the one-run reference settings (``solve_reference``: δ following μ
  inside one run), the default loop and ``before``, ``--rounds`` rounds, the order rotating; wall time and CPU
  time (this process, its finished children and the live ipopt servers it keeps, through psutil); ratios are
  medians of per-round ratios to the reference.

Writes ``first_restoration.md`` and ``first_restoration.csv`` (every run) to ``--out``.

Measured (2026-12-18, this 2-vCPU VM shared with two other agents): ``comparisons/results/first_restoration.md``.
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import statistics
import time
from pathlib import Path

import pandas as pd
from common import RESULTS, example, md_table

SLACK_PUSH = {"warm_start_slack_bound_push": 1e-9}
RESTO_START = {"start_with_resto": "yes", "required_infeasibility_reduction": 0.1}


def first_only(options: dict):
    """``step_options`` giving ``options`` to the first step only."""
    calls = []

    def step(delta: float) -> dict:
        calls.append(delta)
        return dict(options) if len(calls) == 1 else {}

    return step


WAYS = {
    "before": lambda: {"first_infeasibility_reduction": 0.9},
    "default": dict,
    "resto_start": lambda: {"step_options": first_only(RESTO_START)},
    "slack_push": lambda: {"options": SLACK_PUSH},
}


def cases() -> dict:
    """name -> f(**loop options) -> Result, for the examples with pairs whose functions take loop options."""
    slip, walls, vbp = example("pushing_slipping"), example("pendulum_softwalls"), example("vbp")
    hopper, block = example("hopper"), example("block_wall")
    cartpole, motor = example("cartpole_friction"), example("motor_friction")
    return {
        "pushing slipping": lambda **k: slip.solve_default(progress=False, **k),
        "pushing slipping, goal (0, 0.5)": lambda **k: slip.solve_default((0.0, 0.5), progress=False, **k),
        "pendulum soft walls": lambda **k: walls.solve_default(progress=False, **k),
        "cart-pole friction (2 per stage)": lambda **k: cartpole.solve(2, **k),
        "motor friction": motor.solve,
        "vbp 1": lambda **k: vbp.solve_default(1, progress=False, **k),
        "vbp 4": lambda **k: vbp.solve_default(4, progress=False, **k),
        "hopper (hop guess)": lambda **k: hopper.solve("hop", **k),
        "block wall (push guess)": lambda **k: block.solve("push", **k),
        "block wall (rest guess)": lambda **k: block.solve("rest", **k),
    }


def examples_part() -> pd.DataFrame:
    rows = []
    for name, solve in cases().items():
        for way, options in WAYS.items():
            res = solve(**options())
            steps = res.info["mpcc"].trace["iterations"]
            rows.append(
                {"part": "examples", "case": name, "way": way, "first step": int(steps.iloc[0]),
                 "iterations": int(steps.sum()), "steps": len(steps), "objective": res.objective,
                 "status": res.status}
            )  # fmt: skip
        print(f"{name}: done", flush=True)
    return pd.DataFrame(rows)


def cpu_seconds() -> float:
    """CPU time of this process, its finished children and the live ones (the persistent ipopt servers)."""
    import psutil

    dead = resource.getrusage(resource.RUSAGE_CHILDREN)
    live = 0.0
    for child in psutil.Process().children(recursive=True):
        try:
            times = child.cpu_times()
        except psutil.Error:
            continue
        live += times.user + times.system
    return time.process_time() + dead.ru_utime + dead.ru_stime + live


def timing_part(rounds: int) -> pd.DataFrame:
    slip = example("pushing_slipping")
    calls = {
        "reference": lambda: slip.solve_reference(progress=False),
        "default": lambda: slip.solve_default(progress=False),
        "before": lambda: slip.solve_default(progress=False, **WAYS["before"]()),
    }
    rows = []
    for k in range(rounds):
        order = list(calls)[k % 3 :] + list(calls)[: k % 3]
        for way in order:
            wall, cpu = time.perf_counter(), cpu_seconds()
            res = calls[way]()
            rows.append(
                {"part": "timing", "case": "pushing slipping", "way": way, "round": k,
                 "wall": time.perf_counter() - wall, "cpu": cpu_seconds() - cpu, "iterations": res.iterations,
                 "objective": res.objective, "status": res.status}
            )  # fmt: skip
    return pd.DataFrame(rows)


def summary(runs: pd.DataFrame) -> str:
    ex = runs[runs["part"] == "examples"]
    table = ex.pivot(index="case", columns="way", values=["first step", "iterations", "objective"])
    table = table.reindex(ex["case"].unique())
    table.columns = [f"{what} {way}" for what, way in table.columns]
    timing = runs[runs["part"] == "timing"]
    lines = []
    for way in ("default", "before"):
        pairs = [
            (timing[(timing["way"] == way) & (timing["round"] == k)].iloc[0],
             timing[(timing["way"] == "reference") & (timing["round"] == k)].iloc[0])
            for k in sorted(timing["round"].unique())
        ]  # fmt: skip
        wall = statistics.median(a["wall"] / b["wall"] for a, b in pairs)
        cpu = statistics.median(a["cpu"] / b["cpu"] for a, b in pairs)
        its = f"{int(pairs[0][0]['iterations'])} / {int(pairs[0][1]['iterations'])}"
        lines.append(f"| {way} / reference | {len(pairs)} | {wall:.2f}× | {cpu:.2f}× | {its} |")
    med = timing.groupby("way")[["wall", "cpu"]].median().round(3)
    return (
        "# The δ loop's first step from a start that says nothing (benchmarks/first_restoration.py)\n\n"
        f"{platform.node()}: {os.cpu_count()} CPUs, load average at the end {os.getloadavg()[0]:.2f}; each part "
        "interleaved in one process.\n\n## Examples (default loop; iterations do not depend on the load)\n\n"
        f"{md_table(table.rename_axis('case'))}\n\n## Pushing with slipping against the one-run reference\n\n"
        "| ratio | rounds | wall | CPU | iterations |\n|---|---|---|---|---|\n" + "\n".join(lines) + "\n\n"
        f"Medians [s]:\n\n{md_table(med.rename_axis('way'))}\n"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args()
    runs = pd.concat([examples_part(), timing_part(args.rounds)], ignore_index=True)
    args.out.mkdir(parents=True, exist_ok=True)
    runs.to_csv(args.out / "first_restoration.csv", index=False)
    text = summary(runs)
    (args.out / "first_restoration.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
