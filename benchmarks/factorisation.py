"""MUMPS's fill-reducing ordering and the NLP's variable order, on the chain of masses (issue 18, part 3).

    python benchmarks/factorisation.py [--baseline PATH] [--metis PATH] [--openblas PATH] [--sizes 5 10 20 40]
        [--repeats 3] [--parts orders chain references] [--orders BUILD:PIVOT ...] [--configs BUILD:PIVOT ...]
        [--out comparisons/results]

ipopt executables of ``scripts/provision_ipopt.sh``'s recipe 2 (Ipopt 3.11.9, MUMPS 5.7.3): ``--baseline``
(default: the one pyomo_robocop finds; MUMPS with PORD only), ``--metis`` (MUMPS with PORD and METIS) and
optionally ``--openblas`` (the METIS build run on OpenBLAS instead of Debian's reference BLAS, e.g. a wrapper
setting ``LD_LIBRARY_PATH``; CasADi's Ipopt runs on OpenBLAS).  A configuration is ``BUILD:PIVOT``, an
executable and a ``mumps_pivot_order``.  On the chain of masses (:mod:`pyomo_robocop.testing.chain`, n masses,
4n + 2 states, T = 40, Radau K = 1) and the suite's reference cases:

* ``orders`` — Ipopt's own CPU time per iteration without function evaluations ("Total CPU secs in IPOPT (w/o
  function evaluations)" / iterations) on the same model, per configuration of ``--orders`` (pivot orders:
  7 = MUMPS's automatic choice, Ipopt's default; 0 AMD, 2 AMF, 4 PORD, 5 METIS, 6 QAMD) × variable order of
  the ``.nl``: ``pyomo`` (the writer's order of first appearance, what the package writes) or ``element``
  (element by element as CasADi's ``w``: per element x, ẋ, y, u; the writer still puts the nonlinear
  variables first), with the linear rows per element too (``deriv`` and ``continuity`` of each element
  together; the nonlinear ``dae`` rows come first in any ``.nl``).
* ``chain`` — time to solution (transcribe + solve + result) of pyomo_robocop in each configuration of
  ``--configs`` against CasADi's own Ipopt 3.14 / MUMPS 5.8 with METIS
  (``comparisons/harness.py``: the same NLP), and Ipopt's own time per iteration of each.
* ``references`` — status, iterations and objective of the pendulum, cart-pole, acrobot and the pushing
  reference settings (the suite's Appendix A cases) per configuration of ``--configs``.

Runs are interleaved (every configuration once per repeat, repeats outermost); medians over ``--repeats``.
Writes ``factorisation_runs.csv`` (every run) and ``factorisation.md`` (the tables) to ``--out``.

Measured (2026-12-18, this 2-vCPU VM shared with three other agents, load ≈ 4: noisy; 2 repeats here, plus
two earlier partial runs; ``comparisons/results/factorisation.md``):

* MUMPS's automatic choice (7) behaves exactly as AMF (2) on every chain size and in both builds (same
  iterations, same times): MUMPS 5.7 takes AMF for a symmetric indefinite matrix under its constrained
  ordering (``dana_aux.F``), whatever the size and the orderings linked in, so linking METIS changes nothing
  by default.  AMF is fine up to 10 masses and costs 2× Ipopt's time per iteration at 20 masses and ~9× at
  40, where it also doubles the iterations (23 instead of 11).  AMD, QAMD, PORD and METIS are equal within
  the noise on the chain; on the quadrotor reference METIS changes the path (43 iterations instead of 21,
  3× the time), on the acrobot 350 instead of 265; AMD keeps every reference path but costs 10-35 % more
  Ipopt time than AMF on the narrow problems (2-12 states; pendulum T = 10000: 4.2 s against 3.1 s).
  Hence ``prc.solve`` passes ``mumps_pivot_order 0`` (AMD) from 128 variables per point on
  (``pyomo_robocop.solve.trajectory.WIDE_POINT``; the chain of 10 masses has 86, of 20 masses 166) and
  leaves MUMPS's choice below, and the build stays without METIS.
* With AMD the 20-mass chain solves in 0.69× CasADi's time to solution (Ipopt's own time per iteration
  0.67×: CasADi's Ipopt 3.14 / MUMPS 5.8.2 is slower here), the 40-mass chain in 0.35×; with MUMPS's
  choice they took 1.13× and 3.5×.  Objectives equal CasADi's to ≤ 1e-11 relative.
* The element-by-element order changes nothing beyond the noise (it is not kept).
* OpenBLAS (CasADi's BLAS) takes a further 35-50 % off Ipopt's own time from 10 masses on, but it moves the
  pushing reference to another path (416 iterations, J = 10.6087 instead of 155 and 10.5965) and the
  acrobot to 287 iterations: not adopted.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
from collections.abc import Callable
from pathlib import Path

import pandas as pd
import pyomo.environ as pe
from common import RESULTS, comparisons_harness, example, ipopt_at, md_table

import pyomo_robocop as prc
from pyomo_robocop.solve.ipopt import run_ipopt
from pyomo_robocop.solve.nl_source import PyomoNlWriter
from pyomo_robocop.testing.chain import chain_ocp, chain_rates, chain_running_cost
from pyomo_robocop.testing.smooth import Acrobot, CartPole, InvertedPendulum, Quadrotor

harness = comparisons_harness()

OPTIONS = {"linear_solver": "mumps", "tol": 1e-10}  # tight: both tools' objectives agree to ≤ 1e-9 rel
PIVOTS = {7: "auto", 0: "AMD", 2: "AMF", 4: "PORD", 5: "METIS", 6: "QAMD"}
# auto is AMF on every chain size here; 5 (METIS) needs the METIS build, the others run the same code in both
ORDERS = ("baseline:7", "baseline:0", "baseline:4", "baseline:6", "metis:5")
CONFIGS = ("baseline:7", "baseline:0", "metis:5")  # MUMPS's choice (before issue 18), AMD (the default since)


def configurations(specs: list[str], exes: dict) -> list[tuple[str, object, dict]]:
    """``BUILD:PIVOT`` → (label "BUILD, ORDER", executable, extra Ipopt options); a build not given is left out."""
    out = []
    for spec in specs:
        build, pivot = spec.split(":")
        if build not in exes:
            continue
        out.append((f"{build}, {PIVOTS[int(pivot)]}", exes[build], {"mumps_pivot_order": int(pivot)}))
    return out


# -- the chain ---------------------------------------------------------------------------------------------------
def chain_factory(n: int) -> Callable:
    return lambda: chain_ocp(n).problem()


def casadi_chain(n: int) -> tuple[Callable, Callable]:
    """The chain's residual ẋ - f(x, u) and running cost for :func:`harness.build_casadi`."""
    import casadi as ca

    def residual(x, xdot, u):
        return ca.vertcat(*[xdot[k] - r for k, r in enumerate(chain_rates(x, u, n))])

    return residual, lambda x, u: chain_running_cost(x, u, n)


