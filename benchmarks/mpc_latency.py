"""Re-solve latency inside the cart-pole MPC loop: pyomo_robocop's Resolver against CasADi re-solving the same
NLP warm-started from its previous solution, interleaved at the same measured states (issue 19).

The loop is ``examples/cartpole_mpc.py``'s: MuJoCo's cart-pole, the 40-element horizon of
``pyomo_robocop.testing.mpc_problems.cartpole_horizon`` (Radau K = 1, the reference's layout), one re-solve
per 0.05 s sample, swing-up from hanging and balance for ``--duration`` s.  At every sample the *same* measured
state goes to both tools, one after the other (the order alternates): ours is ``Resolver.set_initial_state`` +
``solve(load_solutions=False)`` (warm start with multipliers from the last solution, its values sent to the live
ipopt process, the solution kept out of the Pyomo model: the loop reads the Result) and, as a second resolver in
the same interleaving, ``solve()`` (the solution loaded into the model as well); CasADi's the same NLP
built once by ``comparisons/harness.py``'s ``build_casadi`` (same bounds, guess, cost incl. the terminal term)
and called with ``x0``, ``lam_x0``, ``lam_g0`` of its previous solution and the same Ipopt warm-start options.
The plant follows our plan (the states are MuJoCo's).  Reports medians and 95th percentiles of the latency
(wall seconds per re-solve, everything included) and their ratios, iterations, the agreement of the two
tools' objectives, and the loop's real-time factor.  Writes ``comparisons/results/mpc_latency.md``.

    python benchmarks/mpc_latency.py [--duration 4]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
import pandas as pd
from common import RESULTS, comparisons_harness, md_table

from pyomo_robocop.control import MujocoPlant
from pyomo_robocop.solve.warm_start import WARM_RESOLVE
from pyomo_robocop.testing.mpc_problems import cartpole_horizon, running_cost, terminal_cost
from pyomo_robocop.testing.mujoco_models import cartpole_maps, cartpole_mjcf
from pyomo_robocop.testing.smooth import CartPole

OPTIONS = {"tol": 1e-6}


def casadi_side(ocp):
    """The horizon's NLP in CasADi (cold solver for the first plan, warm one for re-solves)."""
    import casadi as ca

    try:  # numpy's sin/cos on CasADi symbols, as the class's constraint() calls them: casadi values, silently
        ca.GlobalOptions.setNumpyMode(-1)
    except AttributeError:
        pass
    harness = comparisons_harness()
    system = CartPole()
    problem = ocp.problem()

    def residual(x, xdot, u):
        c = np.zeros((4, 1), dtype=object)
        system.constraint(c, 0.0, [x[i] for i in range(4)], [xdot[i] for i in range(4)], [], [u[0]], [])
        return ca.vertcat(*c[:, 0])

    def cost(x, u):
        return running_cost(x[0], x[1], x[2], x[3], u[0])

    def mayer(xf):
        return terminal_cost(xf[0], xf[1], xf[2], xf[3])

    cold = harness.build_casadi(problem, residual, cost, OPTIONS, terminal_cost=mayer)
    warm = harness.build_casadi(problem, residual, cost, {**OPTIONS, **WARM_RESOLVE}, terminal_cost=mayer)
    return cold, warm


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=4.0)
    args = parser.parse_args()
    ocp = cartpole_horizon()
    solvers = {"held": ocp.solver(options=OPTIONS), "loaded": cartpole_horizon().solver(options=OPTIONS)}
    cold, warm = casadi_side(ocp)
    plant = MujocoPlant(cartpole_mjcf(CartPole()), *cartpole_maps())
    x = plant.reset([0.0, 0.0, 0.0, 0.0])
    first = [s.solve() for s in solvers.values()][0]
    lbw, ubw = cold.lbw.copy(), cold.ubw.copy()
    sol = cold.solver(x0=cold.w0, lbx=lbw, ubx=ubw, lbg=0.0, ubg=0.0)
    rows, k, plan = [], 0, first
    start = time.perf_counter()
    ways = ("held", "loaded", "casadi")
    while k * 0.05 < args.duration - 1e-9:
        if k:
            lbw[:4] = ubw[:4] = x
            out = {}
            for side in ways[k % 3 :] + ways[: k % 3]:
                t0 = time.perf_counter()
                if side != "casadi":
                    solvers[side].set_initial_state(x)
                    res = solvers[side].solve(load_solutions=side == "loaded")
                    out[side] = (time.perf_counter() - t0, res.iterations, res.objective, res.status)
                    plan = res if side == "held" else plan
                else:
                    sol = warm.solver(
                        x0=sol["x"], lam_x0=sol["lam_x"], lam_g0=sol["lam_g"], lbx=lbw, ubx=ubw, lbg=0.0, ubg=0.0
                    )
                    stats = warm.solver.stats()
                    seconds = time.perf_counter() - t0
                    out[side] = (seconds, stats["iter_count"], float(sol["f"]), stats["return_status"])
            rows.append((k * 0.05, *out["held"], *out["loaded"], *out["casadi"]))
        u = plan.controls.groupby("element").head(1)["f"].iloc[0]
        x = plant.step([u], 0.05)
        k += 1
    wall = time.perf_counter() - start
    columns = ["time"] + [f"{w}_{c}" for w in ("ours", "loaded", "casadi") for c in ("s", "it", "J", "status")]
    df = pd.DataFrame(rows, columns=columns)
    rel = (df.ours_J - df.casadi_J).abs() / df.casadi_J.abs()
    rel = max(rel.max(), ((df.loaded_J - df.casadi_J).abs() / df.casadi_J.abs()).max())

    def column(prefix: str, ok: str) -> list[str]:
        s, it, status = df[f"{prefix}_s"], df[f"{prefix}_it"], df[f"{prefix}_status"]
        return [f"{1e3 * s.median():.1f}", f"{1e3 * s.quantile(0.95):.1f}", f"{it.mean():.2f}",
                f"{(status == ok).sum()}/{len(df)}"]  # fmt: skip

    def ratio(prefix: str) -> list[str]:
        s, c = df[f"{prefix}_s"], df.casadi_s
        return [f"{s.median() / c.median():.2f}", f"{s.quantile(0.95) / c.quantile(0.95):.2f}", "", ""]

    summary = pd.DataFrame(
        {
            "": ["median latency [ms]", "95th percentile [ms]", "mean iterations", "optimal"],
            "pyomo_robocop (load_solutions=False)": column("ours", "optimal"),
            "pyomo_robocop (loaded)": column("loaded", "optimal"),
            "CasADi 3.x (its Ipopt)": column("casadi", "Solve_Succeeded"),
            "held / CasADi": ratio("ours"),
            "loaded / CasADi": ratio("loaded"),
        }
    )
    text = (
        f"# Cart-pole MPC re-solve latency (benchmarks/mpc_latency.py)\n\n{len(df)} re-solves, 40 elements, "
        f"{args.duration} s of MuJoCo time; ours two ways (two resolvers: load_solutions=False, whose plan the "
        f"plant follows, and loading each solution into the model) and CasADi interleaved at the same states; "
        f"machine {os.cpu_count()} CPUs, load average at the end {os.getloadavg()[0]:.2f}. Objectives agree to "
        f"{rel:.1e} (max relative difference); loop wall time {wall:.1f} s (all three), real-time factor "
        f"of ours (load_solutions=False) alone {args.duration / df.ours_s.sum():.2f}.\n\n"
        f"{md_table(summary, index=False)}\n"
    )
    print(text)
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "mpc_latency.md").write_text(text)
    df.to_csv(RESULTS / "mpc_latency.csv", index=False)


if __name__ == "__main__":
    main()
