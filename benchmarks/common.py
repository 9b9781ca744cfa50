"""Helpers shared by the benchmark scripts: ``from common import md_table, example, comparisons_harness``.

A script's own folder is on ``sys.path`` when it runs as ``python benchmarks/NAME.py``, so this module is
importable without any ``sys.path`` edit.  Problem classes come from :mod:`pyomo_robocop.testing`; the
examples and the comparison notebooks' ``harness.py`` are files, run here (``runpy``) rather than imported.
"""

from __future__ import annotations

import os
import runpy
from functools import cache
from pathlib import Path
from types import SimpleNamespace
from unittest import mock

import pandas as pd

import pyomo_robocop as prc
from pyomo_robocop.solve.executable import ENV_VAR, IpoptExecutable

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "comparisons" / "results"  # where every benchmark writes its tables and plots


def md_table(df: pd.DataFrame, index: bool = True) -> str:
    """A GitHub markdown table (pandas' to_markdown needs the optional tabulate package)."""
    frame = df.reset_index() if index else df
    head = "| " + " | ".join(map(str, frame.columns)) + " |"
    rule = "|" + "---|" * len(frame.columns)
    body = ["| " + " | ".join(map(str, row)) + " |" for row in frame.itertuples(index=False)]
    return "\n".join([head, rule, *body])


@cache
def _run(path: Path) -> SimpleNamespace:
    return SimpleNamespace(**runpy.run_path(str(path)))


def example(name: str) -> SimpleNamespace:
    """The namespace of ``examples/<name>.py`` run as a file (its ``main`` not called), e.g. its
    ``solve_default``/``solve_reference``; each script runs once per process."""
    return _run(ROOT / "examples" / f"{name}.py")


def comparisons_harness() -> SimpleNamespace:
    """The namespace of ``comparisons/harness.py`` (the notebooks' timing and CasADi helpers)."""
    return _run(ROOT / "comparisons" / "harness.py")


def ipopt_at(path: str | Path | None) -> IpoptExecutable:
    """The ipopt at ``path`` (or, for None, the one pyomo_robocop picks), probed for its version."""
    if path is None:
        return prc.find_ipopt()
    with mock.patch.dict(os.environ, {ENV_VAR: str(Path(path).resolve())}):
        return prc.find_ipopt()


def run_numbers(run) -> dict:
    """A ``comparisons/harness.py`` ``Run`` as a table row: status, objective, iterations, Ipopt's own seconds,
    its function evaluations and the time to solution."""
    return {
        "status": run.status,
        "objective": run.objective,
        "iterations": run.iterations,
        "ipopt_s": run.ipopt,
        "function_evaluations_s": run.function_evaluations,
        "total_s": run.total,
    }
