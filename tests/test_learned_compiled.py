"""Learned models compiled to AMPL imported functions (learned.compiled) against the expression route.

The reference is the expression route itself: its Pyomo expression is differentiated exactly (value, gradient,
Hessian) by a small second-order forward-mode evaluator below.  Tolerance 1e-10 relative to the largest entry of
the same quantity: both routes compute the same formulas in double precision, in other orders (observed ≤ 4e-14);
entries that cancel to ~0 cannot be compared relative to themselves.
"""

from __future__ import annotations

import logging
import os
import threading

import numpy as np
import pyomo.environ as pe
import pytest
from pyomo.common.numeric_types import native_numeric_types

from pyomo_robocop._pyomo_compat import external_call_target
from pyomo_robocop.learned import DenseNetwork, GaussianProcess, gp_expression, network_expressions
from pyomo_robocop.learned import compiled as comp
from pyomo_robocop.learned.compiled import LearnedCompileError

needs_compiler = pytest.mark.skipif(isinstance(comp.find_toolchain(), str), reason="no C compiler or funcadd.h")


# -- the reference: the expression route differentiated exactly ------------------------------------------------
class Jet:
    """Value, gradient (n,) and Hessian (n, n) of a scalar."""

    def __init__(self, v, g, H):
        self.v, self.g, self.H = v, g, H

    @staticmethod
    def const(v, n):
        return Jet(float(v), np.zeros(n), np.zeros((n, n)))

    def __add__(self, o):
        return Jet(self.v + o.v, self.g + o.g, self.H + o.H)

    def __mul__(self, o):
        H = self.v * o.H + o.v * self.H + np.outer(self.g, o.g) + np.outer(o.g, self.g)
        return Jet(self.v * o.v, self.v * o.g + o.v * self.g, H)

    def chain(self, f0, f1, f2):
        return Jet(f0, f1 * self.g, f1 * self.H + f2 * np.outer(self.g, self.g))


def _unary(name, a):
    v = a.v
    if name == "exp":
        return a.chain(np.exp(v), np.exp(v), np.exp(v))
    if name == "tanh":
        t = np.tanh(v)
        return a.chain(t, 1 - t * t, -2 * t * (1 - t * t))
    if name == "log":
        return a.chain(np.log(v), 1 / v, -1 / v**2)
    if name == "sin":
        return a.chain(np.sin(v), np.cos(v), -np.sin(v))
    if name == "cos":
        return a.chain(np.cos(v), -np.sin(v), -np.cos(v))
    raise AssertionError(f"no rule for {name}")


def jet(node, xs, memo=None):
    """The Jet of a Pyomo expression in the variables ``xs``."""
    memo = {} if memo is None else memo
    n = len(xs)
    if node.__class__ in native_numeric_types:
        return Jet.const(node, n)
    if id(node) in memo:
        return memo[id(node)]
    if node.is_named_expression_type():
        out = jet(node.expr, xs, memo)
    elif node.is_expression_type():
        args = [jet(a, xs, memo) for a in node.args]
        kind = type(node).__name__.replace("NPV_", "")
        if kind in ("SumExpression", "LinearExpression"):
            out = args[0]
            for a in args[1:]:
                out = out + a
        elif kind in ("ProductExpression", "MonomialTermExpression"):
            out = args[0] * args[1]
        elif kind == "NegationExpression":
            out = Jet(-args[0].v, -args[0].g, -args[0].H)
        elif kind == "DivisionExpression":
            out = args[0] * args[1].chain(1 / args[1].v, -1 / args[1].v ** 2, 2 / args[1].v ** 3)
        elif kind == "PowExpression":
            p = args[1].v
            out = args[0].chain(args[0].v ** p, p * args[0].v ** (p - 1), p * (p - 1) * args[0].v ** (p - 2))
        elif kind == "UnaryFunctionExpression":
            out = _unary(node.getname(), args[0])
        else:
            raise AssertionError(f"no rule for {kind}")
    elif node.is_variable_type() and any(node is x for x in xs):
        i = next(k for k, x in enumerate(xs) if node is x)
        out = Jet(node.value, np.eye(n)[i], np.zeros((n, n)))
    else:
        out = Jet.const(pe.value(node), n)
    memo[id(node)] = out
    return out


