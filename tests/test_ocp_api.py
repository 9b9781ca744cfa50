"""The Pythonic OCP front end states the same problems as the class protocol and gets the same answers."""

import numpy as np
import pyomo.environ as pe
import pytest

import pyomo_robocop as prc
from pyomo_robocop.testing.ocps import pendulum_ocp
from pyomo_robocop.testing.smooth import PENDULUM_REFERENCE as REFERENCE
from pyomo_robocop.testing.smooth import InvertedPendulum


def _pendulum():
    return pendulum_ocp()  # the swing-up of examples/pendulum.py with the OCP verbs, T = 150, tf = 7.5


def test_pendulum_matches_the_class_protocol(ipopt):
    res = _pendulum().solve()
    ref = REFERENCE[("radau", 1)]
    assert res.status == "optimal"
    # same NLP up to how the ω̇ row is scaled (÷ I here, × I in the class): same optimum
    assert res.objective == pytest.approx(ref["objective"], rel=1e-6)


def test_minimum_time_with_a_path_inequality(ipopt):
    # double integrator, rest to rest over distance 1 with |u| <= 1 and speed <= 0.6: t_f = 1/0.6 + 0.6 (trapezoid)
    ocp = prc.OCP(T=60, tf=1.0)
    ocp.parameter("tf", lb=0.1, ub=20, init=3.0)
    ocp.state("pos", start=0.0, end=1.0, init=0.5)
    ocp.state("vel", start=0.0, end=0.0, init=0.3)
    ocp.control("acc", lb=-1, ub=1)
    ocp.set_der("pos", lambda v: v.tf * v.vel)
    ocp.set_der("vel", lambda v: v.tf * v.acc)
    ocp.subject_to(lambda v: v.vel, ub=0.6)
    ocp.add_objective(terminal=lambda v: v.tf)
    res = ocp.solve()
    assert res.status == "optimal", res.message
    # measured 2.26692218 on 60 Radau-1 elements; the continuous optimum 1/0.6 + 0.6 is within O(h) of it
    # (issue 17 item 1: the parameter is reported by its name, the slack apart from the user's algebraics)
    assert res.parameters["tf"] == pytest.approx(2.26692218, rel=1e-6)
    assert res.parameters["tf"] == pytest.approx(1 / 0.6 + 0.6, rel=2e-3)
    assert res.info["slacks"]["subject_to#0"].max() <= 0.6 + 1e-8


def test_bad_declarations():
    ocp = prc.OCP(T=10, tf=1.0)
    ocp.state("x", start=0.0)
    with pytest.raises(ValueError, match="not a new Python identifier"):
        ocp.state("x")
    with pytest.raises(ValueError, match="no set_der"):
        ocp.control("u")
        ocp.problem()
    with pytest.raises(ValueError, match="not a declared state"):
        ocp.set_der("y", lambda v: 0)
    with pytest.raises(ValueError, match="lb = 1 > ub = 0"):
        ocp.subject_to(lambda v: v.x, lb=1, ub=0)
    with pytest.raises(ValueError, match="either times"):
        prc.OCP(T=10)


def test_complementarity_pairs_go_through_the_delta_loop(ipopt):
    # VBP example 1 (spec §6.11) stated with the OCP verbs, against the class in examples/vbp.py, same grid
    from pyomo_robocop.testing.contacts import VBPExample
    from pyomo_robocop.testing.ocps import vbp_ocp

    ocp = vbp_ocp(T=100)
    res = ocp.solve()
    ref = prc.solve_ocp_mpcc(prc.transcribe(VBPExample(1, T=100)))
    assert res.status == ref.status == "optimal"
    assert res.info["residual"] <= 1e-8
    assert res.objective == pytest.approx(ref.objective, rel=1e-6)