def element_order(tr) -> list:
    """The direct layout's variables element by element (x, ẋ, y, u of element e, then x_f and p), and the
    linear rows likewise: ``deriv`` and ``continuity`` replaced by one ConstraintList in element order."""
    b = tr.block
    columns = []
    for e in b.elements:
        for var in (b.x, b.dxdt, b.y, b.u):
            columns += [v for index, v in var.items() if index[0] == e]
    columns += list(b.xf.values()) + list(b.p.values())
    b.element_rows = pe.ConstraintList()
    for e in b.elements:
        for con in (b.deriv, b.continuity):
            for index, row in con.items():
                if index[0] == e:
                    b.element_rows.add(row.expr)
    b.deriv.deactivate()
    b.continuity.deactivate()
    return columns


def order_rows(configs: list, sizes: list[int], repeats: int) -> list[dict]:
    """Part ``orders``: one run per (repeat, n, layout, configuration), interleaved."""
    models = {}
    for n in sizes:
        for layout in ("pyomo", "element"):
            tr = prc.transcribe(chain_ocp(n).problem(), scheme="radau", ncp=1)
            columns = element_order(tr) if layout == "element" else None
            models[n, layout] = (tr, PyomoNlWriter(tr.model, column_order=columns))
    rows = []
    for repeat in range(repeats):
        for (n, layout), (tr, source) in models.items():
            for label, exe, extra in configs:
                run = run_ipopt(tr.model, {**OPTIONS, **extra}, exe, nl_source=source)
                run.restore_start()  # every run from the same guess
                rows.append(
                    {
                        "part": "orders",
                        "case": f"chain n={n}",
                        "layout": layout,
                        "build": label,
                        "repeat": repeat,
                        "status": run.status,
                        "iterations": run.iterations,
                        "objective": run.objective,
                        "ipopt_own_s": run.timing.get("ipopt_cpu"),
                        "function_evaluations_s": run.timing.get("function_evaluations"),
                    }
                )
                print(_line(rows[-1]), flush=True)
    return rows


