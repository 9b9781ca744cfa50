"""A small, Pythonic way to state an optimal-control problem (beside the PyRoboCOP class protocol).

The verbs follow rockit's: ``state``, ``control``, ``algebraic``, ``parameter``, ``set_der``,
``subject_to``, ``add_objective``, ``complementarity``, ``solve``.  Expressions are functions of a
namespace ``v`` whose attributes are the variables by name (``v.theta``, ``v.tau``, ``v.t`` the time)::

    ocp = OCP(T=150, tf=7.5)
    ocp.state("theta", lb=-2 * np.pi, ub=2 * np.pi, start=0.0)
    ocp.state("omega", lb=-10, ub=10, start=0.0)
    ocp.control("tau", lb=-10, ub=10)
    ocp.set_der("theta", lambda v: v.omega)
    ocp.set_der("omega", lambda v: (v.tau - 9.81 * np.sin(v.theta) - 0.01 * v.omega) / 9.81)
    ocp.add_objective(running=lambda v: (v.theta - np.pi) ** 2 + v.omega**2 + 0.01 * v.tau**2)
    res = ocp.solve()

Under the hood :meth:`OCP.problem` is an object implementing the PyRoboCOP protocol, so both ways share
one transcription, one set of checks and one solver path.  Path inequalities ``lb ≤ g ≤ ub`` get a bounded
slack (the reference's pattern, spec §1.6).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any

import numpy as np

from pyomo_robocop.model import transcribe
from pyomo_robocop.results import Result
from pyomo_robocop.solve import solve, solve_ocp_mpcc


@dataclass
class _Variable:
    name: str
    lb: float
    ub: float
    init: float


class OCP:
    """An optimal-control problem on ``times`` (or ``T`` uniform elements over ``[0, tf]``)."""

    def __init__(self, times: Any = None, *, T: int | None = None, tf: float | None = None):
        if times is None:
            if T is None or tf is None:
                raise ValueError("give either times=[t_0, …, t_T] or both T (elements) and tf (final time)")
            times = np.linspace(0.0, float(tf), int(T) + 1)
        self.times = np.asarray(times, dtype=float)
        self._states: list[_Variable] = []
        self._rates: list[tuple[float, float]] = []
        self._start: list[float | None] = []
        self._end: list[tuple[float, float]] = []
        self._controls: list[_Variable] = []
        self._algebraic: list[_Variable] = []
        self._params: list[_Variable] = []
        self._dynamics: dict[str, Callable] = {}
        self._equations: list[Callable] = []
        self._pairs: list[tuple[str, str]] = []
        self._running: Callable | None = None
        self._terminal: Callable | None = None

    # declarations -----------------------------------------------------------------------------------------
    def _check_name(self, name: str) -> None:
        if not name.isidentifier() or name == "t" or name in self._names():
            raise ValueError(f"variable name {name!r} is not a new Python identifier (and 't' is the time)")

    def _names(self) -> list[str]:
        return [v.name for group in (self._states, self._controls, self._algebraic, self._params) for v in group]

    def state(self, name: str, lb=-np.inf, ub=np.inf, init=0.0, start=None, end=None, rate=(-np.inf, np.inf)):
        """A differential state; ``start`` fixes x(t_0), ``end`` a value or (lb, ub) for x(t_f); ``rate``
        bounds its derivative."""
        self._check_name(name)
        self._states.append(_Variable(name, lb, ub, init))
        self._rates.append(tuple(rate))
        self._start.append(start)
        self._end.append((lb, ub) if end is None else (end, end) if np.isscalar(end) else tuple(end))
        return name

    def control(self, name: str, lb=-np.inf, ub=np.inf, init=0.0):
        """A control, one value per collocation point."""
        self._check_name(name)
        self._controls.append(_Variable(name, lb, ub, init))
        return name

    def algebraic(self, name: str, lb=-np.inf, ub=np.inf, init=0.0):
        """An algebraic variable, determined by :meth:`subject_to` equations or complementarity."""
        self._check_name(name)
        self._algebraic.append(_Variable(name, lb, ub, init))
        return name

    def parameter(self, name: str, lb=-np.inf, ub=np.inf, init=0.0):
        """A time-invariant decision variable (e.g. a final time in a time-scaled problem)."""
        self._check_name(name)
        self._params.append(_Variable(name, lb, ub, init))
        return name

    def set_der(self, state: str, rhs: Callable):
        """d(state)/dt = rhs(v)."""
        if state not in [s.name for s in self._states]:
            raise ValueError(f"set_der: {state!r} is not a declared state")
        self._dynamics[state] = rhs

    def subject_to(self, g: Callable, lb: float | None = None, ub: float | None = None):
        """Path constraint at every collocation point: g(v) = 0 when neither bound is given, else
        lb ≤ g(v) ≤ ub (a missing bound is infinite)."""
        if lb is None and ub is None:
            self._equations.append(g)
            return
        lb = -np.inf if lb is None else lb
        ub = np.inf if ub is None else ub
        if lb > ub:
            raise ValueError(f"subject_to: lb = {lb} > ub = {ub}")
        slack = self.algebraic(f"_slack{len(self._algebraic)}", lb, ub)
        self._equations.append(lambda v, g=g, slack=slack: g(v) - getattr(v, slack))

    def complementarity(self, a: str, b: str):
        """0 ≤ a − lb_a ⊥ b − lb_b ≥ 0 for two algebraic variables (each measured from its lower bound)."""
        names = [y.name for y in self._algebraic]
        for name in (a, b):
            if name not in names:
                raise ValueError(f"complementarity: {name!r} is not a declared algebraic variable")
        self._pairs.append((a, b))

    def add_objective(self, running: Callable | None = None, terminal: Callable | None = None):
        """Minimise ∫ running(v) dt + terminal(v at t_f)."""
        self._running, self._terminal = running, terminal

    # solving ----------------------------------------------------------------------------------------------
    def problem(self) -> _ProtocolAdapter:
        """This problem as an object implementing the PyRoboCOP class protocol."""
        missing = [s.name for s in self._states if s.name not in self._dynamics]
        if missing:
            raise ValueError(f"no set_der(...) for state(s) {', '.join(missing)}")
        unset = [s.name for s, x0 in zip(self._states, self._start) if x0 is None]
        if unset:
            raise ValueError(f"state(s) {', '.join(unset)} need a start value (state(..., start=...))")
        if not self._controls:
            raise ValueError("declare at least one control")
        n_res = len(self._equations)
        if n_res != len(self._algebraic) - len(self._pairs):
            raise ValueError(
                f"{len(self._algebraic)} algebraic variables and {len(self._pairs)} complementarity pairs need "
                f"{len(self._algebraic) - len(self._pairs)} subject_to equations, got {n_res}"
            )
        return _ProtocolAdapter(self)

    def solve(self, roots: str = "radau", ncolloc: int = 1, options: dict | None = None, **mpcc: Any) -> Result:
        """Transcribe and solve: :func:`pyomo_robocop.solve`, or with complementarity pairs the δ loop
        :func:`pyomo_robocop.solve_ocp_mpcc` (``mpcc`` keywords go to it)."""
        tr = transcribe(self.problem(), roots=roots, ncolloc=ncolloc)
        if self._pairs:
            return solve_ocp_mpcc(tr, options=options, **mpcc)
        if mpcc:
            raise ValueError(f"{sorted(mpcc)}: δ-loop options need complementarity pairs")
        return solve(tr, options)


class _ProtocolAdapter:
    """The PyRoboCOP protocol (spec §1) over an :class:`OCP`."""

    def __init__(self, ocp: OCP):
        self.ocp = ocp
        o = ocp
        self.n_d, self.n_a, self.n_u, self.n_p = (
            len(o._states),
            len(o._algebraic),
            len(o._controls),
            len(o._params),
        )
        self.n_cc = len(o._pairs)
        self._lb = np.array(
            [s.lb for s in o._states]
            + [r[0] for r in o._rates]
            + [y.lb for y in o._algebraic]
            + [u.lb for u in o._controls],
            dtype=float,
        )
        self._ub = np.array(
            [s.ub for s in o._states]
            + [r[1] for r in o._rates]
            + [y.ub for y in o._algebraic]
            + [u.ub for u in o._controls],
            dtype=float,
        )

    def _namespace(self, t, x, y, u, params) -> SimpleNamespace:
        o = self.ocp
        v = SimpleNamespace(t=t)
        for group, values in ((o._states, x), (o._algebraic, y), (o._controls, u)):
            for var, value in zip(group, values):
                setattr(v, var.name, value)
        for i, var in enumerate(o._params):
            setattr(v, var.name, params[i, 0])
        return v

    def get_info(self):
        return self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc, len(self.ocp.times) - 1, self.ocp.times, 0, 0

    def bounds(self, t):
        return self._lb, self._ub

    def bounds_finaltime(self):
        return [e[0] for e in self.ocp._end], [e[1] for e in self.ocp._end]

    def initialpoint(self, t):
        o = self.ocp
        return (
            [s.init for s in o._states],
            np.zeros(self.n_d),
            [y.init for y in o._algebraic],
            [u.init for u in o._controls],
        )

    def initialcondition(self):
        return list(self.ocp._start)

    def bounds_params(self):
        return [p.lb for p in self.ocp._params], [p.ub for p in self.ocp._params]

    def initialpoint_params(self):
        return [p.init for p in self.ocp._params]

    def get_complementarity_info(self):
        names = [y.name for y in self.ocp._algebraic]
        first = [names.index(a) for a, _ in self.ocp._pairs]
        second = [names.index(b) for _, b in self.ocp._pairs]
        return first, [0] * self.n_cc, second, [0] * self.n_cc

    def objective(self, t, x, xdot, y, u, params):
        running = self.ocp._running
        return 0.0 if running is None else running(self._namespace(t, x, y, u, params))

    def objective_mayer(self, x0, xf, params):
        terminal = self.ocp._terminal
        if terminal is None:
            return 0.0
        v = SimpleNamespace(t=float(self.ocp.times[-1]))
        for i, s in enumerate(self.ocp._states):
            setattr(v, s.name, xf[i, 0])
        for i, p in enumerate(self.ocp._params):
            setattr(v, p.name, params[i, 0])
        return terminal(v)

    def constraint(self, c, t, x, xdot, y, u, params):
        v = self._namespace(t, x, y, u, params)
        for i, s in enumerate(self.ocp._states):
            c[i] = xdot[i] - self.ocp._dynamics[s.name](v)
        for j, g in enumerate(self.ocp._equations):
            c[self.n_d + j] = g(v)
