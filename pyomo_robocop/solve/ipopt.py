"""One Ipopt solve of a Pyomo model through the AMPL executable: the package's one ipopt runner.

:func:`run_ipopt` writes the ``.nl`` file through an NL source (:mod:`pyomo_robocop.solve.nl_source`: Pyomo's
writer by default, or the δ loop's :class:`~pyomo_robocop.solve.nl_cache.NlCache`), runs the executable as a
child that owns its working directory, log, options file and environment (:mod:`pyomo_robocop.solve.process`),
reads the ``.sol`` back and reports what happened as an :class:`IpoptRun`.  The status is read from Ipopt's own
``EXIT:`` line, so a solve that stopped on an iteration limit, converged only to the acceptable level or failed
is never reported as optimal; an ``EXIT`` line without a readable ``.sol`` file is an ``error``.
"""

from __future__ import annotations

import logging
import math
import os
import re
import shutil
import tempfile
import time
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np
import pyomo.environ as pe
from pyomo.mpec import Complementarity
from pyomo.solvers.amplfunc_merge import amplfunc_merge

from pyomo_robocop._pyomo_compat import component_map
from pyomo_robocop.errors import RobocopError
from pyomo_robocop.solve.executable import IpoptExecutable, find_ipopt
from pyomo_robocop.solve.nl_source import NlFile, NlSource, PyomoNlWriter, SolReadError, load_sol
from pyomo_robocop.solve.options import IpoptOptionError, check_options, options_file_text
from pyomo_robocop.solve.process import ProcessOutcome, run_process, signal_name

LOGGER = logging.getLogger("pyomo_robocop.solve.ipopt")

# Ipopt EXIT messages → our status names
_EXIT_STATUS = (
    ("Optimal Solution Found", "optimal"),
    ("Solved To Acceptable Level", "acceptable"),
    ("Maximum Number of Iterations Exceeded", "max_iterations"),
    ("Maximum CPU time exceeded", "time_limit"),
    ("Maximum wallclock time exceeded", "time_limit"),
    ("Converged to a point of local infeasibility", "infeasible"),
    ("Feasible point for square problem found", "optimal"),
)
# what ASL prints when it cannot evaluate a function at a point Ipopt asked for (Ipopt then cuts its step back)
_EVALUATION_ERROR = re.compile(
    r"^Error in an AMPL evaluation.*$|^Error evaluating .*$|can't evaluate .*$", re.MULTILINE
)
_EVALUATION_TEXTS = ("Error in an AMPL evaluation", "Error evaluating ", "can't evaluate ")


class ModelNotReadyError(RobocopError, ValueError):
    """The model holds components Ipopt cannot take (e.g. untransformed complementarity conditions)."""


class IpoptFilesError(RobocopError, OSError):
    """The run's temporary files could not be written (a full or read-only temporary folder)."""


class StartPoint(Mapping):
    """The variables' values before a run (variable → value, as a ``ComponentMap`` reads), kept as the two
    lists they were taken as: the map by variable is made only when one is looked up (a run that succeeds,
    the usual case, never needs it)."""

    def __init__(self, variables: list, values: list):
        self._variables, self._values, self._map = variables, values, None

    def __getitem__(self, var: Any) -> Any:
        if self._map is None:
            self._map = component_map(self._variables, self._values)
        return self._map[var]

    def __iter__(self) -> Iterator:
        return iter(self._variables)

    def __len__(self) -> int:
        return len(self._variables)

    def items(self) -> Any:
        return zip(self._variables, self._values)


