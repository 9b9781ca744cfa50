"""The two ends of every figure the package draws: pyplot with a file backend when the figure goes to a
file, and the save-and-close (or hand back) at the end."""

from __future__ import annotations

from pathlib import Path
from typing import Any


def pyplot(path: str | Path | None) -> Any:
    """``matplotlib.pyplot``; with a ``path`` the Agg backend unless one was chosen (no display needed)."""
    import matplotlib

    if path is not None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def finish(fig: Any, path: str | Path | None, title: str) -> Any:
    """Title, tight layout; saved as PNG at ``path`` (folders made) and closed, or returned open."""
    fig.suptitle(title)
    fig.tight_layout()
    if path is not None:
        import matplotlib.pyplot as plt

        Path(path).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=110)
        plt.close(fig)
    return fig
