"""Learned models compiled to C (AMPL imported functions) against Pyomo expressions, with CasADi side by side.

Issue 18, part 2.  Three measurements, each run interleaved in this process (route A, route B, CasADi, A, ...)
so machine noise hits all alike; the first round is a warm-up (the compiled library is built or found in the
cache there, CasADi builds its functions) and is left out of the medians:

* ``maze_harness`` — the circular maze, ring 1 (examples/maze/, a GP with 600 points and 5 inputs), through
  ``comparisons/harness.py``: Radau K = 1 in the reference's layout on both sides (``run_robocop`` /
  ``run_casadi``), the GP as compiled functions, as Pyomo expressions, and as CasADi SX; Ipopt's own time
  (with its function evaluations), the evaluation part, the time to solution, the objective.
* ``maze_example`` — the example's own transcription (explicit Euler, tol 1e-6): ``.nl`` size and write time
  and the solve, compiled vs expressions.
* ``network_nl`` — ``.nl`` size and write time of a two-hidden-layer tanh network at 90 points, both routes;
* ``pendulum_example`` — examples/pendulum_nn.py's swing-up through its 16-unit network, both routes.

Ratios are medians over the repeats of per-round ratios.  Run: ``python benchmarks/learned_compiled.py
[--repeats 5] [--parts ...]`` from the repository root
(``PYTHONPATH=.`` for a worktree); writes ``comparisons/results/learned_compiled.csv`` and ``.md``.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as the measurements: one thread on both sides

import argparse  # noqa: E402
import platform  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pyomo.environ as pe  # noqa: E402
from common import RESULTS, ROOT, comparisons_harness, md_table, run_numbers  # noqa: E402

import pyomo_robocop as prc  # noqa: E402
from pyomo_robocop.learned import DenseNetwork, network_expressions  # noqa: E402
from pyomo_robocop.testing.learned_models import H, MazeGP  # noqa: E402

MAZE = ROOT / "examples" / "maze"
OPTIONS = {"tol": 1e-6}


# -- the maze in CasADi symbols ----------------------------------------------------------------------------------
def casadi_gp(gp, inputs):
    """The GP posterior mean in CasADi symbols, in the expanded form the package uses (learned/__init__)."""
    import casadi as ca

    w = [(x - s) / (c * ell) for x, s, c, ell in zip(inputs, gp.input_shift, gp.input_scale, gp.lengthscales)]
    S = 0.5 * sum(wj * wj for wj in w)
    keep = gp.alpha != 0
    a = gp.X[keep] / gp.lengthscales
    b = -0.5 * (a**2).sum(1) + np.log(np.abs(gp.alpha[keep]))
    W = ca.vertcat(*w)
    terms = ca.exp(ca.DM(b) + ca.mtimes(ca.DM(a), W) - S)
    return gp.output_shift + gp.output_scale * gp.signal * ca.dot(ca.DM(np.sign(gp.alpha[keep])), terms)


def maze_casadi(problem: MazeGP):
    """(residual, running_cost) of ``problem`` for harness.build_casadi: xdot - (F(x, u) - x)/h, L(x, u)."""
    import casadi as ca

    def one_step(x, u):
        nxt = []
        for axis in range(2):
            a, ad, uu = x[2 + 2 * axis], x[3 + 2 * axis], u[axis]
            c = problem.servo[axis]
            nxt.append((c[0, 0] * a + c[0, 1] * ad + c[0, 2] * uu, c[1, 0] * a + c[1, 1] * ad + c[1, 2] * uu))
        mid_b, mid_g = 0.5 * (x[2] + nxt[0][0]), 0.5 * (x[4] + nxt[1][0])
        acc = casadi_gp(problem.gp, [x[1], ca.sin(x[0]), ca.cos(x[0]), mid_b, mid_g])
        omega = x[1] + H * acc
        return [x[0] + 0.5 * H * (x[1] + omega), omega, nxt[0][0], nxt[0][1], nxt[1][0], nxt[1][1]]

    def residual(x, xdot, u):
        F = one_step(x, u)
        return ca.vertcat(*[xdot[i] - (F[i] - x[i]) / H for i in range(6)])

    def running_cost(x, u):
        effort = sum(
            problem.u_alpha**2 * (ca.cosh((u[i] / problem.u_max) / problem.u_alpha) - 1) for i in range(2)
        )
        return (x[0] - problem.target) ** 2 + 0.1 * x[1] ** 2 + effort

    return residual, running_cost


def _row(case, route, run, round_):
    return {"case": case, "route": route, "round": round_, **run_numbers(run)}


def maze_harness(repeats: int, routes: tuple[str, ...] = ("compiled", "expressions")) -> list[dict]:
    """Round 0 (warm-up) and ``repeats`` timed rounds of each of our ``routes`` and CasADi, interleaved."""
    harness = comparisons_harness()
    residual, running_cost = maze_casadi(MazeGP(1, folder=MAZE))
    rows = []
    for r in range(repeats + 1):
        for route, compiled in ((route, route == "compiled") for route in routes):
            run = harness.run_robocop(lambda c=compiled: MazeGP(1, folder=MAZE, compiled=c), OPTIONS)
            rows.append(_row("maze ring 1, Radau K=1 (harness)", route, run, r))
        run = harness.run_casadi(lambda: MazeGP(1, folder=MAZE), residual, running_cost, OPTIONS)
        rows.append(_row("maze ring 1, Radau K=1 (harness)", "CasADi", run, r))
        print(" ".join(f"{x['route']} {x['ipopt_s']:.3f}s" for x in rows[-len(routes) - 1 :]), flush=True)
    return rows


def _nl(model) -> tuple[float, int]:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "model.nl"
        start = time.perf_counter()
        model.write(str(path), format="nl")
        return time.perf_counter() - start, path.stat().st_size


def example_runs(case: str, make_problem, scheme: str, repeats: int) -> list[dict]:
    """An example's transcription (``make_problem(compiled)``) on both routes: ``.nl`` size and write, solve."""
    rows = []
    for r in range(repeats + 1):
        for route, compiled in (("compiled", True), ("expressions", False)):
            start = time.perf_counter()
            tr = prc.transcribe(make_problem(compiled), scheme=scheme, ncp=1)
            build = time.perf_counter() - start
            write, size = _nl(tr.model)
            res = prc.solve(tr, OPTIONS)
            t = res.timing
            rows.append(
                {
                    "case": case,
                    "route": route,
                    "round": r,
                    "status": res.status,
                    "objective": res.objective,
                    "iterations": res.iterations,
                    "ipopt_s": t.get("ipopt_cpu", np.nan) + t.get("function_evaluations", np.nan),
                    "function_evaluations_s": t.get("function_evaluations", np.nan),
                    "total_s": build + t["solve_total"],
                    "transcribe_s": build,
                    "nl_write_s": write,
                    "nl_bytes": size,
                }
            )
        print(" ".join(f"{x['route']} nl {x['nl_write_s']:.2f}s" for x in rows[-2:]), flush=True)
    return rows


