"""The nl cache (pyomo_robocop.solve.nl_cache): the spliced ``.nl`` file is the writer's file, the δ loop
runs the same Ipopt solves with and without it, and anything but a change of values falls back.  (Its file route:
``live=False`` / ``persistent=False``; the persistent driver on the same cache: tests/test_persistent.py.)

"Same run" is asserted strictly: the cached file equals SolverFactory's file byte for byte, so per step
Ipopt's iteration counts and statuses must be equal and the objectives equal to 1e-10 relative (they come
out identical; the tolerance only allows for a last-digit difference in the ``.sol`` text).
"""

from __future__ import annotations

import stat

import pyomo.environ as pe
import pytest

from pyomo_robocop.solve.executable import IpoptExecutable
from pyomo_robocop.solve.ipopt import run_ipopt
from pyomo_robocop.solve.mpcc import solve_mpcc
from pyomo_robocop.solve.nl_cache import NlCache
from pyomo_robocop.solve.warm_start import carry_multipliers, declare_suffixes
from pyomo_robocop.testing.mpcc_problems import PROBLEMS
from pyomo_robocop.transform.complementarity import get_relaxation

IN_BOUNDS = ("scholtes", "scholtes_sum", "scholtes_equality")
OBJECTIVE_REL_TOL = 1e-10
TRACE_KEYS = ["kind", "delta", "status", "iterations"]


def relaxed(name: str, relaxation: str = "scholtes") -> pe.ConcreteModel:
    m = PROBLEMS[name].build()
    pe.TransformationFactory("robocop.complementarity").apply_to(m, relaxation=relaxation)
    declare_suffixes(m)
    return m


def solverfactory_text(m: pe.Block, tmp_path) -> str:
    """The file SolverFactory('ipopt') writes (its converter calls Block.write with no io_options)."""
    path = tmp_path / "solverfactory.nl"
    m.write(str(path), format="nl")
    return path.read_text()


def change_values(m: pe.Block, delta: float) -> None:
    """What a δ step changes: δ, the start point, the warm-start suffixes, (here also) one bound."""
    get_relaxation(m).delta.set_value(delta)
    for i, v in enumerate(m.component_data_objects(pe.Var)):
        v.set_value((v.value or 0.0) + 0.37 * (i + 1), skip_validation=True)
        m.ipopt_zL_in[v] = 0.5 + i
        m.ipopt_zU_in[v] = -0.25 * i
    for i, con in enumerate(m.component_data_objects(pe.Constraint, active=True)):
        m.dual[con] = 1.5 - i
    first = next(v for v in m.component_data_objects(pe.Var) if not v.fixed)
    first.setub(123.0 if first.ub is None else first.ub + 1.0)


@pytest.mark.parametrize("relaxation", IN_BOUNDS)
@pytest.mark.parametrize("name", sorted(PROBLEMS))
def test_cached_file_is_the_writers_file(name, relaxation, tmp_path, ipopt):
    m = relaxed(name, relaxation)
    cache = NlCache(m, ipopt, get_relaxation(m), live=False)
    cache.write(str(tmp_path / "first.nl"))
    assert cache.last_write == "full"
    for delta in (1e-3, 1e-9):
        change_values(m, delta)
        cache.write(str(tmp_path / "cached.nl"))
        assert cache.last_write == "cached", cache.last_reason
        assert (tmp_path / "cached.nl").read_text() == solverfactory_text(m, tmp_path)


def assert_same_run(cached, full):
    """Per step the same solve: kinds, δ, statuses, iterations equal; objectives to OBJECTIVE_REL_TOL."""
    assert cached.trace[TRACE_KEYS].equals(full.trace[TRACE_KEYS])
    for a, b in zip(cached.trace["objective"], full.trace["objective"]):
        assert a == pytest.approx(b, rel=OBJECTIVE_REL_TOL, abs=1e-300)
    assert (cached.status, cached.iterations) == (full.status, full.iterations)


@pytest.mark.parametrize(
    "name,relaxation",
    [
        ("qpec2_large", "scholtes"),
        ("bard3", "scholtes"),
        ("mcp_box", "scholtes"),
        ("ralph2", "scholtes"),
        ("dempe", "scholtes"),
        ("kth3", "scholtes_sum"),
        ("scholtes4", "scholtes_sum"),
        ("qpec2", "scholtes_equality"),
    ],
)
def test_cached_loop_runs_the_same_solves(name, relaxation, ipopt):
    cached = solve_mpcc(PROBLEMS[name].build(), relaxation, executable=ipopt, persistent=False)
    full = solve_mpcc(PROBLEMS[name].build(), relaxation, executable=ipopt, nl_cache=False)
    assert_same_run(cached, full)
    relaxed_steps = cached.trace[cached.trace["kind"] == "relaxed"]
    assert list(relaxed_steps["nl_write"])[0] == "full"
    assert set(relaxed_steps["nl_write"][1:]) == {"cached"}  # else the comparison proves nothing
    assert set(full.trace["nl_write"]) == {"solverfactory"}
    # the polish fixes the zero sides by bounds, values of the loop's file (scholtes, scholtes_sum), else it
    # writes its own file with rows
    polished = set(cached.trace[cached.trace["kind"] == "polish"]["nl_write"])
    assert polished <= ({"cached"} if relaxation in ("scholtes", "scholtes_sum") else {"solverfactory"})


