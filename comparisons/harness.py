"""Shared logic of the comparison notebooks: pyomo_robocop against CasADi on the same optimal-control problem.

A notebook states one problem twice: our example class (``examples/<system>.py``) solved with
``prc.transcribe`` + ``prc.solve``, and the same dynamics and running cost written with CasADi symbols,
transcribed here by :func:`build_casadi` and solved by CasADi's bundled Ipopt (``nlpsol('ipopt')``).

Both sides get the same NLP:

* Radau K = 1 direct collocation in the reference's layout (spec §2.2–§2.4): per element e the variables
  ``x[e,0]`` (free copy of the left state), ``x[e,1]``, ``xdot[e,1]``, ``u[e,1]``, then the final state
  ``xf``; rows: the DAE residuals at ``(x[e,1], xdot[e,1], u[e,1])``, ``-xdot[e,1] + (x[e,1] - x[e,0]) / h``
  and the continuity ``-x[e+1,0] + x[e,1]`` (``xf`` after the last element);
* the bounds, initial guess, initial condition and final bounds read from the *same* example class
  (``bounds(e)``, ``initialpoint(e)``, ``initialcondition()``, ``bounds_finaltime()``);
* the right-endpoint quadrature ``J = Σ_e h_e L(x[e,1], u[e,1])`` (Radau K = 1's weight is 1);
* the same Ipopt options (tol, mu_strategy, max_iter, linear_solver = mumps).  Ipopt's printing differs:
  ours runs at the default print level because its log is where status and timings are read from, CasADi's
  at ``print_level 0`` with its own timers (``record_time``).

Timings (seconds, ``time.perf_counter`` wall clock unless stated):

* ``total`` — time to solution after imports: problem object + model build + transcription + ``.nl`` write +
  solve + read back (pyomo_robocop: ``transcribe`` + ``solve`` down to the Result's DataFrames; CasADi:
  symbols, graph, ``nlpsol`` construction (its AD), the solver call and the solution as DataFrames);
* ``ipopt`` — Ipopt's own CPU time including function evaluations (ours: the two "Total CPU secs" lines of
  Ipopt's log; CasADi: ``stats()['t_proc_total']``); ``function_evaluations`` — the part spent in NLP
  function evaluations (ours: Ipopt's log line, i.e. ASL; CasADi: the sum of its ``t_proc_nlp_*`` timers);
* ``split`` — the phases of ``total`` per tool (build, discretise, solve_total, outside_ipopt, result …).

Runs of the two tools are interleaved (ours, CasADi, ours, …) so machine noise hits both alike; the first
``warmup`` pair is reported as "first run" and left out of mean ± std.
"""

from __future__ import annotations

import os
import re
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "comparisons" / "results"

INFINITE = 1e19  # Ipopt's nlp_upper_bound_inf: |b| >= 1e19 is no bound
TOOLS = ("pyomo_robocop", "CasADi")
ENV_REPEATS, ENV_WARMUP, ENV_OUT = "ROBOCOP_COMPARE_REPEATS", "ROBOCOP_COMPARE_WARMUP", "ROBOCOP_COMPARE_OUT"


def settings_from_env(repeats: int = 5, warmup: int = 1, out: Path | str = RESULTS) -> tuple[int, int, Path]:
    """(repeats, warmup, output folder) from ``ROBOCOP_COMPARE_REPEATS`` / ``_WARMUP`` / ``_OUT``, or defaults."""
    return (
        int(os.environ.get(ENV_REPEATS, repeats)),
        int(os.environ.get(ENV_WARMUP, warmup)),
        Path(os.environ.get(ENV_OUT, out)),
    )


@dataclass
class Run:
    """One solve by one tool: outcome, timings (s) and the trajectory.

    ``states`` is indexed by time (the initial time, then each element's end), columns ``x0 …``;
    ``controls`` by the collocation times, columns ``u0 …``.
    """

    tool: str
    status: str
    objective: float
    iterations: int
    total: float
    ipopt: float
    function_evaluations: float
    split: dict[str, float]
    final_state: np.ndarray
    states: pd.DataFrame
    controls: pd.DataFrame


