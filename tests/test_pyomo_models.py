"""Issue 17 item 6: a plain pyomo.dae model through the package — Complementarity on a ContinuousSet placed by
discretize(), solved by SolverFactory('robocop.mpcc'), read back by Result.from_model; a point object for
robocop.collision."""

from __future__ import annotations

import numpy as np
import pyomo.environ as pe
import pytest
from pyomo.dae import ContinuousSet, DerivativeVar
from pyomo.mpec import Complementarity, complements

from pyomo_robocop import Result, discretize
from pyomo_robocop.geometry import closest_points
from pyomo_robocop.solve.mpcc import solve_mpcc
from pyomo_robocop.transform import ComplementarityError, add_collision_blocks

G = 9.81


def hopper_model() -> pe.ConcreteModel:
    """The hopper of examples/hopper.py as a pyomo.dae model, its contact written before discretisation."""
    m = pe.ConcreteModel()
    m.t = ContinuousSet(bounds=(0, 1))
    m.z = pe.Var(m.t, bounds=(0, None), initialize=0.0)
    m.v = pe.Var(m.t, initialize=0.0)
    m.lam = pe.Var(m.t, bounds=(0, None), initialize=0.0)
    m.f = pe.Var(m.t, bounds=(0, 40), initialize=0.0)
    m.dz = DerivativeVar(m.z, wrt=m.t)
    m.dv = DerivativeVar(m.v, wrt=m.t)
    m.ode_z = pe.Constraint(m.t, rule=lambda m, t: m.dz[t] == m.v[t])
    m.ode_v = pe.Constraint(m.t, rule=lambda m, t: m.dv[t] == m.lam[t] + m.f[t] - G)
    m.contact = Complementarity(m.t, rule=lambda m, t: complements(m.z[t] >= 0, m.lam[t] >= 0))
    m.z[0].fix(0.0)
    m.v[0].fix(0.0)
    return m


def test_dae_collocation_alone_refuses_the_contact():
    with pytest.raises(TypeError, match="not currently supported"):
        pe.TransformationFactory("dae.collocation").apply_to(hopper_model(), nfe=4, ncp=1)


def test_discretize_places_the_pairs_and_the_package_solves_and_reads_it(ipopt, tmp_path):
    m = hopper_model()
    (contact,) = discretize(m, "dae.collocation", nfe=20, ncp=1, scheme="LAGRANGE-RADAU")
    assert contact is m.contact and list(m.contact) == list(m.t)[1:]  # every point but the initial one
    h = 1 / 20
    m.cost = pe.Objective(expr=sum(0.01 * m.f[t] ** 2 * h for t in list(m.t)[1:]) + 10 * (m.z[1] - 1) ** 2)
    opt = pe.SolverFactory("robocop.mpcc")
    results = opt.solve(m, progress=False)
    assert pe.check_optimal_termination(results)
    # measured; δ0 = 1 (a start of zeros is biactive at every pair): the class route's δ0 = 1 optimum
    assert pe.value(m.cost) == pytest.approx(1.0341491551, rel=1e-6)
    res = Result.from_model(m, time=m.t, outcome=opt.last_result, controls=[m.f])
    assert res.status == "optimal" and res.objective == pytest.approx(pe.value(m.cost))
    assert list(res.states.columns) == ["z", "v", "element", "point"]
    assert list(res.controls.columns) == ["f", "element", "point"]
    assert list(res.algebraic.columns) == ["lam", "element", "point"]
    assert list(res.derivatives.columns) == ["dz", "dv", "element", "point"]
    assert list(res.states.index) == list(m.t)
    assert res.states["element"].tolist() == [*range(20), 19] and res.states["point"].tolist() == [0] * 20 + [1]
    assert res.states["z"].max() > 0.9 and (res.algebraic["lam"] * res.states["z"]).max() <= 1e-8
    assert res.names["x"] == ["z", "v"] and res.final_state == pytest.approx([pe.value(m.z[1]), pe.value(m.v[1])])
    from_results = Result.from_model(m, outcome=results)  # Pyomo's SolverResults: the termination condition
    assert from_results.status == "optimal" and from_results.objective == pytest.approx(res.objective)
    fig = res.plot(tmp_path / "hopper.png")
    assert (tmp_path / "hopper.png").stat().st_size > 0 and fig is not None