@dataclass
class IpoptRun:
    """Outcome of one Ipopt run.

    ``status``: ``optimal``, ``acceptable``, ``max_iterations``, ``time_limit``, ``infeasible``, ``failed``
    or ``error``; ``message`` Ipopt's EXIT line (or why there was none); ``iterations``; ``objective``
    (None when no point was loaded or the objective cannot be evaluated there); ``timing`` seconds:
    ``solve_total`` (write + process + read back), ``nl_write`` and, where Ipopt printed them, ``ipopt_cpu``
    and ``function_evaluations``; ``log`` the full Ipopt output; ``nl_write`` how the ``.nl`` file was made:
    ``"solverfactory"`` (Pyomo's writer as SolverFactory configures it), ``"full"`` or ``"cached"``
    (:class:`~pyomo_robocop.solve.nl_cache.NlCache`).  ``point_loaded`` says whether the model holds Ipopt's
    last iterate (also after a non-optimal exit); ``start`` the variables' values before the run (variable →
    value; :meth:`restore_start` puts them back); ``files`` the folder of the run's files when they were kept.
    """

    status: str
    message: str
    iterations: int | None
    objective: float | None
    timing: dict[str, float] = field(default_factory=dict)
    log: str = ""
    executable: str = ""
    nl_write: str = ""
    point_loaded: bool = False
    start: Mapping | None = field(default=None, repr=False)
    files: str = ""
    # the live route's multipliers in the model's own order (pyomo_robocop.solve.live.ModelOrder), else None
    multipliers: Any = field(default=None, repr=False)
    # the live route's point when it was kept out of the model (pyomo_robocop.solve.live.HeldPoint), else None
    held: Any = field(default=None, repr=False)

    @property
    def success(self) -> bool:
        return self.status == "optimal"

    def to_dict(self) -> dict:
        """The run as plain data (for ``Result.save``): the start point by variable name, no Pyomo objects."""
        data = {f.name: getattr(self, f.name) for f in fields(self) if f.name not in ("start", "multipliers")}
        data["start"] = None if self.start is None else {var.name: value for var, value in self.start.items()}
        return data

    @property
    def ipopt_objective(self) -> float | None:
        """The unscaled objective Ipopt printed for its last iterate (None if it printed none).  It can differ
        from ``objective``, which is evaluated at the returned point: Ipopt projects that point back into the
        variable bounds that ``bound_relax_factor`` loosened (``honor_original_bounds``)."""
        found = re.search(r"Objective\.+:\s*\S+\s+(\S+)", self.log)
        return float(found.group(1)) if found else None

    def restore_start(self) -> None:
        """Put the values the variables had before the run back into the model."""
        for var, value in (self.start or {}).items():
            var.set_value(value, skip_validation=True)


def check_model_ready(model: pe.Block) -> None:
    """Raise :class:`ModelNotReadyError` when active complementarity conditions remain in ``model``."""
    for comp in model.component_objects(Complementarity, active=True, descend_into=True):
        if any(cd.active for cd in comp.values()):
            raise ModelNotReadyError(
                f"{comp.name} is a pyomo.mpec Complementarity: the ipopt executable cannot take complementarity "
                "rows. Relax it first, e.g. TransformationFactory('robocop.complementarity').apply_to(model), "
                "or solve with pyomo_robocop.solve_mpcc(...)."
            )


def parse_log(log: str) -> tuple[str, str, int | None, dict[str, float]]:
    exit_match = re.search(r"EXIT:\s*(.+)", log)
    iterations = re.search(r"Number of Iterations\.+:\s*(\d+)", log)
    timing = {}
    for key, pattern in (
        ("ipopt_cpu", r"Total (?:CPU secs|seconds) in IPOPT \(w/o function evaluations\)\s*=\s*([\d.eE+-]+)"),
        ("ipopt_total", r"Total seconds in IPOPT\s*=\s*([\d.eE+-]+)"),  # 3.14 prints one total
        (
            "function_evaluations",
            r"Total (?:CPU secs|seconds) in NLP function evaluations\s*=\s*([\d.eE+-]+)",
        ),
    ):
        found = re.search(pattern, log)
        if found:
            timing[key] = float(found.group(1))
    if not exit_match:
        tail = log.strip().splitlines()[-3:] if log.strip() else ["(no output)"]
        return "error", "ipopt stopped without an EXIT line: " + " | ".join(tail), None, timing
    message = exit_match.group(1).strip()
    status = next((name for text, name in _EXIT_STATUS if text.lower() in message.lower()), "failed")
    return status, message, int(iterations.group(1)) if iterations else None, timing