@pytest.fixture(scope="module")
def pushing_slipping(example_script):
    """examples/pushing_slipping.py: solve_default."""
    return example_script("pushing_slipping")


def test_pushing_slipping_default_loop_runs_the_same_solves(ipopt, pushing_slipping):
    cached = pushing_slipping.solve_default(executable=ipopt, persistent=False).info["mpcc"]
    full = pushing_slipping.solve_default(executable=ipopt, nl_cache=False).info["mpcc"]
    assert_same_run(cached, full)
    assert (cached.trace["nl_write"] == "cached").sum() >= 5
    # the cached write is the cheap part of a step: seconds, not the whole step
    later = cached.trace[cached.trace["nl_write"] == "cached"]
    assert (later["nl_write_seconds"] < later["seconds"]).all()


def loaded(run, m) -> tuple:
    """What a solve leaves behind: the run's numbers, the point, and the multiplier suffixes by name."""
    suffixes = {
        name: {c.name: v for c, v in m.component(name).items()}
        for name in ("dual", "ipopt_zL_out", "ipopt_zU_out")
    }
    return (
        (run.status, run.iterations, run.objective),
        [v.value for v in m.component_data_objects(pe.Var)],
        suffixes,
    )


def test_cache_loads_the_point_and_multipliers_as_solverfactory(ipopt):
    a, b = relaxed("qpec2_large"), relaxed("qpec2_large")
    for m in (a, b):
        m.y[1].setub(10.0)  # so that ipopt_zU_out is not empty
    cache = NlCache(a, ipopt, get_relaxation(a), live=False)
    for delta in (1.0, 1e-3):  # the second solve is spliced and warm-started from the first
        for m in (a, b):
            get_relaxation(m).delta.set_value(delta)
            carry_multipliers(m)
        got, want = loaded(cache.solve({"tol": 1e-8}), a), loaded(run_ipopt(b, {"tol": 1e-8}, ipopt), b)
        assert got == want
        assert all(got[2].values())
    assert cache.last_write == "cached"


@pytest.mark.parametrize("relaxation", ["penalty", "fischer_burmeister", "kanzow_schwartz", "elastic_l1"])
def test_delta_in_a_body_falls_back(relaxation, tmp_path, ipopt):
    m = relaxed("bard3", relaxation)
    assert not get_relaxation(m).delta_in_bounds
    cache = NlCache(m, ipopt, get_relaxation(m), live=False)
    cache.write(str(tmp_path / "first.nl"))
    change_values(m, 1e-3)
    cache.write(str(tmp_path / "second.nl"))
    assert cache.last_write == "full" and "mutable Param values" in cache.last_reason
    assert (tmp_path / "second.nl").read_text() == solverfactory_text(m, tmp_path)
    # the loop does not use the cache for these relaxations, and gives the full-rewrite run
    cached = solve_mpcc(PROBLEMS["bard3"].build(), relaxation, executable=ipopt, persistent=False)
    full = solve_mpcc(PROBLEMS["bard3"].build(), relaxation, executable=ipopt, nl_cache=False)
    assert_same_run(cached, full)
    assert set(cached.trace["nl_write"]) == {"solverfactory"}


def _fix_one(m):
    v = next(v for v in m.component_data_objects(pe.Var) if not v.fixed and v.lb is not None)
    v.fix(v.lb)


def _deactivate_one(m):
    next(c for c in m.component_data_objects(pe.Constraint, active=True) if c.parent_block() is m).deactivate()


def _add_row(m):
    x = next(v for v in m.component_data_objects(pe.Var) if not v.fixed)
    m.extra = pe.Constraint(expr=x <= 1e3)


@pytest.mark.parametrize(
    "change,reason",
    [
        (_fix_one, "variables"),
        (_deactivate_one, "active constraints"),
        (_add_row, "active constraints"),
    ],
)
def test_a_change_of_structure_falls_back(change, reason, ipopt):
    m, twin = relaxed("bard3"), relaxed("bard3")
    cache = NlCache(m, ipopt, get_relaxation(m), live=False)
    assert cache.solve().nl_write == "full"
    run_ipopt(twin, {}, ipopt)
    assert cache.solve().nl_write == "cached"
    run_ipopt(twin, {}, ipopt)
    for model in (m, twin):
        change(model)
        get_relaxation(model).delta.set_value(1e-2)
        carry_multipliers(model)
    run, want = cache.solve(), run_ipopt(twin, {}, ipopt)
    assert run.nl_write == "full" and reason in cache.last_reason
    assert (run.status, run.iterations, run.objective) == (want.status, want.iterations, want.objective)
    get_relaxation(m).delta.set_value(1e-3)  # the new structure is cached in turn
    assert cache.solve().nl_write == "cached"