# -- pyomo_robocop ------------------------------------------------------------------------------------------
def run_robocop(factory: Callable[[], Any], options: dict[str, Any], executable: Any = None) -> Run:
    """Build, transcribe (Radau K = 1, direct layout) and solve ``factory()`` with pyomo_robocop."""
    import pyomo_robocop as prc

    exe = executable or prc.find_ipopt()
    if exe.version >= (3, 14):  # 3.14 prints its time without the function evaluations only with this
        options = {"timing_statistics": "yes", **options}
    start = time.perf_counter()
    tr = prc.transcribe(factory(), scheme="radau", ncp=1)
    res = prc.solve(tr, options=options, executable=exe)
    total = time.perf_counter() - start
    t = res.timing
    ipopt = t.get("ipopt_cpu", np.nan) + t.get("function_evaluations", np.nan)
    split = {
        "build": t["build"],
        "discretise": t["discretise"],
        "solve_total": t["solve_total"],
        # .nl write + process start + ASL setup + .sol read + load: what Pyomo's route adds to Ipopt
        "outside_ipopt": t["solve_total"] - ipopt,
        "result": total - t["build"] - t["discretise"] - t["solve_total"],
    }
    return Run(
        TOOLS[0],
        res.status,
        res.objective,
        res.iterations,
        total,
        ipopt,
        t.get("function_evaluations", np.nan),
        split,
        res.final_state,
        res.states.filter(regex=r"^x\d+$"),
        res.controls.filter(regex=r"^u\d+$"),
    )


def nl_sizes(factory: Callable[[], Any]) -> tuple[int, int]:
    """(variables, constraints) Ipopt optimises on our route: the ``.nl`` file's counts (after Pyomo drops
    fixed variables) minus the variables with equal bounds, which Ipopt removes (``make_parameter``)."""
    import pyomo.environ as pe

    import pyomo_robocop as prc

    tr = prc.transcribe(factory(), scheme="radau", ncp=1)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "model.nl"
        tr.model.write(str(path), format="nl")
        header = path.read_text().splitlines()[1]
    n, m = (int(v) for v in header.split()[:2])
    pinned = sum(
        1 for v in tr.model.component_data_objects(pe.Var) if not v.fixed and v.lb is not None and v.lb == v.ub
    )
    return n - pinned, m


# -- CasADi --------------------------------------------------------------------------------------------------
@dataclass
class CasadiNLP:
    """The NLP of :func:`build_casadi`: ``solver`` (an nlpsol), start point and bounds as numpy arrays, and
    the index arrays of the states ``x_index`` (n_d, T+1) and controls ``u_index`` (n_u, T) inside ``w``."""

    solver: Any
    w0: np.ndarray
    lbw: np.ndarray
    ubw: np.ndarray
    n_g: int
    times: np.ndarray
    x_index: np.ndarray
    u_index: np.ndarray


def _box(values: Sequence[float]) -> np.ndarray:
    arr = np.asarray(values, dtype=float).reshape(-1)
    return np.where(arr >= INFINITE, np.inf, np.where(arr <= -INFINITE, -np.inf, arr))


def casadi_options(options: dict[str, Any]) -> dict[str, Any]:
    """nlpsol options for the shared Ipopt ``options``: silent Ipopt, CasADi's timers on."""
    return {"ipopt": {**options, "print_level": 0, "sb": "yes"}, "print_time": False, "record_time": True}


