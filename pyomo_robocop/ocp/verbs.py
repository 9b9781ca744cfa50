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

Under the hood :meth:`OCP.problem` is an object implementing the PyRoboCOP protocol
(:mod:`pyomo_robocop.ocp.adapter`), so both ways share one transcription, one set of checks and one solver
path.  Path inequalities ``lb ≤ g ≤ ub`` get a bounded slack (the reference's pattern, spec §1.6).

A free final time is ``OCP(T=50, tf=(lb, ub), tf_init=guess)`` (rockit's ``FreeTime``, CasADi's
``opti.variable()``): ``v.tf`` is then the decision t_f, usable in every function — minimum time is
``add_objective(terminal=lambda v: v.tf)`` — and results are in physical time.  Guesses (``init=``) are a
number, an array over the nodes t_0 … t_T (or over the variable's points on the chosen scheme) or a function
of time; ``solve(initial_guess=res)`` starts from a previous result on any grid, and :meth:`OCP.solver`
keeps one model for repeated solves (:class:`~pyomo_robocop.solve.resolver.Resolver`).

As in rockit and CasADi's Opti, :meth:`OCP.add_objective` *adds* terms: calling it once with ``running=`` and
once with ``terminal=`` minimises their sum.  :meth:`OCP.set_der` states a state's derivative once (a second
call raises unless ``replace=True``).  ``T`` is a whole number of elements; errors name the variables by the
names given here (``theta``, not ``x[0]``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from pyomo_robocop.model import Transcription, transcribe
from pyomo_robocop.model.control_grid import hold_controls
from pyomo_robocop.ocp.adapter import FINAL_TIME, FreeTimeTranscription, ProtocolAdapter
from pyomo_robocop.ocp.checks import (
    FreeTime,
    Guess,
    bound,
    element_count,
    final_time,
    finite,
    guess,
    guess_values,
    interval,
)
from pyomo_robocop.ocp.switched import add_filippov
from pyomo_robocop.problem import ProblemError
from pyomo_robocop.results import Result
from pyomo_robocop.solve import solve, solve_ocp_mpcc
from pyomo_robocop.solve.initial_guess import guess_from_result, set_profile, variable_points
from pyomo_robocop.solve.mpcc_options import CONFIG as _LOOP_CONFIG
from pyomo_robocop.solve.resolver import Resolver
from pyomo_robocop.solve.warm_start import WARM_RESOLVE, declare_suffixes, prefer_point_warm_start

# the keywords OCP.solve hands to the δ loop (solve_ocp_mpcc): its options, a preset and the relaxation
LOOP_KEYWORDS = frozenset(_LOOP_CONFIG.keys()) | {"preset", "relaxation"}


@dataclass
class _Variable:
    name: str
    lb: float
    ub: float
    init: Guess


class OCP:
    """An optimal-control problem on ``times`` (or ``T`` uniform elements over ``[0, tf]``).

    ``tf=(lb, ub)`` makes the final time a decision (``0 < lb ≤ ub``, ``ub`` may be ``inf``) with the guess
    ``tf_init`` (default the middle of the interval); ``times`` is then the scaled grid τ_0 = 0 … τ_T = 1 and
    ``v.tf`` the final time (module docstring)."""

    def __init__(
        self,
        times: Any = None,
        *,
        T: int | None = None,
        tf: float | tuple[float, float] | None = None,
        tf_init: float | None = None,
    ):
        self.free_tf: FreeTime | None = None
        if times is None:
            if T is None or tf is None:
                raise ProblemError("give either times=[t_0, …, t_T] or both T (elements) and tf (final time)")
            horizon = final_time(tf, tf_init)
            if isinstance(horizon, FreeTime):
                self.free_tf, horizon = horizon, 1.0
            times = np.linspace(0.0, horizon, element_count(T) + 1)
        elif T is not None or tf is not None or tf_init is not None:
            raise ProblemError("give either times=[t_0, …, t_T] or T and tf (and tf_init), not both")
        self.times = np.asarray(times, dtype=float)
        self._states: list[_Variable] = []
        self._rates: list[tuple[float, float]] = []
        self._start: list[float | None] = []
        self._end: list[tuple[float, float]] = []
        self._controls: list[_Variable] = []
        self._holds: dict[int, int] = {}  # control index → elements per control interval
        self._algebraic: list[_Variable] = []
        self._params: list[_Variable] = []
        self._dynamics: dict[str, Callable] = {}
        self._equations: list[tuple[str, Callable, str | None]] = []  # (label, g, slack name or None)
        self._slacks: list[str] = []
        self._pairs: list[tuple[str, str]] = []
        self._switched: list[str] = []  # OCP.switched systems: the δ loop's warm_start="auto" takes "primal"
        self._running: list[Callable] = []
        self._terminal: list[Callable] = []

    # declarations -----------------------------------------------------------------------------------------
    def _check_name(self, name: str) -> None:
        if not isinstance(name, str) or not name.isidentifier() or name == "t" or name in self._names():
            raise ProblemError(f"variable name {name!r} is not a new Python identifier (and 't' is the time)")
        if self.free_tf is not None and name == FINAL_TIME:
            raise ProblemError(f"variable name {name!r} is taken: with a free final time v.{FINAL_TIME} is t_f")

    def _names(self) -> list[str]:
        return [v.name for group in (self._states, self._controls, self._algebraic, self._params) for v in group]

    def _variable(self, kind: str, name: str, lb, ub, init) -> _Variable:
        self._check_name(name)
        lb, ub = bound(f"{kind} {name!r}: lb", lb, -np.inf), bound(f"{kind} {name!r}: ub", ub, np.inf)
        if lb > ub:
            raise ProblemError(f"{kind} {name!r}: lb = {lb} > ub = {ub}")
        return _Variable(name, lb, ub, guess(f"{kind} {name!r}: init", init))

    def _declare(self, group: list[_Variable], kind: str, name: str, lb, ub, init) -> str:
        group.append(self._variable(kind, name, lb, ub, init))
        return name

    def state(self, name: str, lb=-np.inf, ub=np.inf, init=0.0, start=None, end=None, rate=(-np.inf, np.inf)):
        """A differential state; ``start`` fixes x(t_0), ``end`` a value or (lb, ub) for x(t_f); ``rate``
        bounds its derivative; ``init`` the guess: a number, T+1 values at the nodes t_0 … t_T (interpolated
        linearly; or one per state point of the chosen scheme, as ``Result.states`` has them) or a function
        of time ``init(t)`` (evaluated at every point)."""
        var = self._variable("state", name, lb, ub, init)
        if start is not None:
            start = finite(f"state {name!r}: start", start)
        rate = interval(f"state {name!r}: rate", rate)
        end = interval(
            f"state {name!r}: end", (lb, ub) if end is None else (end, end) if np.isscalar(end) else end
        )
        if end[0] > var.ub or end[1] < var.lb:
            raise ProblemError(f"state {name!r}: end {end} lies outside its bounds [{var.lb}, {var.ub}]")
        self._end.append(end)
        self._states.append(var)
        self._rates.append(rate)
        self._start.append(start)
        return name

    def control(self, name: str, lb=-np.inf, ub=np.inf, init=0.0, hold: int = 1):
        """A control, one value per collocation point; ``init`` as for :meth:`state` (an array over the
        points: one value per collocation point, as ``Result.controls`` has them).  ``hold=m``: piecewise
        constant over intervals of ``m`` elements (:mod:`pyomo_robocop.model.control_grid`)."""
        if isinstance(hold, bool) or not isinstance(hold, int) or hold < 1:
            raise ProblemError(f"control {name!r}: hold = {hold!r} must be a whole number of elements ≥ 1")
        declared = self._declare(self._controls, "control", name, lb, ub, init)
        self._holds[len(self._controls) - 1] = hold
        return declared

    def algebraic(self, name: str, lb=-np.inf, ub=np.inf, init=0.0):
        """An algebraic variable, determined by :meth:`subject_to` equations or complementarity; ``init`` as
        for :meth:`control`."""
        return self._declare(self._algebraic, "algebraic", name, lb, ub, init)

    def parameter(self, name: str, lb=-np.inf, ub=np.inf, init=0.0):
        """A time-invariant decision variable; ``init`` a number.  (A constant to change between re-solves:
        ``lb = ub`` here, then :meth:`Resolver.set_parameter`.)"""
        return self._declare(self._params, "parameter", name, lb, ub, finite(f"parameter {name!r}: init", init))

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
        lo, hi = bound(f"{label}: lb", lb, -np.inf), bound(f"{label}: ub", ub, np.inf)
        if lo > hi:
            raise ProblemError(f"subject_to: lb = {lb} > ub = {ub}")
        # a bounded slack s with g(v) - s = 0 (spec §1.6): the package's own, reported apart from the user's
        # algebraic variables under a name no identifier can take
        slack = label.replace(" ", "")
        self._algebraic.append(_Variable(slack, lo, hi, 0.0))
        self._slacks.append(slack)
        self._equations.append((label, g, slack))

    def switched(
        self,
        name: str,
        switching: Callable,
        signs: Any,
        dynamics: dict[str, list[Callable]],
        form: str = "stewart",
        start: str | None = None,
    ):
        """Filippov dynamics (:mod:`pyomo_robocop.ocp.switched`): ``switching(v)`` the n_c switching functions,
        ``signs`` one row of signs per mode, ``dynamics`` {state: one function per mode}; ``form`` "stewart"
        (mode weights θ) or "step" (step functions α of the c_j); ``start`` Stewart's initial guess: "balanced"
        (the default), "zero" or "uniform".  Returns the names of θ (or α)."""
        names = add_filippov(self, name, switching, signs, dynamics, form, start)
        self._switched.append(name)
        return names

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
    def problem(self) -> ProtocolAdapter:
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
        return ProtocolAdapter(self)

    def transcribe(
        self, scheme: str = "radau", ncp: int = 1, method: str = "direct", *, roots=None, ncolloc=None
    ) -> Transcription:
        """The discretised Pyomo model (:func:`pyomo_robocop.model.transcribe` of :meth:`problem`) with every
        ``init=`` placed at its points; a :class:`~pyomo_robocop.ocp.adapter.FreeTimeTranscription` for a free
        final time."""
        adapter = self.problem()
        tr = transcribe(adapter, scheme, ncp, method, roots=roots, ncolloc=ncolloc)
        if self.free_tf is not None:
            tr = FreeTimeTranscription(
                **{f.name: getattr(tr, f.name) for f in fields(Transcription)}, final_time_index=adapter.n_p - 1
            )
        nodes = adapter.node_times()
        groups = (("x", self._states), ("y", adapter.algebraic), ("u", self._controls))
        for kind, group in groups:
            for i, var in enumerate(group):
                if isinstance(var.init, float):
                    continue  # a number: the protocol's guess already
                n = len(variable_points(tr, kind, i)[1])
                what = f"{var.name}: init"
                if isinstance(var.init, np.ndarray) and var.init.size not in (n, len(nodes)):
                    guess_values(what, var.init, np.zeros(n), nodes)  # raises: names the lengths it takes
                set_profile(tr, kind, i, lambda t, init=var.init, what=what: guess_values(what, init, t, nodes))
        if any(m > 1 for m in self._holds.values()):
            hold_controls(tr, self._holds)
        if self._switched:
            prefer_point_warm_start(tr.model)
        return tr

    def solve(
        self,
        scheme: str = "radau",
        ncp: int = 1,
        options: dict | None = None,
        *,
        initial_guess: Result | None = None,
        time_limit: float | None = None,
        roots: str | None = None,
        ncolloc: int | None = None,
        **mpcc: Any,
    ) -> Result:
        """Transcribe and solve: :func:`pyomo_robocop.solve`, or with complementarity pairs the δ loop
        :func:`pyomo_robocop.solve_ocp_mpcc` (``mpcc`` keywords: its options, e.g. ``preset=``, ``rule=``).
        ``initial_guess``: a previous :class:`Result` (any grid, scheme or T) interpolated onto this grid —
        and, solved on the same grid without pairs, with its multipliers (Ipopt's warm start,
        :data:`~pyomo_robocop.solve.warm_start.WARM_RESOLVE`).  ``time_limit=`` (seconds) bounds a solve without
        pairs, ``max_time=`` the δ loop.  ``scheme``/``ncp`` as for :func:`pyomo_robocop.transcribe`
        (``roots``/``ncolloc`` deprecated).  An unknown keyword raises ``TypeError``; δ-loop options for a
        problem without pairs raise :class:`ProblemError`."""
        check_keywords("OCP.solve", mpcc, bool(self._pairs), time_limit)
        tr = self.transcribe(scheme, ncp, roots=roots, ncolloc=ncolloc)
        if not self._pairs:
            declare_suffixes(tr.model)  # the result keeps Ipopt's multipliers for a later warm start
        warm = guess_from_result(tr, initial_guess) if initial_guess is not None else False
        if self._pairs:
            return solve_ocp_mpcc(tr, options=options, **mpcc)
        return solve(tr, {**WARM_RESOLVE, **(options or {})} if warm else options, time_limit=time_limit)

    def solver(
        self,
        scheme: str = "radau",
        ncp: int = 1,
        options: dict | None = None,
        persistent: bool = True,
        **mpcc: Any,
    ) -> Resolver:
        """One transcribed model to solve again and again (:class:`~pyomo_robocop.solve.resolver.Resolver`):
        change its initial state, parameters or bounds, then ``solve()`` warm-started from the last solution.
        ``persistent``: solve in one live ipopt process (the persistent driver, where ``make`` built it)."""
        check_keywords("OCP.solver", mpcc, bool(self._pairs), None)
        return Resolver(self.transcribe(scheme, ncp), options, persistent=persistent, **mpcc)


def check_keywords(where: str, given: dict[str, Any], pairs: bool, time_limit: float | None) -> None:
    """``TypeError`` for a keyword nothing takes; :class:`ProblemError` for δ-loop options without pairs (and
    for ``time_limit`` with them: the δ loop's is ``max_time``)."""
    unknown = sorted(set(given) - LOOP_KEYWORDS)
    if unknown:
        names = ", ".join(repr(k) for k in unknown)
        raise TypeError(
            f"{where}() got unexpected keyword argument(s) {names} (a start point is initial_guess=<Result>; "
            f"the δ loop's options: {', '.join(sorted(LOOP_KEYWORDS))})"
        )
    if given and not pairs:
        raise ProblemError(
            f"{where}(): {', '.join(sorted(given))} are options of the δ loop, which runs only for problems with "
            "complementarity pairs; this problem declares none"
        )
    if pairs and time_limit is not None:
        raise ProblemError(f"{where}(): time_limit bounds a solve without pairs; the δ loop takes max_time=")
