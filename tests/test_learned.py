"""Learned models as Pyomo expressions (pyomo_robocop.learned).

References are written out here independently of the module: the textbook GP mean (a double loop over
training points and inputs, no expansion of the square) and a plain numpy forward pass.  Values agree to
1e-10 relative (the expanded kernel exponent only reorders floating-point sums); gradients from Pyomo's
``differentiate`` agree with central differences of the numpy reference to 1e-6 (step 1e-6, O(h²) error).
"""

from __future__ import annotations

import math

import numpy as np
import pyomo.environ as pe
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pyomo.core.expr.calculus.derivatives import differentiate

import pyomo_robocop as prc
from pyomo_robocop.learned import (
    DenseNetwork,
    GaussianProcess,
    gp_block,
    gp_expression,
    network_block,
    network_expressions,
    network_residuals,
)
from pyomo_robocop.model.symbolic import Sym


# -- independent references -----------------------------------------------------------------------------------
def gp_reference(X, alpha, ell, signal, shift, scale, out_scale, out_shift, x):
    z = (np.asarray(x) - shift) / scale
    total = 0.0
    for i in range(X.shape[0]):
        r2 = sum(((X[i, j] - z[j]) / ell[j]) ** 2 for j in range(X.shape[1]))
        total += alpha[i] * signal * math.exp(-0.5 * r2)
    return out_shift + out_scale * total


def act_reference(name, z):
    return {
        "tanh": np.tanh,
        "sigmoid": lambda v: 1 / (1 + np.exp(-v)),
        "softplus": lambda v: np.log1p(np.exp(v)),
        "relu": lambda v: np.maximum(v, 0),
        "linear": lambda v: v,
    }[name](z)


def net_reference(Ws, bs, acts, x):
    h = np.asarray(x, dtype=float)
    for W, b, a in zip(Ws, bs, acts):
        h = act_reference(a, W @ h + b)
    return h


def random_gp(rng, N=40, d=3):
    return dict(
        X=rng.normal(size=(N, d)),
        alpha=rng.normal(size=N),
        ell=rng.uniform(0.4, 2.0, d),
        signal=float(rng.uniform(0.5, 2)),
        shift=rng.normal(size=d),
        scale=rng.uniform(0.5, 2.0, d),
        out_scale=float(rng.uniform(0.5, 3)),
        out_shift=float(rng.normal()),
    )


def make_gp(p):
    return GaussianProcess(
        p["X"], p["alpha"], p["ell"], p["signal"], p["shift"], p["scale"], p["out_scale"], p["out_shift"]
    )


def model_with_inputs(values):
    m = pe.ConcreteModel()
    m.x = pe.Var(range(len(values)))
    for j, v in enumerate(values):
        m.x[j].set_value(float(v))
    return m


points = st.lists(st.floats(-3, 3, allow_nan=False), min_size=3, max_size=3)


# -- Gaussian process --------------------------------------------------------------------------------------
@settings(max_examples=25, deadline=None)
@given(x=points, seed=st.integers(0, 2**16))
def test_gp_expression_matches_textbook_mean(x, seed):
    p = random_gp(np.random.default_rng(seed))
    gp = make_gp(p)
    m = model_with_inputs(x)
    expr = gp_expression(gp, [m.x[j] for j in range(3)])
    ref = gp_reference(
        p["X"], p["alpha"], p["ell"], p["signal"], p["shift"], p["scale"], p["out_scale"], p["out_shift"], x
    )
    assert pe.value(expr) == pytest.approx(ref, rel=1e-10, abs=1e-12)
    assert gp.predict(np.array(x)) == pytest.approx(ref, rel=1e-10, abs=1e-12)
    m.gp = gp_block(gp, m.x)
    assert pe.value(m.gp.output) == pytest.approx(ref, rel=1e-10, abs=1e-12)


