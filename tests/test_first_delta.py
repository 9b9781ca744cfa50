"""Issue 17 item 5: the first δ read from the start point, looser retries of a failed first step; the hopper and
the block-against-a-wall examples (examples/hopper.py, examples/block_wall.py) solved with the default loop."""

from __future__ import annotations

import logging

import pyomo.environ as pe
import pytest
from pyomo.mpec import Complementarity, complements

from pyomo_robocop.solve.first_step import pair_ask, start_delta
from pyomo_robocop.solve.mpcc import solve_mpcc
from pyomo_robocop.solve.mpcc_options import MpccOptionsError, mpcc_options
from pyomo_robocop.transform.complementarity import get_relaxation


def corner(x1: float, x2: float) -> pe.ConcreteModel:
    """min ½((x1-1)² + (x2-1)²), 0 ≤ x1 ⊥ x2 ≥ 0 (solution (1, 0) or (0, 1), J = 0.5), started at (x1, x2)."""
    m = pe.ConcreteModel()
    m.x = pe.Var([1, 2], bounds=(0, None), initialize={1: x1, 2: x2})
    m.f = pe.Objective(expr=sum(0.5 * (m.x[i] - 1) ** 2 for i in (1, 2)))
    m.cc = Complementarity(expr=complements(m.x[1] >= 0, m.x[2] >= 0))
    pe.TransformationFactory("robocop.complementarity").apply_to(m)
    return m


@pytest.mark.parametrize(
    "start,options,expected",
    [
        ((0.9, 0.2), {}, 0.18),  # both sides positive: the start's own product
        ((0.0, 0.0), {}, 1.0),  # biactive everywhere: no information, the top of the range (the former default)
        ((1.0, 0.0), {}, 1e-4),  # strictly complementary: the bottom of the range
        ((3.0, 2.0), {}, 1.0),  # a product above the range is clipped
        ((1.0, 0.0), {"delta0_range": (1e-3, 0.5)}, 1e-3),
        ((0.9, 0.2), {"delta0": 0.5}, 0.5),  # given: used as it is
        ((0.9, 0.2), {"rule": "barrier"}, 0.1),  # the barrier rules keep their own start
    ],
)
def test_the_first_delta_is_read_from_the_start_point(start, options, expected):
    m = corner(*start)
    delta, how = start_delta(get_relaxation(m), mpcc_options(**options))
    assert delta == pytest.approx(expected, rel=1e-12)
    assert "delta0" in how


def test_pair_asks():
    assert pair_ask(0.5, 0.4, 1e-6) == pytest.approx(0.2)
    assert pair_ask(0.5, 0.0, 1e-6) == 0.0 and pair_ask(1e-9, 2.0, 1e-6) == 0.0
    assert pair_ask(0.0, 1e-7, 1e-6) == float("inf") and pair_ask(float("nan"), 1.0, 1e-6) == float("inf")


def test_bad_first_delta_options_fail_at_the_call():
    for bad in ({"delta0": "sometimes"}, {"delta0_range": (1.0, 1e-4)}, {"first_retries": -1}):
        with pytest.raises(MpccOptionsError, match=next(iter(bad))):
            mpcc_options(**bad)


def test_a_failed_first_step_is_retried_at_a_looser_delta(ipopt, caplog):
    calls = []

    def first_run_stops(delta):  # the first relaxed solve may not take a step; later ones run normally
        calls.append(delta)
        return {"max_iter": 0} if len(calls) == 1 else {}

    m = corner(1.0, 0.0)
    with caplog.at_level(logging.INFO, logger="pyomo_robocop.mpcc"):
        out = solve_mpcc(m, step_options=first_run_stops)
    retries = [
        r.getMessage() for r in caplog.records if r.name == "pyomo_robocop.mpcc" and "retrying" in r.getMessage()
    ]
    assert retries == [
        "first relaxed step failed at delta=1.000e-04; retrying from the start point at delta=1.000e-02"
    ]
    assert calls[:2] == pytest.approx([1e-4, 1e-2])
    assert list(out.trace["status"][:2]) == ["max_iterations", "optimal"]
    assert out.status == "optimal" and out.objective == pytest.approx(0.5, abs=1e-8)
    assert "first step failed at delta=1.000e-04 (max_iterations), retried at 1.000e-02" in out.message


