"""Each use of a private Pyomo name (pyomo_robocop/_pyomo_compat.py) still does what the package relies on."""

from __future__ import annotations

import io

import pyomo.environ as pe
from pyomo.dae import ContinuousSet, Integral
from pyomo.mpec import Complementarity, complements
from pyomo.opt import ReaderFactory, ResultsFormat, SolverResults
from pyomo.repn.plugins.nl_writer import NLWriter

from pyomo_robocop import _pyomo_compat as compat


# -- runner (solve/nl_source.py, solve/nl_cache.py) --------------------------------------------------------------
def _written():
    m = pe.ConcreteModel()
    m.x = pe.Var(initialize=1.0)
    m.y = pe.Var(initialize=2.0)
    m.c = pe.Constraint(expr=m.x + m.y >= 1)
    m.o = pe.Objective(expr=(m.x - 1) ** 2 + m.y**2)
    writer = NLWriter()
    info = writer.write(m, io.StringIO())
    return m, writer, info


def test_nl_symbol_map_labels_the_files_components():
    m, writer, info = _written()
    smap = compat.nl_symbol_map(writer, info)
    assert [smap.bySymbol[f"v{i}"] for i in range(2)] == info.variables
    assert smap.bySymbol["c0"] is m.c and smap.bySymbol["o0"] is m.o


def test_load_sol_results_loads_values_and_duals(tmp_path):
    m, writer, info = _written()
    m.dual = pe.Suffix(direction=pe.Suffix.IMPORT)
    sol = tmp_path / "m.sol"
    sol.write_text(
        "\nIpopt: Optimal Solution Found\n\nOptions\n3\n1\n1\n0\n1\n1\n2\n2\n-0.5\n0.25\n0.75\nobjno 0 0\n"
    )
    results = ReaderFactory(ResultsFormat.sol)(str(sol), res=SolverResults(), suffixes=["dual"])
    compat.load_sol_results(m, results, compat.nl_symbol_map(writer, info))
    assert [v.value for v in info.variables] == [0.25, 0.75]
    assert m.dual[m.c] == -0.5


def test_ampl_repn_visitor_gives_the_writers_constant():
    m = pe.ConcreteModel()
    m.x = pe.Var()
    m.p = pe.Param(mutable=True, initialize=3.0)
    visitor = compat.ampl_repn_visitor(True, None)
    repn = visitor.walk_expression((m.x * 2 - m.p + 1, None, 0, 1))
    assert repn.const == -2.0


# -- mode sequences (area: modes) ---------------------------------------------------------------------------------
def test_set_finite_elements_makes_dae_collocation_use_the_points():
    m = pe.ConcreteModel()
    m.t = ContinuousSet(bounds=(0, 1))
    m.x = pe.Var(m.t)
    points = [0.0, 0.1, 0.25, 1.0]  # non-uniform: pyomo.dae would not place these itself
    for p in points[1:-1]:
        m.t.add(p)
    compat.set_finite_elements(m.t, points)
    assert m.t.get_finite_elements() == points
    assert m.t.get_changed()
    pe.TransformationFactory("dae.collocation").apply_to(m, wrt=m.t, nfe=3, ncp=2, scheme="LAGRANGE-RADAU")
    assert m.t.get_finite_elements() == points
    assert m.t.get_discretization_info()["nfe"] == 3
    assert len(m.t) == 1 + 3 * 2  # the elements are the given ones, each with its 2 Radau points


def test_complementarity_rule_places_the_pair_at_a_new_index():
    m = pe.ConcreteModel()
    m.t = ContinuousSet(bounds=(0, 1))
    m.a, m.b = pe.Var(m.t, bounds=(0, None)), pe.Var(m.t)
    m.cc = Complementarity(m.t, rule=lambda m, t: complements(m.a[t] >= 0, m.b[t] >= 1))
    rule = compat.complementarity_rule(m.cc)
    m.t.add(0.5)
    first, second = rule(m, (0.5,))
    assert first.args == (0, m.a[0.5]) and second.args == (1, m.b[0.5])  # a >= 0 is read 0 <= a
    m.plain = Complementarity(m.t)  # no rule
    assert compat.complementarity_rule(m.plain) is None


