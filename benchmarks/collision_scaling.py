"""Size and build time of the collision-avoidance blocks against the number of objects and of vertices.

    python benchmarks/collision_scaling.py [--repeats 3] [--points 50] [--out comparisons/results]

A synthetic scene at ``--points`` discretisation points: n_obj moving 3-D polytopes (vertices on a sphere,
each translated by its own free position variables) with n_v vertices each, every pair modelled.  Two
sweeps: objects 2, 3, 4, 6, 8 at 4 vertices, and vertices 4, 8, 16, 32 with 2 objects.  For each case:
added variables / rows / complementarity pairs (checked against the formula: per pair and point
2 n1 + 2 n2 + 3 variables, n1 + n2 + 3 rows, n1 + n2 pairs), the median build time of
``add_collision_blocks`` (start values included) and of the ``.nl`` write after the
``robocop.complementarity`` transformation, and ratios against the smallest case of the sweep.
Writes ``collision_scaling.csv`` and ``collision_scaling.png``.  Expect variables ∝ pairs × vertices,
i.e. quadratic in the number of objects and linear in the vertices.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pyomo.environ as pe

from pyomo_robocop.transform.collision import add_collision_blocks

ROOT = Path(__file__).resolve().parents[1]


def scene(n_obj: int, n_v: int, n_points: int, seed: int = 0):
    """Model with position variables c[t, obj, 0..2] and the vertex rules of n_obj moving polytopes."""
    rng = np.random.default_rng(seed)
    m = pe.ConcreteModel()
    m.c = pe.Var(range(n_points), range(n_obj), range(3))
    shapes = []
    for obj in range(n_obj):
        P = rng.normal(size=(3, n_v))
        shapes.append(0.4 * P / np.linalg.norm(P, axis=0))
        for t in range(n_points):  # objects start on a line, 1.5 apart, drifting
            for c in range(3):
                m.c[t, obj, c].set_value(1.5 * obj + 0.01 * t if c == 0 else 0.0)

    def rule(obj):
        return lambda t: shapes[obj] + np.array([[m.c[t, obj, c]] for c in range(3)], dtype=object)

    return m, [rule(obj) for obj in range(n_obj)]


def measure(n_obj: int, n_v: int, n_points: int, repeats: int) -> dict:
    builds, writes = [], []
    for _ in range(repeats):
        m, objects = scene(n_obj, n_v, n_points)
        start = time.perf_counter()
        rec = add_collision_blocks(m, range(n_points), objects)
        builds.append(time.perf_counter() - start)
        m.obj = pe.Objective(expr=sum(v**2 for v in m.c.values()))
        pe.TransformationFactory("robocop.complementarity").apply_to(m, relaxation="scholtes", delta=1e-4)
        fd, path = tempfile.mkstemp(suffix=".nl")
        os.close(fd)
        start = time.perf_counter()
        m.write(path, format="nl")
        writes.append(time.perf_counter() - start)
        os.unlink(path)
    pairs = n_obj * (n_obj - 1) // 2
    expected = {
        "variables": n_points * pairs * (4 * n_v + 3),
        "rows": n_points * pairs * (2 * n_v + 3),
        "complementarity": n_points * pairs * 2 * n_v,
    }
    got = {"variables": rec.n_variables, "rows": rec.n_constraints, "complementarity": rec.n_complementarity}
    if got != expected:
        raise AssertionError(f"sizes {got} differ from the formula {expected}")
    return {
        "objects": n_obj,
        "vertices": n_v,
        "pairs": pairs,
        "points": n_points,
        **got,
        "build_s": statistics.median(builds),
        "nl_write_s": statistics.median(writes),
    }


def main(argv=None) -> pd.DataFrame:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--points", type=int, default=50)
    parser.add_argument("--out", type=Path, default=ROOT / "comparisons" / "results")
    args = parser.parse_args(argv)
    rows = []
    for sweep, cases in (
        ("objects", [(n, 4) for n in (2, 3, 4, 6, 8)]),
        ("vertices", [(2, v) for v in (4, 8, 16, 32)]),
    ):
        base = None
        for n_obj, n_v in cases:
            row = {"sweep": sweep, **measure(n_obj, n_v, args.points, args.repeats)}
            base = base or row
            for key in ("variables", "rows", "build_s", "nl_write_s"):
                row[f"{key}_ratio"] = row[key] / base[key]
            rows.append(row)
            print(
                f"{sweep:8s} objects {n_obj} vertices {n_v:2d}: +{row['variables']:6d} vars "
                f"(x{row['variables_ratio']:5.1f}) "
                f"+{row['rows']:6d} rows, build {row['build_s']:.3f} s (x{row['build_s_ratio']:5.1f}), "
                f".nl write {row['nl_write_s']:.3f} s (x{row['nl_write_s_ratio']:5.1f})",
                flush=True,
            )
    table = pd.DataFrame(rows)
    args.out.mkdir(parents=True, exist_ok=True)
    table.to_csv(args.out / "collision_scaling.csv", index=False)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, (sweep, part) in zip(axes, table.groupby("sweep", sort=False)):
        x = part[sweep]
        ax.plot(x, part["variables_ratio"], "o-", label="variables")
        ax.plot(x, part["build_s_ratio"], "s-", label="build time")
        ax.plot(x, part["nl_write_s_ratio"], "^-", label=".nl write time")
        ax.set_xlabel(f"number of {sweep}")
        ax.set_ylabel("ratio to the smallest case")
        ax.grid(True, alpha=0.3)
        ax.legend()
        ax.set_title(f"{args.points} points, sweep over {sweep}")
    fig.tight_layout()
    fig.savefig(args.out / "collision_scaling.png", dpi=110)
    print(f"written {args.out / 'collision_scaling.csv'} and {args.out / 'collision_scaling.png'}")
    return table


if __name__ == "__main__":
    main()