def run_ipopt(
    model: pe.Block,
    options: dict[str, Any] | None = None,
    executable: IpoptExecutable | None = None,
    evaluate_objective: bool = True,
    *,
    time_limit: float | None = None,
    keepfiles: bool = False,
    env: dict[str, str | None] | None = None,
    nl_source: NlSource | None = None,
    nudge: bool = True,
) -> IpoptRun:
    """Solve ``model`` (its active objective and constraints) with the ipopt executable.

    ``options`` are Ipopt options passed through (e.g. ``{"tol": 1e-6}``), checked first
    (:func:`~pyomo_robocop.solve.options.check_options`: a bad name or value gives status ``error`` with a
    message naming it, and nothing runs).  Suffix components declared on the model (``dual``,
    ``ipopt_zL_in`` …) are exchanged as Pyomo does for any ASL solver.  The model's variables hold Ipopt's
    final point afterwards whenever Ipopt returned one (also for non-optimal exits, so the point can be
    inspected); ``IpoptRun.start`` keeps the point before.  ``evaluate_objective=False`` leaves ``objective``
    None instead of evaluating the active objective in Python (e.g. while it calls an AMPL function only
    Ipopt can evaluate).

    ``time_limit``: seconds of wall-clock time, after which the executable (and all it started) is killed
    and the status is ``time_limit`` (None: no limit); unless ``options`` set ``max_wall_time`` or
    ``max_cpu_time``, Ipopt gets :data:`OWN_LIMIT_SHARE` of it as its own ``max_wall_time`` (3.11:
    ``max_cpu_time``), so that it normally stops itself first and returns its last iterate.
    ``keepfiles``: keep the ``.nl``, options, ``.sol`` and log files in the folder ``IpoptRun.files`` names
    (else they are removed in every outcome).  ``env``: variables set (a None value: removed) in the
    executable's environment only, over a copy of this process's.  ``nl_source``: what writes the ``.nl``
    file (default: Pyomo's writer, :class:`~pyomo_robocop.solve.nl_source.PyomoNlWriter`); a source that can solve
    without files (an :class:`~pyomo_robocop.solve.nl_cache.NlCache` with the persistent driver,
    :mod:`pyomo_robocop.solve.live`) does so unless ``keepfiles`` asks for the files.

    ``nudge``: when the run fails at its first evaluation (the executable cannot evaluate a function or
    derivative at the start point, e.g. ``sqrt'(0)`` of ``np.linalg.norm(v)`` with ``v = 0``), run once more
    from a start nudged off the singular point (:func:`nudge_start`); the message says so and ``start`` is
    then the nudged point.
    """
    run = _run_once(model, options, executable, evaluate_objective, time_limit, keepfiles, env, nl_source)
    if not (nudge and failed_at_start(run)):
        return run
    moved = nudge_start(run.start)
    LOGGER.warning("ipopt failed at its first evaluation (%s); retrying from a start nudged off it", run.message)
    again = _run_once(model, options, executable, evaluate_objective, time_limit, keepfiles, env, nl_source)
    again.message += (
        f" (the first run failed at its first evaluation: {run.message}; retried from a start with {moved} "
        f"variables nudged by {NUDGE:g}·max(1, |value|))"
    )
    return again


def _run_once(
    model: pe.Block,
    options: dict[str, Any] | None,
    executable: IpoptExecutable | None,
    evaluate_objective: bool,
    time_limit: float | None,
    keepfiles: bool,
    env: dict[str, str | None] | None,
    nl_source: NlSource | None,
) -> IpoptRun:
    """One run of :func:`run_ipopt` (without the nudged retry)."""
    check_model_ready(model)
    exe = executable or find_ipopt()
    if time_limit is not None and not time_limit > 0:
        raise ValueError(f"time_limit = {time_limit} must be > 0 seconds (or None for no limit)")
    try:
        checked = _with_own_limit(check_options(options or {}, exe, time_limit=time_limit), time_limit, exe)
    except IpoptOptionError as err:  # refused before anything runs: an error status naming the option
        return IpoptRun("error", str(err), None, None, {}, "", exe.path)
    source = nl_source if nl_source is not None else PyomoNlWriter(model)
    live = None if keepfiles else getattr(source, "solve_live", None)
    if live is not None:  # a cached file solved by a live ipopt process (module pyomo_robocop.solve.live)
        run = live(checked, exe, time_limit, env, evaluate_objective)
        if run is not None:
            return run
    start = time.perf_counter()
    workdir = _make_workdir()
    run = None
    try:
        nl, arguments = _write_files(source, workdir, checked)
        begin = StartPoint(nl.variables, [v.value for v in nl.variables])
        cmd = [exe.path, os.path.join(workdir, "model.nl"), "-AMPL", *arguments]
        log = os.path.join(workdir, "ipopt.log")
        outcome = run_process(cmd, workdir, child_environment(env, nl, arguments), log, time_limit)
        run = _interpret(model, outcome, nl, workdir, exe, time_limit, evaluate_objective)
        run.start, run.nl_write = begin, nl.how
        run.timing["nl_write"] = nl.seconds
        run.timing["solve_total"] = time.perf_counter() - start
    finally:
        if keepfiles:
            LOGGER.info("ipopt run files kept in %s", workdir)
            if run is not None:
                run.files = workdir
        else:
            shutil.rmtree(workdir, ignore_errors=True)
    return run


