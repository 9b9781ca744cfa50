"""benchmarks/round_two.py --quick on its one-shot part: the three small cases solve to CasADi's optimum on
both CasADi builds, and the table and runs are written."""

from __future__ import annotations

import runpy
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("casadi")

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"


def test_quick_one_shot_table(ipopt, tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(BENCHMARKS))  # the script imports its neighbours common.py, oneshot_phases.py
    bench = runpy.run_path(str(BENCHMARKS / "round_two.py"))
    runs = bench["main"](["--quick", "--parts", "oneshot", "--out", str(tmp_path)])
    assert (tmp_path / "round_two.md").exists() and (tmp_path / "round_two.csv").exists()
    assert set(runs["case"]) == {"pendulum N=100", "chain n=5", "arm"}
    assert set(runs["tool"]) == {"pyomo_robocop", "CasADi", "CasADi mapped"}
    assert (runs["status"] == "optimal").all()
    for _, case in runs.groupby("case"):  # one NLP: the same optimum and path on all three ways
        assert np.ptp(case["objective"]) <= 1e-9 * abs(case["objective"].iloc[0])
        assert case["iterations"].nunique() == 1
    arm = runs[runs["case"] == "arm"]
    assert arm["objective"].iloc[0] == pytest.approx(8.78902428, rel=1e-8)
