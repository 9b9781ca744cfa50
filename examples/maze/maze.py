"""Circular maze with a learned one-step model (spec §6.12 style): steer the marble to a gate of each ring.

The dynamics are the GP one-step model fitted by ``train.py`` on data from our simulator
(``simulator.py``) and shipped as ``gp_ring<r>.npz``; the GP posterior mean enters the Pyomo model through
``pyomo_robocop.learned.gp_expression``: compiled to C as an AMPL imported function with exact first and
second derivatives when a C compiler is available (``--expressions``: as Pyomo expressions, which the ASL
differentiates exactly too, only slower).

    x = (θ, θ̇, β, β̇, γ, γ̇),  u = (u_β, u_γ) ∈ [-0.1, 0.1]² rad,  h = 1/30 s,  T = 90 steps (3 s)
    β⁺, β̇⁺, γ⁺, γ̇⁺  linear servo map;  a = GP(θ̇, sin θ, cos θ, β̄, γ̄)  (β̄ = (β + β⁺)/2, mid-step angle)
    θ̇⁺ = θ̇ + h a,  θ⁺ = θ + h (θ̇ + θ̇⁺)/2
    explicit Euler: x_{t+1} = x_t + h·(F(x_t, u_t) - x_t)/h  (= F; the reference divides by 0.033 instead)
    L = (θ - θ*)² + 0.1 θ̇² + Σ_i 0.2² (cosh((u_i/0.1)/0.2) - 1)

Rings and tasks as the reference: ring 1: θ 0 → π/4, ring 2: π/4 → 0, ring 3: 0 → π/4, ring 4: π/4 → 0.
The plan is then checked where it matters: the optimised controls are applied open loop to the simulator
and the distance of the marble to the gate is reported (and whether the gate captured it).

Run from anywhere: ``python examples/maze/maze.py [--rings 1 2 3 4]``; plots go to ``examples/output/``.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from simulator import simulate  # noqa: E402

from pyomo_robocop.testing.learned_models import RINGS, H, MazeGP  # noqa: E402

OUTPUT = HERE.parent / "output"
BIG = 1e30


def predict_numpy(problem: MazeGP, x0, controls) -> np.ndarray:
    """Roll the learned model forward in numpy (for checks): states (T+1, 6)."""
    xs = [np.asarray(x0, dtype=float)]
    gp = problem.gp
    for u in controls:
        x = xs[-1]
        nxt = []
        for axis in range(2):
            c = problem.servo[axis]
            v = np.array([x[2 + 2 * axis], x[3 + 2 * axis], u[axis]])
            nxt += [c[0] @ v, c[1] @ v]
        acc = gp.predict([x[1], math.sin(x[0]), math.cos(x[0]), 0.5 * (x[2] + nxt[0]), 0.5 * (x[4] + nxt[2])])
        om = x[1] + H * acc
        xs.append(np.array([x[0] + 0.5 * H * (x[1] + om), om, *nxt]))
    return np.array(xs)


@dataclass
class RingSolution:
    ring: int
    result: object
    planned: np.ndarray  # (T+1, 6) states of the optimised plan (learned model)
    controls: np.ndarray  # (T, 2)
    open_loop: object  # simulator Rollout with the optimised controls
    build_seconds: float

    @property
    def final_gate_error(self) -> float:
        """|θ_T - gate| in the simulator (rad)."""
        return abs(self.open_loop.states[-1, 0] - RINGS[self.ring].gate)

    @property
    def planned_gate_error(self) -> float:
        return abs(self.planned[-1, 0] - RINGS[self.ring].gate)


def solve_ring(ring: int, T: int = 90, options: dict | None = None, compiled: bool | str = "auto") -> RingSolution:
    """Optimise ring ``ring`` with the learned model (the GP compiled or as expressions: ``compiled`` as
    ``gp_expression`` takes it), then apply the controls to the simulator."""
    import pyomo_robocop as prc

    problem = MazeGP(ring, T, folder=HERE, compiled=compiled)
    t0 = time.perf_counter()
    tr = prc.transcribe(problem, scheme="explicit", ncp=1)
    build = time.perf_counter() - t0
    res = prc.solve(tr, {"tol": 1e-6, **(options or {})})
    planned = res.states[[f"x{i}" for i in range(6)]].to_numpy(dtype=float)
    controls = res.controls[["u0", "u1"]].to_numpy(dtype=float)
    rollout = simulate(problem.initialcondition(), controls, ring)
    return RingSolution(ring, res, planned, controls, rollout, build)


def plot_maze(solutions: list[RingSolution], path: Path | None = None):
    """Maze schematic: rings, gates (green), barriers (black), the plan (red circles) and the open-loop
    simulation (blue line) per ring — like the paper's figure."""
    import matplotlib

    if path is not None:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 6))
    phi = np.linspace(0, 2 * np.pi, 400)
    for r, ring in RINGS.items():
        ax.plot(ring.radius * np.cos(phi), ring.radius * np.sin(phi), color="0.8", lw=8, zorder=0)
        g = np.linspace(ring.gate - ring.gate_half_width, ring.gate + ring.gate_half_width, 20)
        ax.plot(ring.radius * np.cos(g), ring.radius * np.sin(g), color="tab:green", lw=8, alpha=0.6, zorder=1)
        w = ring.barrier
        ax.plot(
            [0.9 * ring.radius * np.cos(w), 1.1 * ring.radius * np.cos(w)],
            [0.9 * ring.radius * np.sin(w), 1.1 * ring.radius * np.sin(w)],
            "k",
            lw=2,
        )
        ax.text(ring.radius * np.cos(-0.35), ring.radius * np.sin(-0.35), f"{r}", fontsize=9)
    for k, sol in enumerate(solutions):
        R = RINGS[sol.ring].radius
        th = sol.planned[:, 0]
        ax.plot(
            R * np.cos(th),
            R * np.sin(th),
            "o",
            mfc="none",
            mec="red",
            ms=5,
            label="plan (GP model)" if k == 0 else None,
        )
        ts = sol.open_loop.states[:, 0]
        ax.plot(
            R * np.cos(ts),
            R * np.sin(ts),
            "-",
            color="tab:blue",
            lw=1.5,
            label="simulator, open loop" if k == 0 else None,
        )
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("marble trajectories per ring (gates green, barriers black)")
    ax.legend(loc="lower left", fontsize=8)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=130)
    return fig


