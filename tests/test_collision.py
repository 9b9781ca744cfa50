"""Polytope-distance KKT blocks (pyomo_robocop.transform.collision) and their numpy geometry.

The property test builds pairs whose exact distance is known *by construction* (no distance algorithm is
trusted): P2 is translated so that P1's extreme vertex a* along a random direction u and P2's extreme
vertex b* along -u are g·u apart; then the slab {h ≤ u·z ≤ h + g} separates them (distance ≥ g) and
a*, b* are g apart (distance ≤ g), so the distance is exactly g — 0 for touching pairs.  Overlapping pairs
share the centroid of P1.  2-D pairs in random position are also checked against a brute-force
segment-distance computation written here.  The block alone is solved at fixed poses by the δ loop
(``solve_mpcc``) from a uniform start and must give the exact distance to 1e-6 (the KKT conditions of the
convex closest-point QP characterise its minimisers exactly; the δ loop stops at residual 1e-8, which
moves the closest points by far less than 1e-6 for these well-scaled shapes).

For touching/overlapping pairs a separation row is infeasible at fixed poses — the build says so — so
they are solved with ``separation=None`` (the measuring block: stationarity, simplex, complementarity).
"""

from __future__ import annotations

import math

import numpy as np
import pyomo.environ as pe
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from pyomo.dae import ContinuousSet, DerivativeVar
from pyomo.mpec import Complementarity

from pyomo_robocop.geometry import GeometryError, check_vertices, closest_points, kkt_multipliers
from pyomo_robocop.problem import ProblemError
from pyomo_robocop.solve.mpcc import solve_mpcc
from pyomo_robocop.transform.collision import (
    CollisionError,
    add_collision_blocks,
    get_collision,
)

DIST_TOL = 1e-6


# -- shapes -------------------------------------------------------------------------------------------
def random_polytope(rng: np.random.Generator, dim: int, n: int) -> np.ndarray:
    """n points in convex position: on a circle / sphere, then a random well-conditioned linear map."""
    if dim == 2:
        angles = np.sort(rng.uniform(0, 2 * np.pi, n))
        while np.min(np.diff(np.r_[angles, angles[0] + 2 * np.pi])) < 0.15:
            angles = np.sort(rng.uniform(0, 2 * np.pi, n))
        P = np.vstack([np.cos(angles), np.sin(angles)])
    else:
        while True:
            P = rng.normal(size=(3, n))
            P /= np.linalg.norm(P, axis=0)
            G = P.T @ P
            np.fill_diagonal(G, -1)
            if G.max() < np.cos(0.3):  # no two points closer than 0.3 rad on the sphere
                break
    A = np.eye(dim) + 0.3 * rng.normal(size=(dim, dim))
    while np.linalg.cond(A) > 5:
        A = np.eye(dim) + 0.3 * rng.normal(size=(dim, dim))
    return rng.uniform(0.3, 1.5) * A @ P


def place(rng: np.random.Generator, V1: np.ndarray, V2: np.ndarray, kind: str, gap: float):
    """Translate V2 so that the pair is separated by ``gap``, touching, or overlapping; exact distance."""
    dim = V1.shape[0]
    if kind == "overlapping":
        shift = V1.mean(axis=1) - V2.mean(axis=1)
        return V2 + shift[:, None], 0.0
    u = rng.normal(size=dim)
    u /= np.linalg.norm(u)
    a = V1[:, np.argmax(u @ V1)]
    b = V2[:, np.argmin(u @ V2)]
    g = gap if kind == "separated" else 0.0
    return V2 + (a - b + g * u)[:, None], g


def _seg_dist(p, q, a, b):
    """Distance between segments pq and ab in the plane (exact: min over endpoint–segment distances,
    0 if they cross)."""

    def point_seg(x, s, t):
        d = t - s
        lam = np.clip(np.dot(x - s, d) / max(np.dot(d, d), 1e-300), 0, 1)
        return np.linalg.norm(x - (s + lam * d))

    def cross(o, s, t):
        return (s[0] - o[0]) * (t[1] - o[1]) - (s[1] - o[1]) * (t[0] - o[0])

    d1, d2 = cross(a, b, p), cross(a, b, q)
    d3, d4 = cross(p, q, a), cross(p, q, b)
    if d1 * d2 < 0 and d3 * d4 < 0:
        return 0.0
    return min(point_seg(p, a, b), point_seg(q, a, b), point_seg(a, p, q), point_seg(b, p, q))


