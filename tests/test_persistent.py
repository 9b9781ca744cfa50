"""Issue 18 part 1: the persistent driver (robocop-ipopt-server) — one live ipopt process per model structure.

The persistent route must run *the same solves* as the file route: the driver receives exactly the numbers the
``.nl`` file's value segments would hold and returns exactly the ``.sol`` file's, so per step the statuses and
iteration counts are equal, the points bit for bit, and the objectives to 1e-12 relative (the live route takes
Ipopt's own value at the point, the file route evaluates the objective in Python: rounding apart).  Around that:
the process dies and comes back, a time limit kills it, threads never share a request, a change of structure
starts a new process on a new file, and an executable without the driver keeps using files.
"""

from __future__ import annotations

import math
import os
import shutil
import signal
import stat
import threading

import numpy as np
import pyomo.environ as pe
import pytest
from test_nl_cache import loaded  # tests/ is on sys.path (pytest's rootdir-relative import)

from pyomo_robocop.solve.executable import IpoptExecutable, find_ipopt, option_catalogue
from pyomo_robocop.solve.ipopt import run_ipopt
from pyomo_robocop.solve.mpcc import solve_mpcc
from pyomo_robocop.solve.nl_cache import NlCache
from pyomo_robocop.solve.server import SERVER_NAME, find_server
from pyomo_robocop.solve.warm_start import carry_multipliers, declare_suffixes
from pyomo_robocop.testing.mpcc_problems import PROBLEMS
from pyomo_robocop.testing.ocps import pendulum_ocp
from pyomo_robocop.transform.complementarity import get_relaxation

TRACE_KEYS = ["kind", "delta", "status", "iterations"]


def fresh(ipopt) -> dict:
    """The option that makes MUMPS analyse each request anew, as a fresh process does, so that the two routes
    agree bit for bit (a Resolver's warm re-solves otherwise keep the analysis of one structure:
    test_persistent_structure.py); {} for an Ipopt without it."""
    return {"mumps_keep_analysis": "no"} if "mumps_keep_analysis" in (option_catalogue(ipopt) or {}) else {}


@pytest.fixture(scope="module")
def server(ipopt):
    path = find_server(ipopt)
    if path is None:
        pytest.skip(f"no {SERVER_NAME} beside {ipopt.path} (an ipopt not built by make): the package uses files")
    return path


def _relaxed(name: str) -> pe.ConcreteModel:
    m = PROBLEMS[name].build()
    pe.TransformationFactory("robocop.complementarity").apply_to(m, relaxation="scholtes")
    declare_suffixes(m)
    return m


@pytest.mark.parametrize("objective", ["minimise", "maximise", "none"])
def test_a_live_solve_loads_what_the_sol_file_holds(server, ipopt, objective):
    """Point, duals and bound multipliers bit for bit those of the file route, warm starts included — also
    for a maximisation and a file without objective (AMPL's sign conventions then flip, on both routes)."""
    a, b = _relaxed("qpec2_large"), _relaxed("qpec2_large")
    for m in (a, b):
        m.y[1].setub(10.0)  # so that ipopt_zU_out is not empty
        for obj in m.component_data_objects(pe.Objective, active=True):
            if objective == "maximise":
                obj.sense = pe.maximize
                obj.expr = -obj.expr
            elif objective == "none":
                obj.deactivate()
    cache = NlCache(a, ipopt, get_relaxation(a))
    for delta in (1.0, 1e-3, 1e-6):  # later solves warm-started from the last, with multipliers
        for m in (a, b):
            get_relaxation(m).delta.set_value(delta)
            carry_multipliers(m)
        live = cache.solve({"tol": 1e-8, "warm_start_init_point": "yes"})
        files = run_ipopt(b, {"tol": 1e-8, "warm_start_init_point": "yes"}, ipopt)
        assert live.nl_write == ("full" if delta == 1.0 else "live"), cache.last_reason
        assert loaded(live, a) == loaded(files, b)
        if objective == "none":
            assert live.objective is files.objective is None
        else:  # Ipopt's own value (AMPL's sign undone for the maximisation) is Pyomo's evaluation at the point
            assert live.objective == pytest.approx(
                pe.value(next(a.component_data_objects(pe.Objective, active=True))), rel=1e-12
            )
            assert live.objective == pytest.approx(files.objective, rel=1e-12, abs=0)
        assert live.log.count("EXIT:") == 1 and "Optimal Solution Found" in live.message
    assert cache._server.starts == 1 and cache._server.replies == 3
    cache.close()