# -- issue 16 item 5: verbs that used to drop or truncate silently -------------------------------------------
def test_objective_terms_accumulate(ipopt):
    # add_objective(running=...) then add_objective(terminal=...) used to keep only the terminal term (J = 0)
    terminal = lambda v: 10 * (v.theta - np.pi) ** 2 + v.omega**2  # noqa: E731
    two_calls = _pendulum()
    two_calls.add_objective(terminal=terminal)
    tr = prc.transcribe(two_calls.problem())
    res = prc.solve(tr)
    assert res.status == "optimal", res.message
    running, mayer = pe.value(tr.block.running_cost), pe.value(tr.block.mayer_cost)
    assert res.objective == pytest.approx(running + mayer, rel=1e-9)
    # the running cost alone is 19.886 at its own optimum; the sum cannot be below it by more than the terminal
    assert running > 19.0 and res.objective >= REFERENCE[("radau", 1)]["objective"] - 1e-6
    one_call = _pendulum()
    one_call._running.clear()
    one_call.add_objective(
        running=lambda v: (v.theta - np.pi) ** 2 + v.omega**2 + 0.01 * v.tau**2, terminal=terminal
    )
    assert one_call.solve().objective == pytest.approx(res.objective, rel=1e-9)


def test_objective_terms_are_summed_in_the_model():
    ocp = prc.OCP(T=4, tf=1.0)
    ocp.state("x", start=1.0, init=2.0)
    ocp.control("u", init=3.0)
    ocp.set_der("x", lambda v: v.u)
    ocp.add_objective(running=lambda v: v.x**2)
    ocp.add_objective(running=lambda v: v.u**2, terminal=lambda v: 5 * v.x)
    ocp.add_objective(terminal=lambda v: 7.0)
    tr = prc.transcribe(ocp.problem())
    # at the guess x = 2, u = 3 everywhere: ∫(4 + 9) dt over [0, 1] + 5·2 + 7 (x(0) = 1 is fixed, but
    # Radau-1 evaluates the running cost at the elements' ends)
    assert pe.value(tr.block.objective) == pytest.approx(13 + 10 + 7, rel=1e-12)
    with pytest.raises(prc.ProblemError, match="give running=..., terminal=... or both"):
        ocp.add_objective()


def test_set_der_twice_raises_unless_replace():
    ocp = prc.OCP(T=4, tf=1.0)
    ocp.state("theta", start=0.0)
    ocp.set_der("theta", lambda v: 1.0)
    with pytest.raises(prc.ProblemError, match="state 'theta' already has a derivative; pass replace=True"):
        ocp.set_der("theta", lambda v: 2.0)
    ocp.set_der("theta", lambda v: 2.0 * v.u, replace=True)
    ocp.control("u", init=1.5)
    tr = prc.transcribe(ocp.problem())
    row = tr.block.dae[(0, 1), 0]
    assert pe.value(row.body) == pytest.approx(0.0 - 2.0 * 1.5)  # dxdt guess 0 − 2·u: the replacement


@pytest.mark.parametrize("T", [10.7, 0, -3, True, np.inf, "10"])
def test_a_fractional_or_bad_element_count_is_refused(T):
    with pytest.raises(prc.ProblemError, match="must be a whole number of finite elements"):
        prc.OCP(T=T, tf=1.0)


def test_element_count_and_final_time_are_taken_exactly():
    assert len(prc.OCP(T=10.0, tf=2.5).times) == 11  # 10.0 is a whole number
    # issue 17 item 2: tf=(0.1, 10) used to be a raw TypeError from float(); it is now a free final time
    assert prc.OCP(T=10, tf=(0.1, 10)).free_tf.init == pytest.approx(5.05)
    with pytest.raises(prc.ProblemError, match="must be a positive final time"):
        prc.OCP(T=10, tf=np.nan)
    with pytest.raises(prc.ProblemError, match="not both"):
        prc.OCP([0.0, 1.0], T=1, tf=1.0)


# -- issue 16 item 10: the user's own names in every error ---------------------------------------------------
def _swing():
    ocp = prc.OCP(T=5, tf=1.0)
    ocp.state("theta", lb=-4, ub=4, start=0.0)
    ocp.state("omega", start=0.0)
    ocp.control("tau", lb=-1, ub=1)
    ocp.set_der("theta", lambda v: v.omega)
    return ocp


def _transcribe(ocp):
    return prc.transcribe(ocp.problem())


def test_set_der_returning_none_names_the_state():
    ocp = _swing()

    def forgot_return(v):
        v.tau - np.sin(v.theta)  # noqa: B018 - the classic mistake: no return

    ocp.set_der("omega", forgot_return)
    with pytest.raises(prc.ProblemError, match=r"set_der\('omega', ...\) returned None; .*a missing `return`"):
        _transcribe(ocp)