def build_casadi(
    problem: Any,
    residual: Callable,
    running_cost: Callable,
    options: dict[str, Any],
    symbolic: str = "SX",
    rows: str = "grouped",
    terminal_cost: Callable | None = None,
    build: bool = True,
) -> CasadiNLP:
    """Radau K = 1 collocation of ``problem`` in the reference's layout, as a CasADi nlpsol.

    ``residual(x, xdot, u)`` returns the n_d implicit ODE residuals (a CasADi column), ``running_cost(x, u)``
    the running-cost density L; bounds, guess and initial/final conditions come from ``problem`` (a
    PyRoboCOP-style class without algebraic variables or parameters).  ``symbolic``: ``"SX"`` (scalar
    graph, CasADi's fastest for problems this size) or ``"MX"`` (the style of CasADi's own
    direct-collocation example: MX decision variables calling SX functions).  ``rows``: ``"grouped"`` (all
    DAE residuals, then all derivative relations, then all continuity rows — the row order of the ``.nl``
    our route writes, where Pyomo puts the nonlinear rows first) or ``"element"`` (the reference's
    interleaving per element); ``terminal_cost(xf)``: a Mayer term at the final state (default none);
    ``build=False``: the bounds, guess and index arrays only (``solver`` None; :func:`build_casadi_mapped`).
    Variables are always in the reference's per-element order.  The order is
    not cosmetic: it changes MUMPS's pivoting and so Ipopt's path — on the acrobot some row/variable orders
    (and spellings of the same dynamics) lead from the zero guess to a worse local optimum, J = 101.12,
    instead of our J = 62.5233.
    """
    if rows not in ("grouped", "element"):
        raise ValueError(f"rows={rows!r}: use 'grouped' or 'element'")
    import casadi as ca

    n_d, n_a, n_u, n_p, _, T, times, *_ = problem.get_info()
    if n_a or n_p:
        raise ValueError(f"build_casadi handles ODEs only; the problem has n_a = {n_a}, n_p = {n_p}")
    times = np.asarray(times, dtype=float)
    h = np.diff(times)
    # the problem's functions as SX Functions, called on the decision variables (inlined for SX)
    xs, dxs, us = ca.SX.sym("x", n_d), ca.SX.sym("xdot", n_d), ca.SX.sym("u", n_u)
    f_res = ca.Function("residual", [xs, dxs, us], [ca.vertcat(residual(xs, dxs, us))])
    f_cost = ca.Function("running_cost", [xs, us], [running_cost(xs, us)])
    S = getattr(ca, symbolic)
    count = T if build else 0
    X0 = [S.sym(f"x_{e}_0", n_d) for e in range(count)]
    X1 = [S.sym(f"x_{e}_1", n_d) for e in range(count)]
    DX = [S.sym(f"xdot_{e}_1", n_d) for e in range(count)]
    U = [S.sym(f"u_{e}_1", n_u) for e in range(count)]
    XF = S.sym("x_f", n_d)

    w, lbw, ubw, w0, cost = [], [], [], [], 0
    dae, deriv, cont = [], [], []
    x_init = _box(problem.initialcondition())
    for e in range(T):
        lb, ub = (_box(b) for b in problem.bounds(e))
        gx, gdx, _, gu = (np.asarray(v, dtype=float).reshape(-1) for v in problem.initialpoint(e))
        # x[0,0] fixed to the initial condition, later copies x[e,0] free (Radau: continuity ties them)
        lbw += [x_init if e == 0 else np.full(n_d, -np.inf), lb[:n_d], lb[n_d : 2 * n_d], lb[2 * n_d :]]
        ubw += [x_init if e == 0 else np.full(n_d, np.inf), ub[:n_d], ub[n_d : 2 * n_d], ub[2 * n_d :]]
        w0 += [gx, gx, gdx, gu]
        if not build:
            continue
        w += [X0[e], X1[e], DX[e], U[e]]
        nxt = XF if e == T - 1 else X0[e + 1]
        dae.append(f_res(X1[e], DX[e], U[e]))
        deriv.append(-DX[e] + (X1[e] - X0[e]) / float(h[e]))
        cont.append(-nxt + X1[e])
        cost = cost + float(h[e]) * f_cost(X1[e], U[e])
    lb, ub = (_box(b)[:n_d] for b in problem.bounds(T))
    if hasattr(problem, "bounds_finaltime"):
        lb, ub = (_box(b) for b in problem.bounds_finaltime())
    if terminal_cost is not None:
        cost = cost + terminal_cost(XF)
    w.append(XF)
    lbw.append(lb)
    ubw.append(ub)
    w0.append(np.asarray(problem.initialpoint(T)[0], dtype=float).reshape(-1))

    solver, n_g = None, 3 * n_d * T
    if build:
        g = dae + deriv + cont if rows == "grouped" else [r for e in range(T) for r in (dae[e], deriv[e], cont[e])]
        g_all = ca.vertcat(*g)
        nlp = {"x": ca.vertcat(*w), "f": cost, "g": g_all}
        solver, n_g = ca.nlpsol("robocop_compare", "ipopt", nlp, casadi_options(options)), int(g_all.shape[0])
    block = 2 * n_d + n_d + n_u  # x[e,0], x[e,1], xdot[e,1], u[e,1]
    starts = block * np.arange(T)
    x_index = np.column_stack([starts[:1] + np.arange(n_d)] + [s + n_d + np.arange(n_d) for s in starts])
    u_index = np.column_stack([s + 3 * n_d + np.arange(n_u) for s in starts])
    return CasadiNLP(
        solver,
        np.concatenate(w0),
        np.concatenate(lbw),
        np.concatenate(ubw),
        n_g,
        times,
        x_index,
        u_index.reshape(n_u, T),
    )


