"""Where a small one-shot solve's time goes, ours against CasADi's, phase by phase (issue 18 part 4).

    python benchmarks/oneshot_phases.py [--repeats 7] [--cases pendulum chain arm] [--out comparisons/results]

Cases (the small one-shot solves of :mod:`round_two`'s table, built by :func:`cases`): the pendulum swing-up on
100 elements, the 5-mass chain (:mod:`pyomo_robocop.testing.chain`) and the two-link arm swing-up
(:mod:`pyomo_robocop.testing.arm`), each through ``comparisons/harness.py`` (the same NLP on both sides; tol
1e-6, MUMPS).  Per repeat both tools run back to back (ours first on even repeats, CasADi first on odd ones),
after one warm-up pair.  Time to solution is wall clock from the problem object to the trajectory as
DataFrames, after imports, on both sides (``harness.run_robocop`` / ``harness.run_casadi``):

* ours: ``build`` (problem object and model), ``discretise`` (transcription), ``nl_write`` (Pyomo's NL writer
  to the file), ``process`` (the ipopt child, from start to exit, which holds ASL's read of the ``.nl``,
  Ipopt's own time and the ``.sol`` write), of which ``ipopt`` (Ipopt's CPU seconds with function
  evaluations, its log's two lines, 3 decimals), ``read_back`` (``.sol`` read and load, the objective
  evaluated, status), ``result`` (Result built, states/controls as DataFrames);
* CasADi: ``build`` (symbols, graph, ``nlpsol`` with its AD), ``call − ipopt`` (the solver call outside
  Ipopt's own time), ``ipopt`` (``stats()['t_proc_total']``), ``result`` (solution as DataFrames).

Writes ``oneshot_phases.md`` and ``oneshot_phases.csv`` (every run) to ``--out``.

Measured (2026-12-18, this 2-vCPU VM shared with two other agents, load 1.2-2.5; issue 18 part 4):

* Before any lever, medians of 5 pairs (ms, ours | CasADi): pendulum N=100 total 211 | 242 (0.86×): build 55,
  discretise 12, nl_write 51, process − ipopt 21, ipopt 41, read_back 16, result 13 | build 189 (nlpsol 56 of
  it), ipopt 50, rest 3; chain 5: 433 | 495 (0.89×): nl_write 139, process − ipopt 34, read_back 23; arm: 355 |
  360 (0.95×): nl_write 65, process − ipopt 31, read_back 13.  Against the harness's CasADi build the three are
  already ≤ 1.0×; against ``harness.build_casadi_mapped`` (CasADi's fastest build, ~70 ms for pendulum N=100)
  the pendulum is not: Pyomo's model build and NL writer alone (~100 ms) exceed CasADi's whole build.
* Kept: the ``.sol`` read into arrays (``pyomo_robocop.solve.sol_file``) and the writer's symbol map made only
  for Pyomo's reader: read-back 14.6 → 8.7 ms (pendulum), 36.5 → 18.2 ms (chain 5), 23 → 19 ms (arm), 7
  interleaved rounds at load 2.5; the load itself 7.6 → 3.8, 14.8 → 4.6, 7.6 → 5.5 ms (38 → 7 ms on the chain
  with the warm-start suffixes); the symbol map was 1.5 ms (pendulum) and 15 ms (chain).
* Measured and dropped: the writer's ``file_determinism`` NONE (same bytes, no gain: 1.00× pendulum),
  the garbage collector paused during the transcription (0.97-1.00×), the persistent driver for a single
  solve (its first solve writes the file and runs by files: 0.89-1.07×, noise), and for the ipopt process
  alone (40 alternations) ``MALLOC_TOP_PAD_`` 0.95-0.98× (page faults 1151 → 994, ~3 ms), ``LD_BIND_NOW``
  1.02×, ``mumps_mem_percent`` 100 1.03×.  The process: ``ipopt`` is dynamically linked (LAPACK, BLAS,
  gfortran, ASL, libstdc++) but its loader takes ~0.3 ms (``LD_DEBUG=statistics``); ``ipopt -v`` 7.9 ms against
  1.4 ms for ``/bin/true``; on pendulum N=100 the executable runs ~60 ms wall for Ipopt's 17 ms of reported CPU
  time: its user time 29 ms and system time 16.5 ms (page faults; 1329 ``getrusage`` calls of Ipopt 3.11's
  timers), ASL's read of the text ``.nl`` ~18 % of its samples (``perf``).  Ipopt 3.11's "Total CPU secs"
  count user time only, CasADi's ``t_proc_total`` the process's CPU time, so "outside Ipopt" is a little
  larger on our side by construction.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
from collections.abc import Callable
from pathlib import Path

import pandas as pd
from common import RESULTS, comparisons_harness, md_table

from pyomo_robocop.testing.arm import TwoLinkArm, arm_residual, arm_running_cost
from pyomo_robocop.testing.chain import chain_ocp, chain_rates, chain_running_cost
from pyomo_robocop.testing.smooth import InvertedPendulum

harness = comparisons_harness()
OPTIONS = {"tol": 1e-6}


HORIZON = 5.0  # s, of the pendulum family: N = 100 is the notebook's element width (0.05 s), larger N finer grids


def pendulum_case(T: int) -> tuple[Callable, Callable, Callable]:
    """(factory, residual, running cost) of the comparison notebook's pendulum on ``T`` elements over
    :data:`HORIZON` (a longer horizon at the same width is another problem: N = 1000 at 0.05 s takes 633
    iterations on both sides)."""
    import casadi as ca

    P = InvertedPendulum()

    def residual(x, xdot, u):
        return ca.vertcat(xdot[0] - x[1], P.I * xdot[1] - (u[0] - P.m * P.g * P.l * ca.sin(x[0]) - P.b * x[1]))

    def cost(x, u):
        return (x[0] - ca.pi) ** 2 + x[1] ** 2 + 0.01 * u[0] ** 2

    return (lambda: InvertedPendulum(T=T, dt=HORIZON / T)), residual, cost


def chain_case(n: int) -> tuple[Callable, Callable, Callable]:
    """(factory, residual ẋ - f(x, u), running cost) of the chain of ``n`` masses."""
    import casadi as ca

    def residual(x, xdot, u):
        return ca.vertcat(*[xdot[k] - r for k, r in enumerate(chain_rates(x, u, n))])

    return (lambda: chain_ocp(n).problem()), residual, (lambda x, u: chain_running_cost(x, u, n))


def arm_case() -> tuple[Callable, Callable, Callable]:
    """(factory, residual, running cost) of the two-link arm."""
    import casadi as ca

    def residual(x, xdot, u):
        return ca.vertcat(*arm_residual(x, xdot, u, ca.sin, ca.cos))

    return TwoLinkArm, residual, arm_running_cost


def cases() -> dict[str, tuple[Callable, Callable, Callable]]:
    return {"pendulum N=100": pendulum_case(100), "chain n=5": chain_case(5), "arm": arm_case()}


def ours_phases(run) -> dict[str, float]:
    """The phases of one of our ``harness.Run`` (its ``split`` and the Result's timing in ``split['timing']``)."""
    t = run.split["timing"]
    return {
        "build": t["build"],
        "discretise": t["discretise"],
        "nl_write": t["nl_write"],
        "process - ipopt": t["process"] - run.ipopt,
        "ipopt": run.ipopt,
        "read_back": t["solve_total"] - t["nl_write"] - t["process"],
        "result": run.split["result"],
    }


def casadi_phases(run) -> dict[str, float]:
    return {
        "build": run.split["build"],
        "call - ipopt": run.split["outside_ipopt"],
        "ipopt": run.ipopt,
        "result": run.split["result"],
    }


CASADI_WAYS = {"CasADi": None, "CasADi mapped": "build_casadi_mapped"}  # harness builders by way


def interleaved(
    case: str,
    factory,
    residual,
    cost,
    repeats: int,
    options: dict | None = None,
    ways: tuple[str, ...] = ("pyomo_robocop", "CasADi"),
    warmup: int = 1,
) -> list[dict]:
    """``repeats`` rounds of one run per way (after ``warmup`` rounds), the ways' order rotating per round; one
    row per run.  Ways: ``pyomo_robocop``, ``CasADi`` (``harness.build_casadi``: a Python loop over the
    elements, CasADi's direct-collocation example style) and ``CasADi mapped`` (``harness.build_casadi_mapped``:
    the same NLP built from mapped Functions, CasADi's fastest build)."""
    options = {"linear_solver": "mumps", **(options or OPTIONS)}
    rows = []
    for repeat in range(-warmup, repeats):
        turn = repeat % len(ways)
        for way in ways[turn:] + ways[:turn]:
            if way == "pyomo_robocop":
                run = run_robocop_timed(factory, options)
                phases = ours_phases(run)
            else:
                builder = CASADI_WAYS[way] and getattr(harness, CASADI_WAYS[way])
                run = harness.run_casadi(factory, residual, cost, options, builder=builder)
                phases = casadi_phases(run)
            rows.append(
                {"case": case, "tool": way, "repeat": repeat, "status": run.status, "objective": run.objective,
                 "iterations": run.iterations, "total": run.total, **phases}
            )  # fmt: skip
    return rows


def run_robocop_timed(factory, options):
    """``harness.run_robocop`` with the Result's timing kept in the run's split (for :func:`ours_phases`)."""
    import pyomo_robocop as prc

    seen = {}
    solve = prc.solve

    def keep(*args, **kwargs):
        res = solve(*args, **kwargs)
        seen.update(res.timing)
        return res

    prc.solve = keep
    try:
        run = harness.run_robocop(factory, options)
    finally:
        prc.solve = solve
    run.split["timing"] = dict(seen)
    return run


def table(runs: pd.DataFrame) -> str:
    """Medians per case and tool of every phase (ms) and of the time to solution, with ours / CasADi."""
    runs = runs[runs["repeat"] >= 0]
    lines = []
    for case, group in runs.groupby("case", sort=False):
        med = {
            tool: g.drop(columns=["case", "tool", "repeat", "status"]).median()
            for tool, g in group.groupby("tool")
        }
        ours, theirs = med["pyomo_robocop"], med["CasADi"]
        pairs = group.pivot(index="repeat", columns="tool", values="total")
        ratio = statistics.median(pairs["pyomo_robocop"] / pairs["CasADi"])
        cells = {
            k: f"{1e3 * v:.1f}" for k, v in ours.items() if k not in ("objective", "iterations") and pd.notna(v)
        }
        cas = {
            k: f"{1e3 * v:.1f}" for k, v in theirs.items() if k not in ("objective", "iterations") and pd.notna(v)
        }
        lines.append(
            {
                "case": case,
                "ours [ms]": _join(cells),
                "CasADi [ms]": _join(cas),
                "iterations": f"{int(ours['iterations'])} / {int(theirs['iterations'])}",
                "J rel. diff": f"{abs(ours['objective'] / theirs['objective'] - 1):.1e}",
                "total ours / CasADi": f"{ratio:.2f}×",
            }
        )
    return md_table(pd.DataFrame(lines), index=False)


def _join(cells: dict[str, str]) -> str:
    return ", ".join(f"{k} {v}" for k, v in cells.items())


def main(argv: list[str] | None = None) -> pd.DataFrame:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--cases", nargs="+", default=["pendulum", "chain", "arm"])
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args(argv)
    rows = []
    for name, (factory, residual, cost) in cases().items():
        if name.split()[0] in args.cases:
            rows += interleaved(name, factory, residual, cost, args.repeats)
    runs = pd.DataFrame(rows)
    load = os.getloadavg()[0]
    text = (
        f"# Small one-shot solves, phase by phase\n\nMachine: {platform.node()} ({os.cpu_count()} vCPU, shared: "
        f"noisy), load {load:.1f} at the end; {args.repeats} interleaved pairs after a warm-up pair; medians, "
        "ratio = median of the paired ratios.\n\n" + table(runs) + "\n"
    )
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "oneshot_phases.md").write_text(text)
    runs.to_csv(args.out / "oneshot_phases.csv", index=False)
    print(text)
    return runs


if __name__ == "__main__":
    main()