def test_gp_far_from_data_is_the_prior_mean_without_overflow():
    """Inputs 1e3 length scales away: every kernel term underflows to 0 (exponent ≤ 0, no inf·0)."""
    gp = GaussianProcess(np.zeros((5, 2)), np.ones(5), [1.0, 1.0], output_shift=0.7)
    m = model_with_inputs([1e3, -1e3])
    assert pe.value(gp_expression(gp, [m.x[0], m.x[1]])) == 0.7


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_gp_gradient_matches_finite_differences(seed):
    rng = np.random.default_rng(seed)
    p = random_gp(rng)
    gp = make_gp(p)
    x0 = rng.normal(size=3)
    m = model_with_inputs(x0)
    expr = gp_expression(gp, [pe.sin(m.x[0]), m.x[1] * m.x[2], m.x[2]])  # inputs are expressions too

    def f(x):
        return gp.predict(np.array([math.sin(x[0]), x[1] * x[2], x[2]]))

    grad = differentiate(expr, wrt_list=[m.x[j] for j in range(3)])
    h = 1e-6
    fd = [(f(x0 + h * e) - f(x0 - h * e)) / (2 * h) for e in np.eye(3)]
    np.testing.assert_allclose(grad, fd, rtol=1e-6, atol=1e-8)


def test_gp_with_sym_inputs_returns_sym():
    gp = GaussianProcess(np.eye(2), [1.0, -1.0], [1.0, 2.0])
    m = model_with_inputs([0.3, -0.2])
    out = gp_expression(gp, np.array([Sym(m.x[0]), Sym(m.x[1])], dtype=object))
    assert isinstance(out, Sym)
    assert pe.value(out.expr) == pytest.approx(gp.predict([0.3, -0.2]), rel=1e-12)


def test_gp_fit_interpolates_and_roundtrips(tmp_path):
    rng = np.random.default_rng(3)
    Z = rng.uniform(-2, 2, size=(30, 2))
    y = np.sin(Z[:, 0]) * np.cos(Z[:, 1])
    gp = GaussianProcess.fit(Z, y, [0.8, 0.8], signal=2.5, noise=1e-8, output_scale=0.5, output_shift=0.1)
    np.testing.assert_allclose(gp.predict(Z), y, atol=1e-5)  # nearly noise-free GP interpolates its data
    gp.save(tmp_path / "gp.npz")
    back = GaussianProcess.load(tmp_path / "gp.npz")
    np.testing.assert_allclose(back.predict(Z[:5]), gp.predict(Z[:5]), rtol=1e-14)


class _GPDynamics:
    """x⁺ = x + h·(gp(x, u) - x): a learned one-step map inside a user class (explicit Euler)."""

    def __init__(self, gp, T=8):
        self.gp, self.T = gp, T
        self.times = 0.1 * np.arange(T + 1)

    def get_info(self):
        return 1, 0, 1, 0, 0, self.T, self.times, 0, 0

    def bounds(self, t):
        return [-5, -1e30, -1], [5, 1e30, 1]

    def initialpoint(self, t):
        return [0.0], [0.0], [], [0.0]

    def initialcondition(self):
        return [0.2]

    def objective(self, t, x, xdot, y, u, params):
        return (x[0] - 1.0) ** 2 + 0.1 * u[0] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        c[0] = xdot[0] - (gp_expression(self.gp, [x[0], u[0]]) - x[0])


def test_gp_as_dynamics_of_an_explicit_euler_problem(ipopt):
    """The optimised states equal a numpy rollout of the GP with the optimised controls (1e-8)."""
    rng = np.random.default_rng(4)
    Z = rng.uniform(-2, 2, size=(40, 2))
    gp = GaussianProcess.fit(Z, np.tanh(Z[:, 0] + Z[:, 1]), [1.0, 1.0], 1.0, 1e-6)
    tr = prc.transcribe(_GPDynamics(gp), scheme="explicit", ncp=1)
    res = prc.solve(tr, {"tol": 1e-10})
    assert res.status == "optimal"
    u = res.controls["u0"].to_numpy()
    x = [0.2]
    for uk in u:
        x.append(x[-1] + 0.1 * (gp.predict([x[-1], uk]) - x[-1]))
    np.testing.assert_allclose(res.states["x0"].to_numpy(), x, atol=1e-8)


