"""One transcribed model, solved again and again: the re-solve object under MPC and parameter studies.

:class:`Resolver` keeps one :class:`~pyomo_robocop.model.transcription.Transcription` — the same Pyomo model,
the same components — and between solves changes only *values*: the initial state (:meth:`set_initial_state`),
a parameter (:meth:`set_parameter`), the bounds of a control, algebraic variable or parameter
(:meth:`set_bounds`).  Each :meth:`solve` starts from the last solution with its multipliers (Ipopt's warm
start, :func:`~pyomo_robocop.solve.warm_start.resolve_options`) and returns an ordinary
:class:`~pyomo_robocop.results.Result`.  As Pyomo's persistent solvers and CasADi's ``Opti`` do, the model is
built once; so is the ``.nl`` file: the initial state is held by bounds (lb = ub = x0, which Ipopt treats as
fixed) rather than by fixing it, so every change above is one of values, and the δ loop's
:class:`~pyomo_robocop.solve.nl_cache.NlCache` rewrites only the file's value segments (``nl_writes`` counts
"full" and "cached" writes).  Every setter checks its input first: a bad call raises and leaves the model as
it was.

A problem with complementarity pairs re-runs the δ loop (:func:`~pyomo_robocop.solve.mpcc.solve_ocp_mpcc`)
from the last solution at each :meth:`solve`; the loop keeps its own cache, so each re-solve writes its file
once in full and splices the later steps.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from pyomo_robocop._pyomo_compat import var_values
from pyomo_robocop.model.transcription import Transcription
from pyomo_robocop.problem import ProblemError, bound_number, finite_number
from pyomo_robocop.results.result import Result
from pyomo_robocop.solve.executable import IpoptExecutable, find_ipopt
from pyomo_robocop.solve.initial_guess import guess_from_result, variable_points
from pyomo_robocop.solve.mpcc import solve_ocp_mpcc
from pyomo_robocop.solve.mpcc_options import mpcc_options
from pyomo_robocop.solve.nl_cache import NlCache
from pyomo_robocop.solve.shift import shift_map
from pyomo_robocop.solve.trajectory import solve
from pyomo_robocop.solve.warm_start import carry_multipliers, declare_suffixes, resolve_options
from pyomo_robocop.transform.complementarity import get_relaxation


class Resolver:
    """Re-solve one transcribed problem after changing values (module docstring).

    ``transcription``: a :class:`Transcription` (``prc.transcribe(problem)``, ``OCP.transcribe()``; or use
    ``OCP.solver()``).  ``options``: Ipopt options of every solve; ``mpcc``: δ-loop options for a problem with
    pairs (checked here).  ``executable``: the ipopt to run.  After each solve ``last`` is its Result and
    ``solves`` counts them.
    """

    def __init__(
        self,
        transcription: Transcription,
        options: dict[str, Any] | None = None,
        *,
        executable: IpoptExecutable | None = None,
        persistent: bool = True,
        **mpcc: Any,
    ):
        if not isinstance(transcription, Transcription):
            raise ProblemError(
                f"Resolver takes a Transcription (prc.transcribe(problem), OCP.transcribe()), got "
                f"{type(transcription).__name__}; for an OCP use ocp.solver()"
            )
        self.transcription = tr = transcription
        self.pairs = tr.sizes.n_cc > 0
        if mpcc and not self.pairs:
            raise ProblemError(
                f"Resolver: {', '.join(sorted(mpcc))} are options of the δ loop, which runs only for problems "
                "with complementarity pairs; this problem declares none"
            )
        if self.pairs:
            mpcc = {"persistent": persistent, **mpcc}
        mpcc_options(**mpcc)  # a bad δ-loop option fails here, not at the first solve
        self.options, self.mpcc = dict(options or {}), mpcc
        self.executable = executable or find_ipopt()
        self.names = tr.data.names
        self._initial = tr.state_vars(tr.points[0])
        for var in self._initial:  # held by bounds, not fixed: a new x0 is then a change of values only
            value = float(var.value)
            var.unfix()
            var.setlb(value)
            var.setub(value)
        declare_suffixes(tr.model)
        self._cache = None if self.pairs else NlCache(tr.model, self.executable, live=persistent)
        self.nl_writes: Counter[str] = Counter()
        self._shifts: dict[int, tuple[list, list]] = {}
        self.solves = 0
        self.last: Result | None = None

    def close(self) -> None:
        """End the live ipopt process of the persistent route, if any (a later solve starts a new one)."""
        if self._cache is not None:
            self._cache.close()

    @property
    def model(self) -> Any:
        """The Pyomo model (the same object for every solve; after a ``load_solutions=False`` solve it holds the
        last solution loaded, :meth:`load_solution`)."""
        return self.transcription.model

    # -- values -----------------------------------------------------------------------------------------
    def set_initial_state(self, x0: Sequence[float] | Mapping[str, float]) -> None:
        """The initial state x(t_0): n_d numbers in the state order, or ``{name: value}`` for some states."""
        names = self.names["x"]
        if isinstance(x0, Mapping):
            unknown = sorted(set(x0) - set(names))
            if unknown:
                raise ProblemError(f"set_initial_state: {unknown} are not states (the states: {', '.join(names)})")
            values = {names.index(k): finite_number(f"set_initial_state: {k}", v) for k, v in x0.items()}
        else:
            try:
                arr = np.asarray(x0, dtype=float).reshape(-1)
            except (TypeError, ValueError):
                raise ProblemError(f"set_initial_state: {x0!r} must be {len(names)} numbers") from None
            if arr.size != len(names):
                raise ProblemError(
                    f"set_initial_state: {arr.size} values for {len(names)} states ({', '.join(names)})"
                )
            values = {i: finite_number(f"set_initial_state: {names[i]}", v) for i, v in enumerate(arr)}
        for i, value in values.items():
            self._initial[i].setlb(value)
            self._initial[i].setub(value)
            self._initial[i].set_value(value, skip_validation=True)
        self._noted([self._initial[i] for i in values])

    def set_parameter(self, name: str, value: float) -> None:
        """Hold the parameter ``name`` at ``value`` (its bounds lb = ub = value)."""
        self.set_bounds(name, value, value)

    def set_bounds(self, name: str, lb: float, ub: float) -> None:
        """New bounds ``lb ≤ name ≤ ub`` (±inf for none) of a control, algebraic variable or parameter at every
        point.  (A state's bounds at t_0 are its initial state, :meth:`set_initial_state`.)"""
        kind, index = self._find(name)
        lo = bound_number(f"set_bounds({name!r}): lb", lb, -math.inf)
        hi = bound_number(f"set_bounds({name!r}): ub", ub, math.inf)
        if lo > hi:
            raise ProblemError(f"set_bounds({name!r}): lb = {lo} > ub = {hi}")
        if kind == "p":
            variables = [self.transcription.block.p[index]]
        else:
            variables = variable_points(self.transcription, kind, index)[0]
        for var in variables:
            var.setlb(None if math.isinf(lo) else lo)
            var.setub(None if math.isinf(hi) else hi)
            if var.value is not None and not lo <= var.value <= hi:  # a start inside the new bounds
                var.set_value(min(max(var.value, lo), hi), skip_validation=True)
        self._noted(variables)

    def _noted(self, variables: list) -> None:
        """Tell the live route which bounds changed (its next request is then sent at once and checked while
        ipopt solves, :mod:`~pyomo_robocop.solve.live_guess`)."""
        if self._cache is not None:
            self._cache.note_bounds(variables)

    def _find(self, name: str) -> tuple[str, int]:
        for kind in ("u", "y", "p"):
            if name in self.names[kind]:
                return kind, self.names[kind].index(name)
        if name in self.names["x"]:
            raise ProblemError(
                f"set_bounds: {name!r} is a state; a resolver changes the initial state (set_initial_state), "
                "the bounds of controls, algebraic variables and parameters"
            )
        known = [n for kind in ("u", "y", "p") for n in self.names[kind]]
        raise ProblemError(f"{name!r} is not a control, algebraic variable or parameter ({', '.join(known)})")

    # -- solving ----------------------------------------------------------------------------------------
    def solve(
        self,
        *,
        initial_guess: Result | None = None,
        time_limit: float | None = None,
        load_solutions: bool = True,
    ) -> Result:
        """Solve from the last solution (the first solve: from the transcription's guess), or from
        ``initial_guess`` (a Result on any grid, :func:`~pyomo_robocop.solve.initial_guess.guess_from_result`).
        Returns the :class:`Result`; ``res.info["nl_write"]`` says how its ``.nl`` was made, ``res.timing`` holds
        the transcription's build time only for the first solve.

        ``load_solutions=False`` (as Pyomo's ``solve(..., load_solutions=False)``): the solution is not written
        into the model — the Result holds it, and the next solve starts from it — which saves a re-solve the
        passes over the model's values and multiplier suffixes (an MPC loop that reads only its Results);
        :meth:`load_solution` writes it.  Between such solves the model keeps the last solution loaded, and
        values set in it directly are not a start (use ``initial_guess``).  It applies to problems without
        pairs solved by the live process (else the solution is loaded: ``res.info["loaded"]`` says which)."""
        tr = self.transcription
        warm = self.solves > 0
        if self.pairs and not load_solutions:
            raise ProblemError("Resolver.solve: load_solutions=False is for problems without pairs")
        holding = self._cache is not None and self._cache.held is not None
        if initial_guess is not None or (holding and load_solutions):
            self.load_solution()
            holding = False
        if initial_guess is not None:
            warm = guess_from_result(tr, initial_guess)
            self._keep_initial_state()
        elif warm and not self.pairs and not holding:  # the δ loop warm-starts its own steps
            carry_multipliers(tr.model)
        if self.pairs:
            if time_limit is not None:
                raise ProblemError(
                    "Resolver.solve: time_limit bounds a solve without pairs; give max_time= (δ loop)"
                )
            if self._cache is None and self.mpcc.get("nl_cache", True) is not False and get_relaxation(tr.model):
                # one file and one live process for every later re-solve's δ loop
                record = get_relaxation(tr.model)
                self._cache = NlCache(tr.model, self.executable, record, live=self.mpcc["persistent"])
            mpcc = {**self.mpcc, "nl_cache": self._cache} if self._cache is not None else self.mpcc
            result = solve_ocp_mpcc(tr, options=self.options, executable=self.executable, **mpcc)
            writes = result.info["trace"]["nl_write"] if len(result.info["trace"]) else []
            self.nl_writes.update(str(w) for w in writes)
        else:
            options = {**resolve_options(self.executable), **self.options} if warm else self.options
            self._cache.hold = not load_solutions
            try:
                result = solve(tr, options, self.executable, time_limit=time_limit, nl_source=self._cache)
            finally:
                self._cache.hold = False
            self.nl_writes[result.info["nl_write"]] += 1
        if self.solves:  # the model was built once, before the first solve: its build time is not this one's
            for phase in tr.timing:
                result.timing.pop(phase, None)
        self.solves += 1
        self.last = result
        return result

    def shift(self, elements: int = 1) -> None:
        """Start the next solve from the last solution moved ``elements`` elements earlier in time (each
        trajectory's value at t + elements·h, the last one's past the horizon's end; the initial state as set;
        the multipliers as they are): what ``solve(initial_guess=shifted(last, elements·h))`` starts from
        (:mod:`~pyomo_robocop.solve.shift`), on the model or on a solution kept out of it.  The elements must
        be of equal width."""
        if elements not in self._shifts:  # the initial state is held by its bounds: not moved
            initial = set(map(id, self._initial))
            pairs = [(t, s) for t, s in zip(*shift_map(self.transcription, elements)) if id(t) not in initial]
            self._shifts[elements] = ([t for t, _ in pairs], [s for _, s in pairs])
        targets, sources = self._shifts[elements]
        held = self._cache.held if self._cache is not None else None
        if held is not None:
            held.move(targets, sources)
            return
        values = var_values(sources) or [v.value for v in sources]
        for var, value in zip(targets, values):
            if not var.fixed:
                var.set_value(value, skip_validation=True)

    def load_solution(self) -> None:
        """Write the solution a ``load_solutions=False`` solve kept into the model (values and multipliers, as
        a loading solve writes them); nothing when the model holds the last solution already."""
        if self._cache is not None:
            self._cache.load_held()

    def _keep_initial_state(self) -> None:
        """A guess from a result does not move the initial state: it stays at its bounds."""
        for var in self._initial:
            var.set_value(var.lb, skip_validation=True)
