"""The chain of masses (pyomo_robocop.testing.chain): its dynamics in closed form, and the same NLP as CasADi's.

Tolerances: the straight-line rates are exact sums of equal and opposite spring forces, so they are checked to
1e-12 absolute (m/s²); the OCP is solved by both tools to Ipopt's tol 1e-10 from the same guess on the same NLP,
whose objectives then agree to ~1e-12 relative (measured), asserted at 1e-9 as issue 18 asks.
"""

from __future__ import annotations

import runpy
import shutil
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from pyomo_robocop.solve.trajectory import WIDE_POINT
from pyomo_robocop.testing.chain import (
    GRAVITY,
    STRING_LENGTH,
    STRING_STIFFNESS,
    TOTAL_MASS,
    chain_ocp,
    chain_rates,
    chain_running_cost,
    chain_start,
    state_names,
)

HARNESS = Path(__file__).resolve().parents[1] / "comparisons" / "harness.py"
harness = SimpleNamespace(**runpy.run_path(str(HARNESS)))  # a file, not a package (as in test_comparisons)


def test_straight_line_at_rest_only_falls():
    n = 4
    rates = np.array(chain_rates(list(chain_start(n)), [0.3, -0.2], n), dtype=float)
    names = state_names(n)
    assert len(rates) == len(names) == 4 * n + 2
    by_name = dict(zip(names, rates))
    for i in range(1, n + 1):
        # at rest; equal spacing on a line: the two springs of a mass pull equally and oppositely
        assert by_name[f"x{i}"] == by_name[f"z{i}"] == 0.0
        assert by_name[f"vx{i}"] == pytest.approx(0.0, abs=1e-12)
        assert by_name[f"vz{i}"] == pytest.approx(-GRAVITY, abs=1e-12)
    assert (by_name["xE"], by_name["zE"]) == (0.3, -0.2)


def test_one_mass_spring_forces():
    # one mass at (0.3, -0.4) between the anchor (0, 0) and the end (1, 0): two springs of D = 2 D_string,
    # rest length L_string / 2, each pulling along its own direction
    x = [0.3, -0.4, 0.0, 0.0, 1.0, 0.0]
    rates = chain_rates(x, [0.0, 0.0], 1)
    D, L = 2 * STRING_STIFFNESS, STRING_LENGTH / 2
    d_in, d_out = np.array([0.3, -0.4]), np.array([0.7, 0.4])
    force = D * (1 - L / np.linalg.norm(d_out)) * d_out - D * (1 - L / np.linalg.norm(d_in)) * d_in
    np.testing.assert_allclose(rates[2:4], force / TOTAL_MASS - [0.0, GRAVITY], rtol=1e-14)


def test_running_cost_terms():
    n = 1
    x = [0.0, 0.0, 1.0, 2.0, 0.6, -0.4]  # the end at its goal: only the speed and the control cost
    assert chain_running_cost(x, [1.0, 0.0], n) == pytest.approx(1.0 * 5.0 + 0.01 * 1.0, rel=1e-15)


def test_same_optimum_as_casadi(ipopt):
    ca = pytest.importorskip("casadi")
    n = 2
    factory = lambda: chain_ocp(n, T=10, tf=2.0).problem()  # noqa: E731

    def residual(x, xdot, u):
        return ca.vertcat(*[xdot[k] - r for k, r in enumerate(chain_rates(x, u, n))])

    options = {"linear_solver": "mumps", "tol": 1e-10}
    ours = harness.run_robocop(factory, options)
    theirs = harness.run_casadi(factory, residual, lambda x, u: chain_running_cost(x, u, n), options)
    assert ours.status == theirs.status == "optimal"
    assert ours.objective == pytest.approx(theirs.objective, rel=1e-9)
    np.testing.assert_allclose(ours.final_state, theirs.final_state, rtol=1e-6, atol=1e-8)
    assert harness.nl_sizes(factory) == harness.casadi_sizes(
        factory, residual, lambda x, u: chain_running_cost(x, u, n)
    )


@pytest.mark.parametrize(
    "masses,given,written",
    [(31, {}, "0"), (31, {"mumps_pivot_order": 6}, "6"), (1, {}, None)],
    ids=["wide: AMD", "wide, told: as told", "narrow: MUMPS's choice"],
)
def test_solve_orders_wide_points_by_amd(ipopt, masses, given, written):
    # MUMPS's automatic choice (AMF) is 2-12x slower per iteration on the chain of 20-40 masses
    # (benchmarks/factorisation.py): prc.solve asks for AMD from WIDE_POINT variables per point on (31 masses:
    # 126 states, [x, ẋ, u] = 254 ≥ 128; 1 mass: 14), unless the options name an ordering
    import pyomo_robocop as prc

    tr = prc.transcribe(chain_ocp(masses, T=2, tf=0.2).problem(), scheme="radau", ncp=1)
    assert (tr.sizes.n_var >= WIDE_POINT) == (masses > 1)
    res = prc.solve(tr, given, keepfiles=True)
    lines = (Path(res.info["files"]) / "ipopt.opt").read_text().splitlines()
    shutil.rmtree(res.info["files"])
    assert res.status == "optimal"
    orders = [line for line in lines if line.startswith("mumps_pivot_order")]
    assert orders == ([] if written is None else [f"mumps_pivot_order {written}"])
