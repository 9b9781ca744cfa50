"""Issue 17 item 7: PyRoboCOP class files loaded as they are (removed NumPy names for that file only, scipy
through the `pyrobocop` extra) and a zero-norm start survived by a nudged retry (tests/data/ holds the files,
written the way spec §1 and §8 describe PyRoboCOP's own)."""

from __future__ import annotations

import importlib.util
import logging
import math
import sys
import types
from pathlib import Path

import numpy as np
import pyomo.environ as pe
import pytest

import pyomo_robocop as prc
from pyomo_robocop.problem_files import (
    REMOVED_ALIASES,
    ProblemFileError,
    load_module,
    load_problem_file,
    numpy_for_files,
)
from pyomo_robocop.solve.ipopt import failed_at_start, run_ipopt

DATA = Path(__file__).resolve().parent / "data"


def test_the_file_sees_the_removed_names_and_numpy_does_not():
    before = {name: hasattr(np, name) for name in REMOVED_ALIASES}
    module = load_module(DATA / "pyrobocop_style_point.py")
    assert module.np.infty == math.inf and module.np.Infinity == math.inf and module.np.NINF == -math.inf
    assert module.np.zeros is np.zeros  # everything else is numpy's own
    assert {name: hasattr(np, name) for name in REMOVED_ALIASES} == before  # the global module untouched
    proxy = numpy_for_files()
    assert math.isnan(proxy.NaN) and "infty" in dir(proxy)


def test_load_problem_file_returns_the_class_and_says_what_is_ambiguous(tmp_path):
    cls = load_problem_file(DATA / "pyrobocop_style_point.py")
    assert cls.__name__ == "PointMassSpeedLimit"
    assert load_problem_file(DATA / "pyrobocop_style_point.py", "PointMassSpeedLimit").__name__ == cls.__name__
    with pytest.raises(ProblemFileError, match="no class 'Nope'"):
        load_problem_file(DATA / "pyrobocop_style_point.py", "Nope")
    two = tmp_path / "two.py"
    two.write_text(
        (DATA / "pyrobocop_style_point.py").read_text() + "\n\nclass Other(PointMassSpeedLimit):\n    pass\n"
    )
    with pytest.raises(ProblemFileError, match="2 classes"):
        load_problem_file(two)
    with pytest.raises(ProblemFileError, match="no such file"):
        load_problem_file(tmp_path / "missing.py")


def test_a_missing_scipy_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "scipy", None)  # as if scipy were not installed
    with pytest.raises(ProblemFileError, match=r"pyomo-robocop\[pyrobocop\]"):
        load_problem_file(DATA / "pyrobocop_style_scipy.py")


def test_a_file_that_imports_scipy_solves_once_scipy_is_there(ipopt, monkeypatch):
    if importlib.util.find_spec("scipy") is None:  # the suite's venv has no scipy: a stand-in module
        monkeypatch.setitem(sys.modules, "scipy", types.ModuleType("scipy"))
    cls = load_problem_file(DATA / "pyrobocop_style_scipy.py")
    res = prc.solve(prc.transcribe(cls(), scheme="radau", ncp=1))
    assert res.status == "optimal"
    # ½ Σ (x_k² + u_k²), x_k = x_{k-1} + ½ u_k, x0 = 1, two steps: u2 = -0.4 x1, u1 = -0.9 x1 → J = 18/29
    assert res.objective == pytest.approx(18 / 29, rel=1e-9)


def test_a_zero_norm_start_is_survived_by_a_nudged_retry(ipopt):
    """np.linalg.norm(v) with v = 0 at the guess: sqrt'(0) at the first evaluation; the nudged run converges.
    Measured J = 0.4355400697 (the continuous optimum, u linear in time, is 0.469; T = 20 Radau elements)."""
    cls = load_problem_file(DATA / "pyrobocop_style_point.py")
    res = prc.solve(prc.transcribe(cls(), scheme="radau", ncp=1))
    assert res.status == "optimal", res.message
    assert "failed at its first evaluation" in res.message and "nudged" in res.message
    assert res.objective == pytest.approx(0.4355400697, rel=1e-6)
    assert res.algebraic["y0"].max() <= 1.0 + 1e-8  # the speed limit
    assert res.final_state[:2] == pytest.approx([1.0, 0.5], abs=1e-8)


def test_failed_at_start_and_nudge_off(ipopt):
    m = pe.ConcreteModel()
    m.x = pe.Var(initialize=0.0)
    m.y = pe.Var(initialize=0.0)
    m.o = pe.Objective(expr=pe.sqrt(m.x**2 + m.y**2) + (m.x - 1) ** 2)
    run = run_ipopt(m, {"tol": 1e-8}, nudge=False)
    assert run.status == "error" and failed_at_start(run)
    m.x.set_value(0.0), m.y.set_value(0.0)
    run = run_ipopt(m, {"tol": 1e-8})
    assert run.status == "optimal" and "nudged" in run.message
    assert m.x.value == pytest.approx(0.5, abs=1e-6) and m.y.value == pytest.approx(0.0, abs=1e-6)


def test_the_mpcc_loop_survives_a_zero_norm_start(ipopt, caplog):
    """0 ≤ x1 ⊥ x2 ≥ 0, min (x1 - 1)² + (x2 - 1)² + ‖x‖ from x = 0: sqrt'(0) at the first evaluation of the first
    relaxed step; the nudged run goes on to (0.5, 0) or (0, 0.5), J = 0.25 + 1 + 0.5 = 1.75 (closed form)."""
    from pyomo.mpec import Complementarity, complements

    m = pe.ConcreteModel()
    m.x = pe.Var([1, 2], bounds=(0, None), initialize=0.0)
    m.f = pe.Objective(expr=(m.x[1] - 1) ** 2 + (m.x[2] - 1) ** 2 + pe.sqrt(m.x[1] ** 2 + m.x[2] ** 2))
    m.cc = Complementarity(expr=complements(m.x[1] >= 0, m.x[2] >= 0))
    with caplog.at_level(logging.WARNING, logger="pyomo_robocop.solve.ipopt"):
        out = prc.solve_mpcc(m, progress=False)
    assert out.status == "optimal", out.message
    assert out.objective == pytest.approx(1.75, abs=1e-7)
    nudged = [r for r in caplog.records if "failed at its first evaluation" in r.getMessage()]
    assert len(nudged) == 1 and out.trace.iloc[0]["status"] == "optimal"  # the first step, nudged once
