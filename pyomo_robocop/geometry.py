"""Numpy geometry of convex polytopes given by vertices: closest points, distances, vertex checks.

A polytope is a ``(dim, n)`` float array ``V`` with one vertex per column (``dim`` = 2 or 3); the set is
``conv(V) = {V α : α ≥ 0, Σ α = 1}``.  The distance between two polytopes is the norm of the min-norm point
of their Minkowski difference ``conv({a_k − b_l})``, found exactly (finite active-set method, Wolfe 1976);
the weights of the difference points give the barycentric weights α¹, α² of the closest points.

These are the numbers the collision-avoidance block (:mod:`pyomo_robocop.transform.collision`) starts from
and is checked against; nothing here depends on Pyomo.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pyomo_robocop.errors import RobocopError

#: relative tolerance of "inside the hull of the other vertices" in :func:`check_vertices`
CONVEXITY_TOL = 1e-9


class GeometryError(RobocopError, ValueError):
    """A vertex set is not a usable convex polytope; the message says which object and why."""


@dataclass(frozen=True)
class ClosestPoints:
    """Closest points of two polytopes.

    ``distance`` ‖p1 − p2‖; ``p1``, ``p2`` the points (shape (dim,)); ``alpha1`` (n1,), ``alpha2`` (n2,)
    barycentric weights with ``V1 @ alpha1 = p1``, ``V2 @ alpha2 = p2`` (nonnegative, summing to 1).
    For overlapping polytopes ``distance`` is 0 and ``p1 = p2`` is one common point.
    """

    distance: float
    p1: np.ndarray
    p2: np.ndarray
    alpha1: np.ndarray
    alpha2: np.ndarray


def _affine_min_norm(Q: np.ndarray) -> np.ndarray:
    """Coefficients v (Σ v = 1) of the min-norm point of the affine hull of the rows of ``Q``."""
    m = len(Q)
    if m == 1:
        return np.ones(1)
    kkt = np.zeros((m + 1, m + 1))
    kkt[:m, :m] = Q @ Q.T
    kkt[:m, m] = 1.0
    kkt[m, :m] = 1.0
    rhs = np.zeros(m + 1)
    rhs[m] = 1.0
    sol = np.linalg.lstsq(kkt, rhs, rcond=None)[0]
    v = sol[:m]
    return v / v.sum()


def min_norm_point(P: np.ndarray, tol: float = 1e-14, max_iter: int = 10_000) -> tuple[np.ndarray, np.ndarray]:
    """Point of minimum Euclidean norm in the convex hull of the rows of ``P`` (shape (m, dim)).

    Wolfe's algorithm: an active set of affinely independent points (at most dim + 1) whose affine
    min-norm point has positive weights; exact up to roundoff, finite.  Returns ``(x, w)`` with
    ``x = w @ P``, ``w ≥ 0``, ``Σ w = 1``.
    """
    P = np.asarray(P, dtype=float)
    if P.ndim != 2 or len(P) == 0:
        raise ValueError(f"min_norm_point needs a non-empty (m, dim) array, got shape {P.shape}")
    m = len(P)
    scale = max(float(np.max(np.einsum("ij,ij->i", P, P))), 1e-300)
    eps = 1e-12  # weights below eps·max weight are dropped
    j = int(np.argmin(np.einsum("ij,ij->i", P, P)))
    active, w = [j], np.ones(1)
    x = P[j].copy()
    for _ in range(max_iter):
        dots = P @ x
        j = int(np.argmin(dots))
        # optimality: x·x ≤ x·p for every p (x is the projection of 0 onto the hull)
        if x @ x - dots[j] <= tol * scale or j in active:
            break
        active.append(j)
        w = np.append(w, 0.0)
        for _minor in range(max_iter):
            v = _affine_min_norm(P[active])
            if np.all(v > eps):
                w = v
                break
            # move from w towards v until the first weight hits zero, drop the zeros
            neg = v <= eps
            gap = w[neg] - v[neg]
            ratios = np.where(gap > 0, w[neg] / np.where(gap > 0, gap, 1.0), 0.0)
            theta = min(max(float(ratios.min()), 0.0), 1.0)
            w = (1 - theta) * w + theta * v
            keep = w > eps
            if not keep.any():  # roundoff: fall back to the best single point
                keep[int(np.argmax(w))] = True
            active = [a for a, k in zip(active, keep) if k]
            w = w[keep] / w[keep].sum()
        x = w @ P[active]
    weights = np.zeros(m)
    weights[active] = w
    return weights @ P, weights


def as_vertex_matrix(arr: np.ndarray) -> np.ndarray:
    """A point written as users write one — a 1-D array or list of 2 or 3 coordinates, or a one-row array —
    as the (dim, 1) vertex matrix of a single vertex; any other array unchanged."""
    if arr.ndim == 1 and arr.shape[0] in (2, 3):
        return arr.reshape(-1, 1)
    if arr.ndim == 2 and arr.shape[0] == 1 and arr.shape[1] in (2, 3):
        return arr.reshape(-1, 1)
    return arr


def as_vertices(V, what: str = "vertices") -> np.ndarray:
    """``V`` as a float (dim, n) array with dim 2 or 3 (a single point may be given as a 1-D array or one row:
    :func:`as_vertex_matrix`); raises :class:`GeometryError` otherwise."""
    try:
        arr = as_vertex_matrix(np.asarray(V, dtype=float))
    except (TypeError, ValueError):
        raise GeometryError(f"{what}: expected numbers, got {V!r}") from None
    if arr.ndim != 2 or arr.shape[0] not in (2, 3) or arr.shape[1] < 1:
        raise GeometryError(
            f"{what}: expected a (2, n) or (3, n) array with one vertex per column, got shape {arr.shape}"
        )
    return arr


def closest_points(V1, V2) -> ClosestPoints:
    """Exact closest points of ``conv(V1)`` and ``conv(V2)`` (each (dim, n), same dim)."""
    A, B = as_vertices(V1, "V1"), as_vertices(V2, "V2")
    if A.shape[0] != B.shape[0]:
        raise GeometryError(f"V1 is {A.shape[0]}-D and V2 is {B.shape[0]}-D; both must have the same rows")
    n1, n2 = A.shape[1], B.shape[1]
    diff = (A[:, :, None] - B[:, None, :]).reshape(A.shape[0], n1 * n2).T  # row k·n2 + l = a_k − b_l
    _, w = min_norm_point(diff)
    W = w.reshape(n1, n2)
    a1, a2 = W.sum(axis=1), W.sum(axis=0)
    p1, p2 = A @ a1, B @ a2
    return ClosestPoints(float(np.linalg.norm(p1 - p2)), p1, p2, a1, a2)


def polytope_distance(V1, V2) -> float:
    """Euclidean distance between ``conv(V1)`` and ``conv(V2)`` (0 when they overlap)."""
    return closest_points(V1, V2).distance


def kkt_multipliers(V1, V2, alpha1, alpha2) -> tuple[np.ndarray, np.ndarray, float, float]:
    """Multipliers (ν¹, ν², λ₁, λ₂) that make ``(alpha1, alpha2)`` a KKT point of the closest-point QP.

    With ``d = V1 α¹ − V2 α²`` the stationarity rows are ``V1ᵀ d − ν¹ + λ₁ 1 = 0`` and
    ``−V2ᵀ d − ν² + λ₂ 1 = 0``; choosing ``λ = −min(g)`` makes ν = g + λ ≥ 0 and zero on the vertices
    where g is smallest — the support of the exact minimiser, so ν ⟂ α holds there.
    """
    A, B = np.asarray(V1, dtype=float), np.asarray(V2, dtype=float)
    d = A @ np.asarray(alpha1, float) - B @ np.asarray(alpha2, float)
    g1, g2 = A.T @ d, -(B.T @ d)
    lam1, lam2 = -float(g1.min()), -float(g2.min())
    return g1 + lam1, g2 + lam2, lam1, lam2


def check_vertices(V, what: str = "object") -> np.ndarray:
    """Check a vertex set and return it as a float (dim, n) array.

    A single vertex (or copies of one) is a point object.  Raises :class:`GeometryError` when an entry is
    NaN or infinite, the shape is not (2|3, n), or a vertex lies in the convex hull of the others (a
    non-convex outline, or a redundant point on an edge/face): the block works on ``conv(V)``, so such a
    vertex would silently describe a different shape.  Exact duplicates are allowed.
    """
    arr = as_vertices(V, what)
    bad = ~np.isfinite(arr)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        raise GeometryError(f"{what}: vertex {c} has coordinate {r} = {arr[r, c]}; all entries must be finite")
    distinct, first = np.unique(arr.T, axis=0, return_index=True)
    if len(distinct) < 2:  # a point object (a single vertex, or copies of one)
        return arr
    scale = float(np.max(np.linalg.norm(distinct - distinct.mean(axis=0), axis=1)))
    order = np.sort(first)
    for pos, k in enumerate(order):
        others = arr[:, np.delete(order, pos)]
        gap = np.linalg.norm(min_norm_point((others - arr[:, [k]]).T)[0])
        if gap <= CONVEXITY_TOL * scale:
            raise GeometryError(
                f"{what}: vertex {k} {arr[:, k].tolist()} lies inside the convex hull of the other vertices "
                "(a non-convex outline or a redundant point); give only the corners of a convex polytope — "
                "split a non-convex object into convex parts"
            )
    return arr


def interior_point(V) -> np.ndarray:
    """Centroid of the vertices (a point of conv(V); in its relative interior when V is in convex position)."""
    return np.asarray(V, dtype=float).mean(axis=1)