@pytest.mark.parametrize("name", ["qpec2_large", "bard3", "ralph2", "kth3"])
def test_the_delta_loop_runs_the_same_solves_live(name, server, ipopt):
    live = solve_mpcc(PROBLEMS[name].build(), executable=ipopt)
    files = solve_mpcc(PROBLEMS[name].build(), executable=ipopt, persistent=False)
    assert live.trace[TRACE_KEYS].equals(files.trace[TRACE_KEYS])
    np.testing.assert_allclose(live.trace["objective"], files.trace["objective"], rtol=1e-12, atol=0)
    relaxed = live.trace[live.trace["kind"] == "relaxed"]
    assert list(relaxed["nl_write"]) == ["full"] + ["live"] * (len(relaxed) - 1)
    assert set(files.trace[files.trace["kind"] == "relaxed"]["nl_write"][1:]) == {"cached"}


def _pendulum_solver(**kw):
    return pendulum_ocp(T=20, tf=2.0, theta0=0.0).solver(options=fresh(find_ipopt()), **kw)


def test_resolves_are_live_and_equal_to_the_file_route(server):
    live, files = _pendulum_solver(), _pendulum_solver(persistent=False)
    for theta0 in (0.0, 0.3, -0.2):
        for s in (live, files):
            s.set_initial_state([theta0, 0.0])
        a, b = live.solve(), files.solve()
        assert (a.status, a.iterations) == (b.status, b.iterations) == ("optimal", a.iterations)
        assert a.objective == pytest.approx(b.objective, rel=1e-12, abs=0)
        np.testing.assert_array_equal(a.states.to_numpy(), b.states.to_numpy())
    assert live.nl_writes == {"full": 1, "live": 2} and files.nl_writes == {"full": 1, "cached": 2}
    live.close()


def test_a_dead_driver_is_started_again_from_its_file(server):
    solver = _pendulum_solver()
    first = solver.solve()
    live = solver._cache._server
    os.killpg(live._holder[0].proc.pid, signal.SIGKILL)  # killed between solves
    live._holder[0].proc.wait()
    solver.set_initial_state([0.2, 0.0])
    res = solver.solve()
    assert res.status == "optimal" and live.starts == 2 and first.status == "optimal"
    assert res.info["nl_write"] == "live"  # the same file: nothing written again


# Ipopt's second-order derivative test on 12 elements: a warm solve of ≈ 0.2 s here (≈ 0.1 s on a quiet machine)
SLOW = {"derivative_test": "second-order"}


def test_a_driver_killed_by_a_signal_mid_solve_is_an_error_then_recovers(server):
    solver = pendulum_ocp(T=16, tf=2.0).solver()  # a warm solve with SLOW: ≈ 0.35 s here
    assert solver.solve().status == "optimal"
    live = solver._cache._server
    pid = live._holder[0].proc.pid
    timer = threading.Timer(0.06, lambda: os.kill(pid, signal.SIGSEGV))
    timer.start()
    solver.options = SLOW
    crashed = solver.solve()
    timer.join()
    assert crashed.status == "error" and "killed by SIGSEGV" in crashed.message, crashed.message
    solver.options = {}
    again = solver.solve()
    assert again.status == "optimal" and live.starts == 2 and again.info["nl_write"] == "live"


