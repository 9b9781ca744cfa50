"""Where one pyomo_robocop solve spends its time: build, discretise, .nl write, process start, Ipopt, read-back.

    python benchmarks/time_split.py [--systems pendulum acrobot quadrotor] [--repeats 5]
                                    [--executable PATH ...] [--no-casadi] [--out comparisons/results]

Method.  Each repeat runs the production path, ``prc.transcribe`` + ``prc.solve``, unchanged; the phases are
timed from outside:

* ``build``, ``discretise`` — ``Transcription.timing`` (``transcribe``'s own clock);
* ``nl_write`` — wall time of Pyomo's ``_convert_problem`` (the NL writer), and ``solver_setup`` the rest of
  the shell solver's ``_presolve`` (temporary files, command line) — both timed by wrapping those methods of
  Pyomo's ``IPOPT`` solver class for the duration of the solve (``unittest.mock.patch.object``);
* ``process`` — wall time of ``_apply_solver`` (the ipopt subprocess, from fork to exit), split into
  ``process_start`` — the median wall time of the same executable on a trivial one-variable ``.nl``, run
  ``--repeats`` × 3 times by ``subprocess.run`` before the solves: exec, dynamic loading, (OpenMPI for a
  parallel MUMPS), ASL and Ipopt set-up and exit; ``ipopt`` — Ipopt's own CPU time including function
  evaluations (the two "Total CPU secs" lines of its log, of which ``function_evaluations``); and
  ``process_other`` = process − start − ipopt (ASL reading this ``.nl`` and building its Hessian structure,
  writing the ``.sol``, waiting for a CPU).  The child's CPU time (``getrusage(RUSAGE_CHILDREN)`` around
  ``_apply_solver``) splits that remainder further: ``process_other_cpu`` = process CPU − start CPU − ipopt
  is work outside Ipopt's timers, ``process_wait`` = process wall − process CPU is time spent off a CPU (on a
  busy machine this dominates; compare runs by CPU then);
* ``sol_read`` — ``_postsolve`` (the ``.sol`` and the log into a SolverResults); ``load`` — the rest of
  ``solve_total`` (values into the model, objective, log file); ``result`` — ``prc.solve``'s wall time minus
  ``solve_total`` (the Result's DataFrames).

Baselines in the same run: the ratio columns divide each phase by Ipopt's own time in the same solve
(``/ipopt``: how many seconds of overhead per second of optimisation), and with CasADi installed the same
``.nl`` file is also solved in-process by CasADi's bundled Ipopt (``casadi.NlpBuilder.import_nl``, same
options) — the identical NLP, so ``ipopt / casadi_ipopt`` isolates the Ipopt/MUMPS build from the
formulation.  With several ``--executable`` the first is the baseline of the ``ipopt`` ratio and each
one's process start is printed (issue 7: the 3.11.9 sequential-MUMPS driver against Debian 13's 3.14 with
parallel MUMPS).  Writes ``time_split.csv`` (one row per system, executable and repeat) and
``time_split.png`` (stacked mean phases).
"""

from __future__ import annotations

import argparse
import resource
import statistics
import subprocess
import tempfile
import time
from pathlib import Path
from unittest import mock

import numpy as np
import pandas as pd
import pyomo.environ as pe
from common import ROOT, ipopt_at
from pyomo.solvers.plugins.solvers.IPOPT import IPOPT

import pyomo_robocop as prc
from pyomo_robocop.solve.executable import IpoptExecutable
from pyomo_robocop.testing.smooth import Acrobot, InvertedPendulum, Quadrotor

CASES = {
    "pendulum": (InvertedPendulum, {"tol": 1e-6}),
    "acrobot": (Acrobot, {"tol": 1e-6, "mu_strategy": "monotone", "max_iter": 1000}),
    "quadrotor": (Quadrotor, {"tol": 1e-6, "mu_strategy": "monotone"}),
}
PHASES = (
    "build",
    "discretise",
    "nl_write",
    "solver_setup",
    "process_start",
    "ipopt",
    "process_other",
    "sol_read",
    "load",
    "result",
)


def process_start(exe: IpoptExecutable, runs: int) -> tuple[float, float]:
    """Median wall and CPU time (s) of ``exe`` solving min (x-1)² — a process start with next to no work."""
    m = pe.ConcreteModel()
    m.x = pe.Var(initialize=0.0)
    m.obj = pe.Objective(expr=(m.x - 1) ** 2)
    with tempfile.TemporaryDirectory() as tmp:
        nl = Path(tmp) / "trivial.nl"
        m.write(str(nl), format="nl")
        walls, cpus = [], []
        for _ in range(runs):
            start, cpu = time.perf_counter(), _children_cpu()
            subprocess.run([exe.path, str(nl), "-AMPL"], capture_output=True, check=True, cwd=tmp)
            walls.append(time.perf_counter() - start)
            cpus.append(_children_cpu() - cpu)
    return statistics.median(walls), statistics.median(cpus)


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


