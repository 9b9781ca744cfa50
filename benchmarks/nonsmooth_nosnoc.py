"""pyomo-robocop against nosnoc 0.2 on nosnoc's motor with friction and friction cart-pole (issue 21).

Both tools solve the same maths (:mod:`pyomo_robocop.testing.nonsmooth`: one right-hand side function, given to
nosnoc as CasADi SX) at matched settings: the same control stages and finite elements per stage, the same
Radau IIA points per element, Stewart's form, and the settings ``implicit_euler`` (one point, fixed grid),
``radau2`` (two points, fixed grid), ``radau2_fesd`` (two points, switch detection: ours ``robocop.fesd``
with Σh fixed per control stage, nosnoc's ``use_fesd``, both with the step equilibration
l2_relaxed_scaled) and, on the cart-pole, ``radau3_fesd`` (three points: the n_s = 3 of nosnoc's MATLAB
cart-pole example).  Each tool runs its own homotopy with a complementarity tolerance of 1e-6 (nosnoc's
``comp_tol``, our ``tol``); nosnoc's other options are its defaults.

Each case runs three ways (see :func:`solve_ours`): ours with the package's defaults, ours with nosnoc's recipe
restated (``preset="nosnoc"`` and its formulation choices), and nosnoc.

Printed per case: J, the complementarity residual max G·H (nosnoc's ``comp_res``; the polished rows of ours
reach ~1e-15), the number of NLP solves and Ipopt iterations, the switching times against the
controls re-simulated by scipy's event-detecting ``solve_ivp`` (the motor's two sign changes of v1), the
final-state error of the re-simulation (motor: ‖x(t_f) − x*‖), the first-second error (cart-pole: max over
the element boundaries t ≤ 1 s of ‖x_sim − x‖), wall times (build + solve) and the ratio ours/nosnoc.  The
runs are interleaved (ours, nosnoc, ours, ...) in one process; ``--repeats`` takes the median.

Run: ``python benchmarks/nonsmooth_nosnoc.py [--short] [--repeats N]``; writes
``comparisons/results/nonsmooth_nosnoc.{csv,md}`` (``--short``: ``nonsmooth_nosnoc_short.*``; ``--out DIR``
elsewhere).  nosnoc's J is its ``cost_val``: on these runs half of ours for the same trajectory (its Radau
weights integrate the stage cost over h/2, ``B_irk``), so compare the switches and errors, not J's digits.
"""

from __future__ import annotations

import argparse
import logging
import os
import statistics
import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyomo.environ as pe
from common import RESULTS, md_table

import pyomo_robocop as prc
from pyomo_robocop.testing import nonsmooth as ns
from pyomo_robocop.transform.fesd import get_fesd

SETTINGS = {"implicit_euler": (1, False), "radau2": (2, False), "radau2_fesd": (2, True), "radau3_fesd": (3, True)}
# radau3_fesd (nosnoc's n_s = 3 of its MATLAB cart-pole example) on the cart-pole only: its first-second error
CASES = {"motor": ("implicit_euler", "radau2", "radau2_fesd"), "cartpole": tuple(SETTINGS)}
PROBLEMS = {
    # name: (stages, elements per stage, t_f, x0, switching index, rhs, states)
    "motor": (30, 2, 0.08, np.zeros(5), 1, ns.motor_rhs, ns.MOTOR_STATES),
    "cartpole": (20, 2, 5.0, np.array([1.0, 0.0, 0.0, 0.0]), 2, ns.cartpole_rhs, ns.CARTPOLE_STATES),
}
TOL = 1e-6


