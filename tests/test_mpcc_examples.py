"""The complementarity examples under examples/, solved end to end (pushing with slipping, spec §6.8)."""

from __future__ import annotations

import pushing_slipping  # examples/ is on sys.path via tests/conftest.py
import pytest

# Our default loop (scholtes per pair, δ ×0.1 from 1, polish) on this transcription — measured here,
# not a reference value: the point is S-stationary with residual ≤ 1e-8 (see the example's docstring).
DEFAULT_OBJECTIVE = 10.674124052


def test_pushing_slipping_default_loop_is_optimal_with_small_residual():
    res = pushing_slipping.solve_default()
    assert res.status == "optimal", res.message
    assert res.info["residual"] <= 1e-8
    assert res.info["certificate"].stationarity == "S"
    assert res.objective == pytest.approx(DEFAULT_OBJECTIVE, rel=1e-6)
    assert res.final_state[2] == pytest.approx(3.14159265, abs=1e-7)


@pytest.mark.xfail(
    reason="reference-settings sequence ends at J = 10.6401 (rel. diff 4.1e-3), another local "
    "optimum than the reference's single-run path (10.59652327); not yet reproduced",
    strict=True,
)
def test_pushing_slipping_reference_settings_objective():
    res = pushing_slipping.solve_reference()
    assert res.objective == pytest.approx(pushing_slipping.REFERENCE["objective"], rel=1e-4)