def build_casadi_mapped(
    problem: Any, residual: Callable, running_cost: Callable, options: dict[str, Any], rows: str = "grouped"
) -> CasadiNLP:
    """The NLP of :func:`build_casadi` (same variables, rows and order, ``rows="grouped"``) built the fast way a
    CasADi user would write it: the decision variables as one SX matrix (a column per element), the residual and
    running cost as Functions ``map``-ped over the elements, so the graph is built without a Python loop per
    element (only the bounds and guess still are).  The stricter baseline for the time to solution."""
    import casadi as ca

    if rows != "grouped":
        raise ValueError("build_casadi_mapped writes the grouped row order only")
    plain = build_casadi(problem, residual, running_cost, options, build=False)
    n_d, _, n_u, _, _, T, times, *_ = problem.get_info()
    h = np.diff(np.asarray(times, dtype=float))
    xs, dxs, us = ca.SX.sym("x", n_d), ca.SX.sym("xdot", n_d), ca.SX.sym("u", n_u)
    f_res = ca.Function("residual", [xs, dxs, us], [ca.vertcat(residual(xs, dxs, us))])
    f_cost = ca.Function("running_cost", [xs, us], [running_cost(xs, us)])
    W, XF = ca.SX.sym("w", 3 * n_d + n_u, T), ca.SX.sym("x_f", n_d)
    X0, X1, DX, U = W[:n_d, :], W[n_d : 2 * n_d, :], W[2 * n_d : 3 * n_d, :], W[3 * n_d :, :]
    dae = f_res.map(T)(X1, DX, U)
    deriv = -DX + (X1 - X0) / ca.repmat(ca.DM(h).T, n_d, 1)
    cont = -ca.horzcat(X0[:, 1:], XF) + X1
    cost = ca.dot(ca.DM(h), f_cost.map(T)(X1, U).T)
    g = ca.vertcat(ca.vec(dae), ca.vec(deriv), ca.vec(cont))
    nlp = {"x": ca.vertcat(ca.vec(W), XF), "f": cost, "g": g}
    plain.solver = ca.nlpsol("robocop_compare", "ipopt", nlp, casadi_options(options))
    return plain


_CASADI_STATUS = {"Solve_Succeeded": "optimal", "Solved_To_Acceptable_Level": "acceptable"}


