"""Collocation roots, weights and derivative tables against the reference tables (spec §2.3)."""

import numpy as np
import pytest

from pyomo_robocop.model.collocation import collocation_roots, lagrange_tables, quadrature_weights

# spec §2.3 (the reference's truncated tables, ~6-7 digits; the spec prints Radau-3's second root as
# 0.6444949, a typo for (4 + √6)/10 = 0.644949 — our cart-pole objective matches the reference to 7e-8)
RADAU = {
    1: [1.0],
    2: [0.3333333, 1.0],
    3: [0.155051, 0.644949, 1.0],
    4: [0.088588, 0.409467, 0.787659, 1.0],
    5: [0.057104, 0.276843, 0.583590, 0.860240, 1.0],
}
LEGENDRE = {
    1: [0.5],
    2: [0.211325, 0.788675],
    3: [0.112702, 0.5, 0.887298],
    4: [0.069432, 0.330009, 0.669991, 0.930568],
    5: [0.046910, 0.230765, 0.5, 0.769235, 0.953090],
}


@pytest.mark.parametrize("scheme,table", [("radau", RADAU), ("legendre", LEGENDRE)])
def test_roots_match_reference_table(scheme, table):
    for k, ref in table.items():
        assert collocation_roots(scheme, k) == pytest.approx(ref, abs=1e-6)


@pytest.mark.parametrize(
    "scheme,exact_degree", [("radau", lambda k: 2 * k - 2), ("legendre", lambda k: 2 * k - 1)]
)
def test_quadrature_is_exact_to_its_degree(scheme, exact_degree):
    for k in range(1, 6):
        r = collocation_roots(scheme, k)
        w = quadrature_weights(r)
        for deg in range(exact_degree(k) + 1 if k > 1 else 1):
            assert w @ r**deg == pytest.approx(1.0 / (deg + 1), abs=1e-13)


def test_radau2_derivative_matrix_and_legendre_continuity():
    D, ell1 = lagrange_tables("radau", 2)
    assert D == pytest.approx(np.array([[-2, 2], [1.5, -4.5], [0.5, 2.5]]), abs=1e-12)
    assert ell1 == pytest.approx([0, 0, 1], abs=1e-12)
    assert lagrange_tables("legendre", 1)[1] == pytest.approx([-1, 2])
    assert lagrange_tables("legendre", 2)[1] == pytest.approx([1, -np.sqrt(3), np.sqrt(3)])


def test_derivative_matrix_differentiates_polynomials_exactly():
    for scheme in ("radau", "legendre"):
        for k in range(1, 6):
            nodes = np.concatenate([[0.0], collocation_roots(scheme, k)])
            D, _ = lagrange_tables(scheme, k)
            for deg in range(k + 1):
                assert nodes**deg @ D == pytest.approx(deg * nodes[1:] ** max(deg - 1, 0) * (deg > 0), abs=1e-10)