def test_integral_integrand_is_the_users_rule():
    def integrand(m, t):
        return m.x[t] ** 2

    m = pe.ConcreteModel()
    m.t = ContinuousSet(bounds=(0, 1))
    m.x = pe.Var(m.t)
    m.cost = Integral(m.t, wrt=m.t, rule=integrand)
    assert compat.integral_integrand(m.cost) is integrand
    m.e = pe.Expression(expr=0.0)
    assert compat.integral_integrand(m.e) is None


# -- complementarity (robocop.complementarity) ----------------------------------------------------------------
def test_complementarity_arguments_are_the_two_written_arguments():
    m = pe.ConcreteModel()
    m.x = pe.Var()
    m.y = pe.Var()
    m.cc = Complementarity(expr=complements(m.x >= 0, m.y <= 2))
    first, second = compat.complementarity_arguments(m.cc)
    assert str(first) == "x  >=  0" or str(first) == "0  <=  x"
    assert "y" in str(second) and "2" in str(second)


def test_the_transformation_record_uses_block_private_data():
    import pyomo_robocop.transform.complementarity as cc

    m = pe.ConcreteModel()
    m.x = pe.Var([1, 2], bounds=(0, None))
    m.cc = Complementarity(expr=complements(m.x[1] >= 0, m.x[2] >= 0))
    pe.TransformationFactory("robocop.complementarity").apply_to(m)
    assert cc._private(m).relaxation is cc.get_relaxation(m)


# -- learned models (learned.compiled) ------------------------------------------------------------------------
def test_external_call_target_is_the_called_component_library_and_function():
    m = pe.ConcreteModel()
    m.x = pe.Var()
    m.f = pe.ExternalFunction(library="/nonexistent/robocop_test.so", function="robocop_f")
    fcn, library, function = compat.external_call_target(m.f(m.x, 2.0))
    assert fcn is m.f and library == "/nonexistent/robocop_test.so" and function == "robocop_f"


def test_component_map_equals_one_filled_item_by_item():
    import pyomo.environ as pe
    from pyomo.common.collections import ComponentMap

    from pyomo_robocop._pyomo_compat import component_map

    m = pe.ConcreteModel()
    m.x = pe.Var(range(5), initialize=lambda m, i: 0.5 * i)
    m.y = pe.Var()
    keys = [*m.x.values(), m.y]
    values = [v.value for v in keys]
    fast, slow = component_map(keys, values), ComponentMap(zip(keys, values))
    assert list(fast.items()) == list(slow.items()) and len(fast) == 6
    assert fast[m.x[3]] == 1.5 and fast[m.y] is None and m.y in fast and m.x[4] in fast
    fast[m.y] = 2.0  # still an ordinary ComponentMap
    assert fast[m.y] == 2.0 and len(fast) == 6


def test_var_bounds_are_those_pyomo_resolves():
    """The fast read agrees with ``VarData.bounds`` for numbers, None, ±inf, a Param, an expression and domains
    with bounds of their own."""
    import pyomo.environ as pe

    from pyomo_robocop._pyomo_compat import var_bound_lists

    def var_bounds(variables):
        return list(zip(*var_bound_lists(variables)))

    m = pe.ConcreteModel()
    m.p = pe.Param(initialize=2.5, mutable=True)
    m.x = pe.Var(range(8))
    m.y = pe.Var(domain=pe.NonNegativeReals, bounds=(-1.0, 4))
    m.z = pe.Var(domain=pe.Binary)
    m.x[1].setlb(-3.0)
    m.x[2].setub(7)
    m.x[3].setlb(float("-inf"))
    m.x[4].setub(float("inf"))
    m.x[5].setlb(m.p)
    m.x[6].setub(2 * m.p + 1)
    m.x[7].setlb(1.0)
    m.x[7].setub(1.0)
    variables = [*m.x.values(), m.y, m.z]
    assert var_bounds(variables) == [v.bounds for v in variables]
    assert var_bounds([m.x[5], m.x[6], m.y]) == [(2.5, None), (None, 6.0), (0, 4)]
    plain = [m.x[0], m.x[1], m.x[2], m.x[7]]  # all plain: the one-pass read
    assert var_bounds(plain) == [v.bounds for v in plain] == [(None, None), (-3.0, None), (None, 7), (1.0, 1.0)]
    for one in (m.x[3], m.x[4]):  # an infinite bound among plain ones is None, as Pyomo gives it
        assert var_bounds([*plain, one]) == [v.bounds for v in (*plain, one)]


