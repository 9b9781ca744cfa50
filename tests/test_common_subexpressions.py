"""Shared subexpressions of a user call as named Expressions (``transcribe(common_subexpressions=True)``).

What must hold: only nonlinear nodes of more than one operation that one call references more than once are
named; every residual keeps its value at any point (the same operations on the same operands — checked to
1e-14 relative at random points); the ``.nl`` file carries them as defined variables; a solve reaches the
same optimum (the acrobot, whose path on this grid is unchanged by it: 268 iterations both ways, J equal to
1e-12 in the benchmark; asserted to rel 1e-8, far below any other local optimum's distance).
"""

from __future__ import annotations

import numpy as np
import pyomo.environ as pe
import pytest

import pyomo_robocop as prc
from pyomo_robocop.model.common import share_calls, shared_subexpressions
from pyomo_robocop.testing.smooth import ACROBOT_REFERENCE as REFERENCE
from pyomo_robocop.testing.smooth import Acrobot, CartPole, InvertedPendulum


def _model():
    m = pe.ConcreteModel()
    m.x = pe.Var(initialize=0.3)
    m.y = pe.Var(initialize=-1.2)
    m.p = pe.Param(initialize=2.0, mutable=True)
    return m


def test_only_shared_nonlinear_multi_operation_nodes_are_named():
    m = _model()
    s = pe.sin(m.x)  # one operation: recomputing it costs ASL no more than a defined variable
    lin = m.x + 2 * m.y  # linear
    prod = s * m.y  # nonlinear, two operations
    const = m.p * 3.0  # no variable
    once = pe.cos(m.y) * m.x  # nonlinear but referenced once
    exprs = [prod + s + lin + const, prod * lin + s + const + once]
    named = shared_subexpressions(exprs)
    assert [id(n) for n in named] == [id(prod)]


def test_nested_entries_refer_to_earlier_ones_and_values_are_kept():
    m = _model()
    inner = pe.sin(m.x) * m.y
    outer = (inner + m.x) ** 2
    exprs = [outer + inner, outer * m.y, inner / m.x]
    before = [pe.value(e) for e in exprs]
    (after,) = share_calls(m, "common", [exprs])
    assert len(m.common) == 2
    # inner is named first; outer's body refers to it
    assert m.common[1].expr.args[0].args[0] is m.common[0]
    assert [pe.value(e) for e in after] == pytest.approx(before, rel=1e-15)
    m.x.value, m.y.value = -0.7, 2.5
    fresh = [pe.value(e) for e in [outer + inner, outer * m.y, inner / m.x]]
    assert [pe.value(e) for e in after] == pytest.approx(fresh, rel=1e-15)


def test_nothing_shared_adds_no_component():
    m = _model()
    (out,) = share_calls(m, "common", [[pe.sin(m.x) * m.y, pe.cos(m.x) + m.y]])
    assert m.component("common") is None and len(out) == 2


@pytest.mark.parametrize("factory, named", [(Acrobot, 600), (CartPole, 100), (InvertedPendulum, 0)])
def test_residuals_keep_their_values(factory, named):
    plain = prc.transcribe(factory(), scheme="radau", ncp=1)
    shared = prc.transcribe(factory(), scheme="radau", ncp=1, common_subexpressions=True)
    common = shared.block.component("common")
    assert (len(common) if common is not None else 0) == named
    rng = np.random.default_rng(7)
    pairs = list(zip(plain.model.component_data_objects(pe.Var), shared.model.component_data_objects(pe.Var)))
    for _ in range(3):
        for a, b in pairs:
            if not a.fixed:
                a.value = b.value = float(rng.uniform(-2.0, 2.0))
        for key, row in plain.block.dae.items():
            want = pe.value(row.body)
            assert pe.value(shared.block.dae[key].body) == pytest.approx(want, rel=1e-14, abs=1e-14)


def test_nl_file_has_defined_variables(tmp_path):
    off = prc.transcribe(Acrobot(T=10), scheme="radau", ncp=1)
    on = prc.transcribe(Acrobot(T=10), scheme="radau", ncp=1, common_subexpressions=True)
    counts = []
    for tr, name in ((off, "off.nl"), (on, "on.nl")):
        tr.model.write(str(tmp_path / name), format="nl")
        counts.append(sum(1 for line in (tmp_path / name).read_text().splitlines() if line.startswith("V")))
    assert counts[1] >= len(on.block.common) > 0
    assert counts[0] < counts[1]


def test_acrobot_same_optimum(ipopt):
    opts = {"tol": 1e-6, "mu_strategy": "monotone", "max_iter": 1000}
    plain = prc.solve(prc.transcribe(Acrobot(T=80, dt=0.0625), scheme="radau", ncp=1), options=opts)
    tr = prc.transcribe(Acrobot(T=80, dt=0.0625), scheme="radau", ncp=1, common_subexpressions=True)
    shared = prc.solve(tr, options=opts)
    assert plain.status == shared.status == "optimal"
    assert shared.objective == pytest.approx(plain.objective, rel=1e-8)
    np.testing.assert_allclose(shared.final_state, plain.final_state, atol=1e-8)
    # and on the reference grid the reference's optimum (another path there: 344-370 iterations instead of 265)
    ref = prc.solve(prc.transcribe(Acrobot(), scheme="radau", ncp=1, common_subexpressions=True), options=opts)
    assert ref.status == "optimal"
    assert ref.objective == pytest.approx(REFERENCE[("radau", 1)]["objective"], rel=1e-6)


def test_nl_cache_splices_a_model_with_shared_entries(ipopt):
    """The δ loop's cached .nl (pyomo_robocop.solve.nl_cache) handles the named entries: its first write
    re-renders byte for byte, so a later solve is spliced, and it reaches the same point as a full write."""
    from pyomo_robocop.solve.ipopt import run_ipopt
    from pyomo_robocop.solve.nl_cache import NlCache

    opts = {"tol": 1e-8, "max_iter": 200}
    tr = prc.transcribe(Acrobot(T=20, dt=0.25), scheme="radau", ncp=1, common_subexpressions=True)
    assert len(tr.block.common) > 0
    variables = [v for v in tr.model.component_data_objects(pe.Var) if not v.fixed]
    start = [v.value for v in variables]

    def reset():
        for v, value in zip(variables, start):
            v.value = value

    cache = NlCache(tr.model, ipopt, live=False)  # the file route (the live one: tests/test_persistent.py)
    first = cache.solve(opts)
    assert cache.last_write == "full" and first.status == "optimal"
    reset()
    again = cache.solve(opts)
    assert cache.last_write == "cached", cache.last_reason
    spliced = [v.value for v in variables]
    reset()
    plain = run_ipopt(tr.model, opts, ipopt)
    assert again.status == plain.status == "optimal" and again.iterations == plain.iterations
    assert max(abs(a - v.value) for a, v in zip(spliced, variables)) < 1e-9