def chain_rows(configs: list, sizes: list[int], repeats: int) -> list[dict]:
    """Part ``chain``: time to solution, ours per configuration against CasADi, interleaved per repeat."""
    rows = []
    for repeat in range(repeats):
        for n in sizes:
            residual, cost = casadi_chain(n)
            runs = [("CasADi", harness.run_casadi(chain_factory(n), residual, cost, OPTIONS))]
            for build, exe, extra in configs:
                runs.append((build, harness.run_robocop(chain_factory(n), {**OPTIONS, **extra}, exe)))
            for build, run in runs:
                rows.append(
                    {
                        "part": "chain",
                        "case": f"chain n={n}",
                        "layout": "pyomo" if build != "CasADi" else "casadi",
                        "build": build,
                        "repeat": repeat,
                        "status": run.status,
                        "iterations": run.iterations,
                        "objective": run.objective,
                        "total_s": run.total,
                        "ipopt_own_s": run.ipopt - run.function_evaluations,
                        "function_evaluations_s": run.function_evaluations,
                    }
                )
                print(_line(rows[-1]), flush=True)
    return rows


# -- the reference cases -----------------------------------------------------------------------------------------
def reference_cases() -> dict[str, Callable]:
    """Name → solve(executable, extra options) of the suite's Appendix A cases, as the tests solve them (the
    pushing reference through its δ loop, which keeps MUMPS's automatic ordering unless told), and a long
    pendulum horizon."""

    def smooth(problem, ncp, options):
        def run(exe, extra):
            tr = prc.transcribe(problem(), scheme="radau", ncp=ncp)
            return prc.solve(tr, {"tol": 1e-6, **options, **extra}, executable=exe)

        return run

    def pushing(exe, extra):
        return example("pushing_slipping").solve_reference(executable=exe, options=extra or None)

    return {
        "pendulum": smooth(InvertedPendulum, 1, {}),
        "cart-pole": smooth(CartPole, 3, {}),
        "acrobot": smooth(Acrobot, 1, {"mu_strategy": "monotone", "max_iter": 1000}),
        "quadrotor": smooth(Quadrotor, 1, {"mu_strategy": "monotone"}),
        "pushing (reference settings)": pushing,
        # not a reference: a long horizon of a narrow problem (2 states), where AMF is at its best
        "pendulum T=10000": smooth(lambda: InvertedPendulum(T=10000, dt=7.5 / 10000), 1, {}),
    }


def reference_rows(configs: list) -> list[dict]:
    rows = []
    for case, solve in reference_cases().items():
        for build, exe, extra in configs:
            res = solve(exe, extra)
            timing = res.timing
            rows.append(
                {
                    "part": "references",
                    "case": case,
                    "build": build,
                    "status": res.status,
                    "iterations": res.iterations,
                    "objective": res.objective,
                    "ipopt_own_s": timing.get("ipopt_cpu"),
                    "function_evaluations_s": timing.get("function_evaluations"),
                }
            )
            print(_line(rows[-1]), flush=True)
    return rows


# -- tables -----------------------------------------------------------------------------------------------------
def _line(row: dict) -> str:
    return "  ".join(f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v}" for k, v in row.items())


def _per_iteration_ms(group: pd.DataFrame) -> float:
    return 1e3 * statistics.median(group["ipopt_own_s"] / group["iterations"])


def orders_table(runs: pd.DataFrame) -> str:
    """Ipopt's own ms per iteration (median), per case × layout × build/pivot; iterations; objective."""
    rows = []
    for (case, layout, build), g in runs.groupby(["case", "layout", "build"], sort=False):
        rows.append(
            {
                "case": case,
                "layout": layout,
                "build, pivot order": build,
                "iterations": int(g["iterations"].iloc[0]),
                "objective": f"{g['objective'].iloc[0]:.10g}",
                "Ipopt own [ms/iteration]": f"{_per_iteration_ms(g):.1f}",
            }
        )
    return md_table(pd.DataFrame(rows), index=False)


