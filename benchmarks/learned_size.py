"""Size and build time of learned models as Pyomo expressions (pyomo_robocop.learned).

For a GP posterior mean with N training points (d = 9 inputs, as the reference maze's GP) and for a
two-hidden-layer tanh network of width W (9 inputs, 1 output): expression nodes (Pyomo's
``sizeof_expression``), the time to build the expression for one evaluation point, and the size and write
time of an ``.nl`` file holding it at 10 points (one row each).  ``sizeof_expression`` walks into a named
expression at every use, so ``nodes_per_point`` over-counts shared subexpressions (most for networks, whose
hidden units are shared by the next layer); ``nl_bytes`` is what the solver actually reads.  Ratios are
against the smallest size, measured in the same process.  Writes ``comparisons/results/learned_size.csv``
and ``.png``.  (The compiled route, ``compiled=True``, is measured against this one by
``benchmarks/learned_compiled.py``.)

Run: ``python benchmarks/learned_size.py``.
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pyomo.environ as pe
from pyomo.core.expr.visitor import sizeof_expression

from pyomo_robocop.learned import DenseNetwork, GaussianProcess, gp_expression, network_expressions

OUT = Path(__file__).resolve().parents[1] / "comparisons" / "results"
D = 9
POINTS = 10


def _model(rng):
    m = pe.ConcreteModel()
    m.x = pe.Var(range(POINTS), range(D), initialize=lambda m, k, j: float(rng.normal()))
    return m


def _nl_stats(m):
    fd, path = tempfile.mkstemp(suffix=".nl")
    os.close(fd)
    t0 = time.perf_counter()
    m.write(path, format="nl")
    seconds = time.perf_counter() - t0
    size = os.path.getsize(path)
    os.remove(path)
    return seconds, size


def _nodes(expr):
    # named expressions (defined variables) counted once, with their own bodies
    return sizeof_expression(expr)


def bench_gp(N, rng):
    gp = GaussianProcess(rng.normal(size=(N, D)), rng.normal(size=N), rng.uniform(0.5, 3, D), 1.0)
    m = _model(rng)
    t0 = time.perf_counter()
    exprs = [gp_expression(gp, [m.x[k, j] for j in range(D)], compiled=False) for k in range(POINTS)]
    build = (time.perf_counter() - t0) / POINTS
    m.rows = pe.Constraint(range(POINTS), rule=lambda m, k: exprs[k] <= 1e3)
    write, size = _nl_stats(m)
    return {
        "model": "gp",
        "size": N,
        "nodes_per_point": _nodes(exprs[0].expr),
        "build_s_per_point": build,
        "nl_write_s": write,
        "nl_bytes": size,
    }


def bench_net(W, rng):
    net = DenseNetwork(
        [rng.normal(size=(W, D)), rng.normal(size=(W, W)) / np.sqrt(W), rng.normal(size=(1, W))],
        [rng.normal(size=W), rng.normal(size=W), rng.normal(size=1)],
        ["tanh", "tanh", "linear"],
    )
    m = _model(rng)
    t0 = time.perf_counter()
    exprs = [network_expressions(net, [m.x[k, j] for j in range(D)], compiled=False)[0] for k in range(POINTS)]
    build = (time.perf_counter() - t0) / POINTS
    m.rows = pe.Constraint(range(POINTS), rule=lambda m, k: exprs[k] <= 1e3)
    write, size = _nl_stats(m)
    return {
        "model": "tanh net",
        "size": W,
        "nodes_per_point": _nodes(exprs[0]),
        "build_s_per_point": build,
        "nl_write_s": write,
        "nl_bytes": size,
    }


def main():
    rng = np.random.default_rng(0)
    rows = [bench_gp(N, rng) for N in (100, 300, 1000, 3000, 5000)]
    rows += [bench_net(W, rng) for W in (8, 32, 128, 512)]
    df = pd.DataFrame(rows)
    for kind in df["model"].unique():
        sel = df["model"] == kind
        base = df[sel].iloc[0]
        df.loc[sel, "build_ratio"] = df.loc[sel, "build_s_per_point"] / base["build_s_per_point"]
        df.loc[sel, "nodes_ratio"] = df.loc[sel, "nodes_per_point"] / base["nodes_per_point"]
    df["bytes_per_node"] = df["nl_bytes"] / (df["nodes_per_point"] * POINTS)
    OUT.mkdir(parents=True, exist_ok=True)
    df.to_csv(OUT / "learned_size.csv", index=False)
    print(df.to_string(index=False, float_format=lambda v: f"{v:.4g}"))

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, kind, label in (
        (axes[0], "gp", "GP training points N (d = 9)"),
        (axes[1], "tanh net", "network width W (2 hidden layers)"),
    ):
        sel = df[df["model"] == kind]
        ax.loglog(sel["size"], sel["build_s_per_point"], "o-", label="build s / point")
        ax.loglog(sel["size"], sel["nl_write_s"] / POINTS, "s-", label=".nl write s / point")
        ax.set_xlabel(label)
        ax.set_ylabel("seconds")
        ax2 = ax.twinx()
        ax2.loglog(sel["size"], sel["nodes_per_point"], "^--", color="tab:green", label="nodes / point")
        ax2.set_ylabel("expression nodes per point")
        ax.legend(loc="upper left", fontsize=8)
        ax2.legend(loc="lower right", fontsize=8)
        ax.grid(alpha=0.3, which="both")
    fig.suptitle("learned models as Pyomo expressions: size and build time")
    fig.tight_layout()
    fig.savefig(OUT / "learned_size.png", dpi=120)
    print(f"written {OUT / 'learned_size.csv'} and {OUT / 'learned_size.png'}")


if __name__ == "__main__":
    main()
