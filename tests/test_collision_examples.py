"""Collision-avoidance examples end to end: car parking (spec §6.6, §6.7) and pushing among obstacles (§6.9).

Objectives are asserted at rel 1e-4 against the reference (spec Appendix A's advice for MPCC optima reached
on another solver path).  Measured with δ following μ inside one run, as the reference: car one 6.0e-8, car
two 1.8e-11 (with the outer-sequence emulation of an executable that cannot: 4.6e-5, 1e-9).  Pushing among
obstacles ends at another local optimum than the reference's on its exact model (issue 22: the path is
decided by rounding-level differences), so its values are our measurements.  Distances are the *true*
polytope distances (numpy, independent of the blocks) at every collocation point:

* runs under the reference settings end at the δ floor 1e-6 with the relaxation still active (α·ν ≤ 1e-6
  per pair), so the block's closest points are only approximately the true ones: ≥ ε_ij − 1e-3
  (measured: 0.01975 for car one);
* our loop stops at a measured complementarity residual ≤ 1e-8: ≥ ε_ij − 1e-6.

Between collocation points the distance is not constrained (measured 0.0153 inside elements for car one);
the examples print it, no test asserts it.  Under the reference's compl = 1 (pushing) the summed relaxation
lets the true distance fall well below ε_ij (xfail, strict, documents it).  Each case is solved once, shared
through module fixtures; the pushing default loop on the example's 100 elements (≈ 115 s on the 2-core
machine) is ``slow`` (``pytest -m slow``), the suite runs it on 30 elements.
"""

from __future__ import annotations

import pytest

from pyomo_robocop.results import check_distances
from pyomo_robocop.testing.collisions import CAR_REFERENCE as CAR_REF
from pyomo_robocop.testing.collisions import CAR_SCENES as SCENES
from pyomo_robocop.testing.collisions import PUSHING_OBSTACLES_REFERENCE as PUSH_REF
from pyomo_robocop.testing.collisions import PushingObstacles

RELAXED_TOL = 1e-3
EXACT_TOL = 1e-6


def min_distance_at_points(tr, record) -> float:
    df = check_distances(tr, record, n_inner=0)
    return float(df.loc[df.kind == "point", "distance"].min())


@pytest.fixture(scope="module")
def car(example_script):
    """examples/car_parking.py's solve_reference / solve_default."""
    return example_script("car_parking")


@pytest.fixture(scope="module")
def pushing(example_script):
    """examples/pushing_obstacles.py's solve_reference / solve_default."""
    return example_script("pushing_obstacles")


@pytest.fixture(scope="module")
def car_one_reference(ipopt, car):
    return car.solve_reference(SCENES["one"]())


@pytest.fixture(scope="module")
def car_two_reference(ipopt, car):
    return car.solve_reference(SCENES["two"]())


@pytest.fixture(scope="module")
def car_one_default(ipopt, car):
    return car.solve_default(SCENES["one"](), delta0=0.01)


@pytest.fixture(scope="module")
def pushing_reference(ipopt, pushing):
    return pushing.solve_reference(PushingObstacles())


@pytest.fixture(scope="module")
def pushing_default(ipopt, pushing):
    return pushing.solve_default(PushingObstacles())


@pytest.fixture(scope="module")
def pushing_default_short(ipopt, pushing):
    """The same scene and horizon (10 s) on 30 elements: ≈ 13 s here against ≈ 115 s for 100 elements."""
    return pushing.solve_default(PushingObstacles(T=30, dt=10 / 30))


@pytest.mark.parametrize("name", ["one", "two"])
def test_car_reference_settings_objective_and_distance(name, car_one_reference, car_two_reference):
    res, tr, record = car_one_reference if name == "one" else car_two_reference
    assert res.status in ("relaxed", "optimal"), res.message
    assert res.objective == pytest.approx(CAR_REF[name]["objective"], rel=CAR_REF["objective_rel_tol"])
    assert res.final_state == pytest.approx(tr.problem.goal, abs=1e-6)
    assert min_distance_at_points(tr, record) >= record.pairs[0].separation - RELAXED_TOL


