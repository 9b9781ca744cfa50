"""The persistent route of :class:`~pyomo_robocop.solve.nl_cache.NlCache`: its live ipopt process.

:class:`LiveRoute` holds the part of the cache that solves without files (:mod:`pyomo_robocop.solve.live`): it
starts an :class:`~pyomo_robocop.solve.server.IpoptServer` on the cached file, checks that the model still has
that file's structure, sends the values of the file's value segments as arrays, and turns the reply into an
:class:`~pyomo_robocop.solve.ipopt.IpoptRun`.  Once a live solve has shown the pattern, the next request is
guessed and the model checked while ipopt solves (:mod:`pyomo_robocop.solve.live_guess`).  It is a base of
:class:`~pyomo_robocop.solve.nl_cache.NlCache` and works on that cache's state (``_cached``, ``_fingerprint``,
``_values`` …).
"""

from __future__ import annotations

import logging
import time
from typing import Any

import numpy as np
import pyomo.environ as pe

from pyomo_robocop._pyomo_compat import var_bound_lists
from pyomo_robocop.solve.executable import IpoptExecutable
from pyomo_robocop.solve.ipopt import IpoptRun, StartPoint, child_environment
from pyomo_robocop.solve.live import HeldPoint, ModelOrder, bound_arrays, load_point, run_from_reply, start_array
from pyomo_robocop.solve.live_guess import LiveGuess, noted_bounds, same_environment
from pyomo_robocop.solve.nl_segments import Changed
from pyomo_robocop.solve.nl_source import NlFile
from pyomo_robocop.solve.options import options_file_text
from pyomo_robocop.solve.server import IpoptServer, find_server
from pyomo_robocop.solve.server_pool import POOL, structure_key
from pyomo_robocop.solve.warm_start import carry_multipliers

LOGGER = logging.getLogger("pyomo_robocop.solve.nl_cache")