def test_a_changed_mutable_param_falls_back(tmp_path, ipopt):
    m = relaxed("bard3")
    m.weight = pe.Param(mutable=True, initialize=1.0)
    obj = next(m.component_data_objects(pe.Objective, active=True))
    obj.set_value(obj.expr * m.weight)
    cache = NlCache(m, ipopt, get_relaxation(m), live=False)
    cache.write(str(tmp_path / "first.nl"))
    m.weight.set_value(2.0)
    cache.write(str(tmp_path / "second.nl"))
    assert cache.last_write == "full" and "mutable Param values" in cache.last_reason
    assert (tmp_path / "second.nl").read_text() == solverfactory_text(m, tmp_path)


def _script(tmp_path, body: str) -> IpoptExecutable:
    path = tmp_path / "fake_ipopt"
    path.write_text("#!/bin/sh\n" + body + "\n")
    path.chmod(path.stat().st_mode | stat.S_IXUSR)
    return IpoptExecutable(str(path), "test", (3, 14, 0), "fake")


def test_a_missing_executable_is_an_error_with_a_message(tmp_path):
    m = relaxed("bard3")
    exe = IpoptExecutable(str(tmp_path / "no-such-ipopt"), "test", (3, 14, 0), "none")
    run = NlCache(m, exe, get_relaxation(m), live=False).solve()
    assert run.status == "error" and "ipopt run failed" in run.message and "no-such-ipopt" in run.message
    assert run.objective is None


def test_a_crashing_executable_is_an_error_with_its_output(tmp_path):
    m = relaxed("bard3")
    run = NlCache(
        m, _script(tmp_path, "echo 'MUMPS: out of memory'; exit 3"), get_relaxation(m), live=False
    ).solve()
    assert run.status == "error" and "exited with code 3" in run.message and "out of memory" in run.message


def test_an_executable_without_exit_line_is_an_error(tmp_path):
    m = relaxed("bard3")
    run = NlCache(m, _script(tmp_path, "echo 'hello'"), get_relaxation(m), live=False).solve()
    assert run.status == "error" and "without an EXIT line" in run.message and run.objective is None


def test_a_failing_ipopt_run_is_reported_as_solverfactory_does(ipopt):
    m, twin = relaxed("qpec2_large"), relaxed("qpec2_large")
    cache = NlCache(m, ipopt, get_relaxation(m), live=False)
    for _ in range(2):  # full write, then cached
        run, want = cache.solve({"max_iter": 2}), run_ipopt(twin, {"max_iter": 2}, ipopt)
        assert run.status == want.status == "max_iterations"
        assert (run.iterations, run.objective) == (want.iterations, want.objective)
    assert run.nl_write == "cached"


def test_delta_in_a_users_own_row_is_never_frozen(ipopt):
    """A user's row reading the relaxation's δ (here ``z >= δ``, z in the objective): the cache sees that it does
    not rewrite that row and writes every file in full, so the loop ends where it ends without the cache."""

    def build():
        m = PROBLEMS["bard3"].build()
        pe.TransformationFactory("robocop.complementarity").apply_to(m, relaxation="scholtes")
        m.z = pe.Var(bounds=(0, None), initialize=1.0)
        m.z_row = pe.Constraint(expr=m.z >= get_relaxation(m).delta)
        obj = next(m.component_data_objects(pe.Objective, active=True))
        obj.set_value(obj.expr + m.z)
        return m

    cached_model, full_model = build(), build()
    cached = solve_mpcc(cached_model, "scholtes", executable=ipopt, polish=False, persistent=False)
    full = solve_mpcc(full_model, "scholtes", executable=ipopt, nl_cache=False, polish=False)
    assert_same_run(cached, full)
    assert cached_model.z.value == pytest.approx(full_model.z.value, rel=1e-10)
    # z follows δ down to its last value (within Ipopt's tol; a frozen δ would leave z at the first δ = 1)
    assert cached.delta * (1 - 1e-6) <= cached_model.z.value <= 1.2 * cached.delta
    assert "cached" not in set(cached.trace["nl_write"])
    cache = NlCache(cached_model, ipopt, get_relaxation(cached_model), live=False)
    cache.write_nl("/dev/null")
    assert "z_row uses the relaxation's delta" in cache.last_reason


def test_the_runners_file_is_solverfactorys(tmp_path, ipopt):
    """run_ipopt's default NL source writes byte for byte what SolverFactory('ipopt') writes (same Ipopt path)."""
    import shutil

    m = relaxed("qpec2_large")
    change_values(m, 1e-3)
    want = solverfactory_text(m, tmp_path)  # before the run loads its point
    run = run_ipopt(m, {"max_iter": 0}, ipopt, keepfiles=True)
    try:
        with open(f"{run.files}/model.nl") as fh:
            assert fh.read() == want
    finally:
        shutil.rmtree(run.files)
