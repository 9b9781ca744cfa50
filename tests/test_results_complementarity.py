"""Result.complementarity: one row per pair and collocation point, both sides in the user's names (issue 17.1)."""

import numpy as np
import pytest

import pyomo_robocop as prc
from pyomo_robocop.results.complementarity import NoPairsError
from pyomo_robocop.testing.ocps import vbp_ocp


@pytest.fixture(scope="module")
def vbp_result(ipopt):
    res = vbp_ocp(T=30).solve()
    assert res.status == "optimal", res.message
    return res


def test_one_row_per_pair_and_point_in_the_users_names(vbp_result):
    table = vbp_result.complementarity
    assert list(table.columns) == ["pair", "a", "b", "product", "min", "element", "point"]
    assert len(table) == 30 and set(table["pair"]) == {"v ⊥ w"}
    assert table.index.name == "time" and table.index.to_numpy() == pytest.approx(vbp_result.algebraic.index)
    # the sides are the algebraic variables measured from their lower bounds (0 here)
    assert table["a"].to_numpy() == pytest.approx(vbp_result.algebraic["v"].to_numpy(), abs=1e-14)
    assert table["b"].to_numpy() == pytest.approx(vbp_result.algebraic["w"].to_numpy(), abs=1e-14)
    assert table["product"].to_numpy() == pytest.approx(table["a"] * table["b"], abs=1e-15)
    assert np.abs(table["min"]).max() <= vbp_result.info["residual"] + 1e-15
    # on this trajectory v ≡ 0 and w carries the pair (a nonzero side, so a wrong column would show)
    assert (table["a"].abs() < 1e-6).all() and (table["b"] > 1e-3).any()


def test_round_trip_and_plot(vbp_result, tmp_path):
    back = prc.Result.load(vbp_result.save(tmp_path / "vbp.json"))
    assert back.complementarity.equals(vbp_result.complementarity)
    vbp_result.plot_complementarity(tmp_path / "pairs.png")
    assert (tmp_path / "pairs.png").stat().st_size > 0


def test_upper_bound_flag_measures_from_the_upper_bound(ipopt):
    # VBP example 1 with w stored as its negative w' = -w ≤ 0 and measured from that upper bound (flag 1):
    # the same NLP, so the b side must equal ub - w' = w of the plain version
    from pyomo_robocop.testing.contacts import VBPExample

    class Flipped(VBPExample):
        def bounds(self, t):
            lb, ub = super().bounds(t)
            w = slice(2 * self.n_d + self.n_v, 2 * self.n_d + self.n_a)
            lb[w], ub[w] = -1e20, 0.0
            return lb, ub

        def get_complementarity_info(self):
            first, f1, second, f2 = super().get_complementarity_info()
            return first, f1, second, np.ones_like(f2)

        def constraint(self, c, t, x, xdot, y, u, params):
            super().constraint(c, t, x, xdot, np.concatenate([y[: self.n_v], -y[self.n_v :]]), u, params)

    plain = prc.solve_ocp_mpcc(prc.transcribe(VBPExample(1, T=20)))
    flipped = prc.solve_ocp_mpcc(prc.transcribe(Flipped(1, T=20)))
    assert plain.status == flipped.status == "optimal"
    assert flipped.objective == pytest.approx(plain.objective, rel=1e-6)
    assert flipped.complementarity["b"].to_numpy() == pytest.approx(-flipped.algebraic["y1"].to_numpy(), abs=1e-14)
    assert flipped.complementarity["b"].to_numpy() == pytest.approx(
        plain.complementarity["b"].to_numpy(), abs=1e-5
    )


def test_none_without_pairs(ipopt):
    ocp = prc.OCP(T=5, tf=1.0)
    ocp.state("x", start=0.0)
    ocp.control("u", lb=-1, ub=1)
    ocp.set_der("x", lambda v: v.u)
    ocp.add_objective(running=lambda v: (v.x - 1) ** 2)
    res = ocp.solve()
    assert res.complementarity is None
    with pytest.raises(NoPairsError, match="no complementarity pairs"):
        res.plot_complementarity()


def test_free_final_time_indexes_the_pairs_by_physical_time(ipopt):
    ocp = vbp_ocp(T=20, tf=(0.5, 2.0), tf_init=1.0)
    ocp.add_objective(terminal=lambda s: 0.5 * s.tf)
    res = ocp.solve()
    assert res.status == "optimal", res.message
    tf = res.parameters["tf"]
    assert 0.5 <= tf <= 2.0
    table = res.complementarity
    assert table.index[-1] == pytest.approx(tf, rel=1e-12)
    assert table.index.to_numpy() == pytest.approx(res.algebraic.index.to_numpy(), rel=1e-12)
