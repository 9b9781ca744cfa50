"""Model-predictive control: re-solve a horizon from each measured state, apply its first control, repeat.

:func:`run_mpc` closes the loop between a :class:`~pyomo_robocop.solve.resolver.Resolver` (one transcribed
model, re-solved after its initial state changes — nothing rebuilt, the ``.nl`` only re-valued) and a plant
(:class:`~pyomo_robocop.control.plant.MujocoPlant`, or any object with ``reset(x)``, ``step(u, duration)``
and ``state()``).  At each sample ``t_k = k·Δ``:

1. the plant's state is measured and set as the horizon's initial state (``on_step(k, t, resolver, plant)``
   may first change anything else: a reference, a bound, a disturbance);
2. the horizon is re-solved, warm-started from the last good plan shifted to now (``shift=True``:
   :meth:`Resolver.shift` when the last solve is that plan, else through its Result; else from the previous
   solution as it is, with its multipliers), within ``time_budget`` seconds when given (the loop reads
   the Results only: for a problem without pairs they stay out of the model, ``load_solutions=False``, and the
   model holds the last one when the loop ends);
3. the plan's first control is applied for Δ (zero-order hold; Δ a whole number of the horizon's elements,
   each element's control in turn).  A plant whose input is not the problem's control takes
   ``command(plan, offset, h)``: its input for the plan's element from ``offset`` to ``offset + h`` (e.g. a
   pusher's velocity implied by a plan of contact forces); the trajectory still records the plan's controls.

**Fallback.**  A solve that does not end ``optimal`` (or runs out of its budget: status ``time_limit``) is not
used: the *previous* plan continues — its control at the current time offset (held at its last control past
its horizon) — and the step is counted as a fallback, with the solve's status and message in the record.
The first solve, from ``x0``, has no budget (there is no plan to fall back on) and must end ``optimal``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pyomo_robocop.errors import LOGGER, RobocopError
from pyomo_robocop.results import Result
from pyomo_robocop.results.figures import finish, pyplot
from pyomo_robocop.solve.resolver import Resolver

_LOG = LOGGER.getChild("mpc")


class MpcError(RobocopError, RuntimeError):
    """The loop cannot start or continue (e.g. the first plan failed); the message says why."""


@dataclass
class MpcResult:
    """A closed-loop run.  ``trajectory``: index ``time`` (plant time at each sample and the end), the states
    (names of the problem) and the control applied from that sample on (``u:<name>``; NaN on the last row);
    ``solves``: one row per re-solve — ``time``, ``status``, ``iterations``, ``latency`` (wall seconds of the
    solve), ``objective``, ``fallback`` (the previous plan was applied), ``message``; ``fallbacks`` their count;
    ``wall`` the loop's wall time; ``first_plan`` the Result of the solve from ``x0``."""

    trajectory: pd.DataFrame
    solves: pd.DataFrame
    fallbacks: int
    wall: float
    first_plan: Result
    names: dict[str, list[str]] = field(default_factory=dict)

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall second of the loop (> 1: faster than real time)."""
        return float(self.trajectory.index[-1] - self.trajectory.index[0]) / self.wall

    def latency(self, quantile: float = 0.5) -> float:
        return float(self.solves["latency"].quantile(quantile))

    def plot(self, path: str | Path | None = None, title: str | None = None):
        """States, applied controls and per-solve latency against time (PNG at ``path`` when given)."""
        plt = pyplot(path)
        fig, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 7.5))
        for name in self.names["x"]:
            axes[0].plot(self.trajectory.index, self.trajectory[name], label=name)
        for name in self.names["u"]:
            axes[1].step(self.trajectory.index, self.trajectory[f"u:{name}"], where="post", label=name)
        solves = self.solves
        axes[2].plot(solves["time"], 1e3 * solves["latency"], ".", label="re-solve latency")
        fell = solves[solves["fallback"]]
        axes[2].plot(fell["time"], 1e3 * fell["latency"], "rx", label=f"fallback ({len(fell)})")
        for ax, label in zip(axes, ("states", "controls", "latency [ms]")):
            ax.set_ylabel(label)
            ax.grid(True, alpha=0.3)
            ax.legend(loc="best", fontsize="small")
        axes[2].set_xlabel("time [s]")
        return finish(
            fig, path, f"{title + ': ' if title else ''}MPC, {len(solves)} solves, {self.fallbacks} fallbacks"
        )


def run_mpc(
    controller: Any,
    plant: Any,
    x0: Any,
    duration: float,
    *,
    sample_time: float | None = None,
    time_budget: float | None = None,
    shift: bool = True,
    on_step: Callable[[int, float, Resolver, Any], None] | None = None,
    command: Callable[[Result, float, float], Any] | None = None,
) -> MpcResult:
    """Run the loop (module docstring) for ``duration`` seconds of plant time from the state ``x0``.

    ``controller``: a :class:`Resolver` (e.g. ``ocp.solver()``) or an object with ``solver()`` returning one
    (an :class:`~pyomo_robocop.OCP`).  ``sample_time`` Δ defaults to the horizon's first element width."""
    resolver = controller if isinstance(controller, Resolver) else controller.solver()
    tr = resolver.transcription
    widths = np.diff(tr.data.times)
    if not np.allclose(widths, widths[0], rtol=1e-9):
        raise MpcError("run_mpc needs a horizon of equal elements (the plan is shifted by whole elements)")
    h = float(widths[0])
    delta = h if sample_time is None else float(sample_time)
    per_sample = int(round(delta / h))
    if per_sample < 1 or abs(per_sample * h - delta) > 1e-9 * h or duration <= 0:
        raise MpcError(f"sample_time {delta} must be a whole number of elements of {h} s (and duration > 0)")
    names = tr.data.names
    x = plant.reset(x0)
    first = plan = _first_plan(resolver, x)
    start, rows, solves, t, fallbacks, k, plan_time = time.perf_counter(), [], [], 0.0, 0, 0, 0.0
    last_ok = True
    while t < duration - 1e-9:
        if k > 0:
            if on_step is not None:
                on_step(k, t, resolver, plant)
                x = plant.state()  # measured after whatever the hook did (a push, ...)
            resolver.set_initial_state(x)
            moved = shift and last_ok and not resolver.pairs  # the last solve is the plan: moved where it is
            guess = shifted(plan, t - plan_time) if shift and not moved else None  # the last good plan
            began = time.perf_counter()
            if moved:
                resolver.shift(round((t - plan_time) / h))
            # the loop reads only the Results: the solution stays out of the model (Resolver.load_solution)
            res = resolver.solve(initial_guess=guess, time_limit=time_budget, load_solutions=resolver.pairs)
            latency = time.perf_counter() - began
            ok = last_ok = res.status == "optimal"
            if ok:
                plan, plan_time = res, t
            else:
                fallbacks += 1
                _LOG.info("t = %.3f s: %s (%s); the previous plan continues", t, res.status, res.message)
            solves.append((t, res.status, res.iterations, latency, res.objective, not ok, res.message))
        controls = [plan_control(plan, t - plan_time + j * h, names["u"], h) for j in range(per_sample)]
        rows.append((t, *x, *controls[0]))
        for j, u in enumerate(controls):
            x = plant.step(u if command is None else command(plan, t - plan_time + j * h, h), h)
        t, k = t + delta, k + 1
    rows.append((t, *x, *[np.nan] * len(names["u"])))
    resolver.load_solution()  # the model holds the last solve's solution, as after any solve
    trajectory = pd.DataFrame(rows, columns=["time", *names["x"], *[f"u:{n}" for n in names["u"]]])
    columns = ["time", "status", "iterations", "latency", "objective", "fallback", "message"]
    return MpcResult(
        trajectory.set_index("time"),
        pd.DataFrame(solves, columns=columns),
        fallbacks,
        time.perf_counter() - start,
        first,
        {key: list(names[key]) for key in ("x", "u")},
    )