def run_casadi(
    factory: Callable[[], Any],
    residual: Callable,
    running_cost: Callable,
    options: dict[str, Any],
    builder: Callable | None = None,
    **build: str,
) -> Run:
    """Build :func:`build_casadi`'s NLP for ``factory()`` (``build``: its ``symbolic``, ``rows``; ``builder``:
    another function of the same arguments, e.g. :func:`build_casadi_mapped`), solve it with CasADi's Ipopt,
    read it back."""
    start = time.perf_counter()
    nlp = (builder or build_casadi)(factory(), residual, running_cost, options, **build)
    built = time.perf_counter()
    sol = nlp.solver(x0=nlp.w0, lbx=nlp.lbw, ubx=nlp.ubw, lbg=0.0, ubg=0.0)
    solved = time.perf_counter()
    w = sol["x"].full().ravel()
    objective = float(sol["f"])
    states = pd.DataFrame(
        w[nlp.x_index].T,
        index=pd.Index(nlp.times, name="time"),
        columns=[f"x{i}" for i in range(len(nlp.x_index))],
    )
    controls = pd.DataFrame(
        w[nlp.u_index].T,
        index=pd.Index(nlp.times[1:], name="time"),
        columns=[f"u{i}" for i in range(len(nlp.u_index))],
    )
    total = time.perf_counter() - start
    stats = nlp.solver.stats()
    fe = sum(v for k, v in stats.items() if k.startswith("t_proc_nlp_"))
    split = {
        "build": built - start,  # symbols, graph and nlpsol construction (its AD happens here)
        "solve_call": solved - built,
        "outside_ipopt": solved - built - stats["t_proc_total"],
        "result": total - (solved - start),
    }
    status = _CASADI_STATUS.get(stats["return_status"], stats["return_status"])
    return Run(
        TOOLS[1],
        status,
        objective,
        int(stats["iter_count"]),
        total,
        float(stats["t_proc_total"]),
        float(fe),
        split,
        states.iloc[-1].to_numpy(),
        states,
        controls,
    )


def casadi_sizes(factory: Callable[[], Any], residual: Callable, running_cost: Callable) -> tuple[int, int]:
    """(variables, constraints) Ipopt optimises on CasADi's route: those with equal bounds removed."""
    nlp = build_casadi(factory(), residual, running_cost, {})
    return len(nlp.w0) - int(np.sum(nlp.lbw == nlp.ubw)), nlp.n_g


# -- the comparison ------------------------------------------------------------------------------------------
def _mean_std(values: Sequence[float]) -> tuple[float, float]:
    arr = np.asarray(values, dtype=float)
    return float(arr.mean()), float(arr.std(ddof=1)) if len(arr) > 1 else 0.0


