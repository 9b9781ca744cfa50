"""Write the ``.nl`` file once per δ loop and afterwards rewrite only its value segments (the "nl cache").

The package's interface to Ipopt is the AMPL executable through ``.nl`` files, run by the one ipopt runner
:func:`~pyomo_robocop.solve.ipopt.run_ipopt`, which writes each file through an NL source
(:mod:`pyomo_robocop.solve.nl_source`): Pyomo's writer by default.  Inside the δ loop of
:func:`~pyomo_robocop.solve.mpcc.solve_mpcc`, however, two relaxed steps differ only in *values*: δ, the primal
start, the warm-start suffixes and Ipopt's options.  Pyomo's writer walks every expression of the model again at
each step (a quarter of a warm step on pushing with slipping, seconds per step at tens of thousands of
variables), although the expression segments of the file come out identical.  So the loop's later steps use
:class:`NlCache` as the runner's NL source: it writes the first file with Pyomo's own NL writer in the
configuration SolverFactory('ipopt') uses on this Pyomo version (the writer's legacy call interface: no scaling,
no linear presolve, trivial rows kept), keeps the text and the writer's row/column order, and on later solves
regenerates the segments that hold values, formatted as the writer formats them ("Writing .nl files", D. M. Gay):

* ``S`` export suffixes (``ipopt_zL_in``, ``ipopt_zU_in`` …), ``d`` dual start (suffix ``dual``),
  ``x`` primal start, ``b`` variable bounds — from the model's current values;
* ``r`` row bounds — copied, except for the rows of a relaxation whose δ enters them only as a constant
  (``Relaxation.delta_in_bounds``: scholtes, scholtes_sum, scholtes_equality).  The writer moves a row
  body's constant into the row's bounds (``r`` holds ``bound - constant``); for those rows the constant
  is summed again from the body's constant terms (``-δ``, ``-n·δ``) as the writer sums it, without
  walking the products (a row that is not a sum is walked again with the writer's expression visitor).

What stays Pyomo's: the writer (first write and every fallback), its expression visitor; the runner reads the
``.sol`` with Pyomo's reader and loads it with the writer's symbol map, as for every other run.

Safety.  A later solve uses the cached text only when a structural fingerprint taken at the cached write
is unchanged: active blocks, active constraints and objectives (and their expression objects), every
variable's fixed flag, fixed value and domain, the values of all mutable Params except a δ that enters
only bounds, named-expression bodies.  Anything else — a variable fixed or unfixed, a component added or
(de)activated, a δ that enters expression bodies or the objective (fischer_burmeister, kanzow_schwartz,
penalty, elastic_*: δ is then part of the fingerprint; ``solve_mpcc`` does not use the cache for them), a
δ row whose bound type changes, an export suffix the cache cannot place — gives a full write, which is
cached in turn.  A file with external functions, presolve or scaling is never spliced.  Whenever the
cache is built it is checked by re-rendering the file just written from the model: unless that
reproduces the writer's text byte for byte, the cache is dropped and the next solve writes in full.
What ``delta_in_bounds`` records is trusted for the relaxation's own rows (δ appears only in their constant
terms); every other active row and objective of the file is checked at each full write, and if one uses δ (a
user's row ``z >= delta``, say) the file is not cached: every solve then writes in full, so δ is never stale.
"""

from __future__ import annotations

import logging
import time
from collections import Counter
from functools import lru_cache, partial
from typing import Any

import numpy as np
import pyomo.environ as pe
from pyomo.common.collections import ComponentMap
from pyomo.core.expr import identify_mutable_parameters
from pyomo.repn.plugins.nl_writer import NLWriter
from pyomo.repn.util import FileDeterminism_to_SortComponents