# -- neural network -----------------------------------------------------------------------------------------
def random_net(rng, acts, widths=(3, 6, 5, 2)):
    Ws = [rng.normal(size=(widths[i + 1], widths[i])) for i in range(len(widths) - 1)]
    bs = [rng.normal(size=widths[i + 1]) for i in range(len(widths) - 1)]
    return Ws, bs, list(acts)


@settings(max_examples=25, deadline=None)
@given(x=points, seed=st.integers(0, 2**16), act=st.sampled_from(["tanh", "sigmoid", "softplus"]))
def test_network_expressions_match_numpy(x, seed, act):
    Ws, bs, acts = random_net(np.random.default_rng(seed), [act, "tanh", "linear"])
    net = DenseNetwork(Ws, bs, acts)
    m = model_with_inputs(x)
    out = network_expressions(net, m.x)
    ref = net_reference(Ws, bs, acts, x)
    np.testing.assert_allclose([pe.value(o) for o in out], ref, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(net.forward(np.array(x)), ref, rtol=1e-10, atol=1e-12)
    m.nn = network_block(net, m.x)
    np.testing.assert_allclose([pe.value(m.nn.output[i]) for i in range(2)], ref, rtol=1e-10, atol=1e-12)


def test_network_scaling_and_sym():
    rng = np.random.default_rng(5)
    Ws, bs, acts = random_net(rng, ["sigmoid", "softplus", "linear"])
    net = DenseNetwork(
        Ws, bs, acts, input_shift=[1, 2, 3], input_scale=[2, 2, 4], output_shift=[0.5, -1], output_scale=[3, 0.1]
    )
    x = np.array([0.1, -0.4, 2.0])
    ref = np.array([0.5, -1]) + np.array([3, 0.1]) * net_reference(Ws, bs, acts, (x - [1, 2, 3]) / [2, 2, 4])
    m = model_with_inputs(x)
    out = network_expressions(net, [Sym(m.x[j]) for j in range(3)])
    assert all(isinstance(o, Sym) for o in out)
    np.testing.assert_allclose([pe.value(o.expr) for o in out], ref, rtol=1e-12)


def test_softplus_network_gradient_matches_finite_differences():
    """Pyomo's ``differentiate`` knows exp/log but not tanh; tanh and sigmoid are checked by the ASL below."""
    rng = np.random.default_rng(6)
    Ws, bs, acts = random_net(rng, ["softplus", "softplus", "linear"])
    net = DenseNetwork(Ws, bs, acts)
    x0 = rng.normal(size=3)
    m = model_with_inputs(x0)
    out = network_expressions(net, m.x)
    h = 1e-6
    for i in range(2):
        grad = differentiate(out[i], wrt_list=[m.x[j] for j in range(3)])
        fd = [
            (net_reference(Ws, bs, acts, x0 + h * e)[i] - net_reference(Ws, bs, acts, x0 - h * e)[i]) / (2 * h)
            for e in np.eye(3)
        ]
        np.testing.assert_allclose(grad, fd, rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize("compiled", [False, "auto"])
@pytest.mark.parametrize("act", ["tanh", "sigmoid", "softplus"])
def test_asl_derivatives_pass_ipopts_checker(act, compiled, ipopt):
    """First and second derivatives as the ASL computes them from the .nl file (expressions, or the compiled
    functions the file calls), against Ipopt's finite differences (derivative_test second-order, its default
    relative tolerance 1e-4)."""
    rng = np.random.default_rng(10)
    Ws, bs, acts = random_net(rng, [act, act, "linear"])
    net = DenseNetwork(Ws, bs, acts)
    p = random_gp(rng, N=30)
    m = model_with_inputs(rng.normal(size=3))
    out = network_expressions(net, m.x, compiled=compiled)
    g = gp_expression(make_gp(p), [m.x[0], out[0], out[1]], compiled=compiled)
    m.obj = pe.Objective(expr=g**2 + out[0] * out[1])
    m.con = pe.Constraint(expr=g + pe.tanh(out[1]) <= 10)
    run = prc.run_ipopt(m, {"derivative_test": "second-order", "max_iter": 0})
    assert "Starting derivative checker" in run.log
    assert "No errors detected by derivative checker" in run.log, run.log[-2000:]


def test_relu_network_solved_as_mpcc_matches_forward_pass(ipopt):
    """Inputs fixed at random points; the pairs alone must reproduce max(z, 0): the objective (sum of the
    outputs) would rather move the ReLU values, so a loose relaxation would show.  Residual tol 1e-8."""
    rng = np.random.default_rng(7)
    Ws, bs, acts = random_net(rng, ["relu", "relu", "linear"], widths=(2, 6, 4, 2))
    net = DenseNetwork(Ws, bs, acts)
    X = rng.normal(size=(3, 2))
    m = pe.ConcreteModel()
    m.x = pe.Var(range(3), range(2))
    m.nn = pe.Block(range(3))
    for k in range(3):
        for j in range(2):
            m.x[k, j].fix(float(X[k, j]))
        m.nn[k].transfer_attributes_from(network_block(net, [m.x[k, j] for j in range(2)]))
    m.obj = pe.Objective(expr=sum(m.nn[k].output[i] for k in range(3) for i in range(2)))
    out = prc.solve_mpcc(m)  # default residual tol 1e-8
    assert out.status == "optimal", out.message
    got = np.array([[pe.value(m.nn[k].output[i]) for i in range(2)] for k in range(3)])
    np.testing.assert_allclose(got, [net_reference(Ws, bs, acts, x) for x in X], atol=1e-7)


def test_network_residuals_for_a_user_class():
    """y holds (output, slack) per ReLU unit; at y = the forward pass values the residuals vanish."""
    rng = np.random.default_rng(8)
    Ws, bs, acts = random_net(rng, ["relu", "linear"], widths=(2, 3, 1))
    net = DenseNetwork(Ws, bs, acts)
    x = np.array([0.4, -0.9])
    z = Ws[0] @ x + bs[0]
    yv = np.ravel(np.c_[np.maximum(z, 0), np.maximum(z, 0) - z])
    m = pe.ConcreteModel()
    m.y = pe.Var(range(6))
    for j, v in enumerate(yv):
        m.y[j].set_value(float(v))
    out, res = network_residuals(net, [float(x[0]), float(x[1])], [m.y[j] for j in range(6)])
    np.testing.assert_allclose([pe.value(r) for r in res], 0, atol=1e-14)
    assert pe.value(out[0]) == pytest.approx(net_reference(Ws, bs, acts, x)[0], rel=1e-12)
    v1, f1, v2, f2 = net.complementarity_info(offset=2)
    assert list(v1) == [2, 4, 6] and list(v2) == [3, 5, 7] and not f1.any() and not f2.any()
    with pytest.raises(ValueError, match="ReLU layers"):
        network_expressions(net, [0.0, 0.0])


def test_network_roundtrip(tmp_path):
    rng = np.random.default_rng(9)
    net = DenseNetwork(*random_net(rng, ["tanh", "relu", "linear"]), input_scale=[1, 2, 3])
    net.save(tmp_path / "net.npz")
    back = DenseNetwork.load(tmp_path / "net.npz")
    x = rng.normal(size=(4, 3))
    np.testing.assert_allclose(back.forward(x), net.forward(x), rtol=1e-15)
    assert back.activations == net.activations


# -- bad input ------------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(X=np.ones((4, 2)), alpha=np.ones(3), lengthscales=[1, 1]), "alpha has 3 entries but X has N = 4"),
        (
            dict(X=np.ones((4, 2)), alpha=np.ones(4), lengthscales=[1, 1, 1]),
            "lengthscales has 3 entries but X has d = 2",
        ),
        (dict(X=np.ones((4, 2)), alpha=np.ones(4), lengthscales=[1, 0]), r"lengthscales\[1\] = 0.0 must be > 0"),
        (dict(X=np.ones((4, 2)), alpha=np.ones(4), lengthscales=[-1, 1]), r"lengthscales\[0\] = -1.0 must be > 0"),
        (dict(X=np.ones(4), alpha=np.ones(4), lengthscales=[1]), "X .* must be a 2-D array"),
        (
            dict(X=np.array([[1, np.nan]]), alpha=[1], lengthscales=[1, 1]),
            r"non-finite value \(nan\) at index \(0, 1\)",
        ),
        (dict(X=np.ones((2, 2)), alpha=[1, np.inf], lengthscales=[1, 1]), "alpha holds a non-finite value"),
        (dict(X=np.ones((2, 2)), alpha=[1, 1], lengthscales=[1, 1], signal=0), "signal = 0.0 must be > 0"),
        (
            dict(X=np.ones((2, 2)), alpha=[1, 1], lengthscales=[1, 1], input_scale=[1, 2, 3]),
            "input_scale has shape",
        ),
    ],
)
def test_gp_bad_input(kwargs, message):
    with pytest.raises(ValueError, match=message):
        GaussianProcess(**kwargs)