def plot_controls(solutions: list[RingSolution], path: Path | None = None):
    import matplotlib

    if path is not None:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(
        len(solutions), 1, figsize=(7, 1.8 * len(solutions) + 0.5), sharex=True, squeeze=False
    )
    for ax, sol in zip(axes[:, 0], solutions):
        t = H * np.arange(len(sol.controls))
        ax.step(t, sol.controls[:, 0], where="post", label="u_β")
        ax.step(t, sol.controls[:, 1], where="post", label="u_γ")
        ax.set_ylabel(f"ring {sol.ring} [rad]")
        ax.set_ylim(-0.105, 0.105)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(loc="upper right", fontsize=8)
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle("optimal control sequences per ring")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=130)
    return fig


def main(argv: Sequence[str] | None = None) -> list[RingSolution]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rings", type=int, nargs="+", default=[1, 2, 3, 4])
    parser.add_argument("--plot-dir", type=Path, default=OUTPUT)
    parser.add_argument("--expressions", action="store_true", help="the GP as Pyomo expressions, not compiled")
    args = parser.parse_args(argv)
    solutions = []
    for ring in args.rings:
        sol = solve_ring(ring, compiled=False if args.expressions else "auto")
        res, ol = sol.result, sol.open_loop
        cap = "never" if ol.captured_at is None else f"at step {ol.captured_at} (t = {ol.captured_at * H:.2f} s)"
        print(
            f"ring {ring}: {res.status}, J = {res.objective:.6g}, {res.iterations} iterations, build "
            f"{sol.build_seconds:.1f} s, solve {res.timing.get('solve_total', math.nan):.1f} s; "
            f"u_0 = {np.array2string(sol.controls[0], precision=4)}\n"
            f"   plan: final θ = {sol.planned[-1, 0]:.4f} (gate {RINGS[ring].gate:.4f}, "
            f"error {sol.planned_gate_error:.4f} rad)\n"
            f"   open loop in the simulator: final θ = {ol.states[-1, 0]:.4f}, "
            f"error {sol.final_gate_error:.4f} rad ({sol.final_gate_error * RINGS[ring].radius * 1000:.1f} mm), "
            f"closest {ol.min_gate_distance:.4f} rad; "
            f"gate half-width {RINGS[ring].gate_half_width} rad; captured {cap}"
        )
        solutions.append(sol)
    args.plot_dir.mkdir(parents=True, exist_ok=True)
    plot_maze(solutions, args.plot_dir / "maze_trajectories.png")
    plot_controls(solutions, args.plot_dir / "maze_controls.png")
    print(f"plots written to {args.plot_dir / 'maze_trajectories.png'} and {args.plot_dir / 'maze_controls.png'}")
    return solutions


if __name__ == "__main__":
    main()
