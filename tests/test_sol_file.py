"""The fast ``.sol`` reader (pyomo_robocop.solve.sol_file) loads exactly what Pyomo's reader + load_from load."""

from __future__ import annotations

import os
import shutil

import pyomo.environ as pe
import pytest

import pyomo_robocop as prc
from pyomo_robocop._pyomo_compat import load_sol_results
from pyomo_robocop.solve.nl_source import PyomoNlWriter, load_sol
from pyomo_robocop.solve.sol_file import load_sol_fast
from pyomo_robocop.solve.warm_start import declare_suffixes
from pyomo_robocop.testing.smooth import InvertedPendulum


def _bounded_model() -> pe.ConcreteModel:
    """A small NLP with active lower and upper bounds (nonzero zL and zU) and two rows."""
    m = pe.ConcreteModel()
    m.x = pe.Var(range(4), bounds=(-1.0, 1.0), initialize=0.3)
    m.y = pe.Var(initialize=2.0)
    m.c1 = pe.Constraint(expr=m.x[0] + m.x[1] ** 2 + m.y == 1.5)
    m.c2 = pe.Constraint(expr=m.x[2] - m.x[3] >= 0.25)
    m.obj = pe.Objective(expr=(m.x[0] - 3) ** 2 + (m.x[1] + 2) ** 2 + (m.x[2] - m.x[3] - 4) ** 2 + m.y**2)
    return m


def _state(model: pe.Block) -> tuple:
    values = [(v.name, v.value, v.stale) for v in model.component_data_objects(pe.Var)]
    suffixes = {
        s.local_name: sorted((k.name, val) for k, val in s.items()) for s in model.component_objects(pe.Suffix)
    }
    return values, suffixes


def _pyomo_load(model: pe.Block, path: str, nl) -> bool:
    from pyomo.core.base.suffix import active_import_suffix_generator
    from pyomo.opt import ReaderFactory, ResultsFormat, SolverResults

    names = [name for name, _ in active_import_suffix_generator(model)]
    results = ReaderFactory(ResultsFormat.sol)(path, res=SolverResults(), suffixes=names)
    if len(results.solution) == 0:
        return False
    results.solver.error_rc = 0
    load_sol_results(model, results, nl.symbols())
    return True


def _solved_files(model: pe.Block, tmp_path) -> tuple[str, object]:
    """Solve ``model`` keeping its files; returns the .sol path and the NlFile of a fresh write."""
    res = prc.run_ipopt(model, {"tol": 1e-8}, keepfiles=True)
    sol = str(tmp_path / "model.sol")
    shutil.copy(os.path.join(res.files, "model.sol"), sol)
    shutil.rmtree(res.files, ignore_errors=True)
    nl = PyomoNlWriter(model).write_nl(str(tmp_path / "again.nl"))
    return sol, nl


@pytest.mark.parametrize("case", ["bounded", "pendulum"])
@pytest.mark.parametrize("suffixes", [False, True])
def test_fast_reader_loads_what_pyomo_loads(case, suffixes, tmp_path):
    if case == "bounded":
        model = _bounded_model()
    else:
        model = prc.transcribe(InvertedPendulum(T=10), scheme="radau", ncp=1).model
    if suffixes:
        declare_suffixes(model)
    sol, nl = _solved_files(model, tmp_path)
    with open(sol) as fh:
        text = fh.read()
    for var in model.component_data_objects(pe.Var):  # a different point in the model before each load
        if not var.fixed:
            var.set_value(0.123, skip_validation=True)
    assert load_sol_fast(model, text, nl.variables, nl.file_rows()) is True
    fast = _state(model)
    for var in model.component_data_objects(pe.Var):
        if not var.fixed:
            var.set_value(0.123, skip_validation=True)
    assert _pyomo_load(model, sol, nl) is True
    assert fast == _state(model)
    if suffixes and case == "bounded":  # the case exercises every suffix
        assert len(model.dual) == 2 and len(model.ipopt_zL_out) >= 1 and len(model.ipopt_zU_out) >= 1


def test_fast_reader_leaves_other_suffixes_and_failures_to_the_rules(tmp_path):
    model = _bounded_model()
    sol, nl = _solved_files(model, tmp_path)
    text = open(sol).read()
    model.rc = pe.Suffix(direction=pe.Suffix.IMPORT)  # not one Ipopt writes: Pyomo's reader takes the file
    assert load_sol_fast(model, text, nl.variables, nl.file_rows()) is None
    model.del_component(model.rc)
    head, _, tail = text.rpartition("objno 0 ")
    code = tail.split()[0]
    failed = head + "objno 0 " + tail.replace(code, "500", 1)  # a failure: no point, as Pyomo's reader
    before = [v.value for v in model.component_data_objects(pe.Var)]
    assert load_sol_fast(model, failed, nl.variables, nl.file_rows()) is False
    assert before == [v.value for v in model.component_data_objects(pe.Var)]
    with pytest.raises(ValueError, match="variable values"):
        load_sol_fast(model, text, nl.variables[:-1], nl.file_rows())
    assert load_sol(model, sol, nl) is True