def _first_plan(resolver: Resolver, x: np.ndarray) -> Result:
    resolver.set_initial_state(x)
    plan = resolver.solve()
    if plan.status != "optimal":
        raise MpcError(
            f"the first plan, from x0 = {np.round(x, 6).tolist()}, failed: {plan.status} ({plan.message})"
        )
    return plan


def plan_control(plan: Result, offset: float, names: list[str], h: float) -> np.ndarray:
    """The plan's control ``offset`` seconds after its start (elements of ``h`` seconds): that of the element
    containing the offset (its first collocation point's), held at the last element's past the horizon."""
    controls = plan.controls
    elements = controls["element"].to_numpy()
    present, first_row = np.unique(elements, return_index=True)  # sorted elements, each one's first row
    wanted = min(max(int(np.floor(offset / h + 1e-9)), 0), int(present[-1]))
    i = int(np.searchsorted(present, wanted))
    if present[i] != wanted:  # every element of a plan has collocation points
        raise MpcError(f"the plan has no control for element {wanted}")
    return controls[names].to_numpy(dtype=float)[first_row[i]]


def shifted(plan: Result | None, by: float) -> Result | None:
    """``plan`` moved ``by`` seconds earlier (its frames re-indexed), as the start point of the next horizon;
    beyond its end the interpolation of ``initial_guess`` holds its last values.  Its multipliers stay as they
    were (on the same grid ``initial_guess`` carries them unshifted: measured on the cart-pole loop, that start
    took 4.0 Ipopt iterations on average against 4.7 from the unshifted solution)."""
    if plan is None:
        return None
    frames = {}
    for name in ("states", "derivatives", "algebraic", "controls"):
        df = getattr(plan, name).copy()
        df.index = pd.Index(df.index.to_numpy(dtype=float) - by, name="time")
        frames[name] = df
    return replace(plan, **frames)