def compiled_fgh(expr, point):
    """Value, gradient and full Hessian of a compiled call at ``point`` (through Pyomo's ctypes route)."""
    f, g, h = external_call_target(expr)[0].evaluate_fgh(list(point))
    n = len(point)
    H = np.zeros((n, n))
    for j in range(n):
        for i in range(j + 1):
            H[i, j] = H[j, i] = h[i + j * (j + 1) // 2]
    return f, np.array(g), H


def assert_same(compiled, reference):
    for name, c, r in zip(("value", "gradient", "Hessian"), compiled, (reference.v, reference.g, reference.H)):
        r = np.asarray(r, dtype=float)
        scale = max(float(np.abs(r).max()), 1e-300)
        np.testing.assert_allclose(c, r, rtol=1e-10, atol=1e-10 * scale, err_msg=name)


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """A fresh private library cache for the test."""
    folder = tmp_path / "cache"
    monkeypatch.setenv(comp.CACHE_ENV, str(folder))
    return folder


def _gp(rng, N=40, d=3):
    return GaussianProcess(
        rng.normal(size=(N, d)),
        rng.normal(size=N),
        rng.uniform(0.5, 2, d),
        1.3,
        input_shift=rng.normal(size=d),
        input_scale=rng.uniform(0.5, 2, d),
        output_scale=2.0,
        output_shift=0.5,
    )


def _net(rng, acts, n_in=4, width=(6, 5), n_out=3):
    sizes = [n_in, *width, n_out]
    Ws = [rng.normal(size=(sizes[i + 1], sizes[i])) for i in range(len(sizes) - 1)]
    bs = [rng.normal(size=s) for s in sizes[1:]]
    return DenseNetwork(
        Ws,
        bs,
        acts,
        input_shift=rng.normal(size=n_in),
        input_scale=rng.uniform(1, 2, n_in),
        output_shift=rng.normal(size=n_out),
        output_scale=rng.uniform(1, 2, n_out),
    )


def _vars(rng, n):
    m = pe.ConcreteModel()
    m.x = pe.Var(range(n))
    return m, [m.x[j] for j in range(n)]


# -- equal to the expression route -----------------------------------------------------------------------------
@needs_compiler
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_compiled_gp_equals_expression_route(seed, cache):
    rng = np.random.default_rng(seed)
    gp = _gp(rng)
    m, xs = _vars(rng, 3)
    expression = gp_expression(gp, xs, compiled=False)
    call = gp_expression(gp, xs, compiled=True)
    assert type(call).__name__ == "ExternalFunctionExpression"
    for _ in range(5):
        point = rng.normal(size=3) * 1.5
        for x, v in zip(xs, point):
            x.set_value(float(v))
        assert_same(compiled_fgh(call, point), jet(expression, xs))
        assert pe.value(call) == pytest.approx(gp.predict(point), rel=1e-12)


@needs_compiler
@pytest.mark.parametrize(
    "acts",
    [
        ["tanh", "tanh", "linear"],
        ["sigmoid", "softplus", "linear"],
        ["softplus", "linear", "tanh"],
        ["linear", "sigmoid", "sigmoid"],
    ],
)
def test_compiled_network_equals_expression_route(acts, cache):
    rng = np.random.default_rng(len("".join(acts)))
    net = _net(rng, acts)
    m, xs = _vars(rng, 4)
    expressions = network_expressions(net, xs, compiled=False)
    calls = network_expressions(net, xs, compiled=True)
    assert len(calls) == 3 and len({external_call_target(c)[2] for c in calls}) == 3
    for _ in range(4):
        point = rng.normal(size=4) * 2
        for x, v in zip(xs, point):
            x.set_value(float(v))
        forward = net.forward(point)
        for k in range(3):
            assert_same(compiled_fgh(calls[k], point), jet(expressions[k], xs))
            assert pe.value(calls[k]) == pytest.approx(forward[k], rel=1e-12)


@needs_compiler
def test_outputs_share_one_point_and_the_cache_follows_the_request(cache):
    """Value-only, then gradient, then Hessian calls at one point, other outputs, another point: each answer
    is the one a fresh evaluation gives (the per-thread cache never hands back a lower level or an old point)."""
    rng = np.random.default_rng(7)
    net = _net(rng, ["tanh", "sigmoid", "linear"])
    m, xs = _vars(rng, 4)
    calls = network_expressions(net, xs, compiled=True)
    fresh = _net(rng, ["tanh", "sigmoid", "linear"])  # a second library: evaluating it clears nothing in the first
    other = network_expressions(fresh, xs, compiled=True)
    p, q = rng.normal(size=4), rng.normal(size=4)
    reference = {k: [compiled_fgh(calls[k], p), compiled_fgh(calls[k], q)] for k in range(3)}
    for k in (2, 0, 1):
        fcn = external_call_target(calls[k])[0]
        assert fcn.evaluate(list(p)) == reference[k][0][0]
        external_call_target(other[k])[0].evaluate(list(q))
        f, g, _ = fcn.evaluate_fgh(list(p), fgh=1)
        assert f == reference[k][0][0] and g == list(reference[k][0][1])
        np.testing.assert_array_equal(compiled_fgh(calls[k], p)[2], reference[k][0][2])
        np.testing.assert_array_equal(compiled_fgh(calls[k], q)[1], reference[k][1][1])


@needs_compiler
def test_library_is_cached_by_the_parameters_in_the_users_folder(cache, monkeypatch):
    rng = np.random.default_rng(3)
    gp = _gp(rng)
    m, xs = _vars(rng, 3)
    builds = []
    real_build = comp.build
    monkeypatch.setattr(comp, "build", lambda *a: builds.append(a[1]) or real_build(*a))
    first = external_call_target(gp_expression(gp, xs, compiled=True))[1]
    assert os.path.isabs(first) and os.path.dirname(first) == str(cache.resolve())
    assert cache.stat().st_mode & 0o077 == 0  # created private
    same = GaussianProcess(
        gp.X.copy(), gp.alpha.copy(), gp.lengthscales, gp.signal, gp.input_shift, gp.input_scale, 2.0, 0.5
    )
    comp._LIBRARIES.clear()  # a new process: only the folder remembers
    assert external_call_target(gp_expression(same, xs, compiled=True))[1] == first
    changed = GaussianProcess(
        gp.X, gp.alpha * (1 + 1e-15), gp.lengthscales, 1.3, gp.input_shift, gp.input_scale, 2.0, 0.5
    )
    assert external_call_target(gp_expression(changed, xs, compiled=True))[1] != first
    assert len(builds) == 2 and sorted(p.name for p in cache.iterdir() if p.suffix == ".so") == sorted(
        p.name for p in builds
    )


@needs_compiler
def test_concurrent_builds_and_evaluations_from_threads(cache):
    rng = np.random.default_rng(11)
    net = _net(rng, ["softplus", "tanh", "linear"], width=(32, 32))
    from pyomo_robocop.learned.c_source import network_source

    toolchain = comp.find_toolchain()
    cache.mkdir(mode=0o700)
    target = cache / "robocop_net_race.so"
    errors = []

    def build():
        try:
            comp.build(network_source(net, "robocop_net_race"), target, toolchain)
        except Exception as exc:  # noqa: BLE001 - reported below
            errors.append(exc)

    threads = [threading.Thread(target=build) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors and sorted(p.name for p in cache.iterdir()) == ["robocop_net_race.c", "robocop_net_race.so"]
    m, xs = _vars(rng, 4)
    calls = network_expressions(net, xs, compiled=True)
    points = rng.normal(size=(8, 4))
    serial = [[compiled_fgh(c, p)[1] for c in calls] for p in points]
    results = {}

    def evaluate(i):
        for _ in range(50):
            results[i] = [compiled_fgh(c, points[i])[1] for c in calls]

    threads = [threading.Thread(target=evaluate, args=(i,)) for i in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for i in range(8):
        np.testing.assert_array_equal(np.array(results[i]), np.array(serial[i]))


# -- bad input -------------------------------------------------------------------------------------------------
def test_route_must_be_true_false_or_auto():
    gp = _gp(np.random.default_rng(0))
    with pytest.raises(ValueError, match="compiled='yes': use True, False or 'auto'"):
        gp_expression(gp, [0.1, 0.2, 0.3], compiled="yes")


def test_no_compiler_falls_back_under_auto_and_is_an_error_when_required(cache, monkeypatch, caplog):
    monkeypatch.setenv("CC", "/nonexistent/robocop-cc")
    rng = np.random.default_rng(5)
    gp = _gp(rng)
    m, xs = _vars(rng, 3)
    with caplog.at_level(logging.INFO, logger="pyomo_robocop.learned.compiled"):
        out = gp_expression(gp, xs)
    assert out.is_named_expression_type()  # the expression route
    assert (
        "evaluated as Pyomo expressions (no C compiler ($CC = '/nonexistent/robocop-cc' not found))" in caplog.text
    )
    with pytest.raises(LearnedCompileError, match="no C compiler"):
        gp_expression(gp, xs, compiled=True)


@needs_compiler
def test_compile_error_names_the_compilers_message(cache, tmp_path, monkeypatch, caplog):
    broken = tmp_path / "include"
    broken.mkdir()
    (broken / "funcadd.h").write_text("#error robocop test: this funcadd.h is broken\n")
    monkeypatch.setenv(comp.INCLUDE_ENV, str(broken))
    rng = np.random.default_rng(6)
    net = _net(rng, ["tanh", "linear"], width=(4,))
    m, xs = _vars(rng, 4)
    with pytest.raises(
        LearnedCompileError, match="(?s)compiling a learned model failed.*this funcadd.h is broken"
    ):
        network_expressions(net, xs, compiled=True)
    with caplog.at_level(logging.WARNING, logger="pyomo_robocop.learned.compiled"):
        out = network_expressions(net, xs)
    assert type(out[0]).__name__ != "ExternalFunctionExpression" and "compiling failed" in caplog.text
    assert not list(cache.iterdir())  # nothing half-built left in the cache


def test_missing_header_and_unsafe_cache(cache, tmp_path, monkeypatch):
    monkeypatch.setenv(comp.INCLUDE_ENV, str(tmp_path / "nowhere"))
    assert "no funcadd.h in" in comp.find_toolchain()
    open_folder = tmp_path / "shared"
    open_folder.mkdir()
    open_folder.chmod(0o777)
    monkeypatch.setenv(comp.CACHE_ENV, str(open_folder))
    with pytest.raises(LearnedCompileError, match="writable by others"):
        comp.cache_dir()


# -- end to end: the .nl names the library, the executable loads it (PYOMO_AMPLFUNC) ---------------------------
@needs_compiler
def test_pendulum_through_a_network_is_the_same_solve_on_both_routes(ipopt, example_script, tmp_path):
    """examples/pendulum_nn.py's problem with a briefly trained network: the compiled route reaches the
    expression route's J to 1e-8 (both give Ipopt the same function; observed equal) with a .nl file at
    most a third of the size (observed 1/3.9 for 8 units: most of the file is the pendulum's collocation rows)."""
    import pyomo_robocop as prc
    from pyomo_robocop.testing.learned_models import NeuralPendulum

    net, _ = example_script("pendulum_nn").train(width=8, epochs=300)
    runs, sizes = {}, {}
    for compiled in (False, True):
        tr = prc.transcribe(NeuralPendulum(net, compiled), scheme="radau", ncp=1)
        path = tmp_path / f"{compiled}.nl"
        tr.model.write(str(path), format="nl")
        sizes[compiled] = path.stat().st_size
        runs[compiled] = prc.solve(tr, {"tol": 1e-8})
    assert runs[True].status == runs[False].status == "optimal"
    assert runs[True].objective == pytest.approx(runs[False].objective, rel=1e-8)
    assert sizes[True] < sizes[False] / 3


@pytest.mark.slow
@needs_compiler
def test_maze_ring1_is_the_same_solve_on_both_routes(ipopt, example_script):
    """examples/maze/maze.py, ring 1: the compiled GP gives the expression route's J to 1e-8 (observed 6e-11:
    Ipopt stops both at tol 1e-6 after the same 8 iterations) and the same plan to 1e-7 rad."""
    maze = example_script("maze/maze")
    compiled, expressions = maze.solve_ring(1, compiled=True), maze.solve_ring(1, compiled=False)
    assert compiled.result.objective == pytest.approx(expressions.result.objective, rel=1e-8)
    assert compiled.result.iterations == expressions.result.iterations
    np.testing.assert_allclose(compiled.planned, expressions.planned, atol=1e-7)


@needs_compiler
@pytest.mark.parametrize("rule", ["barrier", "barrier_in_run"])
def test_compiled_gp_in_a_delta_loop(rule, ipopt):
    """A compiled GP inside an MPCC: the δ loop (rows rewritten every step, the NlCache never splicing a file
    with external functions) and the in-run rule (a second function library, robocop_delta) both reach the
    expression route's solution (1e-6: each loop stops at its own tolerance)."""
    from pyomo.mpec import Complementarity, complements

    from pyomo_robocop import solve_mpcc

    rng = np.random.default_rng(8)
    Z = rng.uniform(-2, 2, size=(30, 2))
    gp = GaussianProcess.fit(Z, np.sin(Z[:, 0]) + 0.5 * Z[:, 1], [1.0, 1.0], 1.0, 1e-6)
    solutions = {}
    for compiled in (False, True):
        m = pe.ConcreteModel()
        m.a = pe.Var(bounds=(0, 2), initialize=0.5)
        m.b = pe.Var(bounds=(0, 2), initialize=0.5)
        m.cc = Complementarity(expr=complements(m.a >= 0, m.b >= 0))
        m.obj = pe.Objective(
            expr=(gp_expression(gp, [m.a, m.b], compiled=compiled) - 1.2) ** 2 + 0.1 * (m.a + m.b)
        )
        out = solve_mpcc(m, rule=rule, progress=False)
        assert out.status == "optimal", out
        solutions[compiled] = (m.a.value, m.b.value, pe.value(m.obj))
    np.testing.assert_allclose(solutions[True], solutions[False], atol=1e-6)
