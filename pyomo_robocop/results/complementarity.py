"""The complementarity pairs of a solved transcription as a table and a plot (``Result.complementarity``).

One row per declared pair and collocation point (pairs are placed there, spec §1.5): the pair's label
``"a ⊥ b"`` in the problem's names, the two sides *as the relaxation sees them* — each measured from the bound
its ``get_complementarity_info`` flag names (``y − lb`` for flag 0, ``ub − y`` for flag 1) — their product and
their minimum.  At an exact solution ``min`` is 0 at every row; ``product`` is what the relaxations bound by δ.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyomo.environ as pe

from pyomo_robocop.errors import RobocopError
from pyomo_robocop.results.figures import finish, pyplot

COLUMNS = ["pair", "a", "b", "product", "min", "element", "point"]


class NoPairsError(RobocopError, ValueError):
    """A complementarity view asked of a result without pairs."""


def complementarity_frame(tr: Any, names: dict[str, list[str]]) -> pd.DataFrame | None:
    """The pairs of ``tr`` (a solved transcription) as a long table indexed by time; None without pairs."""
    pairs = tr.data.complementarity
    if pairs is None or not len(pairs[0]):
        return None
    first, flag1, second, flag2 = pairs
    y_names = names["y"]
    labels = [f"{y_names[i]} ⊥ {y_names[j]}" for i, j in zip(first, second)]
    labels = [f"{label} #{n}" if labels.count(label) > 1 else label for n, label in enumerate(labels)]
    col0 = 2 * tr.sizes.n_d  # y's first column in the [x, xdot, y, u] bounds
    rows, times = [], []
    for pt in tr.collocation_points:
        y = [float(pe.value(v, exception=False)) for v in tr.point_vars(pt)[2]]
        lb, ub = tr.data.lb[pt.element, col0:], tr.data.ub[pt.element, col0:]
        for label, i, fi, j, fj in zip(labels, first, flag1, second, flag2):
            a = ub[i] - y[i] if fi else y[i] - lb[i]
            b = ub[j] - y[j] if fj else y[j] - lb[j]
            rows.append((label, a, b, a * b, min(a, b), pt.element, pt.k))
            times.append(tr.collocation_time(pt))
    df = pd.DataFrame(rows, columns=COLUMNS, index=pd.Index(np.asarray(times, dtype=float), name="time"))
    return df.astype({"a": float, "b": float, "product": float, "min": float, "element": int, "point": int})


def plot_complementarity(table: pd.DataFrame | None, path: str | Path | None = None, title: str | None = None):
    """One panel per pair: both sides against time, and |a·b| on a log axis beside them. Returns the figure."""
    if table is None:
        raise NoPairsError("this result has no complementarity pairs to plot")
    plt = pyplot(path)
    labels = list(dict.fromkeys(table["pair"]))
    fig, axes = plt.subplots(len(labels), 1, sharex=True, figsize=(8, 2.2 + 1.8 * len(labels)), squeeze=False)
    for ax, label in zip(axes[:, 0], labels):
        rows = table[table["pair"] == label]
        a_name, b_name = label.split(" #")[0].split(" ⊥ ")
        ax.plot(rows.index, rows["a"], label=a_name)
        ax.plot(rows.index, rows["b"], label=b_name)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        twin = ax.twinx()
        twin.semilogy(rows.index, np.maximum(rows["product"].abs(), 1e-16), "k:", lw=1, label="|a·b|")
        twin.set_ylabel("|a·b|", fontsize="small")
        handles = ax.get_legend_handles_labels()[0] + twin.get_legend_handles_labels()[0]
        ax.legend(handles=handles, loc="best", fontsize="small")
    axes[-1, 0].set_xlabel("time")
    return finish(fig, path, f"{title + ': ' if title else ''}complementarity pairs")