class _Timers:
    """Wall time of Pyomo's shell-solver stages, by wrapping IPOPT's methods during one solve, and the CPU
    time (user + sys) of the child processes they ran."""

    def __init__(self):
        self.seconds: dict[str, float] = {}
        self.cpu: dict[str, float] = {}

    def wrap(self, name: str, method):
        def timed(solver, *args, **kwargs):
            start, cpu = time.perf_counter(), _children_cpu()
            try:
                return method(solver, *args, **kwargs)
            finally:
                self.seconds[name] = self.seconds.get(name, 0.0) + time.perf_counter() - start
                self.cpu[name] = self.cpu.get(name, 0.0) + _children_cpu() - cpu

        return timed

    def patches(self):
        return [
            mock.patch.object(IPOPT, attr, self.wrap(attr, getattr(IPOPT, attr)))
            for attr in ("_convert_problem", "_presolve", "_apply_solver", "_postsolve")
        ]


def one_solve(factory, options: dict, exe: IpoptExecutable, start: tuple[float, float]) -> dict[str, float]:
    """Phases (s) of one transcribe + solve, as the module docstring defines them."""
    timers = _Timers()
    patches = timers.patches()
    for p in patches:
        p.start()
    try:
        wall = time.perf_counter()
        tr = prc.transcribe(factory())
        res = prc.solve(tr, {"linear_solver": "mumps", **options}, executable=exe)
        wall = time.perf_counter() - wall
    finally:
        for p in patches:
            p.stop()
    t, s = res.timing, timers.seconds
    ipopt = t["ipopt_cpu"] + t["function_evaluations"]
    start_s, start_cpu = start
    process_cpu = timers.cpu["_apply_solver"]
    return {
        "status": res.status,
        "objective": res.objective,
        "iterations": res.iterations,
        "total": wall,
        "build": t["build"],
        "discretise": t["discretise"],
        "nl_write": s["_convert_problem"],
        "solver_setup": s["_presolve"] - s["_convert_problem"],
        "process": s["_apply_solver"],
        "process_start": start_s,
        "ipopt": ipopt,
        "function_evaluations": t["function_evaluations"],
        "process_other": s["_apply_solver"] - start_s - ipopt,
        # CPU accounting of the same process: what it computed outside Ipopt's timers, and how long it waited
        "process_cpu": process_cpu,
        "process_other_cpu": process_cpu - start_cpu - ipopt,
        "process_wait": s["_apply_solver"] - process_cpu,
        "sol_read": s["_postsolve"],
        "load": t["solve_total"] - s["_presolve"] - s["_apply_solver"] - s["_postsolve"],
        "result": wall - t["build"] - t["discretise"] - t["solve_total"],
    }


def casadi_same_nl(factory, options: dict) -> dict[str, float]:
    """The .nl our route writes, solved in-process by CasADi's bundled Ipopt: iterations and CPU times (s)."""
    import casadi as ca

    tr = prc.transcribe(factory())
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "model.nl"
        tr.model.write(str(path), format="nl")
        nl = ca.NlpBuilder()
        nl.import_nl(str(path))
    nlp = {"x": ca.vertcat(*nl.x), "f": nl.f, "g": ca.vertcat(*nl.g)}
    ipopt = {"linear_solver": "mumps", **options, "print_level": 0, "sb": "yes"}
    # expand: NlpBuilder gives an MX graph; as SX its function evaluations cost what CasADi's usually do
    opts = {"ipopt": ipopt, "print_time": False, "record_time": True, "expand": True}
    solver = ca.nlpsol("same_nl", "ipopt", nlp, opts)
    sol = solver(x0=nl.x_init, lbx=nl.x_lb, ubx=nl.x_ub, lbg=nl.g_lb, ubg=nl.g_ub)
    stats = solver.stats()
    return {
        "casadi_objective": float(sol["f"]),
        "casadi_iterations": stats["iter_count"],
        "casadi_ipopt": stats["t_proc_total"],
        "casadi_function_evaluations": sum(v for k, v in stats.items() if k.startswith("t_proc_nlp_")),
    }