def _polygon(V):
    c = V.mean(axis=1, keepdims=True)
    return V[:, np.argsort(np.arctan2(V[1] - c[1], V[0] - c[0]))]


def _inside(x, P):
    n = P.shape[1]
    return all(
        (P[0, (k + 1) % n] - P[0, k]) * (x[1] - P[1, k]) - (P[1, (k + 1) % n] - P[1, k]) * (x[0] - P[0, k]) >= 0
        for k in range(n)
    )


def brute_force_distance_2d(V1, V2) -> float:
    """Distance of two convex polygons (vertices in convex position) by edges and containment."""
    P, Q = _polygon(V1), _polygon(V2)
    if _inside(P[:, 0], Q) or _inside(Q[:, 0], P):
        return 0.0
    best = math.inf
    for k in range(P.shape[1]):
        for l in range(Q.shape[1]):
            best = min(best, _seg_dist(P[:, k], P[:, (k + 1) % P.shape[1]], Q[:, l], Q[:, (l + 1) % Q.shape[1]]))
    return best


# -- solving the block alone ------------------------------------------------------------------------------
def block_model(V1, V2, separation, start="uniform"):
    """A model holding only one block: object 0 static, object 1 moving with a *fixed* offset variable."""
    m = pe.ConcreteModel()
    dim = V1.shape[0]
    m.offset = pe.Var(range(dim), initialize=0.0)
    m.offset.fix()
    moving = lambda key: np.array(  # noqa: E731
        [[float(V2[c, k]) + m.offset[c] for k in range(V2.shape[1])] for c in range(dim)], dtype=object
    )
    record = add_collision_blocks(m, [0], [V1, moving], separation=separation, start=start)
    return m, record


def solve_block(m):
    return solve_mpcc(m, "scholtes", delta0=1e-2, kappa=0.01, tol=1e-8, progress=False)


def check_solution(record, expected: float):
    b = record.block
    dist = record.block_distance(0, 0)
    assert dist == pytest.approx(expected, abs=DIST_TOL)
    pair = record.pairs[0]
    a1 = np.array([b.alpha[0, 0, v].value for v in range(pair.n1)])
    a2 = np.array([b.alpha[0, 0, pair.n1 + v].value for v in range(pair.n2)])
    assert a1.min() >= -1e-9 and a2.min() >= -1e-9
    assert a1.sum() == pytest.approx(1, abs=1e-8) and a2.sum() == pytest.approx(1, abs=1e-8)
    # the block's closest points lie in the polytopes and realise the distance
    p1, p2 = record.vertex_values(0, 0) @ a1, record.vertex_values(1, 0) @ a2
    assert np.linalg.norm(p1 - p2) == pytest.approx(expected, abs=DIST_TOL)


settings_block = settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@settings_block
@given(
    seed=st.integers(0, 2**32 - 1),
    dim=st.sampled_from([2, 3]),
    n1=st.integers(3, 7),
    n2=st.integers(3, 7),
    gap=st.floats(0.05, 2.0),
)
# found by hypothesis: an edge at the closest vertex almost perpendicular to the distance vector, so that
# pair's sides both stall at ~7e-5 and the polishing solve must fix the larger one (mpcc._undecided_pairs)
@example(seed=4_079_640_872, dim=2, n1=3, n2=3, gap=0.25)
def test_block_gives_exact_distance_separated(ipopt, seed, dim, n1, n2, gap):
    rng = np.random.default_rng(seed)
    if dim == 3:
        n1, n2 = n1 + 1, n2 + 1  # 4 … 8 vertices: full-dimensional
    V1 = random_polytope(rng, dim, n1)
    V2, exact = place(rng, V1, random_polytope(rng, dim, n2), "separated", gap)
    assert closest_points(V1, V2).distance == pytest.approx(exact, abs=1e-9)  # numpy geometry agrees
    m, record = block_model(V1, V2, separation=0.5 * gap)
    out = solve_block(m)
    assert out.status == "optimal", out.message
    check_solution(record, exact)
    assert pe.value(record.block.slack[0, 0]) >= 0