def test_pairs_at_every_collocation_point_need_ncp_one():
    m = hopper_model()
    with pytest.raises(ComplementarityError, match="ncp=1"):
        discretize(m, "dae.collocation", nfe=4, ncp=3)
    assert m.contact.index_set() is m.t and not m.t.get_discretization_info()  # untouched
    (contact,) = discretize(m, "dae.collocation", nfe=4, ncp=3, pairs_at="element_boundaries")
    assert list(contact) == pytest.approx([0.25, 0.5, 0.75, 1.0])
    m2 = hopper_model()
    discretize(m2, "dae.finite_difference", nfe=5, scheme="BACKWARD")
    assert list(m2.contact) == pytest.approx([0.2, 0.4, 0.6, 0.8, 1.0])


def test_a_multi_index_contact_keeps_its_other_index():
    m = pe.ConcreteModel()
    m.t = ContinuousSet(bounds=(0, 1))
    m.feet = pe.Set(initialize=["left", "right"])
    m.gap = pe.Var(m.t, m.feet, bounds=(0, None))
    m.force = pe.Var(m.feet, m.t, bounds=(0, None))
    m.cc = Complementarity(m.feet, m.t, rule=lambda m, k, t: complements(m.gap[t, k] >= 0, m.force[k, t] >= 0))
    discretize(m, nfe=2, ncp=1)
    assert sorted(m.cc) == sorted((k, t) for k in ("left", "right") for t in (0.5, 1.0))
    res = Result.from_model(m)
    assert {"gap[left]", "gap[right]", "force[left]", "force[right]"} <= set(res.algebraic.columns)
    assert res.status == "unknown"


def test_a_component_without_a_rule_is_refused():
    m = hopper_model()
    m.other = Complementarity(m.t)
    with pytest.raises(ComplementarityError, match="rule"):
        discretize(m, nfe=2, ncp=1)


# -- robocop.collision with a point object ----------------------------------------------------------------------
SQUARE = np.array([[0.0, 1, 1, 0], [0, 0, 1, 1]])


@pytest.mark.parametrize("point", [[2.5, 0.5], np.array([2.5, 0.5]), np.array([[2.5, 0.5]]), [[2.5], [0.5]]])
def test_a_point_object_as_users_write_one(ipopt, point):
    """A unit square at x offset c moves towards the point (2.5, 0.5), min (c - 3)²: it stops 0.02 (the
    separation) short, c = 1.48, J = (1.48 - 3)² = 2.3104 (closed form)."""
    assert closest_points(SQUARE, point).distance == pytest.approx(1.5)
    m = pe.ConcreteModel()
    m.c = pe.Var(initialize=0.0)
    m.o = pe.Objective(expr=(m.c - 3) ** 2)
    rec = add_collision_blocks(m, [0], [point, lambda k: SQUARE + np.array([[m.c], [0.0]], dtype=object)])
    assert rec.objects[0].n_vertices == 1
    out = solve_mpcc(m, progress=False)
    assert out.status == "optimal", out.message
    assert m.c.value == pytest.approx(1.48, abs=1e-6) and out.objective == pytest.approx(2.3104, abs=1e-5)


def test_a_point_in_a_user_class_scene():
    from pyomo_robocop.problem import read_objects_info

    class Scene:
        def get_objects_info(self):
            return 2, [True, False], [4, 1]

        def get_object_vertices(self, verts, ind, x, xdot, y, u):
            pass

    assert read_objects_info(Scene()).n_vertices == [4, 1]
