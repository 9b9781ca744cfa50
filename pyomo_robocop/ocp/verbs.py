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

As in rockit and CasADi's Opti, :meth:`OCP.add_objective` *adds* terms: calling it once with ``running=`` and
once with ``terminal=`` minimises their sum.  :meth:`OCP.set_der` states a state's derivative once (a second
call raises unless ``replace=True``).  ``T`` is a whole number of elements; errors name the variables by the
names given here (``theta``, not ``x[0]``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from numbers import Real
from typing import Any

import numpy as np

from pyomo_robocop.model import transcribe
from pyomo_robocop.model.symbolic import unwrap
from pyomo_robocop.problem import ProblemError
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
                raise ProblemError("give either times=[t_0, …, t_T] or both T (elements) and tf (final time)")
            times = np.linspace(0.0, _final_time(tf), _element_count(T) + 1)
        elif T is not None or tf is not None:
            raise ProblemError("give either times=[t_0, …, t_T] or T and tf, not both")
        self.times = np.asarray(times, dtype=float)
        self._states: list[_Variable] = []
        self._rates: list[tuple[float, float]] = []
        self._start: list[float | None] = []
        self._end: list[tuple[float, float]] = []
        self._controls: list[_Variable] = []
        self._algebraic: list[_Variable] = []
        self._params: list[_Variable] = []
        self._dynamics: dict[str, Callable] = {}
        self._equations: list[tuple[str, Callable, str | None]] = []  # (label, g, slack name or None)
        self._slacks: list[str] = []
        self._pairs: list[tuple[str, str]] = []
        self._running: list[Callable] = []
        self._terminal: list[Callable] = []

    # declarations -----------------------------------------------------------------------------------------
    def _check_name(self, name: str) -> None:
        if not isinstance(name, str) or not name.isidentifier() or name == "t" or name in self._names():
            raise ProblemError(f"variable name {name!r} is not a new Python identifier (and 't' is the time)")

    def _names(self) -> list[str]:
        return [v.name for group in (self._states, self._controls, self._algebraic, self._params) for v in group]

    def _variable(self, kind: str, name: str, lb, ub, init) -> _Variable:
        self._check_name(name)
        lb, ub = _bound(f"{kind} {name!r}: lb", lb, -np.inf), _bound(f"{kind} {name!r}: ub", ub, np.inf)
        if lb > ub:
            raise ProblemError(f"{kind} {name!r}: lb = {lb} > ub = {ub}")
        return _Variable(name, lb, ub, _finite(f"{kind} {name!r}: init", init))

    def _declare(self, group: list[_Variable], kind: str, name: str, lb, ub, init) -> str:
        group.append(self._variable(kind, name, lb, ub, init))
        return name

    def state(self, name: str, lb=-np.inf, ub=np.inf, init=0.0, start=None, end=None, rate=(-np.inf, np.inf)):
        """A differential state; ``start`` fixes x(t_0), ``end`` a value or (lb, ub) for x(t_f); ``rate``
        bounds its derivative."""
        var = self._variable("state", name, lb, ub, init)
        if start is not None:
            start = _finite(f"state {name!r}: start", start)
        rate = _interval(f"state {name!r}: rate", rate)
        end = _interval(
            f"state {name!r}: end", (lb, ub) if end is None else (end, end) if np.isscalar(end) else end
        )
        if end[0] > var.ub or end[1] < var.lb:
            raise ProblemError(f"state {name!r}: end {end} lies outside its bounds [{var.lb}, {var.ub}]")
        self._end.append(end)
        self._states.append(var)
        self._rates.append(rate)
        self._start.append(start)
        return name

    def control(self, name: str, lb=-np.inf, ub=np.inf, init=0.0):
        """A control, one value per collocation point."""
        return self._declare(self._controls, "control", name, lb, ub, init)

    def algebraic(self, name: str, lb=-np.inf, ub=np.inf, init=0.0):
        """An algebraic variable, determined by :meth:`subject_to` equations or complementarity."""
        return self._declare(self._algebraic, "algebraic", name, lb, ub, init)

    def parameter(self, name: str, lb=-np.inf, ub=np.inf, init=0.0):
        """A time-invariant decision variable (e.g. a final time in a time-scaled problem)."""
        return self._declare(self._params, "parameter", name, lb, ub, init)

    def set_der(self, state: str, rhs: Callable, replace: bool = False):
        """d(state)/dt = rhs(v); a state has one derivative: a second call raises unless ``replace=True``."""
        if state not in [s.name for s in self._states]:
            raise ProblemError(f"set_der: {state!r} is not a declared state")
        if not callable(rhs):
            raise ProblemError(
                f"set_der({state!r}, ...): the right-hand side must be a function of v, got {rhs!r}"
            )
        if state in self._dynamics and not replace:
            raise ProblemError(
                f"set_der: state {state!r} already has a derivative; pass replace=True to overwrite it"
            )
        self._dynamics[state] = rhs

    def subject_to(self, g: Callable, lb: float | None = None, ub: float | None = None):
        """Path constraint at every collocation point: g(v) = 0 when neither bound is given, else
        lb ≤ g(v) ≤ ub (a missing bound is infinite)."""
        label = f"subject_to #{len(self._equations)}"
        if not callable(g):
            raise ProblemError(f"{label}: g must be a function of v, got {g!r}")
        if lb is None and ub is None:
            self._equations.append((label, g, None))
            return
        lo, hi = _bound(f"{label}: lb", lb, -np.inf), _bound(f"{label}: ub", ub, np.inf)
        if lo > hi:
            raise ProblemError(f"subject_to: lb = {lb} > ub = {ub}")
        # a bounded slack s with g(v) - s = 0 (spec §1.6): the package's own, reported apart from the user's
        # algebraic variables under a name no identifier can take
        slack = label.replace(" ", "")
        self._algebraic.append(_Variable(slack, lo, hi, 0.0))
        self._slacks.append(slack)
        self._equations.append((label, g, slack))

    def complementarity(self, a: str, b: str):
        """0 ≤ a − lb_a ⊥ b − lb_b ≥ 0 for two algebraic variables (each measured from its lower bound)."""
        declared = {y.name: y for y in self._algebraic if y.name not in self._slacks}
        for name in (a, b):
            if name not in declared:
                raise ProblemError(f"complementarity: {name!r} is not a declared algebraic variable")
            if not np.isfinite(declared[name].lb):
                raise ProblemError(
                    f"complementarity: {name!r} is measured from its lower bound, which is -inf; declare "
                    f"algebraic({name!r}, lb=0.0) (or another finite lb)"
                )
        if a == b:
            raise ProblemError(f"complementarity: a pair needs two different variables, got {a!r} twice")
        self._pairs.append((a, b))

    def add_objective(self, running: Callable | None = None, terminal: Callable | None = None):
        """Add ∫ running(v) dt and/or terminal(v at t_f) to the objective (minimised).

        Terms accumulate, as rockit's ``add_objective``: ``add_objective(running=L)`` then
        ``add_objective(terminal=M)`` minimises ∫ L dt + M."""
        if running is None and terminal is None:
            raise ProblemError("add_objective: give running=..., terminal=... or both")
        for what, term in (("running", running), ("terminal", terminal)):
            if term is not None and not callable(term):
                raise ProblemError(f"add_objective: {what} must be a function of v, got {term!r}")
        if running is not None:
            self._running.append(running)
        if terminal is not None:
            self._terminal.append(terminal)

    # solving ----------------------------------------------------------------------------------------------
    def problem(self) -> _ProtocolAdapter:
        """This problem as an object implementing the PyRoboCOP class protocol."""
        missing = [s.name for s in self._states if s.name not in self._dynamics]
        if missing:
            raise ProblemError(f"no set_der(...) for state(s) {', '.join(missing)}")
        unset = [s.name for s, x0 in zip(self._states, self._start) if x0 is None]
        if unset:
            raise ProblemError(f"state(s) {', '.join(unset)} need a start value (state(..., start=...))")
        if not self._controls:
            raise ProblemError("declare at least one control")
        user = [y.name for y in self._algebraic if y.name not in self._slacks]
        equalities = sum(slack is None for _, _, slack in self._equations)
        if equalities != len(user) - len(self._pairs):
            raise ProblemError(
                f"{len(user)} algebraic variable(s) ({', '.join(user) or 'none'}) and {len(self._pairs)} "
                f"complementarity pair(s) need {len(user) - len(self._pairs)} subject_to equation(s) without "
                f"lb/ub, got {equalities}"
            )
        return _ProtocolAdapter(self)

    def solve(
        self,
        scheme: str = "radau",
        ncp: int = 1,
        options: dict | None = None,
        *,
        roots: str | None = None,
        ncolloc: int | None = None,
        **mpcc: Any,
    ) -> Result:
        """Transcribe and solve: :func:`pyomo_robocop.solve`, or with complementarity pairs the δ loop
        :func:`pyomo_robocop.solve_ocp_mpcc` (``mpcc`` keywords go to it).  ``time_limit=`` (seconds) bounds a
        solve without pairs, ``max_time=`` the δ loop.  ``scheme``/``ncp`` as for :func:`pyomo_robocop.transcribe`
        (``roots``/``ncolloc`` deprecated)."""
        tr = transcribe(self.problem(), scheme, ncp, roots=roots, ncolloc=ncolloc)
        if self._pairs:
            return solve_ocp_mpcc(tr, options=options, **mpcc)
        time_limit = mpcc.pop("time_limit", None)  # prc.solve's own keyword; the rest belong to the δ loop
        if mpcc:
            raise ProblemError(f"{sorted(mpcc)}: δ-loop options need complementarity pairs")
        return solve(tr, options, time_limit=time_limit)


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
        self._lb, self._ub = (
            np.array(
                [getattr(s, side) for s in o._states]
                + [r[k] for r in o._rates]
                + [getattr(y, side) for y in o._algebraic]
                + [getattr(u, side) for u in o._controls],
                dtype=float,
            )
            for k, side in enumerate(("lb", "ub"))
        )

    def _namespace(self, t, x, y, u, params) -> _Values:
        o = self.ocp
        v = _Values(t=t)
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
        v = self._namespace(t, x, y, u, params)
        return sum((_evaluate(L, v, "add_objective(running=...)") for L in self.ocp._running), 0.0)

    def objective_mayer(self, x0, xf, params):
        v = _Values(t=float(self.ocp.times[-1]))
        for i, s in enumerate(self.ocp._states):
            setattr(v, s.name, xf[i, 0])
        for i, p in enumerate(self.ocp._params):
            setattr(v, p.name, params[i, 0])
        return sum((_evaluate(M, v, "add_objective(terminal=...)") for M in self.ocp._terminal), 0.0)

    def constraint(self, c, t, x, xdot, y, u, params):
        v = self._namespace(t, x, y, u, params)
        for i, s in enumerate(self.ocp._states):
            c[i] = xdot[i] - _evaluate(self.ocp._dynamics[s.name], v, f"set_der({s.name!r}, ...)")
        for j, (label, g, slack) in enumerate(self.ocp._equations):
            value = _evaluate(g, v, label)
            if isinstance(value, Real):
                raise ProblemError(f"{label}: g(v) is the constant {value}; it must depend on the variables")
            c[self.n_d + j] = value if slack is None else value - getattr(v, slack)

    def get_names(self) -> dict[str, list[str]]:
        """The names given to :class:`OCP` (the optional ``get_names`` hook of :mod:`pyomo_robocop.problem`)."""
        o = self.ocp
        return {
            "x": [s.name for s in o._states],
            "y": [y.name for y in o._algebraic],
            "u": [u.name for u in o._controls],
            "p": [p.name for p in o._params],
            "slacks": list(o._slacks),
        }


class _Values:
    """The namespace ``v`` handed to the user's functions: one attribute per declared variable and ``t``."""

    def __init__(self, **values: Any):
        self.__dict__.update(values)

    def __getattr__(self, name: str) -> Any:
        known = ", ".join(k for k in self.__dict__ if k.isidentifier())
        raise _UnknownName(f"v.{name} is not a declared variable (declared here: {known})")


class _UnknownName(ProblemError, AttributeError):
    """``v.name`` of an undeclared name (an AttributeError too, so ``hasattr(v, ...)`` keeps working)."""


def _evaluate(fn: Callable, v: _Values, what: str) -> Any:
    """fn(v), with the user's mistakes reported against ``what`` (the verb that gave fn)."""
    try:
        value = fn(v)
    except _UnknownName as err:
        raise ProblemError(f"{what}: {err}") from None
    except TypeError as err:  # e.g. a decision variable in an `if`: Sym says so
        raise ProblemError(f"{what}: {err}") from err
    except ProblemError:
        raise
    except Exception as err:
        raise ProblemError(f"{what} raised {type(err).__name__}: {err}") from err
    if value is None:
        raise ProblemError(f"{what} returned None; it must return an expression of v (a missing `return`?)")
    return unwrap(value, what)


def _final_time(tf: Any) -> float:
    if isinstance(tf, (bool, np.bool_)) or not isinstance(tf, Real) or not (math.isfinite(tf) and tf > 0):
        raise ProblemError(
            f"tf = {tf!r} must be a positive final time (a number); for a free final time declare a "
            "parameter and scale the dynamics by it"
        )
    return float(tf)


def _element_count(T: Any) -> int:
    if isinstance(T, (bool, np.bool_)) or not isinstance(T, Real) or not math.isfinite(T) or T != int(T) or T < 1:
        raise ProblemError(f"T = {T!r} must be a whole number of finite elements (≥ 1); it is not rounded")
    return int(T)


def _bound(what: str, value: Any, default: float) -> float:
    """A bound as a float: None means ``default`` (infinite); NaN and non-numbers are refused."""
    if value is None:
        return default
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, Real) or math.isnan(value):
        raise ProblemError(f"{what} = {value!r} must be a number (±inf for none)")
    return float(value)


def _finite(what: str, value: Any) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, Real) or not math.isfinite(value):
        raise ProblemError(f"{what} = {value!r} must be a finite number")
    return float(value)


def _interval(what: str, pair: Any) -> tuple[float, float]:
    """(lb, ub) with lb ≤ ub, each a number or ±inf."""
    try:
        lo, hi = pair
    except (TypeError, ValueError):
        raise ProblemError(f"{what} = {pair!r} must be a pair (lb, ub)") from None
    lo, hi = _bound(f"{what} lb", lo, -np.inf), _bound(f"{what} ub", hi, np.inf)
    if lo > hi:
        raise ProblemError(f"{what}: lb = {lo} > ub = {hi}")
    return lo, hi