def chain_table(runs: pd.DataFrame) -> str:
    """Per chain size and configuration: medians of time to solution and Ipopt's own ms per iteration, their
    ratios to CasADi's (median of the paired ratios), iterations and the objective's difference to CasADi's."""
    rows = []
    for case, g in runs.groupby("case", sort=False):
        theirs = g[g["build"] == "CasADi"].set_index("repeat")
        for build, mine in g.groupby("build", sort=False):
            mine = mine.set_index("repeat")
            per_it = 1e3 * mine["ipopt_own_s"] / mine["iterations"]
            their_per_it = 1e3 * theirs["ipopt_own_s"] / theirs["iterations"]
            their_objective = theirs["objective"].iloc[0]
            rows.append(
                {
                    "case": case,
                    "tool / build": build,
                    "iterations": int(mine["iterations"].iloc[0]),
                    "objective rel. to CasADi": f"{mine['objective'].iloc[0] / their_objective - 1:+.1e}",
                    "time to solution [s]": f"{mine['total_s'].median():.2f}",
                    "× CasADi": f"{(mine['total_s'] / theirs['total_s']).median():.2f}",
                    "Ipopt own [ms/iteration]": f"{per_it.median():.1f}",
                    "× CasADi ": f"{(per_it / their_per_it).median():.2f}",
                }
            )
    return md_table(pd.DataFrame(rows), index=False)


def references_table(runs: pd.DataFrame) -> str:
    frame = runs[["case", "build", "status", "iterations", "objective", "ipopt_own_s"]].copy()
    frame["objective"] = frame["objective"].map(lambda v: f"{v:.10g}")
    return md_table(frame, index=False)


def main(argv: list[str] | None = None) -> pd.DataFrame:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--metis", default=None, help="an ipopt built with MUMPS + METIS (build name 'metis')")
    parser.add_argument("--baseline", default=None, help="the PORD-only ipopt (default: the one found)")
    parser.add_argument("--sizes", type=int, nargs="+", default=[5, 10, 20, 40])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--openblas", default=None, help="the METIS build on OpenBLAS (build name 'openblas')")
    parser.add_argument("--orders", nargs="+", default=list(ORDERS), help="BUILD:PIVOT configurations of 'orders'")
    parser.add_argument("--configs", nargs="+", default=list(CONFIGS), help="of 'chain' and 'references'")
    parser.add_argument("--parts", nargs="+", default=["orders", "chain", "references"])
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args(argv)
    exes = {"baseline": ipopt_at(args.baseline)}
    for build in ("metis", "openblas"):
        if getattr(args, build):
            exes[build] = ipopt_at(getattr(args, build))
    for build, exe in exes.items():
        print(f"{build}: {exe.banner} at {exe.path}", flush=True)
    rows = []
    if "orders" in args.parts:
        rows += order_rows(configurations(args.orders, exes), args.sizes, args.repeats)
    if "chain" in args.parts:
        rows += chain_rows(configurations(args.configs, exes), args.sizes, args.repeats)
    if "references" in args.parts:
        rows += reference_rows(configurations(args.configs, exes))
    runs = pd.DataFrame(rows)
    args.out.mkdir(parents=True, exist_ok=True)
    runs.to_csv(args.out / "factorisation_runs.csv", index=False)
    text = [
        f"# MUMPS orderings and variable order (benchmarks/factorisation.py)\n\nMachine: {platform.node()}, "
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs (shared with other jobs: noisy); "
        f"medians of {args.repeats} interleaved repeats.\n"
    ]
    titles = {"orders": "Ipopt's own time per iteration", "chain": "Chain: time to solution against CasADi"}
    tables = {"orders": orders_table, "chain": chain_table, "references": references_table}
    for part in ("orders", "chain", "references"):
        if part in args.parts:
            text.append(
                f"## {titles.get(part, 'Reference cases')}\n\n{tables[part](runs[runs['part'] == part])}\n"
            )
    (args.out / "factorisation.md").write_text("\n".join(text))
    print("\n".join(text))
    return runs


if __name__ == "__main__":
    main()