def test_copy_map_is_clear_and_assign():
    import pyomo.environ as pe

    from pyomo_robocop._pyomo_compat import copy_map

    m = pe.ConcreteModel()
    m.x = pe.Var(range(4))
    source, fast, slow = (pe.Suffix(direction=pe.Suffix.IMPORT) for _ in range(3))
    m.a, m.b, m.c = source, fast, slow
    for i in (2, 0, 3):
        source[m.x[i]] = float(i)
    fast[m.x[1]] = slow[m.x[1]] = -1.0  # gone after the copy
    copy_map(source, fast)
    slow.clear()
    for k, v in source.items():
        slow[k] = v
    assert list(fast.items()) == list(slow.items()) == [(m.x[2], 2.0), (m.x[0], 0.0), (m.x[3], 3.0)]
    source[m.x[0]] = 9.0  # a copy, not a view
    assert fast[m.x[0]] == 0.0


def test_fill_map_is_item_by_item_assignment():
    import pyomo.environ as pe

    from pyomo_robocop._pyomo_compat import fill_map

    m = pe.ConcreteModel()
    m.x = pe.Var(range(5))
    m.c = pe.Constraint(range(3), rule=lambda m, i: m.x[i] >= 0)
    for keys in (list(m.x.values()), list(m.c.values())):
        fast, slow = pe.Suffix(direction=pe.Suffix.IMPORT), pe.Suffix(direction=pe.Suffix.IMPORT)
        fast[keys[0]] = slow[keys[0]] = -1.0  # kept or overwritten as assignment does
        items = [(k, float(i)) for i, k in enumerate(keys)]
        fill_map(fast, items)
        for k, v in items:
            slow[k] = v
        assert list(fast.items()) == list(slow.items()) and fast[keys[0]] == 0.0
        assert list(fast._dict) == list(slow._dict)  # hashed as assignment hashes them (rows: by themselves)
    m.y = pe.Var()
    for keys in ([m.y, m.x[1], m.c[2]], [m.x[3], "a label", (1, 2)]):  # a scalar's class; natively hashable keys
        fast, slow = pe.ComponentMap(), pe.ComponentMap()
        items = [(k, float(i)) for i, k in enumerate(keys)]
        fill_map(fast, iter(items))
        for k, v in items:
            slow[k] = v
        assert list(fast.items()) == list(slow.items()) and all(fast[k] == v for k, v in items)


def test_var_values_are_the_value_property():
    import pyomo.environ as pe

    from pyomo_robocop._pyomo_compat import var_values

    m = pe.ConcreteModel()
    m.x = pe.Var(range(3), initialize={0: 1.5, 2: -2.0})
    m.y = pe.Var(initialize=4)
    items = [*m.x.values(), m.y]
    assert var_values(items) == [v.value for v in items] == [1.5, None, -2.0, 4]
    assert var_values([m.y, m.x[0] + 1]) is None and var_values([m.y, 3.0]) is None


def test_load_values_is_set_value_without_validation():
    import pyomo.environ as pe
    from pyomo.core.staleflag import StaleFlagManager

    from pyomo_robocop._pyomo_compat import load_values

    def pair():
        m = pe.ConcreteModel()
        m.x = pe.Var(range(4), bounds=(0, 1), within=pe.NonNegativeReals)
        m.y = pe.Var(initialize=0.5)
        return m, [*m.x.values(), m.y]

    values = [2.0, -1.0, 0.25, float("nan"), 3.0]  # outside the bounds and the domain: not validated
    for delayed in (False, True):
        (_, fv), (_, sv) = pair(), pair()
        StaleFlagManager.mark_all_as_stale(delayed=delayed)
        load_values(fv[:3], values[:3])
        for var, value in zip(sv[:3], values[:3]):
            var.set_value(value, skip_validation=True)
        assert [v.value for v in fv] == [v.value for v in sv] == [2.0, -1.0, 0.25, None, 0.5]
        assert [v.stale for v in fv] == [v.stale for v in sv]
        assert [v.stale for v in fv][:3] == [False] * 3
        load_values(fv, values)
        assert fv[3].value != fv[3].value and [v.stale for v in fv] == [False] * 5