# -- ours ---------------------------------------------------------------------------------------------------------
def solve_ours(problem: str, setting: str, stages: int, recipe: str = "default") -> dict[str, Any]:
    """Our solution: J, residual, element boundaries, boundary states, stage controls, θ₊ per element.

    ``recipe`` "default": the package's defaults (the δ loop's automatic δ0, each step from the point only,
    ``tol`` on both residual measures, polishing; the compacted layout, robocop.compact; ``OCP.switched``'s
    balanced start θ = ½, λ = 2, μ = −2; FESD's pairs form); "nosnoc": nosnoc's own choices
    restated — ``preset="nosnoc"`` (σ0 = 1, ×0.1, primal start only, adaptive μ, stop on max G·H ≤ tol, no
    polishing, the direct layout), its start point (states at x(0), θ = λ = ½, μ = 1), FESD's summed cross
    complementarity (its SUM_LAMBDAS_COMPLEMENT_WITH_EVERY_THETA), its step-equilibration weight (ρ_h = 1 s²,
    our ρ = ĥ²) and no cross pairs on the fixed Radau grid (nosnoc has none there)."""
    _, per_stage, tf, *_ = PROBLEMS[problem]
    ncp, fesd = SETTINGS[setting]
    nosnoc_like = recipe == "nosnoc"
    start = time.perf_counter()
    build = ns.motor_friction_ocp if problem == "motor" else ns.cartpole_friction_ocp
    tr = build(stages, per_stage, tf, guess="nosnoc" if nosnoc_like else "default").transcribe("radau", ncp)
    if fesd:
        # nosnoc's ρ_h = 1 weighs (h_e − h_{e−1})² in s²; ours divides the difference by ĥ first: ρ = ρ_h·ĥ²
        h = tf / (stages * per_stage)
        recipe_fesd = {"cross_complementarity": "sum", "rho": h**2} if nosnoc_like else {}
        pe.TransformationFactory("robocop.fesd").apply_to(tr.model, elements_per_group=per_stage, **recipe_fesd)
    elif nosnoc_like and tr.block.component("cc_cross") is not None:
        tr.block.cc_cross.deactivate()
    res = prc.solve_ocp_mpcc(tr, tol=TOL, progress=False, preset="nosnoc" if nosnoc_like else None)
    seconds = time.perf_counter() - start
    record = get_fesd(tr.model)
    boundaries = record.boundaries if record else np.linspace(0.0, tf, stages * per_stage + 1)
    theta = res.algebraic.groupby("element")["friction_theta0"].mean().to_numpy()
    J = res.objective - (record.equilibration_value() if record else 0.0)
    states = ns.boundary_states(res, PROBLEMS[problem][6]).to_numpy()
    trace = res.info["trace"]
    return {
        "J": J,
        "residual": res.info["mpcc"].residual.product,
        "status": res.status,
        "seconds": seconds,
        "solves": len(trace),
        "iterations": int(trace["iterations"].fillna(0).sum()),
        "per solve": " ".join(str(int(i)) for i in trace["iterations"].fillna(0)),
        "boundaries": boundaries,
        "states": states,
        "u": ns.stage_controls(res, "u", per_stage),
        "theta": theta,
    }


# -- nosnoc -------------------------------------------------------------------------------------------------------
def solve_nosnoc(problem: str, setting: str, stages: int) -> dict[str, Any]:
    """nosnoc's solution of the same problem, in the same dictionary as :func:`solve_ours`."""
    names = PROBLEMS[problem][6]
    start = time.perf_counter()
    solver = nosnoc_solver(problem, setting, stages)
    out = solver.solve()
    seconds = time.perf_counter() - start
    theta = np.array([np.asarray(t).ravel()[0] for t in out["theta_list"]])
    iterations = [i for i in out["nlp_iter"] if i is not None]
    return {
        "J": float(out["cost_val"]),
        "residual": float(solver.problem.comp_res(out["w_sol"], solver.p_val)),
        "status": str(out["status"]),
        "seconds": seconds,
        "solves": len(iterations),
        "iterations": int(sum(iterations)),
        "per solve": " ".join(str(int(i)) for i in iterations),
        "boundaries": np.asarray(out["t_grid"], dtype=float),
        "states": np.asarray(out["x_traj"], dtype=float).reshape(-1, len(names)),
        "u": np.asarray(out["u_list"], dtype=float).ravel(),
        "theta": theta,
    }


def nosnoc_solver(problem: str, setting: str, stages: int) -> Any:
    """nosnoc's solver of the case at the matched settings (module docstring): its NLP is ``solver.problem``."""
    import casadi as ca
    import nosnoc

    _, per_stage, tf, x0, index, rhs, names = PROBLEMS[problem]
    ncp, fesd = SETTINGS[setting]
    x, u = ca.SX.sym("x", len(names)), ca.SX.sym("u")
    xs = [x[i] for i in range(len(names))]
    kw = {"cos": ca.cos, "sin": ca.sin} if problem == "cartpole" else {}
    f = [ca.vertcat(*rhs(xs, u, sign, **kw)) for sign in (1.0, -1.0)]
    model = nosnoc.NosnocModel(x=x, F=[ca.horzcat(*f)], S=[np.array([[1], [-1]])], c=[x[index]], x0=x0, u=u)
    opts = nosnoc.NosnocOpts()
    opts.irk_scheme = nosnoc.IrkSchemes.RADAU_IIA
    opts.n_s, opts.use_fesd, opts.comp_tol, opts.print_level = ncp, fesd, TOL, 0
    opts.step_equilibration = nosnoc.StepEquilibrationMode.L2_RELAXED_SCALED
    opts.N_stages, opts.N_finite_elements, opts.terminal_time = stages, per_stage, tf
    return nosnoc.NosnocSolver(opts, model, _nosnoc_ocp(problem, x, u))