def test_a_time_limit_kills_the_driver_and_the_next_solve_starts_it_again(server):
    solver = pendulum_ocp(T=12, tf=2.0).solver(options={**SLOW, "max_cpu_time": 1e6})  # no own limit
    solver.solve()
    run = solver.solve(time_limit=0.02)
    assert run.status == "time_limit" and "killed after time_limit = 0.02 s" in run.message, run.message
    live = solver._cache._server
    assert not live.alive
    solver.options = {}
    assert solver.solve().status == "optimal" and live.starts == 2


def test_threads_never_share_a_request(server):
    """One resolver per thread, and one resolver called from two threads at once: every answer is its own."""
    solvers = [_pendulum_solver() for _ in range(2)]
    shared = _pendulum_solver()
    want = {t: pendulum_ocp(T=20, tf=2.0, theta0=t).solve().objective for t in (0.1, -0.1)}
    out: dict = {}

    def work(key, solver, theta0):
        if solver is not shared:
            solver.set_initial_state([theta0, 0.0])
            out[key] = solver.solve().objective
        else:
            out[key] = solver.solve().objective  # the same values from two threads: the lock serialises

    threads = [threading.Thread(target=work, args=(t, s, t)) for t, s in zip(want, solvers)]
    threads += [threading.Thread(target=work, args=(f"shared{i}", shared, 0.0)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for t, value in want.items():
        assert out[t] == pytest.approx(value, rel=1e-7)
    assert out["shared0"] == pytest.approx(out["shared1"], rel=1e-7)


def test_a_change_of_structure_gives_a_new_file_and_process(server, ipopt):
    m = _relaxed("qpec2_large")
    cache = NlCache(m, ipopt, get_relaxation(m))
    cache.solve({})
    first = cache._server
    next(v for v in m.component_data_objects(pe.Var) if not v.fixed).fix()
    run = cache.solve({})
    assert run.nl_write == "full" and "variables" in cache.last_reason
    assert cache._server is not first and not first.alive
    assert not os.path.exists(first.folder)  # the old process's folder is gone
    cache.close()


def _copy_without_server(ipopt, tmp_path) -> IpoptExecutable:
    exe = tmp_path / "ipopt"
    shutil.copy(os.path.realpath(ipopt.path), exe)
    lib = os.path.join(os.path.dirname(os.path.realpath(ipopt.path)), "robocop_asl.so")
    if os.path.exists(lib):
        shutil.copy(lib, tmp_path / "robocop_asl.so")
    return IpoptExecutable(str(exe), "test", ipopt.version, ipopt.banner)


def test_an_executable_without_the_driver_uses_files(ipopt, tmp_path):
    exe = _copy_without_server(ipopt, tmp_path)
    m = _relaxed("qpec2_large")
    cache = NlCache(m, exe, get_relaxation(m))
    assert cache.solve({}).nl_write == "full"
    assert cache.solve({}).nl_write == "cached" and cache._server is None


def test_a_driver_that_cannot_run_falls_back_to_files(ipopt, tmp_path):
    exe = _copy_without_server(ipopt, tmp_path)
    broken = tmp_path / SERVER_NAME
    broken.write_text("#!/bin/sh\necho 'cannot start' >&2\nexit 3\n")
    broken.chmod(broken.stat().st_mode | stat.S_IEXEC)
    m = _relaxed("qpec2_large")
    cache = NlCache(m, exe, get_relaxation(m))
    run = cache.solve({})
    assert run.status == "optimal" and run.nl_write == "cached"  # the file route (the file was written once)
    assert not cache.live and cache.solve({}).nl_write == "cached"


def test_keepfiles_takes_the_file_route(server, ipopt):
    m = _relaxed("qpec2_large")
    cache = NlCache(m, ipopt, get_relaxation(m))
    run = cache.solve({}, keepfiles=True)
    assert run.nl_write == "full" and os.path.exists(os.path.join(run.files, "model.sol"))
    shutil.rmtree(run.files)


def _solve_in_child(solver, queue):
    solver.set_initial_state([0.2, 0.0])
    res = solver.solve()
    queue.put((res.status, res.objective, res.info["nl_write"], solver._cache._server.starts))


def test_a_forked_copy_starts_its_own_process_and_leaves_the_parents_alone(server):
    import multiprocessing

    solver = _pendulum_solver()
    solver.solve()
    live = solver._cache._server
    parent_pid = live._holder[0].proc.pid
    ctx = multiprocessing.get_context("fork")
    queue = ctx.Queue()
    child = ctx.Process(target=_solve_in_child, args=(solver, queue))
    child.start()
    status, objective, route, starts = queue.get(timeout=120)
    child.join(60)
    assert child.exitcode == 0 and status == "optimal" and route == "live" and starts == 2
    solver.set_initial_state([0.2, 0.0])
    res = solver.solve()  # the parent's own process still serves it
    assert res.info["nl_write"] == "live" and live._holder[0].proc.pid == parent_pid and live.starts == 1
    assert res.objective == pytest.approx(objective, rel=1e-12)
    solver.close()


def test_a_model_with_shared_entries_is_solved_live(server, ipopt):
    """Defined variables (the .nl's common subexpressions) stay in the file the driver keeps."""
    import pyomo_robocop as prc
    from pyomo_robocop.testing.smooth import Acrobot

    opts = {"tol": 1e-8, "max_iter": 200}
    runs = []
    for live in (True, False):
        tr = prc.transcribe(Acrobot(T=20, dt=0.25), scheme="radau", ncp=1, common_subexpressions=True)
        cache = NlCache(tr.model, ipopt, live=live)
        runs.append([cache.solve(opts) for _ in range(2)])  # the second from the first's point
        cache.close()
    (a1, a2), (b1, b2) = runs
    assert (a1.nl_write, a2.nl_write, b2.nl_write) == ("full", "live", "cached")
    for a, b in ((a1, b1), (a2, b2)):
        assert (a.status, a.iterations) == (b.status, b.iterations)
        assert a.objective == pytest.approx(b.objective, rel=1e-12, abs=0)


def test_the_multipliers_a_live_resolve_keeps_are_the_file_routes(server):
    live, files = _pendulum_solver(), _pendulum_solver(persistent=False)
    for theta0 in (0.0, 0.25):
        for s in (live, files):
            s.set_initial_state([theta0, 0.0])
        a, b = live.solve().info["multipliers"], files.solve().info["multipliers"]
        assert a.grid == b.grid
        for x, y in ((a.dual, b.dual), (a.zL, b.zL), (a.zU, b.zU)):
            np.testing.assert_array_equal(x, y)
    live.close()


def test_a_resolver_with_pairs_keeps_one_live_process_for_its_delta_loops(server):
    from pyomo_robocop.solve.server_pool import POOL
    from pyomo_robocop.testing.ocps import vbp_ocp

    POOL.clear()
    POOL.hits = POOL.misses = 0
    live, files = (vbp_ocp(T=20).solver(persistent=p, progress=False) for p in (True, False))
    polishes = 0
    for x0 in (1.0, 0.8, 1.2):
        for s in (live, files):
            s.set_initial_state([x0])
        a, b = live.solve(), files.solve()
        assert (a.status, a.iterations) == (b.status, b.iterations) and a.status == "optimal"
        assert a.objective == pytest.approx(b.objective, rel=1e-12, abs=0)
        trace = a.info["mpcc"].trace
        polishes += int((trace["kind"] == "polish").sum())
        # the polish fixes the zero sides by their variables' bounds: values of the loop's own file
        assert set(trace[trace["kind"] == "polish"]["nl_write"]) == {"live"}
    assert live.nl_writes["live"] > 0 and "live" not in files.nl_writes
    # the first solve's loop had its own file; from the second on the resolver's one file and process serve all
    # relaxed steps and polishes
    assert live.nl_writes["full"] == 2 and live._cache._server.starts == 1
    # every later step and polish was sent at once and checked while ipopt solved, and no guess was wrong
    assert live._cache.speculation["used"] > 0 and live._cache.speculation["missed"] == 0
    # (the first solve's own loop gave its idle process to the pool: the one miss)
    assert polishes == 3 and (POOL.misses, POOL.hits) == (1, 0)
    live.close()
    POOL.clear()


def test_a_live_run_keeps_its_start_point(server, ipopt):
    """``run.start`` holds every variable's value before the live solve (looked up by variable, iterated in
    order), and ``restore_start`` puts them back, as on the file route."""
    m = _relaxed("qpec2_large")
    variables = list(m.component_data_objects(pe.Var, descend_into=True))
    cache = NlCache(m, ipopt, get_relaxation(m))
    cache.solve({"tol": 1e-8})
    before = {id(v): v.value for v in variables}
    run = cache.solve({"tol": 1e-8, "warm_start_init_point": "yes"})
    assert run.nl_write == "live" and run.success
    assert len(run.start) == len(variables) and all(run.start[v] == before[id(v)] for v in variables)
    assert [v for v, _ in run.start.items()] == list(run.start) and m.x[1] in run.start
    for v in variables:
        v.set_value(123.0, skip_validation=True)
    run.restore_start()
    assert all(v.value == before[id(v)] for v in variables)
    cache.close()


def test_the_starts_sent_are_the_suffixes_even_when_edited_after_a_solve(server, ipopt):
    """A warm re-solve sends back what the last solve loaded without placing it again; a dual or a bound
    multiplier changed (or removed) in between is sent as changed: the arrays equal a fresh placement of the
    suffixes, and the solve equals the file route's from the same edited start."""
    a, b = _relaxed("qpec2_large"), _relaxed("qpec2_large")
    for m in (a, b):
        m.y[1].setub(10.0)
    cache = NlCache(a, ipopt, get_relaxation(a))
    opts = {"tol": 1e-8, "warm_start_init_point": "yes"}
    for m in (a, b):
        get_relaxation(m).delta.set_value(1e-2)
    cache.solve(opts)
    run_ipopt(b, opts, ipopt)
    starts = cache._cached["starts"]

    def sent(m):
        values = [v.value for v in cache._cached["variables"]]
        remembered = cache._value_arrays(values)[2]
        kept, starts.loaded = starts.loaded, {}
        placed = cache._value_arrays(values)[2]
        starts.loaded = kept
        for x, y in zip(remembered, placed):
            assert (x is None and y is None) or np.array_equal(x, y, equal_nan=True)
        return remembered

    for m in (a, b):
        carry_multipliers(m)
    before = sent(a)
    assert starts.loaded and all(x is not None for x in before)
    row = next(iter(a.dual))
    var = next(iter(a.ipopt_zL_in))
    for m in (a, b):
        m.dual[m.find_component(row.name)] = 5.0
        del m.ipopt_zL_in[m.find_component(var.name)]
    after = sent(a)
    assert not np.array_equal(after[0], before[0]) and not np.array_equal(after[1], before[1])
    for m in (a, b):
        get_relaxation(m).delta.set_value(1e-4)
    live, files = cache.solve(opts), run_ipopt(b, opts, ipopt)
    assert live.nl_write == "live" and loaded(live, a) == loaded(files, b)
    cache.close()


def test_bound_arrays_read_none_as_no_bound_and_keep_numbers():
    from pyomo_robocop.solve.live import bound_arrays

    xl, xu = bound_arrays([None, 1.0, -2, float("nan")], [3.0, None, 5, None])
    assert np.array_equal(xl, [-math.inf, 1.0, -2.0, np.nan], equal_nan=True)  # a NaN stays what it was
    assert list(xu) == [3.0, math.inf, 5.0, math.inf]
    assert [a.shape for a in bound_arrays([], [])] == [(0,), (0,)]