def test_var_and_row_states_are_what_the_public_attributes_give():
    import pyomo.environ as pe

    from pyomo_robocop._pyomo_compat import row_states, var_states

    m = pe.ConcreteModel()
    m.x = pe.Var(range(4), initialize=1.0)
    m.x[2].fix(3.5)
    m.x[3].domain = pe.Binary
    m.b = pe.Block()
    m.b.c = pe.Constraint(range(3), rule=lambda b, i: m.x[i] >= 0)
    m.d = pe.Constraint(expr=m.x[0] <= 4)
    m.b.c[1].deactivate()
    m.off = pe.Block()
    m.off.e = pe.Constraint(expr=m.x[1] <= 2)
    m.off.deactivate()
    variables = list(m.x.values())
    assert var_states(variables) == (
        tuple(v.fixed for v in variables),
        tuple(id(v.domain) for v in variables),
        (3.5,),
    )
    states = row_states(m)  # the active blocks' constraint components: b.c and d (off is deactivated)
    assert states == (
        (tuple(map(id, m.b.c.values())), (True, False, True), tuple(id(c.expr) for c in m.b.c.values())),
        ((id(m.d),), (True,), (id(m.d.expr),)),
    ) or states == (
        ((id(m.d),), (True,), (id(m.d.expr),)),
        (tuple(map(id, m.b.c.values())), (True, False, True), tuple(id(c.expr) for c in m.b.c.values())),
    )
    m.b.c[2].set_value(m.x[2] >= 1)
    m.b.c[0].deactivate()
    assert row_states(m) != states


def rows_model():
    """Three variables and the rows ``c[0..2]``, ``d`` and ``gone[0..1]`` (to deactivate and delete)."""
    import pyomo.environ as pe

    m = pe.ConcreteModel()
    m.x = pe.Var(range(3))
    m.c = pe.Constraint(range(3), rule=lambda m, i: m.x[i] >= 0)
    m.d = pe.Constraint(expr=m.x[0] <= 1)
    m.gone = pe.Constraint(range(2), rule=lambda m, i: m.x[i] <= 5)
    return m


def test_rows_in_model_is_active_and_still_in_a_block():
    import pyomo.environ as pe

    from pyomo_robocop._pyomo_compat import rows_in_model

    m = rows_model()
    m.b = pe.Block()
    m.b.e = pe.Constraint(expr=m.x[1] <= 2)
    rows = [*m.c.values(), m.d, *m.gone.values(), m.b.e]
    m.c[1].deactivate()
    m.b.deactivate()  # a row of a deactivated block is still active and in a block
    m.del_component(m.gone)

    def kept(row):  # a deleted row's parent_block() fails inside Pyomo: it is not in the model
        try:
            return row.active and row.parent_block() is not None
        except AttributeError:
            return False

    assert rows_in_model(rows) == [kept(row) for row in rows] == [True, False, True, True, False, False, True]


# -- δ loop steps (solve/warm_start.py: carry_multipliers) ----------------------------------------------------
def test_rows_in_model_with_every_component_held_and_rows_interleaved():
    """The path where every row's component is in a block (runs of rows of one component, interleaved with
    other components' rows, a scalar row, a deactivated row): the flags are ``row.active``."""
    import pyomo.environ as pe

    from pyomo_robocop._pyomo_compat import rows_in_model

    m = pe.ConcreteModel()
    m.x = pe.Var(range(4))
    m.c = pe.Constraint(range(4), rule=lambda m, i: m.x[i] >= 0)
    m.d = pe.Constraint(range(2), rule=lambda m, i: m.x[i] <= 1)
    m.s = pe.Constraint(expr=m.x[3] <= 2)
    rows = [m.c[0], m.c[1], m.d[0], m.c[2], m.s, m.d[1], m.c[3], m.c[0]]
    m.c[2].deactivate()
    m.s.deactivate()
    expected = [True, True, True, False, False, True, True, True]
    assert rows_in_model(rows) == [row.active for row in rows] == expected
    m.del_component(m.s)  # now one component is not in the model: the item-by-item path
    assert rows_in_model(rows) == expected
    assert rows_in_model([]) == []


def test_stored_values_are_the_value_property():
    import pyomo.environ as pe

    from pyomo_robocop._pyomo_compat import stored_values

    m = pe.ConcreteModel()
    m.x = pe.Var(range(3), initialize=lambda m, i: [1.5, -0.0, 7][i])
    m.y = pe.Var()  # no value
    m.z = pe.Var(initialize=2.0)
    m.z.fix()
    variables = list(m.component_data_objects(pe.Var))
    got = stored_values(variables)
    assert got == [v.value for v in variables] == [1.5, -0.0, 7, None, 2.0]
    assert [type(v) for v in got] == [float, float, int, type(None), float]
