"""Pendulum swing-up through a learned model: a small tanh network trained on a simulated pendulum.

The physics is that of ``examples/pendulum.py`` (spec §6.1): I ω̇ = τ - m g l sin θ - b ω with the
reference's I = m g l².  We simulate it (RK4, random torques), record (θ, ω, τ) → ω̇, and fit a
network ω̇ ≈ NN(sin θ, cos θ, ω, τ) with one tanh hidden layer of ``WIDTH`` units — in plain numpy (Adam on
the mean squared error, fixed seed, a few seconds).  The swing-up is then the pendulum problem with the
second ODE row replaced by the network (``pyomo_robocop.learned.network_expressions``: compiled to C as an AMPL
imported function with exact derivatives when a C compiler is available, else Pyomo expressions that the ASL
differentiates exactly; ``--expressions`` forces the latter), solved with the same settings (Radau K = 1,
tol 1e-6), and compared with the physics model's solution: objective and the largest trajectory difference.
The network's controls are also replayed on the true physics (RK4) to show where the learned plan really ends.

Run from the repository root: ``python examples/pendulum_nn.py [--width 16]``.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from pyomo_robocop.testing.learned_models import NeuralPendulum
from pyomo_robocop.testing.smooth import InvertedPendulum

WIDTH = 16
OUTPUT = Path(__file__).resolve().parent / "output"


_PENDULUM = InvertedPendulum()


def true_acceleration(theta, omega, tau, p: InvertedPendulum = _PENDULUM):
    return (tau - p.m * p.g * p.l * np.sin(theta) - p.b * omega) / p.I


def simulate_data(n_traj: int = 60, steps: int = 150, dt: float = 0.05, seed: int = 0):
    """States visited by the pendulum under random piecewise-constant torques in [-10, 10] (RK4) and the
    accelerations there: inputs (M, 3) = (θ, ω, τ), targets (M,)."""
    rng = np.random.default_rng(seed)
    rows = []
    for _ in range(n_traj):
        th, om = rng.uniform(-np.pi, np.pi), rng.uniform(-3, 3)
        tau = 0.0
        for k in range(steps):
            if k % 10 == 0:
                tau = rng.uniform(-10, 10)
            rows.append((th, om, tau))

            def f(s, tau=tau):
                return np.array([s[1], true_acceleration(s[0], s[1], tau)])

            s = np.array([th, om])
            k1 = f(s)
            k2 = f(s + 0.5 * dt * k1)
            k3 = f(s + 0.5 * dt * k2)
            k4 = f(s + dt * k3)
            th, om = s + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            om = float(np.clip(om, -10, 10))
    X = np.array(rows)
    return X, true_acceleration(X[:, 0], X[:, 1], X[:, 2])


def net_inputs(X: np.ndarray) -> np.ndarray:
    return np.c_[np.sin(X[:, 0]), np.cos(X[:, 0]), X[:, 1], X[:, 2]]


def train(width: int = WIDTH, epochs: int = 4000, seed: int = 0):
    """Fit the tanh network in numpy; returns (DenseNetwork, held-out RMSE of ω̇)."""
    from pyomo_robocop.learned import DenseNetwork

    X, y = simulate_data(seed=seed)
    F = net_inputs(X)
    rng = np.random.default_rng(seed + 1)
    order = rng.permutation(len(F))
    test, tr = order[:1000], order[1000:]
    shift, scale = F[tr].mean(0), F[tr].std(0)
    Z = (F - shift) / scale
    y_scale = float(y[tr].std())
    t = y / y_scale
    W1 = rng.normal(size=(width, 4)) / 2
    b1 = np.zeros(width)
    W2 = rng.normal(size=(1, width)) / math.sqrt(width)
    b2 = np.zeros(1)
    params = [W1, b1, W2, b2]
    m = [np.zeros_like(p) for p in params]
    v = [np.zeros_like(p) for p in params]
    lr, beta1, beta2 = 1e-2, 0.9, 0.999
    Zt, tt = Z[tr], t[tr]
    for it in range(1, epochs + 1):
        H = np.tanh(Zt @ W1.T + b1)
        out = H @ W2[0] + b2[0]
        r = out - tt
        g_out = 2 * r / len(r)
        gW2 = (g_out @ H)[None, :]
        gb2 = np.array([g_out.sum()])
        gH = np.outer(g_out, W2[0]) * (1 - H**2)
        gW1 = gH.T @ Zt
        gb1 = gH.sum(0)
        step = lr * (0.1 if it > 0.75 * epochs else 1.0)
        for p, g, mi, vi in zip(params, (gW1, gb1, gW2, gb2), m, v):
            mi *= beta1
            mi += (1 - beta1) * g
            vi *= beta2
            vi += (1 - beta2) * g**2
            p -= step * (mi / (1 - beta1**it)) / (np.sqrt(vi / (1 - beta2**it)) + 1e-8)
    net = DenseNetwork(
        [W1, W2], [b1, b2], ["tanh", "linear"], input_shift=shift, input_scale=scale, output_scale=[y_scale]
    )
    rmse = float(np.sqrt(np.mean((net.forward(F[test])[:, 0] - y[test]) ** 2)))
    return net, rmse


def replay(controls: np.ndarray, dt: float = 0.05, substeps: int = 20) -> np.ndarray:
    """The true pendulum under piecewise-constant ``controls`` (RK4): states at the element ends (T+1, 2)."""
    s = np.zeros(2)
    out = [s.copy()]
    h = dt / substeps
    for tau in controls:

        def f(z, tau=tau):
            return np.array([z[1], true_acceleration(z[0], z[1], tau)])

        for _ in range(substeps):
            k1 = f(s)
            k2 = f(s + 0.5 * h * k1)
            k3 = f(s + 0.5 * h * k2)
            k4 = f(s + h * k3)
            s = s + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(s.copy())
    return np.array(out)


def compare(width: int = WIDTH, plot: Path | None = None, compiled: bool | str = "auto") -> dict:
    """Solve both swing-ups; returns the numbers compared (and writes a plot when ``plot`` is given).
    ``compiled``: the network's route (``network_expressions``: compiled C, or ``False`` Pyomo expressions)."""
    import pyomo_robocop as prc

    net, rmse = train(width)
    phys = prc.solve(prc.transcribe(InvertedPendulum(), scheme="radau", ncp=1), {"tol": 1e-6})
    nn = prc.solve(prc.transcribe(NeuralPendulum(net, compiled), scheme="radau", ncp=1), {"tol": 1e-6})
    xs_p = phys.states[["x0", "x1"]].to_numpy()
    xs_n = nn.states[["x0", "x1"]].to_numpy()
    u_n = nn.controls["u0"].to_numpy()
    true_end = replay(u_n)[-1]
    out = {
        "width": width,
        "train_rmse": rmse,
        "status_physics": phys.status,
        "status_network": nn.status,
        "J_physics": phys.objective,
        "J_network": nn.objective,
        "iterations_physics": phys.iterations,
        "iterations_network": nn.iterations,
        "max_theta_difference": float(np.abs(xs_p[:, 0] - xs_n[:, 0]).max()),
        "max_omega_difference": float(np.abs(xs_p[:, 1] - xs_n[:, 1]).max()),
        "max_u_difference": float(np.abs(phys.controls["u0"].to_numpy() - u_n).max()),
        "final_network_plan": xs_n[-1],
        "final_true_replay": true_end,
        # the same replay for the physics model's controls: the upright pendulum is open-loop unstable, so
        # the discretisation error alone (implicit Euler vs RK4) makes a replay drift too
        "final_true_replay_physics": replay(phys.controls["u0"].to_numpy())[-1],
        "network": net,
        "results": (phys, nn),
    }
    if plot is not None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(3, 1, figsize=(7, 6), sharex=True)
        t = phys.states.index.to_numpy()
        for ax, col, name in ((axes[0], 0, "θ [rad]"), (axes[1], 1, "ω [rad/s]")):
            ax.plot(t, xs_p[:, col], label="physics model")
            ax.plot(t, xs_n[:, col], "--", label=f"tanh network ({width} units)")
            ax.set_ylabel(name)
        axes[2].step(phys.controls.index, phys.controls["u0"], where="post", label="physics")
        axes[2].step(nn.controls.index, u_n, "--", where="post", label="network")
        axes[2].set_ylabel("τ [N m]")
        axes[2].set_xlabel("time [s]")
        axes[0].legend()
        fig.suptitle("pendulum swing-up: physics model vs learned tanh network")
        fig.tight_layout()
        plot.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(plot, dpi=120)
        plt.close(fig)
    return out


