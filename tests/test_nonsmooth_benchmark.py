"""benchmarks/nonsmooth_nosnoc.py in its short form (the motor with friction on implicit Euler, both tools): the
two tools find the same trajectory, and ours with nosnoc's recipe takes nosnoc's number of solves.  Skipped, with
the reason, where nosnoc (the ``nonsmooth`` extra) is absent."""

from __future__ import annotations

import runpy
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip(
    "nosnoc", reason="the nosnoc comparison needs the nonsmooth extra: pip install -e '.[nonsmooth]'"
)

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"


def test_short_comparison_with_nosnoc(ipopt, tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(BENCHMARKS))  # the script imports its neighbour common.py
    bench = runpy.run_path(str(BENCHMARKS / "nonsmooth_nosnoc.py"))
    table = bench["main"](["--short", "--out", str(tmp_path)]).set_index("tool")
    assert (tmp_path / "nonsmooth_nosnoc_short.csv").exists()
    ours, theirs = table.loc["ours"], table.loc["nosnoc"]
    assert ours["residual"] <= 1e-6 and theirs["residual"] <= 1e-6
    # one trajectory: the same switches on the grid and the same re-simulated final state (nosnoc stops at 1e-6)
    assert ours["switches"] == theirs["switches"]
    assert ours["final-state error"] == pytest.approx(theirs["final-state error"], abs=1e-4)
    assert ours["J"] == pytest.approx(2.0 * theirs["J"], rel=1e-4)  # nosnoc's quadrature weight h/2 (docstring)
    assert np.isfinite(ours["time ratio ours/nosnoc"]) and ours["time ratio ours/nosnoc"] > 0
    # nosnoc's recipe restated (preset="nosnoc", its start point): its stopping rule and number of solves
    recipe = table.loc["ours (nosnoc recipe)"]
    assert recipe["status"] == "optimal" and recipe["residual"] <= 1e-6
    assert recipe["solves"] == theirs["solves"] == 7
    assert recipe["switches"] == theirs["switches"]