def test_retries_are_bounded_and_named_in_the_failure(ipopt):
    m = corner(1.0, 0.0)
    out = solve_mpcc(m, options={"max_iter": 0}, progress=False)
    assert out.status == "failed"
    assert list(out.trace["delta"]) == pytest.approx([1e-4, 1e-2, 1.0])  # 2 retries, ×100 each, capped at 1
    assert "after 2 retries at looser delta" in out.message
    out = solve_mpcc(corner(1.0, 0.0), options={"max_iter": 0}, first_retries=0, progress=False)
    assert len(out.trace) == 1 and "retries" not in out.message


# -- the hopper (examples/hopper.py) ------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def hopper(example_script):
    return example_script("hopper")


def test_the_hopper_hops_with_the_default_settings(hopper):
    res = hopper.solve("hop")
    assert res.status == "optimal", res.message
    assert res.info["residual"] <= 1e-8
    assert res.objective == pytest.approx(1.0514405855, rel=1e-6)  # measured (module docstring of the example)
    z, y = res.states["z"], res.algebraic
    assert z.max() > 0.9  # it leaves the ground ...
    assert (y["force"] * y["gap"]).abs().max() <= 1e-8  # ... and the ground pushes only at contact
    first = res.info["trace"].iloc[0]
    assert first["delta"] == pytest.approx(1e-4)  # δ0 read from the (strictly complementary) hop guess
    assert first["objective"] == pytest.approx(res.objective, rel=1e-3)  # no levitation in the first step


def test_the_hopper_levitates_in_a_first_step_at_delta_one(hopper):
    res = hopper.solve("hop", delta0=1.0)
    first = res.info["trace"].iloc[0]
    assert first["delta"] == 1.0 and first["objective"] < 0.5 * res.objective  # the ground held the mass up
    assert res.status == "optimal" and res.objective == pytest.approx(1.0341491551, rel=1e-6)
    # the first relaxed step alone: at δ = 1 the ground pushes across a gap up to the bound λ·z = δ = 1; from
    # the δ0 the hop guess gives, 1e-4 at most (measured 0.99999995 and 9.9997e-5)
    assert hopper.levitation(hopper.solve("hop", delta0=1.0, max_outer=1, polish=False)) > 0.9
    assert hopper.levitation(hopper.solve("hop", max_outer=1, polish=False)) <= 1e-4 * (1 + 1e-6)


# -- the block against a wall (examples/block_wall.py) ------------------------------------------------------------
@pytest.fixture(scope="module")
def block_wall(example_script):
    return example_script("block_wall")


@pytest.mark.parametrize("guess,objective", [("push", 16.482095589), ("rest", 16.518486321)])
def test_the_block_stops_at_the_wall_without_entering_it(block_wall, guess, objective):
    res = block_wall.solve(guess)
    assert res.status == "optimal", res.message
    assert res.info["residual"] <= 1e-8
    assert res.objective == pytest.approx(objective, rel=1e-6)
    x, y = res.states, res.algebraic
    assert x["p"].max() <= 1.0 + 1e-9  # never behind the wall
    assert x["p"].iloc[-1] == pytest.approx(1.0, abs=1e-9) and x["v"].iloc[-1] == pytest.approx(0.0, abs=1e-9)
    assert y["wall_force"].max() > 0.1  # the wall takes part in stopping it
    friction = (y["a_back"] - y["a_fwd"]) / 2
    assert friction.abs().max() <= 0.3 * 9.81 + 1e-8  # inside the friction cone
    sliding = y["v_fwd"] > 1e-6
    assert (friction[sliding] - 0.3 * 9.81).abs().max() <= 1e-6  # sliding forward only on the cone's edge


def test_a_boxed_pair_asks_for_its_distance_to_the_nearer_bound_times_its_function():
    m = pe.ConcreteModel()
    m.x = pe.Var(initialize=0.75)
    m.y = pe.Var(initialize=2.0)
    m.f = pe.Objective(expr=(m.x - 0.2) ** 2 + (m.y - 1) ** 2)
    m.cc = Complementarity(expr=complements(pe.inequality(0, m.x, 1), m.x + m.y - 1))  # g = 1.75 at the start
    pe.TransformationFactory("robocop.complementarity").apply_to(m)
    delta, _ = start_delta(get_relaxation(m), mpcc_options())
    assert delta == pytest.approx(0.25 * 1.75)
