"""Issue 18 part 1 (batch workers): idle live ipopt processes shared by models of the same file structure.

A process that read one model's ``.nl`` solves the next model whose file differs only in its value segments,
with the answers of a fresh solve; a different expression (a changed constant) never gets it; a process is one
cache's at a time, also under threads; the pool keeps at most ``idle_max``; a sweep's cases use it.
"""

from __future__ import annotations

import threading

import pytest

from pyomo_robocop.solve.ipopt import run_ipopt
from pyomo_robocop.solve.nl_cache import NlCache
from pyomo_robocop.solve.server import SERVER_NAME, find_server
from pyomo_robocop.solve.server_pool import POOL, ServerPool
from pyomo_robocop.testing.ocps import pendulum_ocp

OPTIONS = {"tol": 1e-8}


@pytest.fixture
def pool(ipopt):
    if find_server(ipopt) is None:
        pytest.skip(f"no {SERVER_NAME} beside {ipopt.path} (an ipopt not built by make): the package uses files")
    POOL.clear()
    POOL.hits = POOL.misses = 0
    yield POOL
    POOL.clear()


def _model(theta0=0.0, damping=None):
    return pendulum_ocp(T=15, tf=2.0, theta0=theta0, damping=damping).transcribe().model


def test_a_new_model_of_the_same_structure_takes_the_idle_process(pool, ipopt):
    first = NlCache(_model(0.0), ipopt, share=True)
    assert first.solve(OPTIONS).success
    server = first._server
    first.close()
    assert len(pool) == 1 and server.alive  # kept, idle
    for theta0 in (0.3, -0.2):
        model = _model(theta0)
        cache = NlCache(model, ipopt, share=True)
        run = cache.solve(OPTIONS)
        assert cache._server is server and server.starts == 1  # no new process
        own = NlCache(_model(theta0), ipopt)  # the same file, its own new process
        fresh = own.solve(OPTIONS)
        own.close()
        assert (run.status, run.iterations) == (fresh.status, fresh.iterations) == ("optimal", run.iterations)
        assert run.objective == fresh.objective  # the same solve, number for number
        by_files = run_ipopt(_model(theta0), OPTIONS, ipopt)  # Pyomo's writer as SolverFactory configures it
        assert run.objective == pytest.approx(by_files.objective, rel=1e-8)
        cache.close()
    assert pool.hits == 2 and len(pool) == 1


def test_a_changed_expression_is_another_structure(pool, ipopt):
    a = NlCache(pendulum_ocp(T=15, tf=2.0).transcribe().model, ipopt, share=True)
    a.solve(OPTIONS)
    a.close()
    # the horizon's element width is a coefficient of every collocation row: another file structure
    b = NlCache(pendulum_ocp(T=15, tf=2.5).transcribe().model, ipopt, share=True)
    b.solve(OPTIONS)
    assert b._server.starts == 1 and pool.hits == 0 and pool.misses == 2
    b.close()
    assert len(pool) == 2
    # a parameter held by its bounds is a value: the same structure, and the answer of its own process
    c = NlCache(_model(damping=0.02), ipopt, share=True)
    c.solve(OPTIONS)
    c.close()
    d = NlCache(_model(damping=0.05), ipopt, share=True)
    run = d.solve(OPTIONS)
    assert pool.hits == 1 and run.success
    own = NlCache(_model(damping=0.05), ipopt)
    assert own.solve(OPTIONS).objective == run.objective
    own.close()
    d.close()


def test_threads_never_share_a_process(pool, ipopt):
    a = NlCache(_model(0.0), ipopt, share=True)
    a.solve(OPTIONS)
    a.close()  # one idle process; four threads at once take it or start their own
    servers, errors = [], []

    def work(theta0):
        try:
            cache = NlCache(_model(theta0), ipopt, share=True)
            run = cache.solve(OPTIONS)
            assert run.success
            servers.append(cache._server)
            cache.close()
        except Exception as err:  # reported below: a thread's assertion does not fail the test by itself
            errors.append(err)

    threads = [threading.Thread(target=work, args=(0.1 * k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(120)
    assert not errors and len(servers) == 4
    # every process served one thread at a time: each thread's cache held its own until it closed
    assert pool.hits + pool.misses == 5 and len(pool) <= pool.idle_max


def test_the_pool_ends_the_oldest_beyond_its_limit(ipopt):
    if find_server(ipopt) is None:
        pytest.skip("no persistent driver")
    small = ServerPool(idle_max=1)
    caches = []
    for damping in (0.01, 0.02):
        cache = NlCache(_model(damping=damping), ipopt, share=False)
        cache.solve(OPTIONS)
        caches.append(cache)
    old, new = caches[0]._server, caches[1]._server
    small.give("a", old)
    small.give("b", new)
    assert len(small) == 1 and not old.alive and new.alive
    assert small.take("a") is None and small.take("b") is new and len(small) == 0
    new.close()


def test_a_sweep_starts_one_process_per_structure(pool):
    import pyomo_robocop as prc
    from pyomo_robocop.testing.sweeps import pendulum_from

    cases = [{"theta0": 0.1 * k, "omega0": 0.0} for k in range(4)]
    table = prc.solve_many(pendulum_from, cases)
    assert (table.status == "optimal").all()
    assert pool.misses == 1 and pool.hits == 3
    for case, objective in zip(cases, table.objective):
        assert objective == pytest.approx(prc.solve(prc.transcribe(pendulum_from(**case))).objective, rel=1e-9)