@settings_block
@given(
    seed=st.integers(0, 2**32 - 1),
    dim=st.sampled_from([2, 3]),
    n1=st.integers(3, 7),
    n2=st.integers(3, 7),
    kind=st.sampled_from(["touching", "overlapping"]),
)
def test_block_gives_zero_distance_touching_and_overlapping(ipopt, seed, dim, n1, n2, kind):
    rng = np.random.default_rng(seed)
    if dim == 3:
        n1, n2 = n1 + 1, n2 + 1
    V1 = random_polytope(rng, dim, n1)
    V2, exact = place(rng, V1, random_polytope(rng, dim, n2), kind, 0.0)
    assert closest_points(V1, V2).distance == pytest.approx(0.0, abs=1e-9)
    # with a separation row the fixed poses are infeasible, and the build says so
    with pytest.raises(CollisionError, match="infeasible"):
        block_model(V1, V2, separation=0.02)
    m, record = block_model(V1, V2, separation=None)
    out = solve_block(m)
    assert out.status == "optimal", out.message
    check_solution(record, 0.0)


@settings_block
@given(seed=st.integers(0, 2**32 - 1), n1=st.integers(3, 7), n2=st.integers(3, 7))
def test_block_matches_brute_force_2d_random_position(ipopt, seed, n1, n2):
    rng = np.random.default_rng(seed)
    V1 = random_polytope(rng, 2, n1)
    V2 = random_polytope(rng, 2, n2) + rng.uniform(-3, 3, size=(2, 1))
    exact = brute_force_distance_2d(V1, V2)
    assert closest_points(V1, V2).distance == pytest.approx(exact, abs=1e-9)
    m, record = block_model(V1, V2, separation=None)
    out = solve_block(m)
    assert out.status == "optimal", out.message
    check_solution(record, exact)


def test_separated_pair_closer_than_separation_is_infeasible_at_fixed_poses():
    V1 = np.array([[0.0, 1, 1, 0], [0, 0, 1, 1]])
    V2 = V1 + np.array([[1.01], [0.0]])
    with pytest.raises(CollisionError, match=r"0\.01 apart .* infeasible"):
        block_model(V1, V2, separation=0.02)


# -- sizes ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("slack", [True, False])
def test_block_sizes_follow_the_paper_and_spec(slack):
    rng = np.random.default_rng(1)
    n_points, n1, n2 = 5, 4, 6
    m = pe.ConcreteModel()
    m.c = pe.Var(range(n_points), range(3), initialize=3.0)
    V1 = random_polytope(rng, 3, n1)
    V2 = random_polytope(rng, 3, n2)
    moving = lambda t: V2 + np.array([[m.c[t, 0]], [m.c[t, 1]], [m.c[t, 2]]], dtype=object)  # noqa: E731
    static2 = random_polytope(rng, 3, n1) + 10
    rec = add_collision_blocks(m, range(n_points), [V1, moving, static2], slack=slack)
    assert [(p.i, p.j) for p in rec.pairs] == [(0, 1), (1, 2)]  # static–static (0, 2) skipped
    per_pair_vars = [2 * n1 + 2 * n2 + 2 + slack, 2 * n2 + 2 * n1 + 2 + slack]
    per_pair_rows = [n1 + n2 + 3, n2 + n1 + 3]
    assert rec.n_variables == n_points * sum(per_pair_vars)
    assert rec.n_constraints == n_points * sum(per_pair_rows)
    assert rec.n_complementarity == n_points * 2 * (n1 + n2)
    b = rec.block
    assert len(list(b.component_data_objects(pe.Var))) == rec.n_variables
    assert len(list(b.component_data_objects(pe.Constraint, active=True))) == rec.n_constraints
    assert sum(len(c) for c in b.component_objects(Complementarity)) == rec.n_complementarity
    sizes = rec.sizes()
    assert sizes["variables_per_point"].tolist() == per_pair_vars
    assert sizes["rows_per_point"].tolist() == per_pair_rows


