"""δ steps whose points stay out of the model (delta_loop: the live route's ``hold``, solve/live.py's HeldPoint).

From its second relaxed step on, a loop on the live route keeps each step's point in the driver's reply: the
next step starts from it, its residual is measured on it, and the model is written once, when the loop needs
it (its end, a polish, a time limit).  Each case runs the loop twice, holding and writing every step into the
model (``_holds`` patched off), and asserts the same solves, the same point and the same certificate.
"""

from __future__ import annotations

import pyomo.environ as pe
import pytest
from test_loop_warm_start import sliding_block
from test_persistent import server  # noqa: F401  (the fixture)

import pyomo_robocop as prc
from pyomo_robocop.solve import delta_loop
from pyomo_robocop.testing import nonsmooth as ns
from pyomo_robocop.testing.ocps import vbp_ocp
from pyomo_robocop.transform.complementarity import get_relaxation

KEYS = ["kind", "delta", "status", "iterations", "residual_min", "residual_product", "objective"]


def _values(model) -> list:
    return [v.value for v in model.component_data_objects(pe.Var, descend_into=True)]


def _twice(monkeypatch, solve):
    """(holding, writing every step): the result and the model's values after each."""
    calls = []
    real = delta_loop._holds

    def counted(state):
        calls.append(real(state))
        return calls[-1]

    monkeypatch.setattr(delta_loop, "_holds", counted)
    held = solve()
    monkeypatch.setattr(delta_loop, "_holds", lambda state: False)
    written = solve()
    assert any(calls), "no step was held: the comparison proves nothing"
    return held, written


CASES = {
    "vbp": lambda: vbp_ocp(T=30),
    # ends failed after back-offs from held points (10 stages are too few for the fixed final state)
    "motor, Radau 2 (point-only warm start)": lambda: ns.motor_friction_ocp(10, 2, 0.08),
    "sliding block": sliding_block,
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_held_steps_are_the_written_ones(server, monkeypatch, case):  # noqa: F811
    models = []

    def solve():
        ocp = CASES[case]()
        tr = ocp.transcribe("radau", 2 if "Radau 2" in case else 1)
        models.append(tr.model)
        return prc.solve_ocp_mpcc(tr, progress=False)

    held, written = _twice(monkeypatch, solve)
    a, b = held.info["mpcc"], written.info["mpcc"]
    assert a.trace[KEYS].equals(b.trace[KEYS])
    assert held.objective == written.objective and held.status == written.status
    assert held.status == ("failed" if "motor" in case else "optimal")
    assert _values(models[0]) == _values(models[1])  # the model holds the loop's point in the end
    assert a.certificate.stationarity == b.certificate.stationarity
    assert a.certificate.multipliers == b.certificate.multipliers


def test_a_resolver_with_pairs_holds_its_steps_and_ends_with_the_model(server, monkeypatch):  # noqa: F811
    def solve():
        solver = vbp_ocp(T=20).solver(progress=False)
        out = []
        for x0 in (1.0, 0.8):
            solver.set_initial_state([x0])
            out.append(solver.solve())
        out.append(_values(solver.model))
        solver.close()
        return out

    held, written = _twice(monkeypatch, solve)
    for a, b in zip(held[:2], written[:2]):
        assert (a.status, a.iterations, a.objective) == (b.status, b.iterations, b.objective)
        assert a.states.equals(b.states)
    assert held[2] == written[2]


def test_a_time_limit_keeps_the_last_held_point(server, monkeypatch):  # noqa: F811
    """The loop stops at max_time between two steps: the model then holds the last solved step's point."""
    monkeypatch.setattr(delta_loop.LoopState, "remaining", lambda self: 1.0 if self.step < 4 else -1.0)
    models = []

    def solve():
        tr = vbp_ocp(T=30).transcribe()
        models.append(tr.model)
        return prc.solve_ocp_mpcc(tr, progress=False, max_time=10.0).info["mpcc"]

    held, written = _twice(monkeypatch, solve)
    assert held.status == written.status == "time_limit" and len(held.trace) == 4
    assert held.trace[KEYS].equals(written.trace[KEYS])
    assert _values(models[0]) == _values(models[1])


def test_a_polish_by_bounds_runs_at_a_large_delta_and_puts_it_back(server, monkeypatch):  # noqa: F811
    """During the polish by bounds the relaxation rows' δ is POLISH_DELTA (at the loop's last δ each row's slack
    sat at ~δ from its bound: pushing among obstacles ended ``delta_floor``); afterwards the loop's δ again."""
    from pyomo_robocop.solve import polish

    seen = []
    real = polish.run_step

    def spy(model, options, *args, **kw):
        seen.append((get_relaxation(model).delta.value, options.get("fixed_variable_treatment")))
        return real(model, options, *args, **kw)

    monkeypatch.setattr(polish, "run_step", spy)
    tr = vbp_ocp(T=30).transcribe()
    res = prc.solve_ocp_mpcc(tr, progress=False)
    assert res.status == "optimal" and seen == [(polish.POLISH_DELTA, "make_constraint")]
    last = res.info["mpcc"].trace["delta"].iloc[-1]
    assert get_relaxation(tr.model).delta.value == last < 1e-6
