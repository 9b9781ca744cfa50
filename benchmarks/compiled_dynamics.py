"""Does compiling the user's own dynamics pay?  One collocation point's nonlinear residuals as compiled functions.

Issue 18, part 2, the follow-up: the idea of ``pyomo_robocop.learned.compiled`` applied to the rows a problem
class writes.  A prototype, here and not in the package until it pays: for every collocation point the nonlinear
part of each DAE row (Pyomo's standard repn: the linear part stays in the ``.nl`` file, where ASL keeps it as
constant Jacobian entries) is written as straight-line C with exact first and second derivatives (forward mode,
sparse: only the entries a node depends on), one AMPL function per row, all rows of a point sharing one
evaluation through the per-thread cache of ``learned.c_source``; points whose code is the same (a
time-invariant model) share one library.  Then the same NLP is solved on both routes, interleaved, and against
CasADi through ``comparisons/harness.py`` (acrobot; a chain of point masses written for this script).

Measured (2026-12-18, 2 rounds after a warm-up, medians, a loaded 2-vCPU VM): function evaluations per Ipopt
iteration fall 3.4x on the acrobot (5.3 -> 1.45 ms; CasADi 1.07) and 2.3x on the chain per row (5.4 -> 2.3 ms;
CasADi 1.07), and Ipopt's time on the acrobot drops to 0.95x CasADi's (2.57 vs 2.71 s, expressions 1.32x).  But
the per-point form makes ASL treat each call's Hessian as dense (chain: Ipopt's own time per iteration 2x, a
different local optimum), the per-row form shares nothing between rows, and the Python code generation per
transcription (0.8-3.4 s) is as large as the gain of a one-shot solve.  So it stays here, not in the package: it
would pay for re-solves of one transcription (MPC), with the code generated once per row structure.

Run: ``PYTHONPATH=. python benchmarks/compiled_dynamics.py [--repeats 5]``; writes
``comparisons/results/compiled_dynamics.csv`` and ``.md``.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import hashlib  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pyomo.environ as pe  # noqa: E402
from common import RESULTS, comparisons_harness, md_table, run_numbers  # noqa: E402
from pyomo.common.numeric_types import native_numeric_types  # noqa: E402
from pyomo.repn.standard_repn import generate_standard_repn  # noqa: E402

import pyomo_robocop as prc  # noqa: E402
from pyomo_robocop.learned import compiled as comp  # noqa: E402
from pyomo_robocop.learned.c_source import _frame, function_names  # noqa: E402

# -- C of Pyomo expressions with exact first and second derivatives ----------------------------------------------
_UNARY = {  # name: (value, first, second derivative) as C templates of the argument {a} and the value {v}
    "exp": ("exp({a})", "{v}", "{v}"),
    "log": ("log({a})", "1.0 / {a}", "-1.0 / ({a} * {a})"),
    "sin": ("sin({a})", "cos({a})", "-{v}"),
    "cos": ("cos({a})", "-sin({a})", "-{v}"),
    "tanh": ("tanh({a})", "1.0 - {v} * {v}", "-2.0 * {v} * (1.0 - {v} * {v})"),
    "sqrt": ("sqrt({a})", "0.5 / {v}", "-0.25 / ({v} * {a})"),
}


class Node:
    """A value (C expression) and its nonzero gradient / upper Hessian entries (C names) by input index."""

    def __init__(self, v, g=None, h=None):
        self.v, self.g, self.h = v, g or {}, h or {}


class CodeGen:
    """Straight-line C computing expressions of ``inputs`` (x[i]), in three passes (values, gradients,
    Hessians), so a value-only call skips the derivatives."""

    def __init__(self, inputs):
        self.index = {id(v): i for i, v in enumerate(inputs)}
        self.passes = ([], [], [])
        self.memo = {}
        self.count = 0

    def _tmp(self, level, rhs):
        self.count += 1
        name = f"t{self.count}"
        self.passes[level].append(f"    {name} = {rhs};")
        return name

    def node(self, e) -> Node:
        if e.__class__ in native_numeric_types:
            return Node(repr(float(e)))
        key = id(e)
        if key in self.memo:
            return self.memo[key]
        if e.is_expression_type() and e.is_named_expression_type():
            out = self.node(e.expr)
        elif e.is_expression_type() and not e.is_potentially_variable():
            out = Node(repr(float(pe.value(e))))
        elif e.is_expression_type():
            out = self._operation(e)
        elif e.is_potentially_variable() and not e.fixed and key in self.index:
            i = self.index[key]
            out = Node(f"x[{i}]", {i: "1.0"})
        else:
            out = Node(repr(float(pe.value(e))))
        self.memo[key] = out
        return out

    def _operation(self, e) -> Node:
        kind = type(e).__name__
        args = [self.node(a) for a in e.args]
        if kind in ("SumExpression", "LinearExpression"):
            return self._sum(args)
        if kind in ("ProductExpression", "MonomialTermExpression"):
            return self._product(*args)
        if kind == "NegationExpression":
            return self._unary(args[0], "-{a}", "-1.0", None)
        if kind == "DivisionExpression":
            return self._product(args[0], self._unary(args[1], "1.0 / {a}", "-{v} * {v}", "2.0 * {v} * {v} * {v}"))
        if kind == "PowExpression":
            if not args[1].g:
                p = args[1].v
                if float(p) == 2.0:
                    return self._unary(args[0], "{a} * {a}", "2.0 * {a}", "2.0")
                return self._unary(
                    args[0],
                    f"pow({{a}}, {p})",
                    f"{p} * pow({{a}}, {p} - 1.0)",
                    f"{p} * ({p} - 1.0) * pow({{a}}, {p} - 2.0)",
                )
            return self._unary(self._product(args[1], self._unary(args[0], *_UNARY["log"])), *_UNARY["exp"])
        if kind == "UnaryFunctionExpression" and e.getname() in _UNARY:
            return self._unary(args[0], *_UNARY[e.getname()])
        raise NotImplementedError(f"no C for {kind} {getattr(e, 'getname', lambda: '')()}")

    def _sum(self, args):
        v = self._tmp(0, " + ".join(a.v for a in args))
        g = {
            i: self._tmp(1, " + ".join(a.g[i] for a in args if i in a.g))
            for i in sorted({i for a in args for i in a.g})
        }
        h = {
            k: self._tmp(2, " + ".join(a.h[k] for a in args if k in a.h))
            for k in sorted({k for a in args for k in a.h})
        }
        return Node(v, g, h)

    def _product(self, a, b):
        v = self._tmp(0, f"{a.v} * {b.v}")
        g = {}
        for i in sorted(set(a.g) | set(b.g)):
            terms = ([f"{a.v} * {b.g[i]}"] if i in b.g else []) + ([f"{b.v} * {a.g[i]}"] if i in a.g else [])
            g[i] = self._tmp(1, " + ".join(terms))
        keys = set(a.h) | set(b.h) | {(min(i, j), max(i, j)) for i in a.g for j in b.g}
        h = {}
        for i, j in sorted(keys):
            terms = [f"{a.v} * {b.h[i, j]}"] if (i, j) in b.h else []
            terms += [f"{b.v} * {a.h[i, j]}"] if (i, j) in a.h else []
            terms += [f"{a.g[i]} * {b.g[j]}"] if i in a.g and j in b.g else []
            terms += [f"{a.g[j]} * {b.g[i]}"] if j in a.g and i in b.g else []
            h[i, j] = self._tmp(2, " + ".join(terms))
        return Node(v, g, h)

    def _unary(self, a, f, f1, f2):
        v = self._tmp(0, f.format(a=f"({a.v})"))
        sub = {"a": f"({a.v})", "v": v}
        d1 = self._tmp(1, f1.format(**sub)) if a.g else None
        g = {i: self._tmp(1, f"{d1} * {a.g[i]}") for i in sorted(a.g)}
        d2 = self._tmp(2, f2.format(**sub)) if a.g and f2 is not None else None
        h = {}
        keys = set(a.h) | ({(i, j) for i in a.g for j in a.g if i <= j} if d2 else set())
        for i, j in sorted(keys):
            terms = [f"{d1} * {a.h[i, j]}"] if (i, j) in a.h else []
            terms += [f"{d2} * {a.g[i]} * {a.g[j]}"] if d2 else []
            h[i, j] = self._tmp(2, " + ".join(terms))
        return Node(v, g, h)

    def source(self, prefix, outputs, n_in):
        """C of the AMPL functions ``<prefix>_<k>``, one per output expression."""
        nodes = [self.node(e) for e in outputs]
        store = ([], [], [])
        for k, n in enumerate(nodes):
            store[0].append(f"    c->f[{k}] = {n.v};")
            store[1].extend(f"    c->g[{k}][{i}] = {gi};" for i, gi in n.g.items())
            store[2].extend(f"    c->h[{k}][{i + j * (j + 1) // 2}] = {hij};" for (i, j), hij in n.h.items())
        decl = f"    double {', '.join(f't{i}' for i in range(1, self.count + 1))};" if self.count else ""
        body = (
            "static void evaluate(point_cache *c, int level)\n{\n    const double *x = c->x;\n"
            + decl
            + "\n    memset(c->g, 0, sizeof c->g);\n    memset(c->h, 0, sizeof c->h);\n"
            + "\n".join(self.passes[0] + store[0])
            + "\n    if (level < 1)\n        return;\n"
            + "\n".join(self.passes[1] + store[1])
            + "\n    if (level < 2)\n        return;\n"
            + "\n".join(self.passes[2] + store[2])
            + "\n}\n"
        )
        return _frame(prefix, "compiled residuals of one collocation point", n_in, len(outputs), body)


# -- the rows of a transcription, compiled ---------------------------------------------------------------------
def _point_rows(tr):
    """{collocation point key: [dae rows]} of a transcription (the rows ``constraint`` wrote)."""
    rows = {}
    for index in tr.block.dae:
        rows.setdefault(index[:-1], []).append(tr.block.dae[index])
    return rows


def _library(source: str, libraries: dict):
    """(library, prefix) of a generated source with the placeholder prefix ``PREFIX`` (built unless cached)."""
    digest = hashlib.sha256(source.encode()).hexdigest()[:16]
    prefix = f"robocop_rows_{digest}"
    if digest not in libraries:
        library = comp.cache_dir() / f"{prefix}.so"
        if not library.is_file():
            comp.build(source.replace("PREFIX", prefix), library, comp.find_toolchain())
        libraries[digest] = library
    return libraries[digest], prefix


def compile_rows(tr, mode: str = "point") -> dict:
    """Replace the nonlinear part of every DAE row by a compiled function call; returns what it did.

    ``mode="point"``: the rows of a point share one evaluation, each call taking all the point's nonlinear
    variables (ASL then sees a dense Hessian block per point); ``"row"``: each row its own function of its own
    variables (the Hessian keeps its sparsity, nothing is shared between rows)."""
    start = time.perf_counter()
    rows = _point_rows(tr)
    libraries, calls = {}, 0
    for pt in tr.collocation_points:
        key = pt.key if isinstance(pt.key, tuple) else (pt.key,)
        point_vars = [v for group in tr.point_vars(pt) for v in group]
        repns = [
            (con, generate_standard_repn(con.body, compute_values=False, quadratic=False)) for con in rows[key]
        ]
        repns = [(con, r) for con, r in repns if r.nonlinear_expr is not None]
        groups = [repns] if mode == "point" else [[item] for item in repns]
        for group in groups:
            used = {id(v) for _, r in group for v in r.nonlinear_vars}
            inputs = [v for v in point_vars if id(v) in used]
            if len(used) != len(inputs):
                raise NotImplementedError("a nonlinear row uses a variable outside its point")
            source = CodeGen(inputs).source("PREFIX", [r.nonlinear_expr for _, r in group], len(inputs))
            library, prefix = _library(source, libraries)
            for (con, r), name in zip(group, function_names(prefix, len(group))):
                linear = sum(c * v for c, v in zip(r.linear_coefs, r.linear_vars))
                body = r.constant + linear + comp._external(library, name)(*inputs)
                con.set_value((con.lower, body, con.upper))
                calls += 1
    return {"libraries": len(libraries), "calls": calls, "compile_rows_s": time.perf_counter() - start}


# -- runs ------------------------------------------------------------------------------------------------------
def run_ours(factory, options, mode):
    start = time.perf_counter()
    tr = prc.transcribe(factory(), scheme="radau", ncp=1)
    info = compile_rows(tr, mode) if mode else {}
    res = prc.solve(tr, options=options)
    t = res.timing
    return {
        "status": res.status,
        "objective": res.objective,
        "iterations": res.iterations,
        "ipopt_s": t.get("ipopt_cpu", np.nan) + t.get("function_evaluations", np.nan),
        "function_evaluations_s": t.get("function_evaluations", np.nan),
        "nl_write_s": t.get("nl_write", np.nan),
        "total_s": time.perf_counter() - start,
        **info,
    }


def run_casadi(harness, factory, residual, running_cost, options):
    return run_numbers(harness.run_casadi(factory, residual, running_cost, options))


def acrobot_case():
    from acrobot_family import notebook_model

    from pyomo_robocop.testing.smooth import Acrobot

    options, residual, running_cost = notebook_model()
    return "acrobot (notebook grid)", Acrobot, residual, running_cost, {"linear_solver": "mumps", **options}


class Chain:
    """A chain of ``n`` point masses in the plane (2n positions, 2n velocities), linked to a fixed anchor and to
    each other by springs k(|d| - L) d/|d| with damping, under gravity; a force u on the last mass moves its
    end from hanging straight out to a target, at rest.  Radau K = 1, ``T`` elements of ``dt``."""

    def __init__(self, n: int = 5, T: int = 50, dt: float = 0.05):
        self.n = n
        self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc = 4 * n, 0, 2, 0, 0
        self.T, self.times = T, dt * np.arange(T + 1)
        self.k, self.c, self.m, self.L, self.g = 40.0, 0.5, 0.1, 0.2, 9.81
        self.target = np.array([0.5, -0.4])

    def get_info(self):
        return self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc, self.T, self.times, 0, 0

    def bounds(self, t):
        lb = np.r_[np.full(2 * self.n, -3.0), np.full(2 * self.n, -20.0), np.full(4 * self.n, -1e30), [-3.0, -3.0]]
        return lb, -lb

    def initialpoint(self, t):
        return self.initialcondition(), np.zeros(self.n_d), np.zeros(0), np.zeros(2)

    def initialcondition(self):
        pos = np.column_stack([self.L * np.arange(1, self.n + 1), np.zeros(self.n)]).reshape(-1)
        return np.r_[pos, np.zeros(2 * self.n)]

    def accelerations(self, x, u, sqrt):
        """The 2n accelerations (gravity, springs, damping, u on the last mass); ``sqrt`` of the symbols used."""
        n = self.n
        p = [(x[2 * i], x[2 * i + 1]) for i in range(n)]
        v = [(x[2 * n + 2 * i], x[2 * n + 2 * i + 1]) for i in range(n)]
        force = [[0.0, -self.m * self.g] for _ in range(n)]
        for i in range(n):
            a = (0.0, 0.0) if i == 0 else p[i - 1]
            d = (p[i][0] - a[0], p[i][1] - a[1])
            length = sqrt(d[0] * d[0] + d[1] * d[1])
            pull = self.k * (length - self.L) / length
            for j in range(2):
                force[i][j] = force[i][j] - pull * d[j] - self.c * v[i][j]
                if i > 0:
                    force[i - 1][j] = force[i - 1][j] + pull * d[j]
        force[-1] = [force[-1][0] + u[0], force[-1][1] + u[1]]
        return [force[i][j] / self.m for i in range(n) for j in range(2)]

    def objective(self, t, x, xdot, y, u, params):
        n = self.n
        end = (x[2 * n - 2] - self.target[0]) ** 2 + (x[2 * n - 1] - self.target[1]) ** 2
        return 10 * end + 0.1 * sum(x[2 * n + i] ** 2 for i in range(2 * n)) + 0.01 * (u[0] ** 2 + u[1] ** 2)

    def constraint(self, c, t, x, xdot, y, u, params):
        n = self.n
        acc = self.accelerations(x, u, np.sqrt)
        for i in range(2 * n):
            c[i] = xdot[i] - x[2 * n + i]
            c[2 * n + i] = xdot[2 * n + i] - acc[i]


def chain_case(n=5):
    import casadi as ca

    problem = Chain(n)

    def residual(x, xdot, u):
        acc = problem.accelerations(x, u, ca.sqrt)
        return ca.vertcat(
            *[xdot[i] - x[2 * n + i] for i in range(2 * n)], *[xdot[2 * n + i] - acc[i] for i in range(2 * n)]
        )

    def running_cost(x, u):
        return problem.objective(0, x, None, None, u, None)

    return f"chain, {n} masses ({4 * n} states)", lambda: Chain(n), residual, running_cost, {"tol": 1e-8}


ROUTES = {"expressions": None, "compiled, per point": "point", "compiled, per row": "row", "CasADi": None}


def measure(cases, repeats):
    harness = comparisons_harness()
    rows = []
    for name, factory, residual, running_cost, options in cases:
        for r in range(repeats + 1):
            for route, mode in ROUTES.items():
                if route == "CasADi":
                    out = run_casadi(harness, factory, residual, running_cost, options)
                else:
                    out = run_ours(factory, options, mode)
                out["fe_per_iteration_ms"] = 1e3 * out["function_evaluations_s"] / max(out["iterations"], 1)
                rows.append({"case": name, "route": route, "round": r, **out})
                print(name, route, r, {k: v for k, v in out.items() if k != "case"}, flush=True)
    return pd.DataFrame(rows)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    df = measure([acrobot_case(), chain_case(5)], args.repeats)
    RESULTS.mkdir(parents=True, exist_ok=True)
    df.to_csv(RESULTS / "compiled_dynamics_runs.csv", index=False)
    timed = df[df["round"] > 0]
    table = timed.groupby(["case", "route"], sort=False).median(numeric_only=True).drop(columns="round")
    print(table.to_string())
    note = (
        f"Machine: {platform.node()} ({os.cpu_count()} vCPU, shared: noisy); {args.repeats} rounds after a "
        "warm-up, routes interleaved; medians.\n\n"
    )
    (RESULTS / "compiled_dynamics.md").write_text(
        "# Compiled user dynamics (prototype)\n\n" + note + md_table(table.round(4)) + "\n"
    )
    table.to_csv(RESULTS / "compiled_dynamics.csv")


if __name__ == "__main__":
    main()