def _nosnoc_ocp(problem: str, x: Any, u: Any) -> Any:
    import nosnoc

    if problem == "motor":
        return nosnoc.NosnocOcp(
            lbu=np.array([-5.0]), ubu=np.array([5.0]), f_q=u**2, g_terminal=x - np.array(ns.MOTOR_TARGET)
        )
    ref = np.array(ns.CARTPOLE_REF)
    Q, QT = np.diag(ns.CARTPOLE_Q), np.diag(ns.CARTPOLE_Q_TERMINAL)
    bound = np.array([5.0, np.inf, np.inf, np.inf])
    return nosnoc.NosnocOcp(
        lbu=np.array([-30.0]),
        ubu=np.array([30.0]),
        f_q=(x - ref).T @ Q @ (x - ref) + u**2,
        f_terminal=(x - ref).T @ QT @ (x - ref),
        lbx=-bound,
        ubx=bound,
    )


# -- measures -----------------------------------------------------------------------------------------------------
def measures(problem: str, sol: dict[str, Any], stages: int) -> dict[str, float]:
    """Switching-time and re-simulation errors of one solution (module docstring)."""
    _, per_stage, tf, x0, index, rhs, _ = PROBLEMS[problem]
    stage_times = np.linspace(0.0, tf, stages + 1)
    b = sol["boundaries"]
    sim = ns.resimulate(rhs, x0, stage_times, sol["u"], index, b)
    found, simulated = ns.solution_switches(sol["theta"], b), ns.sign_changes(sim)
    out = {"switch error": ns.switch_error(found, simulated) if problem == "motor" else np.nan}
    if problem == "motor":
        out["final-state error"] = float(np.linalg.norm(sim.states[-1] - np.asarray(ns.MOTOR_TARGET)))
        out["switches"] = ", ".join(f"{t:.6f}" for t in found)
        out["re-simulated"] = ", ".join(f"{t:.6f}" for t in simulated)
    else:
        first = b <= 1.0 + 1e-9
        out["first-second error"] = float(np.linalg.norm(sim.states[first] - sol["states"][first], axis=1).max())
    return out


TOOLS = {
    "ours": solve_ours,
    "ours (nosnoc recipe)": lambda problem, setting, stages: solve_ours(problem, setting, stages, "nosnoc"),
    "nosnoc": solve_nosnoc,
}


def run(cases: list[tuple[str, str, int]], repeats: int) -> pd.DataFrame:
    rows = []
    for problem, setting, stages in cases:
        times: dict[str, list[float]] = {tool: [] for tool in TOOLS}
        sols = {}
        for _ in range(repeats):  # interleaved
            for tool, solve in TOOLS.items():
                sols[tool] = solve(problem, setting, stages)
                times[tool].append(sols[tool]["seconds"])
        case = []
        for tool, sol in sols.items():
            row = {"problem": problem, "setting": setting, "stages": stages, "tool": tool, "status": sol["status"]}
            row |= {"J": sol["J"], "residual": sol["residual"], "seconds": statistics.median(times[tool])}
            row |= {key: sol[key] for key in ("solves", "iterations", "per solve")}
            case.append(row | measures(problem, sol, stages))
        for row in case[:-1]:
            row["time ratio ours/nosnoc"] = row["seconds"] / case[-1]["seconds"]
        rows += case
        print(pd.DataFrame(case).to_string(index=False), flush=True)
    return pd.DataFrame(rows)


def main(argv: list[str] | None = None) -> pd.DataFrame:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--short", action="store_true", help="the motor on implicit Euler only (~10 s)")
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--out", default=str(RESULTS), help="folder for the csv and md tables")
    args = parser.parse_args(argv)
    logging.getLogger("pyomo_robocop").setLevel(logging.WARNING)
    if args.short:
        cases = [("motor", "implicit_euler", PROBLEMS["motor"][0])]
    else:
        cases = [(p, s, PROBLEMS[p][0]) for p in PROBLEMS for s in CASES[p]]
    load = os.getloadavg()[0]
    table = run(cases, args.repeats)
    note = (
        f"{os.cpu_count()} CPUs, load average {load:.2f} at the start and {os.getloadavg()[0]:.2f} at the end; "
        f"seconds are medians of {args.repeats} repeats, the three ways interleaved in one process."
    )
    name = "nonsmooth_nosnoc_short" if args.short else "nonsmooth_nosnoc"
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    table.to_csv(out / f"{name}.csv", index=False)
    shown = table.round(6).assign(residual=table["residual"].map("{:.2e}".format))
    (out / f"{name}.md").write_text(note + "\n\n" + md_table(shown, index=False) + "\n")
    return table


if __name__ == "__main__":
    main()