@pytest.mark.parametrize(
    "build,message",
    [
        (
            lambda o: o.set_der("omega", lambda v: v.tua),
            r"set_der\('omega', ...\): v.tua is not a declared variable \(declared here: t, theta, omega, tau\)",
        ),
        (
            lambda o: (o.set_der("omega", lambda v: v.tau), o.add_objective(running=lambda v: None)),
            r"add_objective\(running=...\) returned None",
        ),
        (
            lambda o: (o.set_der("omega", lambda v: v.tau), o.add_objective(terminal=lambda v: v.tau)),
            r"add_objective\(terminal=...\): v.tau is not a declared variable \(declared here: t, theta, omega\)",
        ),
        (
            lambda o: (o.set_der("omega", lambda v: v.tau), o.subject_to(lambda v: 3.0, ub=1.0)),
            r"subject_to #0: g\(v\) is the constant 3.0",
        ),
        (
            lambda o: o.set_der("omega", lambda v: v.tau if v.theta > 0 else -v.tau),
            r"set_der\('omega', ...\): a decision variable was used in a Python condition",
        ),
        (
            lambda o: o.set_der("omega", lambda v: [v.tau]),
            r"set_der\('omega', ...\) returned list; expected a number",
        ),
        (lambda o: o.set_der("omega", lambda v: v.tau / 0), r"set_der\('omega', ...\) raised ZeroDivisionError"),
        (
            lambda o: (
                o.set_der("omega", lambda v: v.tau),
                o.add_objective(running=lambda v: np.array([v.tau] * 2)),
            ),
            r"add_objective\(running=...\): expected a scalar expression, got an array of shape \(2,\)",
        ),
    ],
    ids=["misspelt", "running-none", "terminal-control", "constant-path", "branch", "list", "zero", "array"],
)
def test_errors_in_user_functions_name_the_verb_and_the_variables(build, message):
    ocp = _swing()
    build(ocp)
    ocp.add_objective(running=lambda v: v.tau**2)
    with pytest.raises(prc.ProblemError, match=message):
        _transcribe(ocp)


@pytest.mark.parametrize(
    "declare,message",
    [
        (lambda o: o.state("phi", lb=1, ub=0, start=0.0), r"state 'phi': lb = 1.0 > ub = 0.0"),
        (lambda o: o.state("phi", init=np.nan, start=0.0), r"state 'phi': init = nan must be a finite number"),
        (lambda o: o.state("phi", start=np.inf), r"state 'phi': start = inf must be a finite number"),
        (lambda o: o.state("phi", start=0.0, end=(2, 1)), r"state 'phi': end: lb = 2.0 > ub = 1.0"),
        (
            lambda o: o.state("phi", ub=1, start=0.0, end=5),
            r"state 'phi': end \(5.0, 5.0\) lies outside its bounds",
        ),
        (lambda o: o.state("phi", start=0.0, rate=(0, np.nan)), r"state 'phi': rate ub = nan must be a number"),
        (lambda o: o.control("f", ub="big"), r"control 'f': ub = 'big' must be a number"),
        (lambda o: o.parameter("k", lb=np.nan), r"parameter 'k': lb = nan must be a number"),
        (lambda o: o.algebraic("lam", lb=3, ub=2), r"algebraic 'lam': lb = 3.0 > ub = 2.0"),
        (lambda o: o.set_der("omega", 2.0), r"set_der\('omega', ...\): the right-hand side must be a function"),
        (lambda o: o.subject_to(lambda v: v.theta, lb=np.nan), r"subject_to #0: lb = nan must be a number"),
        (
            lambda o: (o.algebraic("lam"), o.algebraic("gap", lb=0), o.complementarity("lam", "gap")),
            r"'lam' is measured from its lower bound, which is -inf; declare algebraic\('lam', lb=0",
        ),
        (
            lambda o: (o.algebraic("lam", lb=0), o.complementarity("lam", "lam")),
            r"needs two different variables, got 'lam' twice",
        ),
    ],
)
def test_bad_declarations_name_the_variable(declare, message):
    with pytest.raises(prc.ProblemError, match=message):
        declare(_swing())