def test_car_sizes_match_the_reference(car_two_reference):
    _, tr, record = car_two_reference
    # spec §4: car with two obstacles → 2 pairs (obstacle–obstacle skipped), +38 algebraic, +16 pairs
    assert [(p.i, p.j) for p in record.pairs] == [(0, 1), (1, 2)]
    per_point = record.n_variables // len(record.points)
    assert per_point == 38 and record.n_complementarity // len(record.points) == 16
    s = tr.sizes
    n_ipopt = s.T * 2 * s.n_d + s.n_d + s.T * (s.n_d + s.n_a + per_point + s.n_u)
    assert n_ipopt == CAR_REF["two"]["n_ipopt"]


def test_car_default_loop_reaches_residual_and_keeps_distance(car_one_default):
    res, tr, record = car_one_default
    assert res.status == "optimal", res.message
    assert res.info["residual"] <= 1e-8
    assert min_distance_at_points(tr, record) >= record.pairs[0].separation - EXACT_TOL
    # measured here (not a reference value): the exact MPCC point next to the reference's relaxed one
    assert res.objective == pytest.approx(35.2576002, rel=1e-6)


def test_pushing_reference_settings_rows_hold(pushing_reference):
    res, tr, record = pushing_reference
    assert res.status in ("relaxed", "optimal"), res.message
    assert [(p.i, p.j) for p in record.pairs] == [(0, 1), (1, 2)]
    assert record.n_complementarity // len(record.points) + tr.sizes.n_cc == 18  # spec §6.9: n_cc 2 → 18
    assert res.final_state[:3] == pytest.approx([0.5, 0.5, 0.0], abs=1e-6)
    # the separation rows hold on the block's own points ...
    assert record.distances()["block_distance"].min() >= record.pairs[0].separation - 1e-6


@pytest.mark.xfail(
    reason="compl = 1 sums α·ν over the element's 18 pairs (budget 18·18e-6): single pairs keep products up "
    "to ~3e-4, so the block's points are not the closest points and the true distance falls to 0.0038 < "
    "0.02 (measured). The reference's settings do not guarantee the separation; our loop does",
    strict=True,
)
def test_pushing_reference_settings_true_distance(pushing_reference):
    _, tr, record = pushing_reference
    assert min_distance_at_points(tr, record) >= record.pairs[0].separation - RELAXED_TOL


def test_pushing_default_loop_keeps_distance_short(pushing_default_short):
    res, tr, record = pushing_default_short
    assert res.status == "optimal", res.message
    assert res.info["residual"] <= 1e-8
    assert min_distance_at_points(tr, record) >= record.pairs[0].separation - EXACT_TOL
    assert res.final_state[:3] == pytest.approx([0.5, 0.5, 0.0], abs=1e-6)
    # measured here (not a reference value): 548 iterations, residual 1.2e-10
    assert res.objective == pytest.approx(4.900285868, rel=1e-6)


@pytest.mark.slow
def test_pushing_default_loop_keeps_distance(pushing_default):
    res, tr, record = pushing_default
    assert res.status == "optimal", res.message
    assert res.info["residual"] <= 1e-8
    assert min_distance_at_points(tr, record) >= record.pairs[0].separation - EXACT_TOL
    # measured here (not a reference value) on the exact model: J = 5.150441637, residual 5.9e-11; with the
    # printed radius 0.0636396 it was 5.150441445 (rel. 3.7e-8), the same optimum — not always: a radius 1e-7
    # smaller ends at 5.157734158 (benchmarks/pushing_sensitivity.py, issue 22)
    assert res.objective == pytest.approx(5.150441637, rel=1e-6)


def test_pushing_reference_settings_objective(pushing_reference):
    res, _, _ = pushing_reference
    # Re-pinned on the reference's exact model (issue 22; radius √(2·0.045²) computed instead of its printed
    # 0.0636396, with which this run ended at 4.961304147, x3 -5.809e-5, rel. 2.3e-6 to the reference's
    # 4.961292567): measured J = 4.814932068 after 449 iterations, x3 = -4.412e-5 (Ipopt 3.11.9, MUMPS 5.7.3).
    # Another local optimum of the same MPCC; rel 1e-4 (the file's tolerance) tells it from the reference's
    # (3.0 % higher) and from 4.982331182 (the reference's quadrature c_m, 1.8e-11 from our closed form).
    assert res.objective == pytest.approx(4.814932068, rel=PUSH_REF["objective_rel_tol"])
    # a radius one ulp larger ends at 4.814932063, x3 -4.399e-5: the same point, not only the same objective
    assert res.final_state[3] == pytest.approx(-4.412e-5, abs=1e-6)
