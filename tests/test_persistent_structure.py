"""The persistent driver keeps Ipopt's algorithm objects between requests of the same structure.

``robocop-ipopt-server`` re-optimises (Ipopt's ``ReOptimizeTNLP``: the objects of the last solve kept, the TNLP's
spaces, bounds, scaling and start read again) when a request's build-time options and pattern of fixed variables,
equality rows and finite bounds are those of the solve before, and builds everything anew (``OptimizeTNLP``)
otherwise.  Either way each solve must be the one a fresh ipopt process makes: here a sequence of requests that
changes the structure back and forth (a variable fixed by its bounds and freed again, ``mu_strategy``, a
limited-memory Hessian whose history must not carry over) is compared, step by step and bit for bit, with the
file route, and the driver's trace (``ROBOCOP_SERVER_TRACE``) says which steps were re-optimised.
"""

from __future__ import annotations

import pyomo.environ as pe
import pytest
from test_nl_cache import loaded  # tests/ is on sys.path (pytest's rootdir-relative import)
from test_persistent import _relaxed, fresh, server  # noqa: F401  (the fixture)

from pyomo_robocop.solve.executable import IpoptNotFoundError, find_ipopt
from pyomo_robocop.solve.ipopt import run_ipopt
from pyomo_robocop.solve.nl_cache import NlCache
from pyomo_robocop.solve.warm_start import carry_multipliers
from pyomo_robocop.transform.complementarity import get_relaxation


def _fresh() -> dict:
    try:
        return fresh(find_ipopt())
    except IpoptNotFoundError:
        return {}


BASE = {"tol": 1e-8}
WARM = {**BASE, "warm_start_init_point": "yes", "mu_init": 1e-4}
ANALYSIS = "MUMPS used permuting_scaling"  # printed by each analysis at print_level 6


def _trace(path) -> list[str]:
    """What the driver did per request ("optimize" or "reoptimize"; the line goes on with CPU seconds)."""
    return [line.split()[0] for line in path.read_text().splitlines()]


def _fix_x1(m: pe.ConcreteModel) -> None:
    m.x[1].setlb(0.7)
    m.x[1].setub(0.7)


def _free_x1(m: pe.ConcreteModel) -> None:
    m.x[1].setlb(None)
    m.x[1].setub(None)


def _next_step(models, delta, change) -> None:
    """δ, the step's other change and the multipliers carried, on each of the twin models."""
    for m in models:
        get_relaxation(m).delta.set_value(delta)
        if change is not None:
            change(m)
        carry_multipliers(m)


# (δ, what else changes in the model, options, what the driver does)
STEPS = [
    (1.0, None, BASE, "optimize"),
    (1e-2, None, WARM, "reoptimize"),  # values and run-time options only
    (1e-2, _fix_x1, WARM, "optimize"),  # x[1] fixed by its bounds: removed from Ipopt's problem
    (1e-4, None, WARM, "reoptimize"),
    (1e-4, _free_x1, WARM, "optimize"),  # and back in
    (1e-3, None, {**BASE, "mu_strategy": "adaptive"}, "optimize"),
    (1e-5, None, {**WARM, "mu_strategy": "adaptive"}, "reoptimize"),
    (1e-5, None, {**BASE, "hessian_approximation": "limited-memory"}, "optimize"),
    (1e-6, None, {**BASE, "hessian_approximation": "limited-memory"}, "reoptimize"),  # no history carried
    (1e-6, None, {**BASE, "max_iter": 3}, "optimize"),
    (1e-7, None, WARM, "reoptimize"),  # after a solve that stopped at its iteration limit
]


def test_each_request_is_the_solve_of_a_fresh_process(server, ipopt, tmp_path):  # noqa: F811
    trace = tmp_path / "trace"
    a, b = _relaxed("qpec2_large"), _relaxed("qpec2_large")
    cache = NlCache(a, ipopt, get_relaxation(a))
    cache.speculate = False  # the trace lists every request: a guessed one dropped (test_live_guess) adds one
    for k, (delta, change, options, _) in enumerate(STEPS):
        _next_step((a, b), delta, change)
        live = cache.solve(options, env={"ROBOCOP_SERVER_TRACE": str(trace)})
        files = run_ipopt(b, options, ipopt)
        assert live.nl_write == ("full" if k == 0 else "live"), cache.last_reason
        assert loaded(live, a) == loaded(files, b), f"step {k}"
        assert live.status == ("max_iterations" if options.get("max_iter") == 3 else "optimal"), f"step {k}"
    assert _trace(trace) == [what for *_, what in STEPS]
    assert cache._server.starts == 1
    cache.close()