@dataclass
class Comparison:
    """All runs of both tools on one system, and what the notebooks show and save."""

    system: str
    runs: list[Run]
    warmup: int
    sizes: dict[str, tuple[int, int]] = field(default_factory=dict)

    def timed(self, tool: str) -> list[Run]:
        """The runs of ``tool`` that count for mean ± std (after the warm-up)."""
        return [r for r in self.runs if r.tool == tool][self.warmup :]

    def first(self, tool: str) -> Run:
        return next(r for r in self.runs if r.tool == tool)

    def runs_frame(self) -> pd.DataFrame:
        """One row per run: tool, repeat index (negative = warm-up), outcome, timings and split."""
        rows = []
        for tool in TOOLS:
            for i, r in enumerate(r for r in self.runs if r.tool == tool):
                rows.append(
                    {
                        "system": self.system,
                        "tool": tool,
                        "repeat": i - self.warmup,
                        "status": r.status,
                        "objective": r.objective,
                        "iterations": r.iterations,
                        "total_s": r.total,
                        "ipopt_s": r.ipopt,
                        "function_evaluations_s": r.function_evaluations,
                        **{f"split_{k}_s": v for k, v in r.split.items()},
                    }
                )
        return pd.DataFrame(rows)

    def summary(self) -> pd.DataFrame:
        """One row per tool plus a ratio row (pyomo_robocop / CasADi): sizes, cost, iterations, mean and std
        of each timing, the first run's total, the split means and the final state ``xf0 …``."""
        rows = []
        for tool in TOOLS:
            runs, first = self.timed(tool), self.first(tool)
            n, m = self.sizes.get(tool, (np.nan, np.nan))
            row = {
                "system": self.system,
                "tool": tool,
                "n_ipopt": n,
                "m_ipopt": m,
                "status": runs[-1].status,
                "objective": runs[-1].objective,
                "iterations": runs[-1].iterations,
                "repeats": len(runs),
            }
            for key in ("total", "ipopt", "function_evaluations"):
                row[f"{key}_s_mean"], row[f"{key}_s_std"] = _mean_std([getattr(r, key) for r in runs])
            row["total_first_s"] = first.total
            for key, per in _per_iteration(runs).items():
                row[f"{key}_ms_per_iteration"] = float(np.mean(per))
            for key in runs[0].split:
                row[f"split_{key}_s"] = float(np.mean([r.split[key] for r in runs]))
            row.update({f"xf{i}": v for i, v in enumerate(runs[-1].final_state)})
            rows.append(row)
        ours, theirs = self.timed(TOOLS[0]), self.timed(TOOLS[1])
        ratio = {"system": self.system, "tool": "ratio"}
        for key in ("total", "ipopt", "function_evaluations"):
            # paired ratios: run i of ours against run i of CasADi (they ran back to back)
            pairs = [getattr(a, key) / getattr(b, key) for a, b in zip(ours, theirs)]
            ratio[f"{key}_s_mean"], ratio[f"{key}_s_std"] = _mean_std(pairs)
        their_per = _per_iteration(theirs)
        for key, per in _per_iteration(ours).items():
            ratio[f"{key}_ms_per_iteration"] = float(np.mean(per)) / float(np.mean(their_per[key]))
        ratio["total_first_s"] = self.first(TOOLS[0]).total / self.first(TOOLS[1]).total
        ratio["objective"] = ours[-1].objective / theirs[-1].objective
        done = ours[-1].iterations and theirs[-1].iterations  # None where Ipopt stopped with an error
        ratio["iterations"] = ours[-1].iterations / theirs[-1].iterations if done else np.nan
        rows.append(ratio)
        return pd.DataFrame(rows)

    def table(self) -> str:
        """The paper's columns plus time to solution, as a markdown table."""
        return markdown_table(self.summary())

    def per_iteration_table(self) -> str:
        """Ipopt's own time and the function evaluations per Ipopt iteration, per tool (ms), as markdown."""
        return markdown_per_iteration(self.summary())

    def split_table(self) -> str:
        """Mean time of each phase of the time to solution, per tool, as a markdown table (s)."""
        return markdown_split(self.summary())

    def max_final_state_difference(self) -> float:
        """max |xf(pyomo_robocop) − xf(CasADi)| over the state components."""
        return float(np.max(np.abs(self.runs[0].final_state - self.runs[1].final_state)))

    def plot(self, path: Path | str | None = None):
        """States and controls of both tools overlaid (ours solid, CasADi dashed); saved to ``path`` if given."""
        import matplotlib.pyplot as plt

        ours, theirs = self.first(TOOLS[0]), self.first(TOOLS[1])
        fig, axes = plt.subplots(2, 1, sharex=True, figsize=(9, 6.5))
        for ax, attr in zip(axes, ("states", "controls")):
            a, b = getattr(ours, attr), getattr(theirs, attr)
            for i, col in enumerate(a.columns):
                colour = f"C{i % 10}"
                ax.plot(a.index, a[col], color=colour, lw=2.2, alpha=0.6, label=f"{col} pyomo_robocop")
                ax.plot(b.index, b[col], color=colour, lw=1.0, ls="--", label=f"{col} CasADi")
            ax.set_ylabel(attr)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7, ncol=4 if len(a.columns) > 4 else 2, loc="best")
        axes[-1].set_xlabel("time [s]")
        fig.suptitle(
            f"{self.system}: J = {ours.objective:.8g} (pyomo_robocop), {theirs.objective:.8g} (CasADi)",
            fontsize=10,
        )
        fig.tight_layout()
        if path is not None:
            fig.savefig(path, dpi=110)
        return fig

    def save(self, out: Path | str = RESULTS) -> Path:
        """Write ``<system>.csv`` (summary), ``<system>_runs.csv`` and ``<system>.png`` into ``out``."""
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        self.summary().to_csv(out / f"{self.system}.csv", index=False)
        self.runs_frame().to_csv(out / f"{self.system}_runs.csv", index=False)
        self.plot(out / f"{self.system}.png")
        return out / f"{self.system}.csv"