def test_reference_row_form():
    """Defaults ε_ij = 0.02, ε = 0.01 give PyRoboCOP's sqrt(dᵀd + 1e-4) - sqrt(5e-4) - s exactly."""
    m = pe.ConcreteModel()
    m.c = pe.Var(range(2), initialize={0: 1.7, 1: 0.4})
    m.c.fix()
    square = np.array([[0.0, 1, 1, 0], [0, 0, 1, 1], [0, 0, 0, 0]])
    rec = add_collision_blocks(
        m, [0], [square, lambda k: square + np.array([[m.c[0]], [m.c[1]], [0]], dtype=object)]
    )
    b = rec.block
    d = np.array([pe.value(b.d[0, 0, c]) for c in range(3)])
    body = pe.value(b.separation[0, 0].body)
    expected = math.sqrt(d @ d + 1e-4) - math.sqrt(5e-4) - b.slack[0, 0].value
    assert body == pytest.approx(expected, abs=1e-15)
    # the z row of a planar scene is identically zero and drops out of the rows
    assert b.d[0, 0, 2].expr.is_constant() and pe.value(b.d[0, 0, 2]) == 0


# -- start values ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("dim", [2, 3])
def test_projection_start_satisfies_the_block(dim):
    rng = np.random.default_rng(7)
    m = pe.ConcreteModel()
    m.c = pe.Var(range(4), range(dim))
    V1 = random_polytope(rng, dim, 5)
    V2 = random_polytope(rng, dim, 6)
    for t in range(4):  # an initial guess that keeps the objects apart
        for c in range(dim):
            m.c[t, c].set_value(4.0 + t if c == 0 else 0.3 * t)
    moving = lambda t: V2 + np.array([[m.c[t, c]] for c in range(dim)], dtype=object)  # noqa: E731
    rec = add_collision_blocks(m, range(4), [V1, moving])
    b = rec.block
    for con in b.component_data_objects(pe.Constraint, active=True):
        assert abs(pe.value(con.body) - pe.value(con.upper)) <= 1e-10, con.name
    for comp in b.component_objects(Complementarity):
        for cdata in comp.values():
            alpha, nu = (pe.value(arg.args[0] if hasattr(arg, "args") else arg) for arg in cdata._args)
            assert alpha >= 0 and nu >= 0 and alpha * nu <= 1e-12
    for t in range(4):
        exact = closest_points(rec.vertex_values(0, t), rec.vertex_values(1, t)).distance
        assert rec.block_distance(t, 0) == pytest.approx(exact, abs=1e-12)
        assert b.slack[t, 0].value > 0


def test_kkt_multipliers_are_consistent():
    rng = np.random.default_rng(3)
    V1, V2 = random_polytope(rng, 3, 6), random_polytope(rng, 3, 5) + 4
    cp = closest_points(V1, V2)
    nu1, nu2, l1, l2 = kkt_multipliers(V1, V2, cp.alpha1, cp.alpha2)
    d = cp.p1 - cp.p2
    assert np.allclose(V1.T @ d - nu1 + l1, 0) and np.allclose(-V2.T @ d - nu2 + l2, 0)
    assert nu1.min() >= 0 and nu2.min() >= 0
    assert abs(cp.alpha1 @ nu1) < 1e-12 and abs(cp.alpha2 @ nu2) < 1e-12


def test_zeros_start_is_the_reference_start():
    m, rec = block_model(np.array([[0.0, 1, 0], [0, 0, 1]]), np.array([[3.0, 4, 3], [0, 0, 1]]), 0.02, "zeros")
    assert all(v.value == 0 for v in rec.block.component_data_objects(pe.Var))


# -- bad input -------------------------------------------------------------------------------------------
SQUARE = np.array([[0.0, 1, 1, 0], [0, 0, 1, 1]])


def _moving(m):
    m.c = pe.Var(initialize=5.0)
    return lambda k: SQUARE + np.array([[m.c], [0.0]], dtype=object)


