"""The NLP's layout and start against the time per solve on nosnoc's motor and cart-pole (issue 21's levers).

Our default route (``solve_ocp_mpcc`` with its defaults but for the layout, as ``benchmarks/nonsmooth_nosnoc.py``'s
"ours" rows) on the same cases, one variant at a time:

``direct``      the default route before session 12: the direct layout as transcribed (``compact=False``),
                θ = λ = μ = 0 (``start="zero"``);
``pyomo.dae``   ``transcribe(..., method="pyomo.dae")``: pyomo.dae's merged layout (an element's start state is
                the previous element's last point; ẋ still a ``DerivativeVar`` with its discretisation rows);
``compact``     the direct layout given ``robocop.compact`` after ``robocop.fesd``: ẋ at the collocation points
                replaced by the collocation polynomial's derivative (1/h)·Σ_j D_jk x_j, the element start
                states of Radau by the previous element's last point, a held control by its interval's first
                value — nosnoc's NLP in size;
``compact starts``  the same with ẋ kept (``derivatives=False``);
``uniform``     the direct layout from θ = λ = ½, μ = 1 (``start="uniform"``, states 0) with δ0 = 1;
``default``     the package's defaults now: compacted by the δ loop (``compact="auto"``) from ``OCP.switched``'s
                ``start="balanced"`` (θ = ½, λ = 2, μ = −2: products 1, so the automatic δ0 is 1).

Printed per case and variant: the NLP's size (variables, rows, Jacobian nonzeros of the first relaxed
problem, as its ``.nl`` says; nosnoc's from its CasADi NLP), J, solves, Ipopt iterations, Ipopt's seconds
per iteration, wall seconds, and the accuracy measures of ``nonsmooth_nosnoc.py`` (switching times against
the event-detecting re-simulation, final-state and first-second errors).  Run:
``python benchmarks/nonsmooth_layouts.py [--cases motor:radau2,...] [--variants direct,compact]``; writes
``comparisons/results/nonsmooth_layouts.{csv,md}``.
"""

from __future__ import annotations

import argparse
import logging
import os
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyomo.environ as pe
from common import RESULTS, md_table
from nonsmooth_nosnoc import CASES, PROBLEMS, SETTINGS, TOL, measures, nosnoc_solver

import pyomo_robocop as prc
from pyomo_robocop.testing import nonsmooth as ns
from pyomo_robocop.transform.fesd import get_fesd

VARIANTS = ("direct", "pyomo.dae", "compact", "compact starts", "uniform", "default")


def build(problem: str, setting: str, variant: str) -> Any:
    """The transcription of one case in one variant (FESD applied, not yet relaxed)."""
    stages, per_stage, tf, *_ = PROBLEMS[problem]
    ncp, fesd = SETTINGS[setting]
    builder = ns.motor_friction_ocp if problem == "motor" else ns.cartpole_friction_ocp
    ocp = builder(stages, per_stage, tf, guess={"uniform": "uniform", "default": "default"}.get(variant, "zero"))
    tr = ocp.transcribe("radau", ncp, method="pyomo.dae" if variant == "pyomo.dae" else "direct")
    if fesd:
        pe.TransformationFactory("robocop.fesd").apply_to(tr.model, elements_per_group=per_stage)
    if variant in ("compact", "compact starts", "default"):  # "default": as the δ loop would (compact="auto")
        pe.TransformationFactory("robocop.compact").apply_to(tr.model, derivatives=variant != "compact starts")
    return tr


def nl_size(tr: Any) -> dict[str, int]:
    """Variables, rows and Jacobian nonzeros of the model relaxed at δ = 1, read from its ``.nl`` header."""
    pe.TransformationFactory("robocop.complementarity").apply_to(tr.model, relaxation="scholtes", delta=1.0)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "size.nl"
        tr.model.write(str(path), format="nl")
        header = path.read_text().splitlines()[:8]
    variables, rows = (int(v) for v in header[1].split()[:2])
    return {"variables": variables, "rows": rows, "jacobian nonzeros": int(header[7].split()[0])}