def maze_example(repeats: int) -> list[dict]:
    def problem(compiled):
        return MazeGP(1, folder=MAZE, compiled=compiled)

    return example_runs("maze ring 1, the example (explicit)", problem, "explicit", repeats)


def network_nl(repeats: int, width: int = 128, points: int = 90) -> list[dict]:
    rng = np.random.default_rng(0)
    d = 9
    net = DenseNetwork(
        [
            rng.normal(size=(width, d)),
            rng.normal(size=(width, width)) / np.sqrt(width),
            rng.normal(size=(1, width)),
        ],
        [rng.normal(size=width), rng.normal(size=width), rng.normal(size=1)],
        ["tanh", "tanh", "linear"],
    )
    rows = []
    for r in range(repeats + 1):
        for route, compiled in (("compiled", True), ("expressions", False)):
            m = pe.ConcreteModel()
            m.x = pe.Var(range(points), range(d), initialize=lambda m, k, j: float(rng.normal()))
            start = time.perf_counter()
            out = [
                network_expressions(net, [m.x[k, j] for j in range(d)], compiled=compiled)[0]
                for k in range(points)
            ]
            build = time.perf_counter() - start
            m.rows = pe.Constraint(range(points), rule=lambda m, k, out=out: out[k] <= 1e3)
            write, size = _nl(m)
            rows.append(
                {
                    "case": f"tanh network 9-{width}-{width}-1 at {points} points",
                    "route": route,
                    "round": r,
                    "transcribe_s": build,
                    "nl_write_s": write,
                    "nl_bytes": size,
                }
            )
    return rows


