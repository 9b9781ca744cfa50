"""The complementarity pairs of a solved transcription as a table and a plot (``Result.complementarity``).

One row per declared pair and collocation point (pairs are placed there, spec §1.5): the pair's label
``"a ⊥ b"`` in the problem's names, the two sides *as the relaxation sees them* — each measured from the bound
its ``get_complementarity_info`` flag names (``y − lb`` for flag 0, ``ub − y`` for flag 1) — their product and
their minimum.  At an exact solution ``min`` is 0 at every row; ``product`` is what the relaxations bound by δ.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pyomo_robocop.errors import RobocopError
from pyomo_robocop.results.figures import finish, pyplot

COLUMNS = ["pair", "a", "b", "product", "min", "element", "point"]


class NoPairsError(RobocopError, ValueError):
    """A complementarity view asked of a result without pairs."""


@dataclass(frozen=True)
class PairLayout:
    """Where a transcription's pairs are (what :func:`pairs_table` needs besides the values; no model in it):
    ``pairs`` (first, flag1, second, flag2) as the problem declares them, the algebraic variables' declared
    bounds ``lower``/``upper`` at each collocation point (rows), and the points' ``times``, ``element``, ``k``."""

    pairs: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
    lower: np.ndarray
    upper: np.ndarray
    times: np.ndarray
    element: np.ndarray
    k: np.ndarray


def pair_layout(tr: Any) -> PairLayout | None:
    """The :class:`PairLayout` of ``tr`` (a transcription); None without pairs."""
    pairs = tr.data.complementarity
    if pairs is None or not len(pairs[0]):
        return None
    col0 = 2 * tr.sizes.n_d  # y's first column in the [x, xdot, y, u] bounds
    colloc = tr.collocation_points
    element = np.array([pt.element for pt in colloc], dtype=np.int64)
    return PairLayout(
        tuple(np.asarray(part) for part in pairs),
        np.asarray(tr.data.lb, dtype=float)[element, col0:],
        np.asarray(tr.data.ub, dtype=float)[element, col0:],
        np.array([tr.collocation_time(pt) for pt in colloc], dtype=float),
        element,
        np.array([pt.k for pt in colloc], dtype=np.int64),
    )


def pairs_table(layout: PairLayout, names: dict[str, list[str]], y: np.ndarray) -> pd.DataFrame:
    """The pairs as a long table indexed by time, from the algebraic variables' values ``y`` (one row per
    collocation point): per point, one row per pair, its sides measured from the bounds their flags name."""
    first, flag1, second, flag2 = layout.pairs
    y_names = names["y"]
    labels = [f"{y_names[i]} ⊥ {y_names[j]}" for i, j in zip(first, second)]
    labels = [f"{label} #{n}" if labels.count(label) > 1 else label for n, label in enumerate(labels)]

    def side(index: np.ndarray, flag: np.ndarray) -> np.ndarray:
        return np.where(flag != 0, layout.upper[:, index] - y[:, index], y[:, index] - layout.lower[:, index])

    a, b = side(first, flag1).reshape(-1), side(second, flag2).reshape(-1)
    n = len(labels)
    data = {
        "pair": np.tile(np.array(labels, dtype=object), len(layout.times)),
        "a": a,
        "b": b,
        "product": a * b,
        "min": np.minimum(a, b),
        "element": np.repeat(layout.element, n),
        "point": np.repeat(layout.k, n),
    }
    return pd.DataFrame(data, columns=COLUMNS, index=pd.Index(np.repeat(layout.times, n), name="time"))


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