def test_an_invalid_option_between_solves_leaves_the_next_one_fresh(server, ipopt, tmp_path):  # noqa: F811
    """A request Ipopt refuses while it initialises the kept objects (mumps_pivtolmax below mumps_pivtol: the
    MUMPS interface throws) solves nothing; the next request builds anew and is the fresh process's solve."""
    trace = tmp_path / "trace"
    a, b = _relaxed("qpec2_large"), _relaxed("qpec2_large")
    cache = NlCache(a, ipopt, get_relaxation(a))
    cache.speculate = False  # the trace lists every request: a guessed one dropped (test_live_guess) adds one
    env = {"ROBOCOP_SERVER_TRACE": str(trace)}
    cache.solve(BASE, env=env)
    run_ipopt(b, BASE, ipopt)
    refused = {**BASE, "mumps_pivtol": 0.1, "mumps_pivtolmax": 0.01}
    bad = cache.solve(refused, env=env)
    assert bad.nl_write == "live" and "mumps_pivtolmax" in bad.log
    assert bad.status == run_ipopt(b, refused, ipopt).status != "optimal"
    for m in (a, b):
        get_relaxation(m).delta.set_value(1e-3)
        carry_multipliers(m)
    live, files = cache.solve(WARM, env=env), run_ipopt(b, WARM, ipopt)
    assert loaded(live, a) == loaded(files, b)
    assert _trace(trace) == ["optimize", "reoptimize", "optimize"]
    cache.close()


@pytest.mark.parametrize("text", ["mu_strategy adaptive", "nlp_scaling_method none"])
def test_the_driver_tells_build_time_options_apart(server, ipopt, tmp_path, text):  # noqa: F811
    """Only options the algorithm's builder reads make a request build anew (a new tolerance does not); the
    same build-time options twice re-optimise."""
    trace = tmp_path / "trace"
    a = _relaxed("qpec2_large")
    cache = NlCache(a, ipopt, get_relaxation(a))
    env = {"ROBOCOP_SERVER_TRACE": str(trace)}
    key, value = text.split()
    for options in (BASE, {**BASE, "tol": 1e-7}, {**BASE, key: value}, {**BASE, key: value, "tol": 1e-9}):
        assert cache.solve(options, env=env).status == "optimal"
    assert _trace(trace) == ["optimize", "reoptimize", "optimize", "reoptimize"]
    cache.close()


@pytest.mark.skipif(not _fresh(), reason="an Ipopt without mumps_keep_analysis (not recipe 2's build)")
def test_mumps_keeps_its_analysis_for_one_structure_when_asked(server, ipopt):  # noqa: F811
    """With ``mumps_keep_analysis yes`` (ipopt-3.11.9-mumps-keep-analysis.patch; a Resolver's warm re-solves set
    it) a re-optimisation whose KKT matrix has the structure of the last one analysed skips MUMPS's analysis, as
    the iterations of one solve do.  The pivot order is then the earlier matrix's, so the solve is the fresh
    process's to rounding, not bit for bit.  Without it (Ipopt's default), or for a new structure, each request
    analyses anew."""
    a, b = _relaxed("qpec2_large"), _relaxed("qpec2_large")
    cache = NlCache(a, ipopt, get_relaxation(a))
    keep = {**WARM, "print_level": 6, "mumps_keep_analysis": "yes"}
    steps = [
        (1.0, None, {**BASE, "print_level": 6}, True),  # the first solve analyses
        (1e-2, None, keep, False),  # kept
        (1e-3, None, {**WARM, "print_level": 6}, True),  # not asked to keep
        (1e-4, None, keep, False),  # the analysis the step before made anew is kept
        (1e-5, _fix_x1, keep, True),  # another structure
    ]
    for k, (delta, change, options, analyses) in enumerate(steps):
        _next_step((a, b), delta, change)
        live, files = cache.solve(options), run_ipopt(b, options, ipopt)
        assert live.nl_write == ("full" if k == 0 else "live"), cache.last_reason
        assert live.status == files.status == "optimal", f"step {k}"
        assert (ANALYSIS in live.log) is analyses and ANALYSIS in files.log, f"step {k}"
        assert live.objective == pytest.approx(files.objective, rel=1e-9, abs=1e-12), f"step {k}"
        pairs = zip(a.component_data_objects(pe.Var), b.component_data_objects(pe.Var))
        assert all(v.value == pytest.approx(w.value, rel=1e-6, abs=1e-7) for v, w in pairs), f"step {k}"
    cache.close()