def compare(
    system: str,
    factory: Callable[[], Any],
    residual: Callable,
    running_cost: Callable,
    options: dict[str, Any],
    repeats: int = 5,
    warmup: int = 1,
    symbolic: str = "SX",
    rows: str = "grouped",
    executable: Any = None,
    our_options: dict[str, Any] | None = None,
) -> Comparison:
    """Solve ``factory()`` ``warmup + repeats`` times with each tool, interleaved; returns a :class:`Comparison`.

    ``options``: the Ipopt options both tools get (``linear_solver`` defaults to mumps); ``symbolic``,
    ``rows``: see :func:`build_casadi`; ``executable``: the ipopt executable for our route (default: the one
    :func:`pyomo_robocop.find_ipopt` picks); ``our_options``: added for our route only (an executable-specific
    workaround, e.g. the acrobot's MUMPS ordering on Ipopt 3.14).
    """
    options = {"linear_solver": "mumps", **options}
    ours = {**options, **(our_options or {})}
    runs = []
    for _ in range(warmup + repeats):
        runs.append(run_robocop(factory, ours, executable))
        runs.append(run_casadi(factory, residual, running_cost, options, symbolic=symbolic, rows=rows))
    sizes = {TOOLS[0]: nl_sizes(factory), TOOLS[1]: casadi_sizes(factory, residual, running_cost)}
    return Comparison(system, runs, warmup, sizes)


def _per_iteration(runs: Sequence[Run]) -> dict[str, list[float]]:
    """Per run, in ms per Ipopt iteration: Ipopt's own time (its CPU time without the function evaluations)
    and the function evaluations.  Unlike the totals these do not depend on how many iterations the path
    took, which on a nonconvex problem can change with rounding (the acrobot: 247 … 361 for one NLP).
    A run without an iteration count (Ipopt stopped with an error) gives NaN."""

    def per(seconds: float, run: Run) -> float:
        return 1e3 * seconds / run.iterations if run.iterations else np.nan

    return {
        "ipopt_own": [per(r.ipopt - r.function_evaluations, r) for r in runs],
        "function_evaluations": [per(r.function_evaluations, r) for r in runs],
    }


# -- tables across systems ------------------------------------------------------------------------------------
def _pm(mean: float, std: float, digits: int = 3) -> str:
    return f"{mean:.{digits}f} ± {std:.{digits}f}"


def _count(value: Any) -> str:
    """An integer count as text; "–" where there is none (a failed run's iterations, unknown sizes)."""
    return "–" if value is None or pd.isna(value) else str(int(value))


def markdown_table(summary: pd.DataFrame) -> str:
    """The paper's table (Ipopt time, function-evaluation time, problem size, cost, iterations) plus time to
    solution and the first run, for the rows of one or more :meth:`Comparison.summary` frames."""
    head = (
        "| system | tool | Ipopt time [s] | func. eval. time [s] | n / m (Ipopt) | cost | iterations "
        "| time to solution [s] | first run [s] |"
    )
    lines = [head, "|---|---|---:|---:|---:|---:|---:|---:|---:|"]
    for _, r in summary.iterrows():
        times = [_pm(r[f"{k}_s_mean"], r[f"{k}_s_std"]) for k in ("ipopt", "function_evaluations", "total")]
        if r["tool"] == "ratio":  # times as ×, cost as relative difference, iterations as ×
            times = [re.sub(r"^(\S+) ±", r"\1× ±", t) for t in times]
            size, cost = "", f"{r['objective'] - 1:+.1e} rel."
            iters, first = f"{r['iterations']:.2f}×", f"{r['total_first_s']:.2f}×"
        else:
            size = f"{_count(r['n_ipopt'])} / {_count(r['m_ipopt'])}"
            cost, iters, first = f"{r['objective']:.8f}", _count(r["iterations"]), f"{r['total_first_s']:.3f}"
        lines.append(
            f"| {r['system']} | {r['tool']} | {times[0]} | {times[1]} | {size} | {cost} | {iters} "
            f"| {times[2]} | {first} |"
        )
    return "\n".join(lines)