def test_the_equation_count_names_the_algebraic_variables_not_the_slacks():
    ocp = _swing()
    ocp.set_der("omega", lambda v: v.tau)
    ocp.algebraic("lam", lb=0)
    ocp.subject_to(lambda v: v.theta, ub=3)  # an inequality: its slack needs no equation of the user's
    with pytest.raises(
        prc.ProblemError, match=r"1 algebraic variable\(s\) \(lam\) and 0 complementarity pair\(s\) need 1"
    ):
        ocp.problem()


# -- issue 17 item 1: results in the user's names -----------------------------------------------------------
def _guess_result(tr):
    """The Result of a transcription at its initial guess (no solve: the names and shapes are the point)."""
    return prc.Result.from_transcription(tr, "not solved", "guess", None, None, {})


def test_results_use_the_ocp_names(tmp_path):
    ocp = _pendulum()
    ocp.parameter("gain", lb=0, ub=2, init=1.0)
    ocp.subject_to(lambda v: v.omega + v.gain * v.tau, lb=-5, ub=5)
    res = _guess_result(prc.transcribe(ocp.problem()))
    assert list(res.states.columns) == ["theta", "omega", "element", "point"]
    assert list(res.derivatives.columns) == ["dtheta", "domega", "element", "point"]
    assert list(res.controls.columns) == ["tau", "element", "point"]
    assert list(res.parameters.index) == ["gain"] and res.parameters["gain"] == 1.0
    # the path inequality's slack is the package's: not a user algebraic variable, but still inspectable
    assert list(res.algebraic.columns) == ["element", "point"]
    assert list(res.info["slacks"].columns) == ["subject_to#0", "element", "point"]
    assert res.names == {"x": ["theta", "omega"], "y": ["subject_to#0"], "u": ["tau"]}
    fig = res.plot(tmp_path / "named.png")
    assert [ax.get_legend_handles_labels()[1] for ax in fig.axes] == [["theta", "omega"], ["tau"]]
    back = prc.Result.load(res.save(tmp_path / "named.json"))
    assert back.names == res.names and list(back.states.columns) == list(res.states.columns)
    assert back.info["slacks"].equals(res.info["slacks"])
    assert back.final_state == pytest.approx([0.0, 0.0])  # the guess: state init 0


class _NamedPendulum(InvertedPendulum):
    def get_names(self):
        return {"x": ["theta", "omega"], "u": ["torque"]}


def test_a_class_names_its_variables_with_get_names():
    res = _guess_result(prc.transcribe(_NamedPendulum(T=10)))
    assert list(res.states.columns) == ["theta", "omega", "element", "point"]
    assert list(res.controls.columns) == ["torque", "element", "point"]
    assert res.final_state.shape == (2,)
    plain = _guess_result(prc.transcribe(InvertedPendulum(T=10)))  # no hook: today's names
    assert (
        list(plain.states.columns) == ["x0", "x1", "element", "point"] and list(plain.controls.columns)[0] == "u0"
    )


@pytest.mark.parametrize(
    "names,message",
    [
        ({"x": ["theta"]}, r"get_names\(\)\['x'\] has 1 names, expected 2"),
        ({"x": ["a", "a"]}, r"\['a'\] repeated or reserved"),
        ({"u": ["element"]}, r"\['element'\] repeated or reserved"),
        ({"x": ["a", ""]}, r"must hold non-empty strings"),
        ({"z": ["a"]}, r"keys among x, y, u, p, slacks"),
        ({"slacks": ["s"]}, r"\['s'\] are not among the y names"),
    ],
)
def test_bad_names_are_refused(names, message):
    cls = type("Named", (InvertedPendulum,), {"get_names": lambda self: names})
    with pytest.raises(prc.ProblemError, match=message):
        prc.transcribe(cls(T=5))


def test_protocol_errors_carry_the_names():
    def bounds(self, t):
        lo, hi = InvertedPendulum.bounds(self, t)
        lo, hi = lo.copy(), hi.copy()
        lo[1], hi[1] = 2.0, 1.0
        return lo, hi

    cls = type("Named", (_NamedPendulum,), {"bounds": bounds})
    with pytest.raises(prc.ProblemError, match=r"lower bound of x\[1\] \(omega\) is 2.0 > upper bound 1.0"):
        prc.transcribe(cls(T=5))
