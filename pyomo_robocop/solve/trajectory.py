"""Solve a transcribed optimal-control problem and return a :class:`~pyomo_robocop.results.Result`."""

from __future__ import annotations

from typing import Any

from pyomo_robocop.model.transcription import Transcription
from pyomo_robocop.results.result import Result
from pyomo_robocop.solve.executable import IpoptExecutable
from pyomo_robocop.solve.initial_guess import grid_key
from pyomo_robocop.solve.ipopt import run_ipopt
from pyomo_robocop.solve.nl_source import NlSource
from pyomo_robocop.solve.warm_start import Multipliers, has_suffixes, read_multipliers
from pyomo_robocop.transform.complementarity import get_relaxation, measure

DEFAULT_OPTIONS = {"tol": 1e-6}  # the reference mains' setting (spec §3.4)
# MUMPS's automatic ordering (mumps_pivot_order 7, Ipopt's default) is its constrained AMF: the fastest on narrow
# problems (2-12 states), but from ~128 variables per point ([x, ẋ, y, u]) on it costs 2-12x Ipopt's time per
# iteration and up to twice the iterations (the chain of 20-40 masses); AMD there is as fast as METIS or PORD
# and keeps the reference cases' paths (benchmarks/factorisation.py, comparisons/results/factorisation.md)
WIDE_POINT = 128
RESIDUAL_TOL = 1e-8  # complementarity residual below which a relaxed solve counts as solved (as solve_mpcc)


def mumps_ordering(tr: Transcription) -> dict[str, int]:
    """``{"mumps_pivot_order": 0}`` (AMD) for a transcription with at least :data:`WIDE_POINT` variables per
    point, else ``{}`` (MUMPS's own choice)."""
    return {"mumps_pivot_order": 0} if tr.sizes.n_var >= WIDE_POINT else {}


def solve(
    tr: Transcription,
    options: dict[str, Any] | None = None,
    executable: IpoptExecutable | None = None,
    *,
    time_limit: float | None = None,
    keepfiles: bool = False,
    nl_source: NlSource | None = None,
) -> Result:
    """Solve ``tr.model`` with the ipopt executable; Ipopt ``options`` override ``DEFAULT_OPTIONS`` and
    :func:`mumps_ordering`'s.

    ``time_limit``: seconds of wall time after which the ipopt process is killed (status ``time_limit``; Ipopt
    gets most of it as its own limit, so that it normally stops first and returns its last iterate);
    ``keepfiles``: keep the run's ``.nl``/``.sol``/log files (``res.info["files"]``); ``nl_source``: what writes
    the ``.nl`` (default Pyomo's writer; a :class:`~pyomo_robocop.solve.nl_cache.NlCache` rewrites only values).
    When the model has the warm-start suffixes (:func:`~pyomo_robocop.solve.warm_start.declare_suffixes`),
    ``res.info["multipliers"]`` keeps Ipopt's multipliers for a later solve on the same grid.
    Returns a :class:`Result` whose status is ``"optimal"`` only when Ipopt reported an optimal solution.
    """
    run = run_ipopt(
        tr.model,
        {**DEFAULT_OPTIONS, **mumps_ordering(tr), **(options or {})},
        executable,
        time_limit=time_limit,
        keepfiles=keepfiles,
        nl_source=nl_source,
    )
    timing = {**tr.timing, **run.timing}
    info = {"executable": run.executable, "scheme": tr.scheme, "ncolloc": tr.ncolloc, "nl_write": run.nl_write}
    info["loaded"] = run.point_loaded
    multipliers = None
    if (run.point_loaded or run.held is not None) and has_suffixes(tr.model):
        if run.multipliers is not None:  # the live route read them from its reply, in the model's order
            counts, dual, zl, zu = run.multipliers
            multipliers = Multipliers(grid_key(tr, counts), dual, zl, zu)
        else:
            multipliers = read_multipliers(tr.model, grid_key(tr))
    if multipliers is not None:
        info["multipliers"] = multipliers
    if run.files:
        info["files"] = run.files
    status, message = run.status, run.message
    if run.held is not None and (get_relaxation(tr.model) is not None or hasattr(tr, "annotate")):
        nl_source.load_held()  # the residual and the mode sequence's annotation read the model
        run.held, info["loaded"] = None, True
    if get_relaxation(tr.model) is not None:
        # a model relaxed by robocop.complementarity solves a relaxed problem: optimal only if the measured
        # residual of the original pairs is within tolerance (solve_ocp_mpcc tightens δ until it is)
        residual = measure(tr.model)
        info["residual"] = residual.value
        if status == "optimal" and not residual <= RESIDUAL_TOL:
            status = "relaxed"
            message = (
                f"{message} (relaxed problem: complementarity residual {residual.value:.2e} > "
                f"{RESIDUAL_TOL:.0e}; use solve_ocp_mpcc to tighten δ)"
            )
    read = None if run.held is None else run.held.values  # a live point kept out of the model (Resolver)
    try:
        result = Result.from_transcription(tr, status, message, run.objective, run.iterations, timing, info, read)
    except LookupError:  # a trajectory value is an expression: the point goes into the model after all
        nl_source.load_held()
        info["loaded"] = True
        result = Result.from_transcription(tr, status, message, run.objective, run.iterations, timing, info)
    # a mode-sequence transcription adds physical time, the mode index and the durations
    return tr.annotate(result) if hasattr(tr, "annotate") else result