@pytest.mark.parametrize(
    "vertices,match",
    [
        (np.array([[0.0, 2, 2, 1, 0], [0, 0, 2, 1, 2]]), "inside the convex hull"),  # L-shape: non-convex
        (np.array([[0.0, 1, 2], [0, 1, 2]]), "inside the convex hull"),  # collinear middle point
        # issue 17 item 6: a single vertex (or copies of one) is a point object now, a 1-D (3,) array a 3-D point
        (np.array([[0.0, 1, np.nan], [0, 0, 1]]), "must be finite"),
        (np.zeros((4, 3)), "shape"),
        (np.array([0.0, 1.0, 2.0, 3.0]), "shape"),
        (np.array([0.0, 1.0, 2.0]), "3-D and a 2-D"),
    ],
)
def test_bad_vertex_sets(vertices, match):
    m = pe.ConcreteModel()
    with pytest.raises((CollisionError, GeometryError), match=match):
        add_collision_blocks(m, [0], [vertices, _moving(m)])
    if np.asarray(vertices).ndim == 2 and np.asarray(vertices).shape[0] in (2, 3):
        with pytest.raises(GeometryError, match=match):
            check_vertices(vertices)


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"separation": 0.0}, "must be a finite number > 0"),
        ({"separation": -0.1}, "must be a finite number > 0"),
        ({"separation": math.inf}, "must be a finite number > 0"),
        ({"smoothing": 0.0}, "smoothing"),
        ({"smoothing": -1e-4}, "smoothing"),
        ({"start": "random"}, "start="),
        ({"pairs": [(0, 0)]}, "two different objects"),
        ({"pairs": [(0, 5)]}, "two different objects"),
        ({"separation": {(0, 2): 0.1}}, "no value for pair"),
    ],
)
def test_bad_options(kwargs, match):
    m = pe.ConcreteModel()
    with pytest.raises(CollisionError, match=match):
        add_collision_blocks(m, [0], [SQUARE, _moving(m)], **kwargs)


def test_static_objects_overlapping_and_dimension_mismatch():
    m = pe.ConcreteModel()
    with pytest.raises(CollisionError, match="static objects 0 and 1 overlap"):
        add_collision_blocks(m, [0], [SQUARE, SQUARE + 0.5, _moving(m)])
    m = pe.ConcreteModel()
    square3 = np.vstack([SQUARE, np.zeros(4)])
    with pytest.raises(CollisionError, match="3-D and a 2-D vertex matrix"):
        add_collision_blocks(m, [0], [square3, _moving(m)])


# -- user classes ------------------------------------------------------------------------------------------
class PointMass:
    """A unit square moved by a double integrator past a static square; PyRoboCOP-style."""

    def __init__(self, mode="ok"):
        self.mode = mode
        self.n_a = 0

    def get_info(self):
        return 2, 0, 2, 0, 0, 10, np.linspace(0, 1, 11), 0, 0

    def bounds(self, t):
        return np.full(6, -1e30), np.full(6, 1e30)

    def initialpoint(self, t):
        return np.array([3.0 + t, 0.1 * t]), np.zeros(2), np.zeros(0), np.zeros(2)

    def initialcondition(self):
        return np.array([3.0, 0.0])

    def objective(self, t, x, xdot, y, u, params):
        return u[0] ** 2 + u[1] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        c[0] = xdot[0] - u[0]
        c[1] = xdot[1] - u[1]

    def get_objects_info(self):
        if self.mode == "bad_info":
            return 2, [True], [4, 4]
        if self.mode == "all_static":
            return 2, [False, False], [4, 4]
        return 2, [False, True], [4, 4]

    def get_object_vertices(self, verts, ind, x, xdot, y, u):
        if ind == 0:
            if self.mode == "static_moves":
                verts[0, :] = x[0] + SQUARE[0]
                verts[1, :] = SQUARE[1]
            else:
                verts[:2, :] = SQUARE - 3
            return None
        if self.mode == "rebind":
            verts = np.zeros((3, 4))  # noqa: F841 — the classic mistake: writes nothing
            return None
        if self.mode == "too_many":
            for k in range(5):
                verts[0, k] = x[0] + k
            return None
        for k in range(4):
            verts[0, k] = x[0] + SQUARE[0, k]
            verts[1, k] = x[1] + SQUARE[1, k]
        return None