def nosnoc_size(problem: str, setting: str) -> dict[str, int]:
    """The same three numbers of nosnoc's NLP (its CasADi w and g) for the case."""
    import casadi as ca

    nlp = nosnoc_solver(problem, setting, PROBLEMS[problem][0]).problem
    jacobian = ca.jacobian(nlp.g, nlp.w).nnz()
    return {"variables": nlp.w.shape[0], "rows": nlp.g.shape[0], "jacobian nonzeros": jacobian}


def solve(problem: str, setting: str, variant: str) -> dict[str, Any]:
    """One default-route solve of the variant: the numbers of the module docstring."""
    stages, per_stage, tf, *_ = PROBLEMS[problem]
    start = time.perf_counter()
    tr = build(problem, setting, variant)
    # the δ loop compacts switched models itself (compact="auto"): the other variants keep their layout
    extra = {} if variant == "default" else {"compact": False} | ({"delta0": 1.0} if variant == "uniform" else {})
    res = prc.solve_ocp_mpcc(tr, tol=TOL, progress=False, **extra)
    seconds = time.perf_counter() - start
    record = get_fesd(tr.model)
    trace = res.info["trace"]
    iterations = int(trace["iterations"].fillna(0).sum())
    ipopt = float(trace["ipopt_seconds"].sum())
    boundaries = record.boundaries if record else np.linspace(0.0, tf, stages * per_stage + 1)
    sol = {
        "boundaries": boundaries,
        "states": ns.boundary_states(res, PROBLEMS[problem][6]).to_numpy(),
        "u": ns.stage_controls(res, "u", per_stage),
        "theta": res.algebraic.groupby("element")["friction_theta0"].mean().to_numpy(),
    }
    out = {
        "J": res.objective - (record.equilibration_value() if record else 0.0),
        "status": res.status,
        "solves": len(trace),
        "iterations": iterations,
        "per solve": " ".join(str(int(i)) for i in trace["iterations"].fillna(0)),
        "ipopt seconds": ipopt,
        "ms per iteration": 1000.0 * ipopt / max(iterations, 1),
        "seconds": seconds,
    }
    return out | measures(problem, sol, stages)


def run(cases: list[tuple[str, str]], variants: list[str]) -> pd.DataFrame:
    rows = []
    for problem, setting in cases:
        case = [{"problem": problem, "setting": setting, "variant": "nosnoc"} | nosnoc_size(problem, setting)]
        for variant in variants:
            row = {"problem": problem, "setting": setting, "variant": variant}
            row |= nl_size(build(problem, setting, variant))
            case.append(row | solve(problem, setting, variant))
        print(pd.DataFrame(case).drop(columns=["per solve"], errors="ignore").to_string(index=False), flush=True)
        rows += case
    return pd.DataFrame(rows)


def main(argv: list[str] | None = None) -> pd.DataFrame:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    every = ",".join(f"{p}:{s}" for p in PROBLEMS for s in CASES[p])
    parser.add_argument("--cases", default=every, help=f"problem:setting, comma-separated (default {every})")
    names = ", ".join(VARIANTS)
    parser.add_argument("--variants", default=",".join(VARIANTS), help=f"comma-separated, of {names}")
    parser.add_argument("--out", default=str(RESULTS), help="folder for the csv and md tables")
    args = parser.parse_args(argv)
    logging.getLogger("pyomo_robocop").setLevel(logging.WARNING)
    cases = [tuple(c.split(":")) for c in args.cases.split(",")]
    load = os.getloadavg()[0]
    table = run(cases, args.variants.split(","))
    note = (
        f"{os.cpu_count()} CPUs, load average {load:.2f} at the start and {os.getloadavg()[0]:.2f} at the end; "
        "one solve per case and variant (iterations are exact, seconds move with the load)."
    )
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    table.to_csv(out / "nonsmooth_layouts.csv", index=False)
    shown = table.round(6)
    (out / "nonsmooth_layouts.md").write_text(note + "\n\n" + md_table(shown, index=False) + "\n")
    return table


if __name__ == "__main__":
    main()
