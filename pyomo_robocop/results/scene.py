"""Pictures of a scene of polytopes (a user class with ``get_objects_info``): a plot of the paths and a GIF.

Planar scenes: the outlines are the (x, y) rows of the vertex matrices; the moving objects follow the
solution's states, the static ones are drawn once.  matplotlib is imported when a picture is drawn.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from pyomo_robocop.problem import object_vertices, read_objects_info
from pyomo_robocop.results.figures import pyplot


def scene_vertices(problem: Any, states: np.ndarray) -> list[list[np.ndarray]]:
    """Per object, the float (3, n) vertices at each row of ``states`` (n_d columns; xdot, y, u are zeros)."""
    n, _, counts = read_objects_info(problem)
    n_a, n_u = (int(v) for v in problem.get_info()[1:3])
    out = []
    for ind in range(n):
        frames = []
        for f, x in enumerate(np.asarray(states, dtype=float)):
            verts = object_vertices(
                problem, ind, counts[ind], x, np.zeros(len(x)), np.zeros(n_a), np.zeros(n_u), f"row {f}"
            )
            frames.append(np.asarray(verts, dtype=float))
        out.append(frames)
    return out


def _outline(V: np.ndarray) -> np.ndarray:
    """Closed outline of a planar convex vertex set (vertices sorted by angle around the centroid)."""
    P = np.asarray(V, dtype=float)[:2]
    c = P.mean(axis=1, keepdims=True)
    order = np.argsort(np.arctan2(P[1] - c[1], P[0] - c[0]))
    P = P[:, order]
    return np.hstack([P, P[:, :1]])


def _states(res: Any) -> np.ndarray:
    return res.states.filter(regex=r"^x\d+$").to_numpy()


def plot_scene(problem: Any, res: Any, path: Path, title: str, moving: Sequence[int], every: int = 3) -> Path:
    """Write a PNG of the scene: the path of every ``moving`` object's centre (its first two states) with its
    outline every ``every`` points, the static objects filled grey.  ``res``: a
    :class:`~pyomo_robocop.results.Result`.  Returns ``path``."""
    plt = pyplot(path)  # pictures go to files
    states = _states(res)
    frames = scene_vertices(problem, states)
    fig, ax = plt.subplots(figsize=(6, 6))
    for ind, per_obj in enumerate(frames):
        if ind in moving:
            for f, V in enumerate(per_obj):
                if f % every == 0 or f == len(per_obj) - 1:
                    o = _outline(V)
                    ax.plot(o[0], o[1], color="tab:blue", lw=0.6, alpha=0.6)
            ax.plot(states[:, 0], states[:, 1], color="tab:red", lw=1.5, label="path of the centre")
        else:
            o = _outline(per_obj[0])
            ax.fill(o[0], o[1], color="0.6", alpha=0.8)
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    ax.set_title(title)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def animate_scene(problem: Any, res: Any, path: Path, moving: Sequence[int], fps: int = 12) -> Path:
    """Write a GIF of the ``moving`` objects along the solution ``res`` (matplotlib's PillowWriter), one frame
    per point, the time in the title.  Returns ``path``."""
    plt = pyplot(path)  # pictures go to files
    from matplotlib.animation import FuncAnimation, PillowWriter

    states = _states(res)
    times = res.states.index.to_numpy()
    frames = scene_vertices(problem, states)
    fig, ax = plt.subplots(figsize=(5, 5))
    everything = np.hstack([V[:2] for per_obj in frames for V in per_obj])
    pad = 0.2 * (everything.max(axis=1) - everything.min(axis=1)).max()
    ax.set_xlim(everything[0].min() - pad, everything[0].max() + pad)
    ax.set_ylim(everything[1].min() - pad, everything[1].max() + pad)
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    for ind, per_obj in enumerate(frames):
        if ind not in moving:
            o = _outline(per_obj[0])
            ax.fill(o[0], o[1], color="0.6", alpha=0.8)
    (trail,) = ax.plot([], [], color="tab:red", lw=1)
    shapes = {ind: ax.fill([], [], color="tab:blue", alpha=0.7)[0] for ind in moving}
    label = ax.set_title("")

    def draw(f):
        trail.set_data(states[: f + 1, 0], states[: f + 1, 1])
        for ind in moving:
            shapes[ind].set_xy(_outline(frames[ind][f]).T)
        label.set_text(f"t = {times[f]:.1f}")
        return [trail, label, *shapes.values()]

    anim = FuncAnimation(fig, draw, frames=len(states), blit=False)
    path.parent.mkdir(parents=True, exist_ok=True)
    anim.save(path, writer=PillowWriter(fps=fps))
    plt.close(fig)
    return path