def test_user_objects_are_added_at_every_collocation_point():
    import pyomo_robocop as prc

    tr = prc.transcribe(PointMass(), scheme="radau", ncp=1)
    rec = get_collision(tr.block)[-1]
    assert rec.points == [pt.key for pt in tr.collocation_points]
    assert [(p.i, p.j) for p in rec.pairs] == [(0, 1)]
    assert rec.n_variables == 10 * (2 * 4 + 2 * 4 + 3)
    assert rec.n_constraints == 10 * (4 + 4 + 3)
    # the z row (all zeros) drops out: d has 3 entries but only two depend on α
    assert pe.value(rec.block.d[(*rec.points[0], 0, 2)]) == 0


@pytest.mark.parametrize(
    "mode,match",
    [
        ("bad_info", "dynamic flags"),
        ("all_static", "every object is static"),
        ("static_moves", "declared static"),
        ("rebind", "left verts all zero"),
        ("too_many", "failed writing into verts of shape"),
    ],
)
def test_user_class_errors(mode, match):
    import pyomo_robocop as prc

    with pytest.raises(ProblemError, match=match):
        prc.transcribe(PointMass(mode), scheme="radau", ncp=1)  # transcribe adds the objects itself


# -- the transformation on a plain pyomo.dae model --------------------------------------------------------
def dae_model(discretise=True):
    """A unit square pushed by a double integrator from (-3, 0.1) to (3, 0.1) past a square at the origin."""
    m = pe.ConcreteModel()
    m.t = ContinuousSet(bounds=(0, 1))
    m.q = pe.Var(m.t, range(2))
    m.v = pe.Var(m.t, range(2))
    m.a = pe.Var(m.t, range(2), bounds=(-200, 200))
    m.dq = DerivativeVar(m.q, wrt=m.t)
    m.dv = DerivativeVar(m.v, wrt=m.t)
    m.kin = pe.Constraint(m.t, range(2), rule=lambda m, t, i: m.dq[t, i] == m.v[t, i])
    m.dyn = pe.Constraint(m.t, range(2), rule=lambda m, t, i: m.dv[t, i] == m.a[t, i])
    if discretise:
        pe.TransformationFactory("dae.collocation").apply_to(m, nfe=20, ncp=1, scheme="LAGRANGE-RADAU")
    t0, tf = m.t.first(), m.t.last()
    for i, (start, end) in enumerate([(-3.0, 3.0), (0.1, 0.1)]):
        m.q[t0, i].fix(start)
        m.q[tf, i].fix(end)
        m.v[t0, i].fix(0)
        m.v[tf, i].fix(0)
        for t in m.t:
            m.q[t, i].set_value(start + (end - start) * t)  # straight through the obstacle
            m.v[t, i].set_value(end - start)
    m.obj = pe.Objective(expr=sum(m.a[t, i] ** 2 for t in m.t for i in range(2)) / 20)
    return m


def test_transformation_on_a_plain_dae_model(ipopt):
    m = dae_model()
    half = 0.5 * np.array([[1.0, 1, -1, -1], [1, -1, 1, -1]])
    mover = lambda m, t: half + np.array([[m.q[t, 0]], [m.q[t, 1]]], dtype=object)  # noqa: E731
    pe.TransformationFactory("robocop.collision").apply_to(m, objects=[half, mover], separation=0.05)
    rec = get_collision(m)[-1]
    assert len(rec.points) == 21
    out = solve_mpcc(m, "scholtes", delta0=1e-2, progress=False)
    assert out.status == "optimal", out.message
    true = [closest_points(rec.vertex_values(0, t), rec.vertex_values(1, t)).distance for t in m.t]
    assert min(true) >= 0.05 - 1e-6
    assert max(abs(m.q[t, 1].value) for t in m.t) > 0.5  # it had to go round


def test_transformation_refuses_an_undiscretised_model():
    m = dae_model(discretise=False)
    with pytest.raises(CollisionError, match="not discretised"):
        pe.TransformationFactory("robocop.collision").apply_to(m, objects=[SQUARE, lambda m, t: SQUARE])