def markdown_per_iteration(summary: pd.DataFrame) -> str:
    """Ipopt's own time and the function-evaluation time per Ipopt iteration (ms, mean over the timed runs)
    and their ratios, for the rows of one or more :meth:`Comparison.summary` frames."""
    lines = [
        "| system | tool | iterations | Ipopt w/o func. eval. [ms/iteration] | func. eval. [ms/iteration] |",
        "|---|---|---:|---:|---:|",
    ]
    for _, r in summary.iterrows():
        own, fe = r["ipopt_own_ms_per_iteration"], r["function_evaluations_ms_per_iteration"]
        if r["tool"] == "ratio":
            cells = [f"{r['iterations']:.2f}×", f"{own:.2f}×", f"{fe:.2f}×"]
        else:
            cells = [_count(r["iterations"]), f"{own:.3f}", f"{fe:.3f}"]
        lines.append(f"| {r['system']} | {r['tool']} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


# phases of Run.split in reading order; outside_ipopt is the part of solve_total / solve_call not spent in Ipopt
PHASES = ("build", "discretise", "solve_total", "solve_call", "outside_ipopt", "result")


def markdown_split(summary: pd.DataFrame) -> str:
    """Mean time (s) and share of the time to solution of each phase (``split_*`` columns), per system and tool;
    ``outside_ipopt`` is a part of ``solve_total`` (ours) / ``solve_call`` (CasADi), not a further phase."""
    lines = ["| system | tool | phase | mean [s] | share of total |", "|---|---|---|---:|---:|"]
    for _, r in summary[summary["tool"] != "ratio"].iterrows():
        for phase in PHASES:
            col = f"split_{phase}_s"
            if col not in summary.columns or pd.isna(r[col]):
                continue
            lines.append(
                f"| {r['system']} | {r['tool']} | {phase} | {r[col]:.4f} | {r[col] / r['total_s_mean']:.0%} |"
            )
    return "\n".join(lines)


# -- running the notebooks -------------------------------------------------------------------------------------
KERNEL = "robocop-compare"


def execute_notebook(
    path: Path | str, env: dict[str, str] | None = None, timeout: int = 1800, save_to: Path | str | None = None
) -> Any:
    """Execute the notebook at ``path`` (working directory: its folder) in a kernel of *this* interpreter.

    ``env`` is added to the kernel's environment (e.g. ``{ENV_REPEATS: "1"}``); the executed notebook is
    written to ``save_to`` when given.  Returns the executed ``nbformat`` notebook; raises nbclient's
    ``CellExecutionError`` when a cell fails.
    """
    import json

    import nbclient
    import nbformat
    from jupyter_client import KernelManager
    from jupyter_client.kernelspec import KernelSpecManager

    path = Path(path)
    nb = nbformat.read(path, as_version=4)
    with tempfile.TemporaryDirectory() as kernels:
        spec = Path(kernels) / KERNEL
        spec.mkdir()
        argv = [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"]
        (spec / "kernel.json").write_text(json.dumps({"argv": argv, "display_name": KERNEL, "language": "python"}))
        km = KernelManager(kernel_name=KERNEL, kernel_spec_manager=KernelSpecManager(kernel_dirs=[kernels]))
        client = nbclient.NotebookClient(
            nb, km=km, timeout=timeout, resources={"metadata": {"path": str(path.parent)}}
        )
        # the inline backend even under `make` (which exports MPLBACKEND=Agg), so the plots land in the notebook
        inline = {"MPLBACKEND": "module://matplotlib_inline.backend_inline"}
        client.execute(env={**os.environ, **inline, **(env or {})})
    if save_to is not None:
        nbformat.write(nb, str(save_to))
    return nb
