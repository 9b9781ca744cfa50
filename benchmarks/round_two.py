"""Issue 18's table, "performance, round two", reproduced with CasADi side by side in one process.

    python benchmarks/round_two.py [--quick] [--skip-large] [--repeats 3] [--parts oneshot resolve maze delta]
        [--out comparisons/results]

Rows (every way of a row interleaved in this process, the order rotating per round; medians):

* one-shot solves (``oneshot``): pendulum N = 100 / 1000 / 10000, the chain of 5 / 10 / 20 / 40 masses, the
  two-link arm (``benchmarks/oneshot_phases.py``'s cases and phases, through ``comparisons/harness.py``: the
  same NLP on both sides, tol 1e-6, MUMPS).  Time to solution is wall clock from the problem object to the
  trajectory as DataFrames on both sides; ours is ``prc.transcribe`` + ``prc.solve`` (.nl write, the ipopt
  process, the ``.sol`` read, the Result), CasADi's the symbols, ``nlpsol`` (its AD) and the call.  Two CasADi
  builds: ``CasADi`` (``harness.build_casadi``, a Python loop over the elements as CasADi's direct-collocation
  example; the baseline of every earlier table) and ``CasADi mapped`` (``harness.build_casadi_mapped``: the same
  NLP from mapped Functions, CasADi's fastest build).  "outside Ipopt" is the time to solution minus Ipopt's
  own CPU time (with function evaluations) on each side.
* ``resolve``: pendulum N = 40, a new θ0, primal–dual warm start (``benchmarks/persistent_driver.py``'s
  ``resolve_case``: ours live and by files against CasADi's warm re-solve).
* ``maze``: ring 1 of the maze (GP dynamics) compiled, Ipopt's own time and time to solution against CasADi
  (``benchmarks/learned_compiled.py``'s ``maze_harness``).
* ``delta``: pushing with slipping, the default δ loop (live) against the one-run reference settings
  (``persistent_driver.delta_loop_case``).

The pendulum family keeps the horizon of N = 100 (5 s) and refines the grid.  ``--quick``: pendulum N = 100,
chain 5 and the arm, one round without warm-up, 5 re-solves, one δ loop, the maze left out unless named in
``--parts``.  ``--skip-large``: without pendulum N = 10000 and chain 40 (the slowest); ``--cases``: only the
one-shot cases named.  Writes ``round_two.md`` and ``round_two.csv`` (every run) to ``--out``; ``--table-from
CSV`` writes the table of an earlier run's ``round_two.csv`` without running anything.

Measured (2026-12-18, ``comparisons/results/round_two.md``; this 2-vCPU VM shared with two other agents, load
2.2-4.9 during the run: absolute times ~1.5-2× a quiet machine's, ratios interleaved; 3 rounds after a warm-up,
1 round for pendulum N = 1000 / 10000 and chain 40):

* Small one-shot solves against the harness's CasADi: pendulum N = 100 0.91×, chain 5 0.87×, arm 0.92×
  (target ≤ 1.0×: met); against CasADi's mapped build 1.57×, 1.10×, 1.12× (not met).  What stands in the
  way there is Pyomo's side of the build, not Ipopt or the process: on pendulum N = 100 (quiet machine,
  ``benchmarks/oneshot_phases.py``) the model build 55 ms + transcription 12 ms + Pyomo's NL writer 40-50 ms
  against the mapped CasADi's whole build of ~70 ms; the ipopt process costs ~20 ms beyond Ipopt's own
  time, the ``.sol`` read ~9 ms and the Result ~13 ms.
* Chain 20: 1.31× (target ≤ 1.2× not met; 1.16× against the mapped build): Ipopt's own time is 0.91× CasADi's,
  but the time outside Ipopt is 3.4 s against CasADi's 3.1 s — the Pyomo model and writer of 82 states × 40
  elements.  Chain 40: 0.40× (Ipopt's time 0.27×: ours orders MUMPS by AMD from 128 variables per point).
* Re-solve (live) 2.02× and the pushing δ loop 2.41× the one-run reference: not met (issue 18 part 1's
  closing note says why); maze ring 1 Ipopt's time 0.18× (met).
* The re-solve rows were measured again after the re-solve levers of the same day (lazy Result tables, Ipopt's own
  objective, bounds and suffixes in one pass; ``--parts resolve``, load 0.9, 50 re-solves): live 1.45×, files
  3.13× (they replace that part's rows in ``round_two.csv``).

Measured again (2026-12-18, session 10, after the driver's re-optimisation, Ipopt's timer patch, MUMPS without
save/restore and the re-solve's Python passes; ``--parts oneshot resolve delta --cases "pendulum N=100" "chain
n=5" "chain n=20" arm``, quiet machine, load 0.9, 3 rounds; these rows replace the earlier ones in
``round_two.csv``, the other rows are the earlier run's):

* pendulum N = 100 0.71× (mapped 1.32×), chain 5 0.95× (mapped 0.95×), arm 0.88× (mapped 1.19×): the one-shot
  target ≤ 1.0× met against the harness's CasADi, and for the chain against the mapped build too;
* chain 20 0.79× (mapped 0.75×; Ipopt's own time 0.74× CasADi's): the ≤ 1.2× target met;
* re-solve live 1.14× (files 2.91×): not met; the pushing δ loop 2.58× the one-run reference (4.72 vs 1.67 s,
  449 vs 155 iterations): not met.

Measured again (2026-12-18, session 11, ``--parts delta --repeats 5``, load 1.4-2.9; these rows replace the
delta rows in ``round_two.csv``): after a first step from a start that decides no pair lets Ipopt's restoration
phase go on until the infeasibility is down to a tenth (``solve/first_step.py``,
``first_infeasibility_reduction``), the pushing δ loop takes 282 iterations (first step 113; before 449, first
step 281) and 1.77× the one-run reference's time (3.71 vs 2.14 s; ``benchmarks/first_restoration.py``: 1.72×
wall, 1.92× CPU at load 3, before 2.99× / 2.88×): not met.  What remains: 127 iterations more than the
reference — the later steps take ~20 each, mostly spent undoing Ipopt's warm-start push of the relaxed rows'
slacks (1e-2·max(1, |δ|), above δ itself below 1e-2; pushing them by 1e-9 takes the loop to 228 iterations but
lengthens the collision examples', so it is not the default) — and the loop's fixed costs (the polishing solve's
``.nl`` write 0.13-0.43 s, ~20-30 ms per later step).  Starting the first step in restoration as well
(``start_with_resto``) gave 234 iterations and 1.54-1.61×, but made the cart-pole with friction slower and left a
FESD problem uncertified.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as the measurements: one thread on both sides

import argparse  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
from pathlib import Path  # noqa: E402

import pandas as pd  # noqa: E402
from common import RESULTS, md_table  # noqa: E402
from oneshot_phases import arm_case, chain_case, interleaved, pendulum_case  # noqa: E402

WAYS = ("pyomo_robocop", "CasADi", "CasADi mapped")
LARGE = ("pendulum N=10000", "chain n=40")


def oneshot_cases(quick: bool, skip_large: bool, names: list[str] | None = None) -> dict:
    """The one-shot cases to run (``names``: only these, e.g. ``"chain n=40"``)."""
    cases = {f"pendulum N={T}": pendulum_case(T) for T in ((100,) if quick else (100, 1000, 10000))}
    cases.update({f"chain n={n}": chain_case(n) for n in ((5,) if quick else (5, 10, 20, 40))})
    cases["arm"] = arm_case()
    return {k: v for k, v in cases.items() if not (skip_large and k in LARGE) and (not names or k in names)}


def oneshot_rows(runs: pd.DataFrame) -> list[dict]:
    """One table row per one-shot case: medians per way, paired ratios ours / each CasADi build."""
    out = []
    for case, group in runs[runs["repeat"] >= 0].groupby("case", sort=False):
        by = {way: g.set_index("repeat") for way, g in group.groupby("tool")}
        ours = by["pyomo_robocop"]
        row = {"case": case, "rounds": len(ours), "ours [s]": ours["total"].median()}
        for way in WAYS[1:]:
            row[f"{way} [s]"] = by[way]["total"].median()
            row[f"ours / {way}"] = statistics.median(ours["total"] / by[way]["total"])
        row["outside Ipopt ours [s]"] = (ours["total"] - ours["ipopt"]).median()
        row["outside Ipopt CasADi [s]"] = (by["CasADi"]["total"] - by["CasADi"]["ipopt"]).median()
        row["Ipopt ours / CasADi"] = statistics.median(ours["ipopt"] / by["CasADi"]["ipopt"])
        row["J rel. diff"] = float((ours["objective"] / by["CasADi"]["objective"] - 1).abs().max())
        row["iterations"] = f"{int(ours['iterations'].iloc[0])} / {int(by['CasADi']['iterations'].iloc[0])}"
        out.append(row)
    return out


def resolve_rows(df: pd.DataFrame) -> list[dict]:
    med = df.groupby("way")["seconds"].median()
    rows = []
    for way in ("live", "files"):
        ratios = df.pivot(index="repeat", columns="way", values="seconds")
        rows.append(
            {"case": f"re-solve pendulum N=40, warm ({way})", "rounds": df["repeat"].nunique(),
             "ours [s]": med[way], "CasADi [s]": med["casadi"],
             "ours / CasADi": statistics.median(ratios[way] / ratios["casadi"]),
             "iterations": f"{int(df[df['way'] == way]['iterations'].median())} / "
             f"{int(df[df['way'] == 'casadi']['iterations'].median())}"}
        )  # fmt: skip
    return rows


def maze_rows(df: pd.DataFrame) -> list[dict]:
    timed = df[df["round"] > 0].pivot(index="round", columns="route")
    ours, theirs = timed.xs("compiled", axis=1, level=1), timed.xs("CasADi", axis=1, level=1)
    return [
        {"case": "maze ring 1 (GP), Ipopt's time", "rounds": len(ours), "ours [s]": ours["ipopt_s"].median(),
         "CasADi [s]": theirs["ipopt_s"].median(), "ours / CasADi": (ours["ipopt_s"] / theirs["ipopt_s"]).median(),
         "Ipopt ours / CasADi": (ours["ipopt_s"] / theirs["ipopt_s"]).median(),
         "J rel. diff": float((ours["objective"] / theirs["objective"] - 1).abs().max())},
        {"case": "maze ring 1 (GP), time to solution", "rounds": len(ours), "ours [s]": ours["total_s"].median(),
         "CasADi [s]": theirs["total_s"].median(),
         "ours / CasADi": (ours["total_s"] / theirs["total_s"]).median()},
    ]  # fmt: skip


def delta_rows(df: pd.DataFrame) -> list[dict]:
    med = df.groupby("way")[["seconds", "iterations", "processes", "later_step_overhead"]].median()
    pairs = df.pivot(index="repeat", columns="way", values="seconds")
    return [
        {"case": "pushing with slipping, δ loop (live) / one-run reference", "rounds": len(pairs),
         "ours [s]": med.loc["live", "seconds"], "reference [s]": med.loc["reference", "seconds"],
         "ours / reference": statistics.median(pairs["live"] / pairs["reference"]),
         "iterations": f"{int(med.loc['live', 'iterations'])} / {int(med.loc['reference', 'iterations'])}",
         "note": f"{int(med.loc['live', 'processes'])} processes; later steps Ipopt + "
         f"{1e3 * med.loc['live', 'later_step_overhead']:.1f} ms"}
    ]  # fmt: skip


SUMMARIES = {"oneshot": oneshot_rows, "resolve": resolve_rows, "maze": maze_rows, "delta": delta_rows}
# the targets: the row's case → (the ratio column it is read from, its limit)
TARGETS = {
    "pendulum N=100": ("ours / CasADi", 1.0),
    "chain n=5": ("ours / CasADi", 1.0),
    "arm": ("ours / CasADi", 1.0),
    "chain n=20": ("ours / CasADi", 1.2),
    "re-solve pendulum N=40, warm (live)": ("ours / CasADi", 1.0),
    "maze ring 1 (GP), Ipopt's time": ("ours / CasADi", 1.0),
    "pushing with slipping, δ loop (live) / one-run reference": ("ours / reference", 1.5),
}


def summarise(runs: pd.DataFrame) -> list[dict]:
    """The table's rows from every run (``round_two.csv``), part by part, with the targets and whether they
    are met (for the one-shot cases also against the mapped CasADi build)."""
    rows = []
    for part, summary in SUMMARIES.items():
        sub = runs[runs["part"] == part].dropna(axis=1, how="all")
        rows += summary(sub) if len(sub) else []
    for row in rows:
        if row["case"] in TARGETS:
            column, limit = TARGETS[row["case"]]
            row["target"] = f"≤ {limit:.1f}×"
            row["met"] = "yes" if row[column] <= limit else "no"
            if "ours / CasADi mapped" in row:
                row["met"] += f" (vs mapped: {'yes' if row['ours / CasADi mapped'] <= limit else 'no'})"
    return rows


def measure(args: argparse.Namespace) -> list[pd.DataFrame]:
    repeats = 1 if args.quick else args.repeats
    frames = []
    if "oneshot" in args.parts:
        runs = []
        for case, (factory, residual, cost) in oneshot_cases(args.quick, args.skip_large, args.cases).items():
            runs += interleaved(case, factory, residual, cost, repeats, ways=WAYS, warmup=0 if args.quick else 1)
            print(f"{case}: done", flush=True)
        frames.append(pd.DataFrame(runs).assign(part="oneshot"))
    if "resolve" in args.parts:
        from persistent_driver import resolve_case

        frames.append(resolve_case(5 if args.quick else 50).assign(part="resolve"))
    if "maze" in args.parts and not (args.quick and "maze" not in args.named_parts):
        from learned_compiled import maze_harness

        frames.append(pd.DataFrame(maze_harness(repeats, routes=("compiled",))).assign(part="maze"))
    if "delta" in args.parts:
        from persistent_driver import delta_loop_case

        frames.append(delta_loop_case(1 if args.quick else args.repeats).assign(part="delta"))
    return frames


def markdown(rows: list[dict], args: argparse.Namespace) -> str:
    load = f"load {os.getloadavg()[0]:.1f} at the end"
    if args.table_from is not None:
        load = f"table of {args.table_from.name} (the load during its runs: this script's docstring)"
    table = pd.DataFrame(rows)
    for col in table.columns:
        if table[col].dtype.kind == "f":
            digits = "{:.2f}×" if "/" in col else "{:.1e}" if "diff" in col else "{:.4g}"
            table[col] = table[col].map(lambda v, d=digits: "" if pd.isna(v) else d.format(v))
    table = table.fillna("")
    return (
        "# Performance, round two (issue 18): ours against CasADi 3.8\n\n"
        f"Machine: {platform.node()} ({os.cpu_count()} vCPU, shared with other agents: noisy), {load}, "
        f"OPENBLAS_NUM_THREADS={os.environ['OPENBLAS_NUM_THREADS']}; "
        f"{'--quick, ' if args.quick else ''}every way of a row interleaved in one process, medians, ratios = "
        "medians of per-round ratios.  What each clock holds: `benchmarks/round_two.py`'s docstring.\n\n"
        + md_table(table, index=False)
        + "\n"
    )


def main(argv: list[str] | None = None) -> pd.DataFrame:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="small sizes, one round")
    parser.add_argument("--skip-large", action="store_true", help="without pendulum N=10000 and chain 40")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--parts", nargs="+", choices=["oneshot", "resolve", "maze", "delta"])
    parser.add_argument("--out", type=Path, default=RESULTS)
    parser.add_argument("--cases", nargs="+", help='only these one-shot cases, e.g. "chain n=40"')
    parser.add_argument("--table-from", type=Path, help="no runs: the table from this round_two.csv")
    args = parser.parse_args(argv)
    args.named_parts = args.parts or []
    args.parts = args.parts or ["oneshot", "resolve", "maze", "delta"]
    args.out.mkdir(parents=True, exist_ok=True)
    if args.table_from is not None:
        runs = pd.read_csv(args.table_from)
    else:
        runs = pd.concat(measure(args), ignore_index=True)
        runs.to_csv(args.out / "round_two.csv", index=False)
    text = markdown(summarise(runs), args)
    (args.out / "round_two.md").write_text(text)
    print(text)
    return runs


if __name__ == "__main__":
    main()
