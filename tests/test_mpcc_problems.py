"""The MPCC test problems (pyomo_robocop.testing.mpcc_problems) solved by the default relaxation and loop.

Each must end with status "optimal", a measured residual ≤ 1e-8 and the known objective within the
problem's ``abs_tol`` (1e-6, or the digits MacMPEC prints).  dempe's infimum 28.25 is not attained
(w → ∞); a local method may stop at its stationary point 31.25, which is accepted and said so.
"""

from __future__ import annotations

import pytest

from pyomo_robocop.solve.mpcc import solve_mpcc
from pyomo_robocop.testing.mpcc_problems import PROBLEMS

TOL = 1e-8


@pytest.mark.parametrize("name", sorted(PROBLEMS))
def test_default_loop_reaches_known_objective(name):
    problem = PROBLEMS[name]
    out = solve_mpcc(problem.build())
    assert out.status == "optimal", out.message
    assert out.residual.min_residual <= TOL and out.residual.product <= TOL
    targets = [problem.objective] + ([problem.local_objective] if problem.local_objective is not None else [])
    assert min(abs(out.objective - t) for t in targets) <= problem.abs_tol, (out.objective, targets)


def test_collection_covers_the_required_kinds():
    tags = set().union(*(p.tags for p in PROBLEMS.values()))
    assert {"degenerate", "bilevel", "nonconvex", "large", "mixed"} <= tags
    assert len(PROBLEMS) >= 15
    assert PROBLEMS["qpec2_large"].n_pairs >= 50


def test_trace_and_certificate_are_reported():
    out = solve_mpcc(PROBLEMS["scholtes2"].build())
    assert list(out.trace.columns)[:5] == ["step", "kind", "delta", "status", "iterations"]
    assert (out.trace["residual_min"] >= 0).all()
    # (x, y1, y2) = (0, 2, 0) is biactive; by hand ν_G = 4 (∂f/∂y1), ν_H = 6: strongly stationary
    assert out.certificate.biactive == ["cc"]
    nu_g, nu_h = out.certificate.multipliers["cc"]
    assert nu_g == pytest.approx(4.0, abs=1e-5) and nu_h == pytest.approx(6.0, abs=1e-5)
    assert out.certificate.stationarity == "S"
