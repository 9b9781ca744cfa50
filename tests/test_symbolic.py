"""User numpy code on wrapped Pyomo variables builds expressions that evaluate like numpy on floats."""

import numpy as np
import pyomo.environ as pe
from hypothesis import given, settings
from hypothesis import strategies as st

from pyomo_robocop.model.symbolic import unwrap, wrap_array


def _user_function(x):
    """Numpy idioms seen in PyRoboCOP classes: ufuncs, dot, norm, array of expressions, powers, abs."""
    rot = np.array([[np.cos(x[2]), -np.sin(x[2])], [np.sin(x[2]), np.cos(x[2])]])
    v = np.dot(rot, np.array([x[0], x[1]]))
    w = np.matmul(np.eye(2) * 2.0, v) - np.array([0.5, -0.25])
    return (
        np.linalg.norm(w)
        + np.exp(-(x[0] ** 2))
        + np.tanh(x[1]) * np.sqrt(1.0 + x[2] ** 2)
        + abs(x[0] - x[1])
        + np.arctan(x[2]) / (2.0 + np.cos(x[0]))
        + np.float64(3.0) * x[1] ** 3
        + np.sum(x) ** 2
        + (x * np.array([1.0, 2.0, 3.0])).dot(x)
    )


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-3, 3), min_size=3, max_size=3))
def test_expression_matches_numpy(values):
    m = pe.ConcreteModel()
    m.x = pe.Var(range(3))
    for i, v in enumerate(values):
        m.x[i].set_value(v)
    expr = unwrap(_user_function(wrap_array([m.x[i] for i in range(3)])), "test")
    assert pe.value(expr) == np.float64(_user_function(np.array(values))).item() or np.isclose(
        pe.value(expr), _user_function(np.array(values)), rtol=1e-12, atol=1e-12
    )


def test_parameter_column_and_one_element_arrays():
    m = pe.ConcreteModel()
    m.p = pe.Var(initialize=2.0)
    m.x = pe.Var(initialize=3.0)
    params = np.empty((1, 1), dtype=object)
    params[0, 0] = wrap_array([m.p])[0]
    x = wrap_array([m.x])
    # the reference hands params as an (n_p, 1) array: params[0] * x[0] is a 1-element array
    value = unwrap(params[0] * x[0] ** 2, "objective()")
    assert pe.value(value) == 18.0
