"""Issue 7's targets as ratios, measured in one process: the installed ipopt (baseline) against a candidate.

    python benchmarks/perf_summary.py [--candidate PATH] [--repeats 3] [--skip comparisons delta mpcc scaling]
                                      [--out comparisons/results]

Targets (each row of ``perf_summary.csv`` / ``.md`` is one target × executable; ``ratio`` is the measured
quantity divided by its target's reference, ``goal`` the ratio to reach):

* ``time_to_solution/<system>`` — pendulum, acrobot, quadrotor: mean time to solution of pyomo_robocop over
  CasADi's on the comparison notebooks' problems (``comparisons/harness.compare``, interleaved runs, one
  warm-up pair, ``--repeats`` timed pairs), goal ≤ 1.0; ``objective_rel`` is |J_ours / J_CasADi - 1| (1e-6
  wanted).  ``ipopt_ratio``: Ipopt's own CPU time (with function evaluations) ours / CasADi.
* ``delta_loop/pushing_slipping`` — the example's default loop (``examples/pushing_slipping.solve_default``)
  from transcription to Result, over one cold solve of the same relaxation at the loop's final δ
  (``delta0`` = final δ, one outer step, no polish), goal ≤ 2.0; median of ``--repeats``.
* ``mpcc_set`` — mean wall time per problem of ``solve_mpcc`` (defaults) over the 20 problems of
  ``pyomo_robocop.testing.mpcc_problems`` (one run each), in seconds; goal ≤ 0.7 s (``ratio`` = mean / 0.7).
* ``build_write_linearity/pendulum`` — build + discretise + ``.nl`` write of the pendulum at 250 … 5000
  elements; ``ratio`` = seconds per element at 5000 over seconds per element at 250 (1.0 = linear);
  independent of the executable, run once.

The candidate executable (e.g. recipe 3 of ``scripts/provision_ipopt.sh``, ``ROBOCOP_IPOPT_RECIPE=driver``:
the AMPL driver on Debian 12's libipopt with MUMPS 5.5.1, against the default recipe 2 on MUMPS 5.7) is
given by path; without one only the baseline rows are written.  Wall-clock numbers on a shared machine:
compare the two executables' rows of one run, not rows of different runs.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import tempfile
import time
from pathlib import Path

import pandas as pd
from common import ROOT, comparisons_harness, example, ipopt_at

import pyomo_robocop as prc
from pyomo_robocop.solve import mpcc
from pyomo_robocop.solve.executable import IpoptExecutable
from pyomo_robocop.testing.contacts import PlanarPusherSlipping
from pyomo_robocop.testing.mpcc_problems import PROBLEMS
from pyomo_robocop.testing.smooth import InvertedPendulum, ordering_options

harness = comparisons_harness()

SYSTEMS = ("pendulum", "acrobot", "quadrotor")
TARGETS = ("comparisons", "delta", "mpcc", "scaling")
MPCC_GOAL = 0.7  # s per problem


def notebook_problem(system: str) -> dict:
    """The notebook's CasADi statement of ``system``: its code cells up to the ``harness.compare`` call
    (imports, ``residual``, ``running_cost``, ``OPTIONS``), run here; returns their namespace."""
    cells = json.loads((ROOT / "comparisons" / f"{system}.ipynb").read_text())["cells"]
    namespace: dict = {"harness": harness}
    for cell in cells:
        if cell["cell_type"] != "code":
            continue
        source = "".join(cell["source"])
        if "settings_from_env" in source:
            continue
        # the notebook imports its harness from its own folder; here it is the namespace above
        lines = [line for line in source.splitlines() if "IPython" not in line and line != "import harness"]
        if "harness.compare(" in source:  # keep the settings above the call, run the call ourselves
            call = next(i for i, line in enumerate(lines) if "harness.compare(" in line or "our_options" in line)
            lines = lines[:call]
            exec("\n".join(lines), namespace)
            return namespace
        exec("\n".join(lines), namespace)
    raise ValueError(f"{system}.ipynb has no harness.compare call")


def comparison_rows(exe: IpoptExecutable, repeats: int) -> list[dict]:
    rows = []
    for system in SYSTEMS:
        ns = notebook_problem(system)
        factory = {"pendulum": "InvertedPendulum", "acrobot": "Acrobot", "quadrotor": "Quadrotor"}[system]
        our_options = ordering_options(exe) if system == "acrobot" else None
        cmp = harness.compare(
            system,
            ns[factory],
            ns["residual"],
            ns["running_cost"],
            ns["OPTIONS"],
            repeats,
            1,
            executable=exe,
            our_options=our_options,
        )
        ours, theirs = cmp.timed("pyomo_robocop"), cmp.timed("CasADi")
        mean = statistics.fmean
        rows.append(
            {
                "target": f"time_to_solution/{system}",
                "value": mean(r.total for r in ours),
                "reference": mean(r.total for r in theirs),
                "goal": 1.0,
                "ipopt_ratio": mean(r.ipopt for r in ours) / mean(r.ipopt for r in theirs),
                "iterations": f"{ours[0].iterations} / {theirs[0].iterations}",
                "objective_rel": abs(ours[0].objective / theirs[0].objective - 1),
                "repeats": repeats,
            }
        )
    return rows


def delta_loop_row(exe: IpoptExecutable, repeats: int) -> dict:
    from pyomo_robocop.solve.mpcc import solve_ocp_mpcc

    loops, colds = [], []
    for _ in range(repeats):
        start = time.perf_counter()
        res = example("pushing_slipping").solve_default(executable=exe)
        loops.append(time.perf_counter() - start)
        final_delta, steps = res.info["delta"], len(res.info["trace"])
        start = time.perf_counter()
        tr = prc.transcribe(PlanarPusherSlipping(), scheme="radau", ncp=1)
        cold = solve_ocp_mpcc(tr, "scholtes", delta0=final_delta, max_outer=1, polish=False, executable=exe)
        colds.append(time.perf_counter() - start)
    return {
        "target": "delta_loop/pushing_slipping",
        "value": statistics.median(loops),
        "reference": statistics.median(colds),
        "goal": 2.0,
        "iterations": f"{res.info['mpcc'].iterations} in {steps} steps / {cold.info['mpcc'].iterations}",
        "objective_rel": abs(res.objective / cold.objective - 1) if cold.objective else float("nan"),
        "repeats": repeats,
        "note": f"status {res.status}; final delta {final_delta:.1e}; cold solve status {cold.status}",
    }


def mpcc_row(exe: IpoptExecutable) -> dict:
    seconds, failed = [], []
    for name in sorted(PROBLEMS):
        start = time.perf_counter()
        out = mpcc.solve_mpcc(PROBLEMS[name].build(), max_time=120, progress=False, executable=exe)
        seconds.append(time.perf_counter() - start)
        if not out.success:
            failed.append(name)
    return {
        "target": f"mpcc_set ({len(seconds)} problems)",
        "value": statistics.fmean(seconds),
        "reference": MPCC_GOAL,
        "goal": 1.0,
        "repeats": 1,
        "note": f"not optimal: {', '.join(failed) or 'none'}",
    }


def scaling_row(sizes=(250, 1000, 2500, 5000)) -> dict:
    per_element = {}
    with tempfile.TemporaryDirectory() as tmp:
        for n in sizes:
            start = time.perf_counter()
            tr = prc.transcribe(InvertedPendulum(T=n), scheme="radau", ncp=1)
            tr.model.write(str(Path(tmp) / "m.nl"), format="nl")
            per_element[n] = (time.perf_counter() - start) / n
    first, last = sizes[0], sizes[-1]
    return {
        "target": "build_write_linearity/pendulum",
        "value": per_element[last],
        "reference": per_element[first],
        "goal": 1.0,
        "repeats": 1,
        "note": "s/element: " + ", ".join(f"{n}: {v * 1e3:.3f} ms" for n, v in per_element.items()),
    }


def markdown(table: pd.DataFrame, header: str) -> str:
    cols = ["target", "executable", "value", "reference", "ratio", "goal", "ipopt_ratio", "iterations"]
    cols += ["objective_rel", "repeats", "note"]
    lines = [header, "", "| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for _, row in table.iterrows():
        cells = []
        for c in cols:
            v = row.get(c, "")
            if isinstance(v, float):
                v = "" if pd.isna(v) else (f"{v:.2e}" if c == "objective_rel" else f"{v:.3f}")
            cells.append(str(v))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> pd.DataFrame:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--candidate", help="a second ipopt executable to measure against the installed one")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--skip", nargs="*", choices=TARGETS, default=[])
    parser.add_argument("--out", type=Path, default=ROOT / "comparisons" / "results")
    args = parser.parse_args(argv)
    exes = [("baseline", ipopt_at(None))]
    if args.candidate:
        exes.append(("candidate", ipopt_at(args.candidate)))
    rows = []
    if "scaling" not in args.skip:
        rows.append({**scaling_row(), "executable": "(any)"})
        print(rows[-1])
    for label, exe in exes:
        tag = f"{label}: {exe.path} ({exe.version_string})"
        print(f"== {tag}", flush=True)
        todo = []
        if "comparisons" not in args.skip:
            todo += comparison_rows(exe, args.repeats)
        if "delta" not in args.skip:
            todo.append(delta_loop_row(exe, args.repeats))
        if "mpcc" not in args.skip:
            todo.append(mpcc_row(exe))
        for row in todo:
            rows.append({**row, "executable": tag})
            print({k: v for k, v in rows[-1].items() if k != "executable"}, flush=True)
    table = pd.DataFrame(rows)
    table["ratio"] = table["value"] / table["reference"]
    args.out.mkdir(parents=True, exist_ok=True)
    table.to_csv(args.out / "perf_summary.csv", index=False)
    header = (
        f"# Performance targets (issue 7)\n\nWritten by `benchmarks/perf_summary.py` on "
        f"{time.strftime('%Y-%m-%d %H:%M')}; {platform.node() and platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} CPUs; repeats per cell in the table.  ratio = value / reference; goal: the ratio "
        "to reach.  Wall clock on a possibly shared machine: compare rows of one run."
    )
    (args.out / "perf_summary.md").write_text(markdown(table, header))
    print(markdown(table, header))
    return table


if __name__ == "__main__":
    main()