def plot(table: pd.DataFrame, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    means = table.groupby(["system", "executable"], sort=False)[list(PHASES)].mean()
    fig, ax = plt.subplots(figsize=(9, 0.9 + 0.6 * len(means)))
    left = np.zeros(len(means))
    labels = [
        f"{s}\n{Path(e).name} {v}"
        for (s, e), v in zip(means.index, table.groupby(["system", "executable"], sort=False)["version"].first())
    ]
    for i, phase in enumerate(PHASES):
        ax.barh(labels, means[phase], left=left, color=f"C{i}", label=phase)
        left += means[phase].to_numpy()
    ax.set_xlabel("mean wall time per solve [s]")
    ax.invert_yaxis()
    ax.legend(fontsize=7, ncol=5, loc="upper center", bbox_to_anchor=(0.5, -0.25))
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv=None) -> pd.DataFrame:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--systems", nargs="+", choices=list(CASES), default=list(CASES))
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--executable", action="append", help="ipopt to measure (repeatable; default: ours)")
    parser.add_argument("--no-casadi", action="store_true", help="skip the same-.nl run in CasADi's Ipopt")
    parser.add_argument("--out", type=Path, default=ROOT / "comparisons" / "results")
    args = parser.parse_args(argv)
    exes = [ipopt_at(p) for p in (args.executable or [None])]
    starts = {exe.path: process_start(exe, 3 * args.repeats) for exe in exes}
    for exe in exes:
        wall, cpu = starts[exe.path]
        print(
            f"{exe.banner} at {exe.path}: process start {wall * 1e3:.1f} ms wall, {cpu * 1e3:.1f} ms CPU (median)"
        )
    use_casadi = not args.no_casadi
    if use_casadi:
        try:
            import casadi  # noqa: F401
        except ImportError:
            print("casadi not installed: no same-.nl baseline (pip install -e '.[compare]')")
            use_casadi = False
    rows = []
    for system in args.systems:
        factory, options = CASES[system]
        baseline = casadi_same_nl(factory, options) if use_casadi else {}
        for exe in exes:
            one_solve(factory, options, exe, starts[exe.path])  # warm-up: lazy imports, caches
            for r in range(args.repeats):
                row = {"system": system, "executable": exe.path, "version": exe.version_string, "repeat": r}
                rows.append({**row, **one_solve(factory, options, exe, starts[exe.path]), **baseline})
    table = pd.DataFrame(rows)
    base = table[table["executable"] == exes[0].path].groupby("system")[["ipopt"]].mean()
    for phase in PHASES:
        table[f"{phase}/ipopt"] = table[phase] / table["ipopt"]
    table["ipopt/first_executable"] = table["ipopt"] / table["system"].map(base["ipopt"])
    if use_casadi:
        table["ipopt/casadi_ipopt"] = table["ipopt"] / table["casadi_ipopt"]
        # Ipopt without function evaluations: linear algebra and the algorithm, the build's share
        own = table["ipopt"] - table["function_evaluations"]
        table["ipopt_own/casadi"] = own / (table["casadi_ipopt"] - table["casadi_function_evaluations"])

    for (system, exe), grp in table.groupby(["system", "executable"], sort=False):
        total, spread = grp["total"].mean(), grp["total"].std(ddof=1) if len(grp) > 1 else 0.0
        print(
            f"\n{system}, {exe} ({grp['version'].iloc[0]}): {grp['iterations'].iloc[0]} iterations, "
            f"J = {grp['objective'].iloc[0]:.8f}, total {total:.3f} ± {spread:.3f} s"
        )
        for phase in PHASES:
            mean, per_ipopt = grp[phase].mean(), grp[f"{phase}/ipopt"].mean()
            print(f"  {phase:14s} {mean:8.4f} s  {mean / total:5.1%}  {per_ipopt:6.2f}× Ipopt time")
        print(
            f"  process CPU {grp['process_cpu'].mean():.4f} s: outside Ipopt's timers "
            f"{grp['process_other_cpu'].mean():.4f} s CPU; waiting for a CPU {grp['process_wait'].mean():.4f} s"
        )
        outside = total - grp["ipopt"].mean()
        print(f"  outside Ipopt  {outside:8.4f} s  {outside / total:5.1%}")
        if len(exes) > 1:
            print(f"  Ipopt time / first executable's: {grp['ipopt/first_executable'].mean():.2f}×")
        if use_casadi:
            print(
                f"  same .nl in CasADi's Ipopt: {int(grp['casadi_iterations'].iloc[0])} iterations, "
                f"J = {grp['casadi_objective'].iloc[0]:.8f}, Ipopt {grp['casadi_ipopt'].iloc[0]:.3f} s "
                f"(function evaluations {grp['casadi_function_evaluations'].iloc[0]:.3f} s); "
                f"ours / CasADi's Ipopt time {grp['ipopt/casadi_ipopt'].mean():.2f}×, without function "
                f"evaluations {grp['ipopt_own/casadi'].mean():.2f}×"
            )
    args.out.mkdir(parents=True, exist_ok=True)
    table.to_csv(args.out / "time_split.csv", index=False)
    plot(table, args.out / "time_split.png")
    print(f"\nwritten {args.out / 'time_split.csv'} and {args.out / 'time_split.png'}")
    return table


if __name__ == "__main__":
    main()