def pendulum_example(repeats: int) -> list[dict]:
    """examples/pendulum_nn.py: its 16-unit network (trained once), the swing-up on both routes."""
    from common import example

    from pyomo_robocop.testing.learned_models import NeuralPendulum

    net, _ = example("pendulum_nn").train(16)
    case = "pendulum through a 16-unit tanh network (the example)"
    return example_runs(case, lambda compiled: NeuralPendulum(net, compiled), "radau", repeats)


PARTS = {"maze_harness": maze_harness, "maze_example": maze_example, "network_nl": network_nl}
PARTS["pendulum_example"] = pendulum_example


def summary(df: pd.DataFrame) -> pd.DataFrame:
    """Per case and route: medians over the timed rounds, and per-round ratios against the other routes."""
    timed = df[df["round"] > 0]
    out = []
    for (case, route), runs in timed.groupby(["case", "route"], sort=False):
        row = {"case": case, "route": route, "runs": len(runs)}
        for col in (
            "objective",
            "iterations",
            "ipopt_s",
            "function_evaluations_s",
            "total_s",
            "nl_write_s",
            "nl_bytes",
        ):
            if col in runs and runs[col].notna().any():
                row[col] = runs[col].median()
        for base in ("expressions", "CasADi"):
            other = timed[(timed["case"] == case) & (timed["route"] == base)].set_index("round")
            if base == route or other.empty:
                continue
            mine = runs.set_index("round")
            if "objective" in mine and mine["objective"].notna().any():
                row[f"objective rel. diff. to {base}"] = float(
                    (mine["objective"] / other["objective"] - 1).abs().max()
                )
            for col in ("ipopt_s", "total_s", "nl_write_s", "nl_bytes"):
                if col in mine and mine[col].notna().any() and col in other:
                    row[f"{col} / {base}"] = float((mine[col] / other[col]).median())
        out.append(row)
    table = pd.DataFrame(out)
    first = ["case", "route", "runs", "objective", "iterations", "ipopt_s", "function_evaluations_s", "total_s"]
    first += ["nl_write_s", "nl_bytes"]
    first = [c for c in first if c in table]
    return table[first + [c for c in table.columns if c not in first]]


def main(argv=None) -> pd.DataFrame:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--parts", nargs="+", choices=list(PARTS), default=list(PARTS))
    args = parser.parse_args(argv)
    df = pd.DataFrame([row for part in args.parts for row in PARTS[part](args.repeats)])
    # a subset of the parts is written beside the full table, not over it
    name = "learned_compiled" if args.parts == list(PARTS) else "learned_compiled_" + "_".join(args.parts)
    RESULTS.mkdir(parents=True, exist_ok=True)
    df.to_csv(RESULTS / f"{name}_runs.csv", index=False)
    table = summary(df)
    table.to_csv(RESULTS / f"{name}.csv", index=False)
    fmt = table.copy()
    for col in fmt.columns:
        if fmt[col].dtype.kind == "f":
            fmt[col] = fmt[col].map(lambda v: "" if pd.isna(v) else f"{v:.4g}")
    note = (
        f"Machine: {platform.node()} ({os.cpu_count()} vCPU, shared with other jobs: noisy), "
        f"OPENBLAS_NUM_THREADS={os.environ['OPENBLAS_NUM_THREADS']}; {args.repeats} timed rounds after one "
        "warm-up, routes interleaved in each round; medians, ratios = medians of per-round ratios.\n\n"
    )
    (RESULTS / f"{name}.md").write_text(
        "# Learned models: compiled C vs Pyomo expressions vs CasADi\n\n"
        + note
        + md_table(fmt, index=False)
        + "\n"
    )
    print(md_table(fmt, index=False))
    return table


if __name__ == "__main__":
    main()