from pyomo_robocop._pyomo_compat import (
    ampl_repn_visitor,
    nl_symbol_map,
    row_states,
    var_bound_lists,
    var_states,
    var_values,
)
from pyomo_robocop.solve.executable import IpoptExecutable, find_ipopt
from pyomo_robocop.solve.ipopt import IpoptRun, run_ipopt
from pyomo_robocop.solve.live import (
    LiveStarts,
    ModelOrder,
    merge_suffixes,
)
from pyomo_robocop.solve.live_guess import LiveGuess
from pyomo_robocop.solve.live_route import LiveRoute
from pyomo_robocop.solve.nl_segments import BoundRow, Changed, DeltaRows, bound_line, line_bounds, skip_lines
from pyomo_robocop.solve.nl_source import NlFile, legacy_config, libraries, write_with_pyomo
from pyomo_robocop.solve.server import IpoptServer

LOGGER = logging.getLogger("pyomo_robocop.solve.nl_cache")
_INT_FLOAT = (int, float)
_HEADER_LINES = 10  # the fixed header of a text ("g") .nl file


class NlCache(LiveRoute):
    """One ``.nl`` file for a sequence of solves of ``model`` that differ only in values (module docstring).

    ``executable`` the ipopt to run (default :func:`find_ipopt`); ``relaxation`` the model's
    :class:`~pyomo_robocop.transform.complementarity.Relaxation` — its δ may change between cached solves
    when it enters only the rows' bounds.  ``live``: solve through the persistent driver when it was built
    beside the executable (:mod:`~pyomo_robocop.solve.live`; the file is then written once per structure and
    its values sent to a live ipopt process).  ``share``: take that process from, and :meth:`close` it back
    into, the pool of idle processes of other models with the same file structure
    (:mod:`~pyomo_robocop.solve.server_pool`; a sweep's next case then starts no process).  After each
    :meth:`solve`, ``last_write`` is ``"full"``, ``"cached"`` or ``"live"`` and ``last_reason`` says why a full
    write was needed.  :meth:`close` ends the live process (so does garbage collection).
    """

    def __init__(
        self,
        model: pe.Block,
        executable: IpoptExecutable | None = None,
        relaxation: Any = None,
        live: bool = True,
        share: bool = False,
    ):
        self.model = model
        self.live, self.share = live, share
        self._key: str | None = None
        self._server: IpoptServer | None = None
        self._order: ModelOrder | None = None
        self._model_vars: list | None = None
        self._server_env: dict[str, str] | None = None
        self.executable = executable or find_ipopt()
        self._writer = NLWriter()
        self._config = legacy_config(self._writer)
        self._sorter = FileDeterminism_to_SortComponents(self._config.file_determinism)
        self._bound_rows: list[Any] = []
        self._value_params: set[int] = set()
        self._delta = None
        if relaxation is not None and getattr(relaxation, "delta_in_bounds", False):
            relax = relaxation.block.component("relax")
            self._bound_rows = list(relax.values()) if relax is not None else []
            self._value_params = {id(relaxation.delta)}
            self._delta = relaxation.delta
        self._cached: dict[str, Any] | None = None
        self._guess: LiveGuess | None = None
        self._noted: dict[int, Any] = {}
        self.hold, self.held = False, None
        self.speculate = True  # guess a live request and check it while ipopt solves (live_guess)
        self.speculation: Counter[str] = Counter()  # guessed requests "used", and "missed" (sent again)
        self.last_write = ""
        self.last_reason = "first solve"

    # -- writing ------------------------------------------------------------------------------------------
    def write(self, path: str) -> float:
        """Write the model's current ``.nl`` to ``path``, from the cache when only values changed;
        returns the seconds taken (``last_write`` says how)."""
        return self.write_nl(path).seconds

    def write_nl(self, path: str) -> NlFile:
        """:meth:`write`, as an NL source of :func:`~pyomo_robocop.solve.ipopt.run_ipopt`: returns the
        :class:`~pyomo_robocop.solve.nl_source.NlFile` (symbol map, variables, libraries, how, seconds)."""
        start = time.perf_counter()
        self.load_held(carry=True)  # (a point a live solve kept out of the model, as its warm start)
        pieces = None
        if self._cached is not None:
            try:
                changed = self._changed()
                if changed:
                    raise Changed(f"changed since the cached write: {', '.join(changed)}")
                pieces = self._render()
            except Changed as why:
                self.last_reason = str(why)
        if pieces is None:
            nl = self._full_write(path)
            self.last_write = "full"
        else:
            with open(path, "w", newline="") as fh:
                fh.writelines(pieces)
            self.last_write = "cached"
            nl = NlFile(self._symbol_map, self._cached["variables"], [], "cached", rows=self._cached["rows"])
        nl.seconds = time.perf_counter() - start
        return nl

    def _full_write(self, path: str) -> NlFile:
        self._model_vars = None  # walk the model's variables afresh for this write's fingerprint
        fingerprint = self._fingerprint()
        text, info = write_with_pyomo(self.model, self._writer, self._config, path)
        # made from info alone, once, when a load through Pyomo's reader needs it (the live route never does)
        self._symbol_map = lru_cache(maxsize=1)(partial(nl_symbol_map, self._writer, info))
        self._cached = None
        try:
            self._check_value_params(info)
            self._cache(text, info, fingerprint)
        except (Changed, ValueError, IndexError) as why:
            self._cached = None
            self.last_reason = f"not cacheable: {why}"
        return NlFile(self._symbol_map, info.variables, libraries(info), "full", rows=info.constraints)

    def _check_value_params(self, info: Any) -> None:
        """Refuse the cache when a value it rewrites only in the relaxation's row bounds (δ) appears anywhere
        else in the file: in another row (a user's own, say) or in an objective."""
        if not self._value_params:
            return
        own = {id(con) for con in self._bound_rows}
        for comp in (*info.constraints, *info.objectives):
            if id(comp) in own:
                continue
            if any(id(p) in self._value_params for p in identify_mutable_parameters(comp.expr)):
                raise Changed(
                    f"{comp.name} uses the relaxation's delta, which the cache rewrites only in its rows"
                )

    def _cache(self, text: str, info: Any, fingerprint: dict) -> None:
        """Keep the static segments of ``text`` and the writer's order; verify by re-rendering."""
        if info.eliminated_vars or info.scaling is not None or info.external_function_libraries:
            raise Changed("presolve, scaling or external functions in the file")
        header = text.split("\n", _HEADER_LINES)[:_HEADER_LINES]
        n_vars, n_cons = (int(v) for v in header[1].split()[:2])
        if int(header[5].split()[1]):
            raise Changed("external functions in the file")
        head_end = skip_lines(text, 0, _HEADER_LINES)
        pos = head_end
        while text.startswith("S", pos):
            eol = text.index("\n", pos)
            pos = skip_lines(text, eol + 1, int(text[pos:eol].split()[1]))
        s_end = pos
        x_start = text.index("\nx", s_end - 1) + 1
        d_start = text.find("\nd", s_end - 1, x_start)
        expr_end = x_start if d_start < 0 else d_start + 1
        r_start = skip_lines(text, x_start + 1, int(text[x_start + 1 : text.index("\n", x_start)]) + 1)
        b_start = skip_lines(text, r_start, n_cons + 1)
        tail_start = skip_lines(text, b_start, n_vars + 1)
        if not (text.startswith("r", r_start) and text.startswith("b", b_start)):
            raise Changed("unexpected segment order")
        r_lines = text[r_start:b_start].split("\n")[1:-1]
        row_bounds = np.array([line_bounds(line) for line in r_lines], dtype=float).reshape(-1, 2)
        rows = {id(con): i for i, con in enumerate(info.constraints)}
        bound_rows = [BoundRow(rows[id(con)], con) for con in self._bound_rows if id(con) in rows]
        self._cached = {
            "fingerprint": fingerprint,
            "variables": info.variables,
            # suffix keys → (kind: 0 variable, 1 row, 2 objective; index in the file)
            "place": {
                id(comp): (kind, i)
                for kind, comps in enumerate((info.variables, info.constraints, info.objectives))
                for i, comp in enumerate(comps)
            },
            "head": text[:head_end],
            "expressions": text[s_end:expr_end],
            "r_lines": r_lines,
            "rows": info.constraints,
            "starts": LiveStarts(info.variables, info.constraints),
            "row_bounds": row_bounds,
            "bound_rows": bound_rows,
            "delta_rows": self._delta_rows(bound_rows),
            "tail": text[tail_start:],
        }
        if "".join(self._render()) != text:
            raise Changed("re-rendering the first write did not reproduce the writer's file")

    def _delta_rows(self, bound_rows: list[BoundRow]) -> DeltaRows | None:
        """The δ rows as arrays (:class:`~pyomo_robocop.solve.nl_segments.DeltaRows`), if they all fit and give
        the numbers each row's own evaluation gives now."""
        rows = DeltaRows.of(bound_rows, self._delta) if bound_rows and self._delta is not None else None
        if rows is None:
            return None
        gl, gu = rows.bounds_at(self._delta.value)
        own = [row.bounds_now(None) for row in bound_rows]
        same = np.array_equal(gl, [b[1] for b in own]) and np.array_equal(gu, [b[2] for b in own])
        return rows if same else None

    def _visitor(self) -> Any:
        return ampl_repn_visitor(self._config.export_defined_variables, self._sorter)

    # -- value segments -----------------------------------------------------------------------------------
    def _render(self) -> list[str]:
        c = self._cached
        suffixes, dual = self._suffix_segments()
        return [
            c["head"],
            suffixes,
            c["expressions"],
            dual,
            self._x_segment(),
            self._r_segment(),
            self._b_segment(),
            c["tail"],
        ]

    def _values(self) -> list:
        """The cached file's variables' current values (None where unset), in the file's order."""
        return var_values(self._cached["variables"]) or [v.value for v in self._cached["variables"]]

    def _x_segment(self) -> str:
        values = self._values()
        lines = [
            f"{i} {val if val.__class__ in _INT_FLOAT else float(val)!s}\n"
            for i, val in enumerate(values)
            if val is not None
        ]
        return f"x{len(lines)}\n" + "".join(lines)

    def _b_segment(self) -> str:
        return "b\n" + "".join(bound_line(*b) + "\n" for b in zip(*var_bound_lists(self._cached["variables"])))

    def _r_segment(self) -> str:
        c = self._cached
        lines = c["r_lines"]
        if c["bound_rows"]:
            lines = list(lines)
            visitor = self._visitor()
            for row in c["bound_rows"]:
                line = row.line(visitor)
                if line[0] != lines[row.index][0]:
                    raise Changed(f"the bound type of {row.con.name} changed")
                lines[row.index] = line
        return "r\n" + "\n".join(lines) + ("\n" if lines else "")

    def _suffix_segments(self) -> tuple[str, str]:
        """(``S`` segments, ``d`` segment) from the export suffixes, in the writer's order."""
        s_parts, dual = [], ""
        for name, types, fields in self._export_suffixes():
            if name == "dual":
                if fields[1]:
                    dual = f"d{len(fields[1])}\n" + "".join(f"{i} {fields[1][i]!s}\n" for i in sorted(fields[1]))
                continue
            if len(types) != 1 or next(iter(types)) not in (pe.Suffix.FLOAT, pe.Suffix.INT):
                raise Changed(f"export suffix {name!r} has no single numeric datatype")
            flag = 4 if next(iter(types)) == pe.Suffix.FLOAT else 0
            for kind, vals in enumerate(fields):
                if vals:
                    s_parts.append(f"S{kind | flag} {len(vals)} {name}\n")
                    s_parts.append("".join(f"{i} {vals[i]!s}\n" for i in sorted(vals)))
        return "".join(s_parts), dual

    def _export_suffixes(self) -> list[tuple[str, set, tuple[dict, dict, dict, dict]]]:
        """(name, datatypes, values by place) of the active export suffixes, merged as the writer merges them."""
        return [
            (name, {suffix.datatype for suffix in suffixes}, self._place(merge_suffixes(suffixes)))
            for name, suffixes in self._export_suffix_lists().items()
        ]

    def _export_suffix_lists(self) -> dict[str, list]:
        """The active, non-empty export suffixes by name, in the order the writer merges them."""
        merged: dict[str, list] = {}
        blocks = list(self.model.block_data_objects(active=True, descend_into=True, sort=self._sorter))
        for block in reversed(blocks):  # higher-level suffixes override lower ones, as in the writer
            for suffix in block.component_objects(pe.Suffix, active=True, descend_into=False, sort=self._sorter):
                if suffix.export_enabled() and suffix:
                    merged.setdefault(suffix.local_name, []).append(suffix)
        return merged

    def _place(self, values: ComponentMap) -> tuple[dict, dict, dict, dict]:
        """Suffix values by (variable, row, objective, problem) index; keys not in the file are skipped,
        as the writer skips them (with a warning)."""
        place = self._cached["place"]
        out: tuple[dict, dict, dict, dict] = ({}, {}, {}, {})
        for comp, val in values.items():
            if val.__class__ not in _INT_FLOAT:
                if isinstance(val, dict):
                    raise Changed("a suffix value is a dict")
                val = float(val)
            hit = place.get(id(comp))
            if hit is not None:
                out[hit[0]][hit[1]] = val
            else:
                if comp is self.model:
                    out[3][0] = val
                elif getattr(comp, "ctype", None) in (pe.Var, pe.Constraint, pe.Objective) and comp.is_indexed():
                    raise Changed("a suffix holds an indexed component")
        return out

    def _changed(self) -> list[str]:
        """The parts of the fingerprint that differ from the cached write's (:meth:`_fingerprint`)."""
        now, then = self._fingerprint(), self._cached["fingerprint"]
        return [part for part in now if now[part] != then[part]]

    def _fingerprint(self) -> dict[str, tuple]:
        """What must not change for the cached file to stay valid (module docstring), by part."""
        m = self.model
        if self._model_vars is None:
            # kept from the full write: a variable added since matters only through a row, objective or named
            # expression that uses it, and those are walked afresh below
            self._model_vars = list(m.component_data_objects(pe.Var, descend_into=True))
        blocks = tuple(id(b) for b in m.block_data_objects(active=True, descend_into=True))
        rows = row_states(m)
        objectives = tuple(
            (id(o), id(o.args[0]), o.sense) for o in m.component_data_objects(pe.Objective, active=True)
        )
        variables = var_states(self._model_vars)  # the list is the full write's: its ids do not change
        params = tuple(
            (id(p), p.value)
            for comp in m.component_objects(pe.Param, descend_into=True)
            if comp.mutable
            for p in comp.values()
            if id(p) not in self._value_params
        )
        expressions = tuple(
            (id(e), id(e.args[0])) for e in m.component_data_objects(pe.Expression, descend_into=True)
        )
        return {
            "active blocks": blocks,
            "active constraints": rows,
            "active objectives": objectives,
            "variables (fixed, fixed value, domain)": variables,
            "mutable Param values": params,
            "named expressions": expressions,
        }

    # -- solving ------------------------------------------------------------------------------------------
    def solve(
        self,
        options: dict[str, Any] | None = None,
        *,
        time_limit: float | None = None,
        keepfiles: bool = False,
        env: dict[str, str | None] | None = None,
    ) -> IpoptRun:
        """Solve the model by :func:`~pyomo_robocop.solve.ipopt.run_ipopt` with this cache as its NL source
        (the same keywords).  Returns the :class:`IpoptRun`; ``timing["nl_write"]`` the seconds spent on the
        file and ``nl_write`` how it was made."""
        return run_ipopt(
            self.model,
            options,
            self.executable,
            time_limit=time_limit,
            keepfiles=keepfiles,
            env=env,
            nl_source=self,
        )
