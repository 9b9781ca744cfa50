"""Re-solve latency inside the cart-pole MPC loop: pyomo_robocop's Resolver against CasADi re-solving the same
NLP warm-started from its previous solution, interleaved at the same measured states (issue 19).

The loop is ``examples/cartpole_mpc.py``'s: MuJoCo's cart-pole, the 40-element horizon of
``pyomo_robocop.testing.mpc_problems.cartpole_horizon`` (Radau K = 1, the reference's layout), one re-solve
per 0.05 s sample, swing-up from hanging and balance for ``--duration`` s.  At every sample the *same* measured
state goes to both tools, one after the other (the order alternates): ours is ``Resolver.set_initial_state`` +
``solve()`` (warm start with multipliers, ``.nl`` values rewritten, a new ipopt process); CasADi's the same NLP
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
    solver = ocp.solver(options=OPTIONS)
    cold, warm = casadi_side(ocp)
    plant = MujocoPlant(cartpole_mjcf(CartPole()), *cartpole_maps())
    x = plant.reset([0.0, 0.0, 0.0, 0.0])
    first = solver.solve()
    lbw, ubw = cold.lbw.copy(), cold.ubw.copy()
    sol = cold.solver(x0=cold.w0, lbx=lbw, ubx=ubw, lbg=0.0, ubg=0.0)
    rows, k, plan = [], 0, first
    start = time.perf_counter()
    while k * 0.05 < args.duration - 1e-9:
        if k:
            lbw[:4] = ubw[:4] = x
            sides = ("ours", "casadi") if k % 2 else ("casadi", "ours")
            for side in sides:
                t0 = time.perf_counter()
                if side == "ours":
                    solver.set_initial_state(x)
                    plan = solver.solve()
                    ours = (time.perf_counter() - t0, plan.iterations, plan.objective, plan.status)
                else:
                    sol = warm.solver(
                        x0=sol["x"], lam_x0=sol["lam_x"], lam_g0=sol["lam_g"], lbx=lbw, ubx=ubw, lbg=0.0, ubg=0.0
                    )
                    stats = warm.solver.stats()
                    theirs = (
                        time.perf_counter() - t0,
                        stats["iter_count"],
                        float(sol["f"]),
                        stats["return_status"],
                    )
            rows.append((k * 0.05, *ours, *theirs))
        u = plan.controls.groupby("element").head(1)["f"].iloc[0]
        x = plant.step([u], 0.05)
        k += 1
    wall = time.perf_counter() - start
    df = pd.DataFrame(
        rows,
        columns=[
            "time",
            "ours_s",
            "ours_it",
            "ours_J",
            "ours_status",
            "casadi_s",
            "casadi_it",
            "casadi_J",
            "casadi_status",
        ],
    )
    rel = (df.ours_J - df.casadi_J).abs() / df.casadi_J.abs()
    summary = pd.DataFrame(
        {
            "": ["median latency [ms]", "95th percentile [ms]", "mean iterations", "optimal"],
            "pyomo_robocop": [
                f"{1e3 * df.ours_s.median():.1f}",
                f"{1e3 * df.ours_s.quantile(0.95):.1f}",
                f"{df.ours_it.mean():.2f}",
                f"{(df.ours_status == 'optimal').sum()}/{len(df)}",
            ],
            "CasADi 3.x (its Ipopt)": [
                f"{1e3 * df.casadi_s.median():.1f}",
                f"{1e3 * df.casadi_s.quantile(0.95):.1f}",
                f"{df.casadi_it.mean():.2f}",
                f"{(df.casadi_status == 'Solve_Succeeded').sum()}/{len(df)}",
            ],
            "ours / CasADi": [
                f"{df.ours_s.median() / df.casadi_s.median():.2f}",
                f"{df.ours_s.quantile(0.95) / df.casadi_s.quantile(0.95):.2f}",
                "",
                "",
            ],
        }
    )
    text = (
        f"# Cart-pole MPC re-solve latency (benchmarks/mpc_latency.py)\n\n{len(df)} re-solves, 40 elements, "
        f"{args.duration} s of MuJoCo time, the two tools interleaved at the same states; machine "
        f"{os.cpu_count()} CPUs, load average at the end {os.getloadavg()[0]:.2f}. Objectives agree to "
        f"{rel.max():.1e} (max relative difference); loop wall time {wall:.1f} s (both tools), real-time factor "
        f"of ours alone {args.duration / df.ours_s.sum():.2f}.\n\n{md_table(summary, index=False)}\n"
    )
    print(text)
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "mpc_latency.md").write_text(text)
    df.to_csv(RESULTS / "mpc_latency.csv", index=False)


if __name__ == "__main__":
    main()
