"""Ipopt's clocks as the package reads them (scripts/ipopt_driver/ipopt-3.11.9-timers.patch).

The provisioned Ipopt 3.11.9 runs its detailed timers (two getrusage calls at each start and end of every timed
task, many per iteration) only with ``print_timing_statistics yes``, as 3.14 does with ``timing_statistics``; the
overall and function-evaluation clocks behind the "Total CPU secs" lines that
:func:`~pyomo_robocop.solve.ipopt.parse_log` reads keep running.  Both must still say what they said.
"""

from __future__ import annotations

import re

import pyomo.environ as pe

from pyomo_robocop.solve.ipopt import run_ipopt


def _chain(n: int = 400) -> pe.ConcreteModel:
    """A hanging chain (a few tens of ms of Ipopt): min Σ y_i with links of length ≤ 1/n·1.5."""
    m = pe.ConcreteModel()
    m.I = pe.RangeSet(0, n)
    m.x = pe.Var(m.I, initialize=lambda m, i: i / n)
    m.y = pe.Var(m.I, initialize=0.0)
    for end, x in ((0, 0.0), (n, 1.0)):
        m.x[end].fix(x)
        m.y[end].fix(0.0)
    m.f = pe.Objective(expr=sum(m.y[i] for i in m.I))
    link = 1.5 / n
    m.link = pe.Constraint(
        pe.RangeSet(1, n), rule=lambda m, i: (m.x[i] - m.x[i - 1]) ** 2 + (m.y[i] - m.y[i - 1]) ** 2 <= link**2
    )
    return m


def _timing(log: str, task: str) -> float:
    return float(re.search(rf"^ *{task}\.+: +([\d.]+)", log, re.M).group(1))


def test_the_totals_are_read_and_the_detailed_times_come_on_request(ipopt):
    plain = run_ipopt(_chain(), {"tol": 1e-8}, ipopt)
    assert plain.status == "optimal"
    assert plain.timing["ipopt_cpu"] > 0 and plain.timing["function_evaluations"] >= 0
    assert "Timing Statistics" not in plain.log
    timed = run_ipopt(_chain(), {"tol": 1e-8, "print_timing_statistics": "yes"}, ipopt)
    assert (timed.status, timed.iterations) == (plain.status, plain.iterations)
    overall = _timing(timed.log, "OverallAlgorithm")
    search = _timing(timed.log, "ComputeSearchDirection")
    assert 0 < search <= overall
    assert abs(overall - timed.timing["ipopt_cpu"] - timed.timing["function_evaluations"]) <= 2e-3