def test_gp_wrong_number_of_inputs():
    gp = GaussianProcess(np.ones((2, 3)), [1, 1], [1, 1, 1])
    with pytest.raises(ValueError, match="takes 3 inputs, got 2"):
        gp_expression(gp, [0.0, 1.0])


@pytest.mark.parametrize(
    "weights, biases, acts, message",
    [
        (
            [np.ones((4, 2)), np.ones((3, 5))],
            [np.ones(4), np.ones(3)],
            "tanh",
            r"weights\[1\] has shape \(3, 5\): it takes 5 inputs but layer 0 has 4",
        ),
        ([np.ones((4, 2))], [np.ones(3)], "tanh", r"biases\[0\] has 3 entries, weights\[0\] has 4 rows"),
        ([np.ones((4, 2)), np.ones((1, 4))], [np.ones(4)], "tanh", "2 weight matrices but 1 bias vectors"),
        ([np.array([[1.0, np.nan]])], [np.ones(1)], "tanh", r"weights\[0\] holds a non-finite value \(nan\)"),
        ([np.ones((1, 2))], [np.array([np.nan])], "tanh", r"biases\[0\] holds a non-finite value"),
        ([np.ones((1, 2))], [np.ones(1)], ["swish"], "'swish' is not one of"),
        ([np.ones((1, 2))], [np.ones(1)], ["tanh", "tanh"], "1 layers but 2 activations"),
        ([], [], "tanh", "at least one layer"),
    ],
)
def test_network_bad_input(weights, biases, acts, message):
    with pytest.raises(ValueError, match=message):
        DenseNetwork(weights, biases, acts)


def test_pendulum_swing_up_through_a_tanh_network(ipopt, example_script):
    """examples/pendulum_nn.py: a 16-unit tanh network trained on the simulated pendulum gives the physics
    model's swing-up to within 1 % in J (observed 3.6e-3) and 0.05 rad in θ (observed 0.010)."""
    out = example_script("pendulum_nn").compare(16)
    assert out["status_physics"] == out["status_network"] == "optimal"
    assert out["J_physics"] == pytest.approx(19.88562742, rel=1e-6)
    assert out["J_network"] == pytest.approx(out["J_physics"], rel=1e-2)
    assert out["max_theta_difference"] < 0.05