NUDGE = 1e-4  # relative size of the nudge off a start point where a function cannot be evaluated


def failed_at_start(run: IpoptRun) -> bool:
    """Whether the run stopped at its first evaluation because a function or derivative could not be
    evaluated at the start point (an ASL "can't evaluate" error, or Ipopt's invalid number before any step)."""
    if run.status not in ("error", "failed") or run.start is None:
        return False
    log = run.log
    bad = _EVALUATION_ERROR.search(log) or "Invalid number in NLP function or derivative" in log
    return bool(bad) and not _iterations(log)


def nudge_start(start: Mapping) -> int:
    """Put the start point back into the model, every free variable moved by ``NUDGE``·max(1, |value|) with a
    reproducible random sign (the other way when that leaves its bounds; not at all when neither fits).
    Returns how many variables moved."""
    rng = np.random.default_rng(0)
    moved = 0
    for var, value in start.items():
        sign = 1.0 if rng.random() < 0.5 else -1.0
        var.set_value(value, skip_validation=True)
        if var.fixed or value is None:
            continue
        step = NUDGE * max(1.0, abs(value))
        lb, ub = var.lb, var.ub
        for candidate in (value + sign * step, value - sign * step):
            if (lb is None or candidate >= lb) and (ub is None or candidate <= ub):
                var.set_value(candidate, skip_validation=True)
                moved += 1
                break
    return moved


# of a wall-clock time_limit, the part given to Ipopt as its own limit: it then stops itself and returns its last
# iterate; the kill at time_limit is for an executable that does not stop
OWN_LIMIT_SHARE = 0.9


def _with_own_limit(options: dict[str, str], time_limit: float | None, exe: IpoptExecutable) -> dict[str, str]:
    if time_limit is None or "max_wall_time" in options or "max_cpu_time" in options:
        return options
    return {
        **options,
        **check_options({"max_wall_time": OWN_LIMIT_SHARE * time_limit}, exe, against_catalogue=False),
    }


def _make_workdir() -> str:
    try:
        return tempfile.mkdtemp(prefix="robocop-ipopt-")
    except OSError as err:
        raise IpoptFilesError(
            f"no folder for the ipopt run's files could be made in {tempfile.gettempdir()} ({err}); point TMPDIR "
            "at a writable folder with free space"
        ) from None


def _write_files(source: NlSource, workdir: str, options: dict[str, str]) -> tuple[NlFile, list[str]]:
    """The ``.nl`` file (from ``source``) and the options file in ``workdir``; returns the ``NlFile`` and the
    executable's ``-AMPL`` arguments (``option_file_name=…``: all options go through the file, module
    :mod:`~pyomo_robocop.solve.options`)."""
    try:
        nl = source.write_nl(os.path.join(workdir, "model.nl"))
        arguments = []
        if options:
            path = os.path.join(workdir, "ipopt.opt")
            with open(path, "w") as fh:
                fh.write(options_file_text(options))
            arguments.append(f"option_file_name={path}")
    except OSError as err:
        raise IpoptFilesError(
            f"the ipopt run's files could not be written in {workdir} ({err}); point TMPDIR at a writable folder "
            "with free space"
        ) from None
    return nl, arguments


def child_environment(env: dict[str, str | None] | None, nl: NlFile, arguments: list[str]) -> dict[str, str]:
    """The executable's environment: this process's, with ``env`` over it, the file's external-function
    libraries in ``PYOMO_AMPLFUNC`` (merged into ``AMPLFUNC`` as Pyomo does) and the options in
    ``ipopt_options`` as SolverFactory('ipopt') sets them."""
    child = dict(os.environ)
    for key, value in (env or {}).items():
        if value is None:
            child.pop(key, None)
        else:
            child[key] = value
    child["PYOMO_AMPLFUNC"] = "\n".join(nl.libraries)
    amplfunc = amplfunc_merge(child)
    if amplfunc:
        child["AMPLFUNC"] = amplfunc
    child["ipopt_options"] = " ".join(arguments)
    return child