class LiveRoute:
    """The live-process part of :class:`~pyomo_robocop.solve.nl_cache.NlCache` (module docstring)."""

    _cached: dict[str, Any] | None
    _server: IpoptServer | None
    _guess: LiveGuess | None
    _delta: Any  # the relaxation's δ Param when it enters only the rows' bounds, else None
    _noted: dict[int, Any]  # file position → variable whose bounds changed since the last request (note_bounds)
    hold: bool  # keep the next live solve's point out of the model (HeldPoint)
    held: HeldPoint | None  # the point the last live solve kept out of the model, while the model lacks it

    def solve_live(
        self,
        options: dict[str, str],
        exe: IpoptExecutable,
        time_limit: float | None,
        env: dict[str, str | None] | None,
        evaluate_objective: bool,
    ) -> IpoptRun | None:
        """One solve by the live ipopt process of this file, for :func:`~pyomo_robocop.solve.ipopt.run_ipopt`
        (its checked ``options``); None when it must go through files (no persistent driver beside ``exe``, a
        file the cache cannot keep, an export suffix the driver does not take).  With a guess of the request
        (:mod:`~pyomo_robocop.solve.live_guess`) the model is checked while ipopt solves."""
        server = find_server(exe) if self.live else None
        if server is None:
            return None
        start = time.perf_counter()
        guess = self._guess if self.speculate and self._server is not None and self._server.alive else None
        starts = None if guess is None else self._guessed_starts(guess)
        if starts is not None and self._server.server == server:
            try:
                return self._solve_guessed(guess, starts, options, exe, time_limit, env, evaluate_objective, start)
            except Changed as why:  # the guess was wrong: its reply is dropped, the request sent as checked
                self.speculation["missed"] += 1
                self.last_reason = f"guessed request dropped: {why}"
                LOGGER.debug("%s", self.last_reason)
                if time_limit is not None:
                    time_limit -= time.perf_counter() - start
                    if time_limit <= 0:
                        message = f"ipopt killed after time_limit: it ran out ({self.last_reason})"
                        return IpoptRun("time_limit", message, None, None, {}, "", exe.path)
        self._guess = None
        self.load_held(carry=True)  # the checked route reads the model: it holds the last solution again
        child = _child(env)
        try:
            if self._live_current(server, child):
                self.last_write = "live"
            else:
                self._start_server(server, child)
            values = self._values()
            x0, bounds, starts = self._value_arrays(values)
        except Changed as why:
            self.last_reason = f"not solved live: {why}"
            self.close()
            return None
        loaded = self._cached["starts"].loaded
        prepared = time.perf_counter() - start
        self._noted.clear()
        reply = self._server.solve(options_file_text(options), x0, bounds, starts, time_limit)
        if reply.died and not self._server.replies:  # a driver that cannot run here: files from now on
            LOGGER.warning(
                "the persistent driver %s ended before its first reply (%s); using files", server, reply.died
            )
            self.live = False
            self.close()
            return None
        self._guess = LiveGuess.after(bounds[0], bounds[1], starts, loaded)
        return self._live_run(reply, values, exe, time_limit, evaluate_objective, start, prepared)

    def _solve_guessed(
        self,
        guess: LiveGuess,
        starts: tuple,
        options: dict[str, str],
        exe: IpoptExecutable,
        time_limit: float | None,
        env: dict[str, str | None] | None,
        evaluate_objective: bool,
        start: float,
    ) -> IpoptRun:
        """A live solve whose variable bounds and ``starts`` are guessed (:class:`LiveGuess`) and checked with
        the rest while ipopt solves; raises ``Changed`` (its reply dropped) when they were not the model's."""
        held = self.held
        if held is None:
            values = self._values()
            x0 = start_array(values)
        else:  # from the held point (the model does not hold it), noted variables within their new bounds
            x0 = held.reply.x.copy()
            at = list(self._noted)
            x0[at] = np.clip(x0[at], guess.xl[at], guess.xu[at])
            values = x0.tolist()
        gl, gu = self._row_bounds()

        def check() -> None:
            same_environment(_child(env), self._server_env)
            changed = self._changed()
            if changed:
                raise Changed(f"changed since the cached write: {', '.join(changed)}")
            guess.check_bounds(self._var_bounds())
            if held is None:  # (a held point's multipliers are the start by definition)
                guess.check_starts(self._starts(), starts)

        prepared = time.perf_counter() - start
        reply = self._server.solve(
            options_file_text(options), x0, (guess.xl, guess.xu, gl, gu), starts, time_limit, during=check
        )
        self._noted.clear()  # (kept when the guess is dropped: loading a held point then reads them)
        self.speculation["used"] += 1
        self.last_write = "live"
        return self._live_run(reply, values, exe, time_limit, evaluate_objective, start, prepared)

    def _live_run(
        self,
        reply: Any,
        values: list,
        exe: IpoptExecutable,
        time_limit: float | None,
        evaluate: bool,
        start: float,
        prepared: float,
    ) -> IpoptRun:
        """The :class:`IpoptRun` of a live ``reply`` to a request of the start point ``values`` (``prepared``:
        the seconds from ``start`` until it was sent)."""
        c = self._cached
        objectives = c["fingerprint"]["active objectives"]  # current: the fingerprint was checked
        run = run_from_reply(
            self.model, reply, c["variables"], c["rows"], exe.path, time_limit, evaluate, self._order,
            objectives[0][2] if objectives else None, c["starts"], c["place"] if self.hold else None,
        )  # fmt: skip
        if run.held is not None or run.point_loaded:  # (a run without a point leaves what was held)
            self.held = run.held
        run.start, run.nl_write = StartPoint(c["variables"], values), self.last_write
        run.timing["nl_write"] = prepared
        run.timing["solve_total"] = time.perf_counter() - start
        return run

    def note_bounds(self, variables: list) -> None:
        """Tell the live route that these variables' bounds changed (a re-solve's new initial state, say), so
        that its next request needs no walk of every variable's bounds before it is sent (it is still checked
        while ipopt solves: :mod:`~pyomo_robocop.solve.live_guess`); a held point's values of them are taken
        within their new bounds."""
        if self._cached is None:
            return
        place = self._cached["place"]
        for var in variables:
            hit = place.get(id(var))
            if hit is not None and hit[0] == 0:
                self._noted[hit[1]] = var
                if self._guess is not None:
                    self._guess.note(hit[1], *noted_bounds(var))

    def forget_guess(self) -> None:
        """Check the next live request before sending it (its caller starts a new pattern: a δ loop's cold first
        step after a polished re-solve, say)."""
        self._guess = None

    def load_held(self, carry: bool = False) -> None:
        """Load the point a solve kept out of the model (``hold``) into it, as a live solve loads its reply
        (values and multiplier suffixes); variables fixed since keep their values, variables noted since
        (:meth:`note_bounds`) are put within their bounds.  ``carry``: and its multipliers made the next start,
        as a warm re-solve from it carries them (:func:`~pyomo_robocop.solve.warm_start.carry_multipliers`)."""
        held, self.held = self.held, None
        if held is None:
            return
        c = self._cached
        fixed = [(var, var.value) for var in c["variables"] if var.fixed]  # fixed since: their values stay
        suffixes = load_point(self.model, held.reply, c["variables"], c["rows"])
        c["starts"].remember(suffixes, held.reply)
        for var, value in fixed:
            var.set_value(value, skip_validation=True)
        for var in self._noted.values():
            lb, ub = noted_bounds(var)
            if var.value is not None:
                var.set_value(min(max(var.value, lb), ub), skip_validation=True)
        if carry:
            carry_multipliers(self.model)

    def _guessed_starts(self, guess: LiveGuess) -> tuple | None:
        """The starts of a guessed request: a held point's multipliers (as a warm re-solve carries them), else
        :meth:`LiveGuess.starts`."""
        held = self.held
        if held is None:
            # which start suffixes hold entries now (cheap): a guess of none where there are some, or the other
            # way round, would be dropped (a polish that carries after point-only steps, say)
            present = set(self._export_suffix_lists())
            if not guess.agrees(present):
                return None
            return guess.starts(self._cached["starts"].loaded)
        reply = held.reply
        return reply.duals, np.where(reply.zl != 0, reply.zl, 0.0), np.where(reply.zu != 0, reply.zu, 0.0)

    def _live_current(self, server: str, child: dict[str, str]) -> bool:
        """Whether the live process holds this model's current file (only values changed since)."""
        if self._server is None or self._cached is None or self._server.server != server:
            return False
        if self._server_env != child:
            self.last_reason = "the environment of the ipopt process changed"
            return False
        changed = self._changed()
        if changed:
            self.last_reason = f"changed since the cached write: {', '.join(changed)}"
        return not changed

    def _start_server(self, server: str, child: dict[str, str]) -> None:
        """Write the file in full and start a live process on it (ending the one before)."""
        self.close()
        live = IpoptServer(server, child)
        try:
            self._full_write(live.nl_path)
            self.last_write = "full"
            if self._cached is None:
                raise Changed(self.last_reason)
        except BaseException:
            live.close()
            raise
        if self.share:  # an idle process that read a file of this structure, if there is one
            c = self._cached
            self._key = structure_key(server, child, (c["head"], c["expressions"], c["tail"]))
            pooled = POOL.take(self._key)
            if pooled is not None:
                live.close()
                live = pooled
        live.n, live.m = len(self._cached["variables"]), len(self._cached["rows"])
        m = self.model
        self._order = ModelOrder(
            self._model_vars,  # listed by this write's fingerprint
            list(m.component_data_objects(pe.Constraint, active=True, descend_into=True)),
            self._cached["variables"],
            self._cached["rows"],
        )
        self._server, self._server_env = live, child

    def _value_arrays(self, values: list) -> tuple[np.ndarray, tuple, tuple]:
        """The values the file route writes into the ``x``, ``b``, ``r``, ``d`` and ``S`` segments, as arrays:
        (x0, (xl, xu, gl, gu), (row duals, zL, zU)) — NaN for a missing start, ±inf for a missing bound, a
        missing bound multiplier 0 (as ASL fills a suffix), a start not given at all None.  ``values``: the
        variables' current values in the file's order."""
        return start_array(values), (*self._var_bounds(), *self._row_bounds()), self._starts()

    def _var_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return bound_arrays(*var_bound_lists(self._cached["variables"]))

    def _row_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        c = self._cached
        gl, gu = c["row_bounds"][:, 0].copy(), c["row_bounds"][:, 1].copy()
        if c["delta_rows"] is not None:  # the scholtes rows' bounds in one pass
            rows = c["delta_rows"]
            gl[rows.index], gu[rows.index] = rows.bounds_at(self._delta.value)
        elif c["bound_rows"]:
            # the writer's visitor only for rows whose body is not a sum (BoundRow)
            visitor = self._visitor() if any(row.terms is None for row in c["bound_rows"]) else None
            for row in c["bound_rows"]:
                kind, gl[row.index], gu[row.index] = row.bounds_now(visitor)
                if kind != c["r_lines"][row.index][0]:
                    raise Changed(f"the bound type of {row.con.name} changed")
        return gl, gu

    def _starts(self) -> tuple:
        return self._cached["starts"].arrays(self._export_suffix_lists(), self._place)

    def close(self) -> None:
        """End the live ipopt process, if any (the next solve starts a new one); with ``share``, a process
        that still runs goes back to the pool instead."""
        if self._server is not None:
            if self.share and self._key is not None and self._server.alive:
                POOL.give(self._key, self._server)
            else:
                self._server.close()
            self._server, self._server_env, self._key = None, None, None
        self._guess = None


def _child(env: dict[str, str | None] | None) -> dict[str, str]:
    """The live process's whole environment for the caller's ``env`` (as a file-route process would get)."""
    return child_environment(env, NlFile(None, [], [], ""), [])
