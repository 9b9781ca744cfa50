"""Run the comparison notebooks in full and collect their tables (what ``make compare`` calls).

    python comparisons/run_all.py [--repeats 5] [--warmup 1] [--systems pendulum acrobot quadrotor]
                                  [--out comparisons/results] [--save-notebooks]

Executes each ``comparisons/<system>.ipynb`` in a kernel of this interpreter (so the venv's packages and
ipopt are used); each writes ``<out>/<system>.csv``, ``<system>_runs.csv`` and ``<system>.png`` (with
``--save-notebooks`` also the executed copy ``<out>/<system>.ipynb``, ~0.3 MB each).  Then writes
``<out>/summary.csv`` (all rows) and ``<out>/table.md`` (the paper's columns plus time to solution, the ratio
rows, and where the time goes).
Set ``ROBOCOP_IPOPT=/path/to/ipopt`` to compare another ipopt executable.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import time
from pathlib import Path

import harness
import pandas as pd

SYSTEMS = ("pendulum", "acrobot", "quadrotor")


def machine() -> str:
    """One line: CPU model, core count, Python, Pyomo, CasADi and the ipopt executable our route runs."""
    import casadi
    import pyomo

    import pyomo_robocop as prc

    cpu = platform.processor() or "unknown CPU"
    try:
        info = subprocess.run(["lscpu"], capture_output=True, text=True, check=False).stdout
        cpu = next((ln.split(":", 1)[1].strip() for ln in info.splitlines() if ln.startswith("Model name")), cpu)
    except OSError:
        pass
    exe = prc.find_ipopt()
    return (
        f"{cpu}, {os.cpu_count()} CPUs; Python {platform.python_version()}, Pyomo {pyomo.__version__}, "
        f"CasADi {casadi.__version__} (bundled Ipopt); our ipopt: {exe.banner} at {exe.path} ({exe.source})"
    )


def main(argv=None) -> pd.DataFrame:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--warmup", type=int, default=1)
    parser.add_argument("--systems", nargs="+", choices=SYSTEMS, default=list(SYSTEMS))
    parser.add_argument("--out", type=Path, default=harness.RESULTS)
    parser.add_argument("--save-notebooks", action="store_true", help="keep the executed notebooks in --out")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    env = {harness.ENV_REPEATS: str(args.repeats), harness.ENV_WARMUP: str(args.warmup)}
    env[harness.ENV_OUT] = str(args.out.resolve())
    here = Path(__file__).resolve().parent
    frames = []
    for system in args.systems:
        start = time.perf_counter()
        saved = args.out / f"{system}.ipynb" if args.save_notebooks else None
        harness.execute_notebook(here / f"{system}.ipynb", env=env, save_to=saved)
        frames.append(pd.read_csv(args.out / f"{system}.csv"))
        print(f"{system}: notebook executed in {time.perf_counter() - start:.1f} s")
    summary = pd.concat(frames, ignore_index=True)
    summary.to_csv(args.out / "summary.csv", index=False)
    text = "\n\n".join(
        [
            "# pyomo_robocop vs CasADi",
            f"Written by `comparisons/run_all.py` on {time.strftime('%Y-%m-%d %H:%M')}: {args.repeats} timed runs "
            f"per tool after {args.warmup} warm-up run(s), interleaved; mean ± std; ratio rows are "
            "pyomo_robocop / CasADi of paired runs (cost: relative difference). Ipopt time includes the "
            "function evaluations (CPU s); time to solution is wall clock from the problem object to the "
            "solution in DataFrames, after imports. What each column measures: `comparisons/harness.py`.",
            f"Machine: {machine()}",
            harness.markdown_table(summary),
            "## Where the time to solution goes (mean per phase)",
            "`outside_ipopt` is the part of `solve_total` (ours: `.nl` write, process start, ASL set-up, `.sol` "
            "read and load) or of `solve_call` (CasADi) that Ipopt's own CPU timer does not cover; wall clock, so "
            "on a busy machine it also holds time spent waiting for a CPU.",
            harness.markdown_split(summary),
            "## Per Ipopt iteration",
            "The totals above depend on how many iterations Ipopt's path took, which on a nonconvex problem can "
            "change with rounding-level differences between two evaluations of the same NLP (the acrobot: "
            "247 to 361 iterations, same optimum). Per iteration, the two parts of the Ipopt time: its own "
            "algorithm and linear algebra, and the NLP function evaluations (ours: ASL on the `.nl` file; "
            "CasADi: its SX virtual machine). Mean over the timed runs; ratio rows: ratio of the means.",
            harness.markdown_per_iteration(summary),
        ]
    )
    (args.out / "table.md").write_text(text + "\n")
    print(harness.markdown_table(summary))
    print(f"written {args.out / 'table.md'} and {args.out / 'summary.csv'}")
    return summary


if __name__ == "__main__":
    main()