def main(argv: Sequence[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--width", type=int, default=WIDTH)
    parser.add_argument("--plot", type=Path, default=OUTPUT / "pendulum_nn.png")
    parser.add_argument(
        "--expressions", action="store_true", help="the network as Pyomo expressions, not compiled"
    )
    args = parser.parse_args(argv)
    out = compare(args.width, args.plot, compiled=False if args.expressions else "auto")
    J_p, J_n = out["J_physics"], out["J_network"]
    print(f"network: 4 → {args.width} tanh → 1, held-out RMSE of ω̇ {out['train_rmse']:.2e} rad/s²")
    print(f"physics model: {out['status_physics']}, J = {J_p:.8g}, {out['iterations_physics']} iterations")
    print(f"tanh network:  {out['status_network']}, J = {J_n:.8g}, {out['iterations_network']} iterations")
    print(
        f"J difference {J_n - J_p:+.3e} (rel {abs(J_n / J_p - 1):.1e}); "
        f"max |Δθ| = {out['max_theta_difference']:.3e} rad, max |Δω| = {out['max_omega_difference']:.3e} rad/s, "
        f"max |Δτ| = {out['max_u_difference']:.3e} N m"
    )
    fmt = lambda v: np.array2string(v, precision=5)  # noqa: E731
    print(
        f"network plan ends at {fmt(out['final_network_plan'])}; its controls replayed on the true pendulum (RK4) "
        f"end at {fmt(out['final_true_replay'])}, the physics model's controls replayed the same way at "
        f"{fmt(out['final_true_replay_physics'])} (the upright position is open-loop unstable)"
    )
    print(f"plot written to {args.plot}")
    return out


if __name__ == "__main__":
    main()