def _interpret(
    model: pe.Block,
    outcome: ProcessOutcome,
    nl: NlFile,
    workdir: str,
    exe: IpoptExecutable,
    time_limit: float | None,
    evaluate_objective: bool,
) -> IpoptRun:
    """The :class:`IpoptRun` of a finished child: status from its exit and EXIT line, point from the ``.sol``."""
    log = outcome.log
    timing = {"process": outcome.seconds}
    if outcome.error:
        return IpoptRun("error", f"ipopt run failed: {outcome.error}", None, None, timing, log, exe.path)
    if outcome.timed_out:
        message = failure_message(f"ipopt killed after time_limit = {time_limit} s of wall-clock time", log)
        return IpoptRun("time_limit", message, _iterations(log), None, timing, log, exe.path)
    if outcome.returncode < 0:
        reason = f"ipopt run failed: {exe.path} was killed by {signal_name(outcome.returncode)}"
        return IpoptRun("error", failure_message(reason, log), None, None, timing, log, exe.path)
    if outcome.returncode != 0:
        reason = f"ipopt run failed: {exe.path} exited with code {outcome.returncode}"
        return IpoptRun("error", failure_message(reason, log), None, None, timing, log, exe.path)
    status, message, iterations, parsed = parse_log(log)
    timing.update(parsed)
    run = IpoptRun(status, message, iterations, None, timing, log, exe.path)
    sol = os.path.join(workdir, "model.sol")
    if status == "error":
        return run
    if not os.path.exists(sol):
        run.status = "error" if status in ("optimal", "acceptable") else status
        run.message = f"Ipopt printed 'EXIT: {message}' but wrote no .sol file: no point was returned"
        return run
    try:
        run.point_loaded = load_sol(model, sol, nl)
    except SolReadError as err:
        run.status, run.message = "error", f"Ipopt printed 'EXIT: {message}' but {err}"
        return run
    note_evaluation_errors(run, model, evaluate_objective)
    return run


def _iterations(log: str) -> int | None:
    """The last iteration number in Ipopt's iteration table (for a run that was cut off)."""
    rows = re.findall(r"^\s*(\d+)r?\s+[-+]?\d\.\d+e[-+]\d+\s", log, re.MULTILINE)
    return int(rows[-1]) if rows else None


def note_evaluation_errors(run: IpoptRun, model: pe.Block, evaluate_objective: bool) -> None:
    """Say in the message when the executable could not evaluate a function during the run, and evaluate the
    objective at the returned point: if it is undefined there, a converged status becomes ``error``."""
    log = run.log
    # (the expression's three literal starts first: a substring search is ~10x cheaper than the scan)
    errors = _EVALUATION_ERROR.findall(log) if any(text in log for text in _EVALUATION_TEXTS) else []
    if errors:
        run.message += f" (after {len(errors)} evaluation error(s) in the run, e.g. {errors[0].strip()!r})"
    if not (evaluate_objective and run.point_loaded):
        return
    try:
        run.objective = active_objective(model)
    except (ArithmeticError, ValueError, TypeError) as err:
        run.message += f"; the objective cannot be evaluated at the returned point ({err})"
        if run.status in ("optimal", "acceptable"):
            run.status = "error"


def failure_message(reason: str, log: str) -> str:
    """``reason`` and the last two lines of Ipopt's output (what it said before failing), with the first
    exception Ipopt reported (e.g. an option it refused) when that is not among them."""
    tail = " | ".join(log.strip().splitlines()[-2:])
    complaint = re.search(r"Exception message: (.*)|(Setting: .* is not a valid setting .*)", log)
    if complaint and complaint.group(0).strip() not in tail:
        tail = f"{complaint.group(0).strip()} | {tail}"
    return reason + (f": {tail}" if tail else "")


def active_objective(model: pe.Block) -> float | None:
    """Value of the model's active objective at its current point (None if it has none).  Raises
    ``ArithmeticError``/``ValueError`` where the objective is undefined (e.g. ``log`` of 0)."""
    active = list(model.component_data_objects(pe.Objective, active=True))
    if not active:
        return None
    value = float(pe.value(active[0]))
    if math.isnan(value):
        raise ValueError("it evaluates to NaN")
    return value
