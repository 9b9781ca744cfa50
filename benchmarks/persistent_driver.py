"""The persistent driver (issue 18 part 1): re-solves and δ-loop steps without a process, a file or a ``.sol``.

    python benchmarks/persistent_driver.py [--repeats 50] [--loops 3] [--out comparisons/results]

Two cases, each interleaved in one process (the order of the ways rotates per repeat):

* ``resolve`` — the 40-element pendulum swing-up (2 s, ``pyomo_robocop.testing.ocps.pendulum_ocp``) re-solved
  after a new initial angle θ0 ∈ [-0.5, 0.5] (the same draw for every way), primal–dual warm start:
  ``files`` (``ocp.solver(persistent=False)``: ``.nl`` values rewritten, a new ipopt process, ``.sol`` read),
  ``live`` (``ocp.solver()``: the values sent to the live ``robocop-ipopt-server``), ``held`` (the same with
  ``solve(load_solutions=False)``: the solution kept out of the model), and ``casadi`` (the same NLP
  built once by ``comparisons/harness.py``'s ``build_casadi``, called with the previous ``x``, ``lam_x``,
  ``lam_g`` and the same warm-start options).  Split of ours: ``prepare`` (values → arrays, or the ``.nl``
  write), ``process`` (the child or the server round trip), ``ipopt`` (Ipopt's own time, inside ``process``),
  ``rest`` (multipliers, the Result).  Every objective agrees with CasADi's to 1e-7 (checked).
* ``delta_loop`` — ``examples/pushing_slipping.py``: its default δ loop ``live`` and with ``files``
  (``persistent=False``), and its one-run reference settings (``solve_reference``: δ following μ inside one
  Ipopt run).  Per loop: wall time, Ipopt processes started, and for the relaxed steps after the first the
  overhead ``seconds - ipopt_seconds`` (everything but Ipopt's own time).

``--baseline PATH``: another ipopt build (its ``robocop-ipopt-server`` beside it, e.g. an older checkout's
``.venv/bin/ipopt``) re-solves live as the way ``baseline`` in the same interleaving, for an A/B of two drivers.

Writes ``persistent_driver.md`` and ``persistent_driver.csv`` (every repeat) to ``--out``.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np
import pandas as pd
from common import RESULTS, comparisons_harness, example, md_table

from pyomo_robocop.solve.executable import find_ipopt
from pyomo_robocop.solve.resolver import Resolver
from pyomo_robocop.solve.warm_start import WARM_RESOLVE
from pyomo_robocop.testing.ocps import pendulum_ocp

OPTIONS = {"tol": 1e-8}


def _pendulum(theta0: float = 0.0):
    return pendulum_ocp(T=40, tf=2.0, theta0=theta0)


def _casadi():
    import casadi as ca

    harness = comparisons_harness()

    def residual(x, xdot, u):
        return ca.vertcat(xdot[0] - x[1], xdot[1] - (u[0] - 9.81 * ca.sin(x[0]) - 0.01 * x[1]) / 9.81)

    def cost(x, u):
        return (x[0] - np.pi) ** 2 + x[1] ** 2 + 0.01 * u[0] ** 2

    problem = _pendulum().problem()
    cold = harness.build_casadi(problem, residual, cost, OPTIONS)
    warm = harness.build_casadi(problem, residual, cost, {**OPTIONS, **WARM_RESOLVE})
    return cold, warm


def _ours_row(way: str, seconds: float, res) -> dict:
    t = res.timing
    ipopt = t.get("ipopt_total", t.get("ipopt_cpu", 0.0) + t.get("function_evaluations", 0.0))
    prepare, process = t.get("nl_write", 0.0), t.get("process", 0.0)
    return {
        "way": way,
        "seconds": seconds,
        "prepare": prepare,
        "process": process,
        "ipopt": ipopt,
        "rest": seconds - prepare - process,
        "iterations": res.iterations,
        "objective": res.objective,
        "route": res.info.get("nl_write", ""),
    }


def resolve_case(repeats: int, baseline: str | None = None) -> pd.DataFrame:
    rng = np.random.default_rng(18)
    solvers = {
        "files": _pendulum().solver(options=OPTIONS, persistent=False),
        "live": _pendulum().solver(options=OPTIONS),
        "held": _pendulum().solver(options=OPTIONS),  # live, solve(load_solutions=False)
    }
    if baseline:
        exe = find_ipopt()
        exe = type(exe)(baseline, "--baseline", exe.version, exe.banner)
        solvers["baseline"] = Resolver(_pendulum().transcribe("radau", 1), OPTIONS, executable=exe)
    for solver in solvers.values():
        solver.solve()  # the first solve writes the .nl (and starts the server): not timed
    cold, warm = _casadi()
    lbw, ubw = cold.lbw.copy(), cold.ubw.copy()
    sol = cold.solver(x0=cold.w0, lbx=lbw, ubx=ubw, lbg=0.0, ubg=0.0)
    rows = []
    ways = [*solvers, "casadi"]
    for k, theta0 in enumerate(rng.uniform(-0.5, 0.5, repeats)):
        for way in ways[k % len(ways) :] + ways[: k % len(ways)]:
            start = time.perf_counter()
            if way == "casadi":
                lbw[0] = ubw[0] = theta0
                sol = warm.solver(
                    x0=sol["x"], lam_x0=sol["lam_x"], lam_g0=sol["lam_g"], lbx=lbw, ubx=ubw, lbg=0, ubg=0
                )
                seconds = time.perf_counter() - start
                stats = warm.solver.stats()
                ipopt = float(stats["t_proc_total"])
                rows.append(
                    {"way": way, "seconds": seconds, "prepare": 0.0, "process": 0.0, "ipopt": ipopt,
                     "rest": seconds - ipopt, "iterations": stats["iter_count"], "objective": float(sol["f"]),
                     "route": stats["return_status"]}
                )  # fmt: skip
            else:
                solver = solvers[way]
                solver.set_initial_state([theta0, 0.0])
                res = solver.solve(load_solutions=way != "held")
                rows.append(_ours_row(way, time.perf_counter() - start, res))
            rows[-1]["repeat"] = k
    for solver in solvers.values():
        solver.close()
    df = pd.DataFrame(rows)
    objectives = df.pivot(index="repeat", columns="way", values="objective")
    gap = objectives[list(solvers)].sub(objectives["casadi"], axis=0).abs()
    worst = gap.div(objectives["casadi"].abs(), axis=0).max()
    if not (worst <= 1e-7).all():
        raise SystemExit(f"objectives disagree with CasADi's: {worst.to_dict()}")
    df["case"] = "resolve"
    return df


def delta_loop_case(loops: int) -> pd.DataFrame:
    push = example("pushing_slipping")
    calls = {
        "live": push.solve_default,
        "files": lambda: push.solve_default(persistent=False),
        "reference": push.solve_reference,
    }
    rows = []
    for k in range(loops):
        order = list(calls)[k % 3 :] + list(calls)[: k % 3]
        for way in order:
            start = time.perf_counter()
            res = calls[way]()
            seconds = time.perf_counter() - start
            mpcc = res.info["mpcc"]
            trace = mpcc.trace
            relaxed = trace[trace["kind"] == "relaxed"]
            later = relaxed.iloc[1:]
            overhead = (later["seconds"] - later["ipopt_seconds"]).median() if len(later) else np.nan
            processes = int((trace["nl_write"] != "live").sum())
            rows.append(
                {"case": "delta_loop", "way": way, "repeat": k, "seconds": seconds, "objective": res.objective,
                 "iterations": mpcc.iterations, "steps": len(trace), "processes": processes,
                 "later_step_overhead": overhead}
            )  # fmt: skip
    return pd.DataFrame(rows)


def _summaries(resolve: pd.DataFrame, loop: pd.DataFrame) -> str:
    med = resolve.groupby("way")[["seconds", "prepare", "process", "ipopt", "rest", "iterations"]].median()
    med = med.reindex([w for w in ("files", "live", "held", "baseline", "casadi") if w in med.index])
    table = (1e3 * med.drop(columns="iterations")).round(2)
    table["iterations"] = med["iterations"]
    table["/ casadi"] = (med["seconds"] / med.loc["casadi", "seconds"]).round(2)
    lmed = loop.groupby("way")[["seconds", "iterations", "steps", "processes", "later_step_overhead"]].median()
    lmed = lmed.reindex(["live", "files", "reference"])
    lmed["/ reference"] = (lmed["seconds"] / lmed.loc["reference", "seconds"]).round(2)
    lmed["later_step_overhead"] = (1e3 * lmed["later_step_overhead"]).round(2)
    return (
        f"## Re-solve, pendulum N = 40 (milliseconds, medians of {resolve['repeat'].nunique()})\n\n"
        f"{md_table(table.rename_axis('way'))}\n\n"
        f"## δ loop, pushing with slipping (medians of {loop['repeat'].nunique()}; overhead in ms per later "
        f"relaxed step: wall − Ipopt's own time)\n\n{md_table(lmed.round(3).rename_axis('way'))}\n"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=50)
    parser.add_argument("--loops", type=int, default=3)
    parser.add_argument("--out", default=str(RESULTS))
    parser.add_argument("--baseline", help="another ipopt (server beside it) re-solving live as 'baseline'")
    args = parser.parse_args()
    resolve = resolve_case(args.repeats, args.baseline)
    loop = delta_loop_case(args.loops)
    head = (
        f"# Persistent driver (benchmarks/persistent_driver.py)\n\n{platform.node()}: {os.cpu_count()} CPUs, "
        f"load average at the end {os.getloadavg()[0]:.2f}; every way interleaved in one process.\n\n"
    )
    if args.baseline:
        head += f"`live`: {find_ipopt().path}'s driver; `baseline`: {args.baseline}'s.\n\n"
    text = head + _summaries(resolve, loop)
    print(text)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "persistent_driver.md"), "w") as fh:
        fh.write(text)
    pd.concat([resolve, loop], ignore_index=True).to_csv(
        os.path.join(args.out, "persistent_driver.csv"), index=False
    )


if __name__ == "__main__":
    main()
