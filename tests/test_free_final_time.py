"""Issue 17 item 2: a free final time in the OCP verbs — t_f a decision on the scaled grid, results in physical
time — checked on the bang-bang double integrator against its closed forms."""

import numpy as np
import pytest

import pyomo_robocop as prc
from pyomo_robocop.testing.ocps import double_integrator, vbp_ocp


def test_the_example_reaches_both_closed_forms(example_script, capsys):
    # T = 82 puts every switch on an element boundary (examples/min_time_double_integrator.py): the discrete
    # optimum is the exact t_f, and what remains is Ipopt's tol = 1e-6 (measured 3.7e-6 relative)
    ns = example_script("min_time_double_integrator")
    results = ns.main()
    for vmax, exact in ns.EXACT.items():
        res = results[vmax]
        assert res.status == "optimal", res.message
        assert res.parameters["tf"] == pytest.approx(exact, rel=1e-5)
    assert "t_f = 2.05" in capsys.readouterr().out
    # bang-bang: u = +1 then -1 (away from the switch and the ends the barrier keeps it within 1e-4 of the bound)
    u = results[None].controls["u"]
    assert u[u.index < 0.9].min() > 1 - 1e-4 and u[u.index > 1.1].max() < -1 + 1e-4


def test_the_exact_value_at_a_tight_tolerance():
    res = double_integrator(82, 0.8).solve(options={"tol": 1e-10})
    assert res.parameters["tf"] == pytest.approx(2.05, rel=1e-7)  # measured 6e-9


def test_results_are_indexed_by_physical_time():
    res = double_integrator(40).solve()
    tf = res.parameters["tf"]
    assert res.info["tf"] == tf
    for frame in (res.states, res.derivatives, res.controls):
        assert frame.index.name == "time"
        assert np.allclose(frame.index.to_numpy(), tf * frame["tau"].to_numpy(), rtol=0, atol=1e-14)
    assert res.states.index[0] == 0.0 and res.states.index[-1] == pytest.approx(tf, rel=1e-14)
    assert res.states["tau"].iloc[-1] == 1.0
    # derivatives are physical rates: dx/dt = v at every collocation point (Radau-1: the element's end), to the
    # rows' feasibility at Ipopt's tol = 1e-6 (measured 4.9e-9); dx/dτ would be t_f = 2 times larger
    v_at = res.states["v"].loc[res.derivatives.index]
    assert np.allclose(res.derivatives["dx"].to_numpy(), v_at.to_numpy(), rtol=0, atol=1e-7)


def test_v_t_is_the_physical_time():
    # x' = t from 0 on T implicit-Euler elements of width h = t_f/T: x(t_f) = h·Σ_k k·h = t_f²·(T + 1)/(2T),
    # with t_f pinned at 1.5 by its bounds and minimised anyway
    T = 6
    ocp = prc.OCP(T=T, tf=(1.5, 1.5))
    ocp.state("x", start=0.0)
    ocp.control("u", lb=-1, ub=1)
    ocp.set_der("x", lambda v: v.t)
    ocp.add_objective(running=lambda v: v.u**2, terminal=lambda v: v.tf)
    res = ocp.solve()
    assert res.status == "optimal", res.message
    assert res.final_state[0] == pytest.approx(1.5**2 * (T + 1) / (2 * T), rel=1e-9)


def test_rate_bounds_hold_for_the_physical_rate():
    # |x'| <= 0.8 as a rate bound (a slack on the physical rate v) is the speed bound of the example
    ocp = prc.OCP(T=82, tf=(0.1, 10.0), tf_init=3.0)
    ocp.state("x", start=0.0, end=1.0, rate=(-0.8, 0.8))
    ocp.state("v", start=0.0, end=0.0)
    ocp.control("u", lb=-1.0, ub=1.0)
    ocp.set_der("x", lambda v: v.v)
    ocp.set_der("v", lambda v: v.u)
    ocp.add_objective(terminal=lambda v: v.tf)
    res = ocp.solve()
    assert res.status == "optimal", res.message
    assert res.parameters["tf"] == pytest.approx(2.05, rel=1e-5)
    assert res.derivatives["dx"].max() <= 0.8 + 1e-6
    assert list(res.info["slacks"].columns)[:2] == ["tau", "rate#x"]  # the package's slack, not the user's


def test_complementarity_pairs_keep_a_free_final_time():
    # VBP example 1 (spec §6.11) with t_f in [0.5, 1]: the δ loop runs on the scaled problem with its pair; the
    # optimum puts t_f at its upper bound (measured 1 - 1.3e-8), where the NLP is the fixed horizon's
    res = vbp_ocp(T=20, tf=(0.5, 1.0), tf_init=0.8).solve()
    assert res.status == "optimal", res.message
    assert res.info["residual"] <= 1e-8
    assert res.parameters["tf"] == pytest.approx(1.0, abs=1e-6)
    assert res.states.index[-1] == pytest.approx(res.parameters["tf"], rel=1e-12)
    fixed = vbp_ocp(T=20, tf=1.0).solve()
    assert res.objective == pytest.approx(fixed.objective, rel=1e-6)


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"tf": (2.0, 1.0)}, r"tf = \(2.0, 1.0\): lb = 2.0 > ub = 1.0"),
        ({"tf": (0.0, 1.0)}, r"lower bound 0.0 of a free final time must be a positive finite number"),
        ({"tf": (-1.0, 1.0)}, r"lower bound -1.0 of a free final time must be a positive"),
        ({"tf": (np.nan, 1.0)}, r"tf = \(nan, 1.0\): lb = nan must be a number"),
        ({"tf": (0.1, np.nan)}, r"ub = nan must be a number"),
        ({"tf": (0.1, np.inf)}, r"has no upper bound: give a guess tf_init"),
        ({"tf": (0.1, 1.0), "tf_init": 2.0}, r"tf_init = 2.0 lies outside tf = \(0.1, 1.0\)"),
        ({"tf": (0.1, 1.0), "tf_init": np.nan}, r"tf_init = nan must be a finite number"),
        ({"tf": 5.0, "tf_init": 3.0}, r"tf_init = 3.0 is the guess of a free final time, but tf = 5.0 is fixed"),
        ({"tf": (0.1, 1.0, 2.0)}, r"must be a positive final time \(a number\) or \(lb, ub\)"),
        ({"tf": "long"}, r"must be a positive final time \(a number\) or \(lb, ub\)"),
        ({"tf": ("a", 1.0)}, r"lb = 'a' must be a number"),
    ],
)
def test_bad_final_times_are_problem_errors(kwargs, message):
    with pytest.raises(prc.ProblemError, match=message):
        prc.OCP(T=10, **kwargs)


def test_the_final_time_name_is_taken_only_when_free():
    with pytest.raises(prc.ProblemError, match=r"'tf' is taken: with a free final time v.tf is t_f"):
        prc.OCP(T=10, tf=(1, 2)).parameter("tf")
    prc.OCP(T=10, tf=1.0).parameter("tf", lb=0.1, ub=2)  # a fixed horizon: the user's own time scale
    assert prc.OCP(T=10, tf=np.array([1.0, 3.0])).free_tf == prc.OCP(T=10, tf=[1.0, 3.0]).free_tf
    with pytest.raises(prc.ProblemError, match="not both"):
        prc.OCP([0.0, 1.0], tf_init=1.0)
