"""Solve an MPCC by relaxed NLPs with δ going to its floor — and say what was reached.

:func:`solve_mpcc` works on any Pyomo model with pyomo.mpec ``Complementarity`` components (or one already
transformed by ``robocop.complementarity``); :func:`solve_ocp_mpcc` does the same for a transcribed
PyRoboCOP problem and returns a :class:`~pyomo_robocop.results.Result`.  The same solver is
``SolverFactory('robocop.mpcc')`` (:mod:`pyomo_robocop.solve.solver`).  Options: :mod:`~.mpcc_options`
(one ``ConfigDict``, presets such as ``"pyrobocop_reference"``); the loops: :mod:`~.delta_loop`; polishing:
:mod:`~.polish`; the certificate: :mod:`~.certificate`.

Where δ enters only the rows' bounds (scholtes, scholtes_sum, scholtes_equality) the ``.nl`` file is written
once and later steps rewrite only its value segments (:mod:`pyomo_robocop.solve.nl_cache`).  Statuses:

* ``optimal``          — the last Ipopt run converged and both residuals (max |min(G, H)|, max G·H,
                          measured on the user's own expressions) are ≤ ``tol``;
* ``max_outer_iterations`` / ``time_limit`` — the budget ran out first (best point kept; ``max_time`` also
                          bounds each run, by Ipopt's own wall-time limit — CPU time for a 3.11 executable);
* ``delta_floor``      — δ reached ``delta_min`` and the residual is still above ``tol``;
* ``relaxed``          — ``stop="delta_floor"`` (or the in-run rule): the relaxed problem at the floor is
                          solved, but the residual is above ``tol`` (PyRoboCOP's own end state);
* ``failed``           — a subproblem failed and ``max_backoffs`` retries from the last good point with
                          smaller δ steps failed too; the model holds the last good point, ``message`` why.

δ rules (``rule``): ``"linear"`` δ ← κδ (κ = 0.1); ``"superlinear"`` δ ← min(κδ, δ^θ) (θ = 1.5);
``"barrier"`` — the outer-sequence replacement for PyRoboCOP's ``compladapt=1``: Ipopt's own monotone barrier
update applied to δ, δ ← max(δ_min, min(0.2δ, δ^1.5)), with ``mu_init = δ`` and a full warm start at each
step, from δ0 = 0.1 down to the floor; ``"barrier_in_run"`` — the reference's rule itself, in one Ipopt run:
δ ← ``delta_scale``·max(``delta_min``, min(δ, μ)) at every objective (unless ``delta_on_objective=False``),
constraint, Jacobian and Hessian evaluation, from δ = ``delta0`` (default 1) and μ = ``mu_init`` (0.1); it
needs the executable ``scripts/provision_ipopt.sh`` builds (:mod:`pyomo_robocop.solve.in_run`; with
``in_run_fallback=True`` another executable runs the outer emulation instead).  The rule reaches the
executable through the environment: one in-run solve per process at a time.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import pandas as pd
import pyomo.environ as pe
from pyomo.common.config import ConfigDict

from pyomo_robocop.solve.certificate import Certificate, residual_dict, strict_json
from pyomo_robocop.solve.delta_loop import finish, run_in_one, run_outer_loop
from pyomo_robocop.solve.executable import find_ipopt
from pyomo_robocop.solve.in_run import require_library
from pyomo_robocop.solve.ipopt import IpoptRun
from pyomo_robocop.solve.mpcc_options import (  # noqa: F401  (DEFAULT_IPOPT ... compladapt_loop: the old home)
    DEFAULT_IPOPT,
    REFERENCE_IPOPT,
    compladapt_loop,
    first_delta,
    mpcc_options,
    resolve_fallback,
)
from pyomo_robocop.solve.mpcc_step import LoopState, objective_values, progress_display
from pyomo_robocop.solve.nl_cache import NlCache
from pyomo_robocop.solve.warm_start import declare_suffixes, save_point, warm_start_mode
from pyomo_robocop.transform.compact import CompactError, get_compact, restore_eliminated
from pyomo_robocop.transform.complementarity import (
    PENALTY_RELAXATIONS,
    ComplementarityError,
    Relaxation,
    Residual,
    get_relaxation,
)


@dataclass
class MpccResult:
    """Outcome of :func:`solve_mpcc`: ``status`` (module docstring), ``message``, ``objective`` (the
    model's own objective, without penalty terms), ``relaxed_objective`` (what Ipopt minimised last),
    ``delta`` (last δ), ``residual`` (:class:`Residual`), ``iterations`` (Ipopt iterations, all solves),
    ``trace`` (one row per outer step; ``seconds`` the whole step, ``nl_write`` how its ``.nl`` file was made
    — see :class:`~pyomo_robocop.solve.ipopt.IpoptRun`: ``"live"`` when the persistent driver got only values —
    ``nl_write_seconds`` the time for it, NaN on the SolverFactory route, ``ipopt_seconds`` Ipopt's own time as it
    printed it), ``certificate``, ``seconds`` (wall time), ``last_run``, ``delta_path`` (for
    ``rule="barrier_in_run"``: each change of δ inside the run — Ipopt iteration, μ, δ), ``rule`` the rule
    that ran (its name, or "callable"), ``warm_start`` how the steps were warm-started ("multipliers" or
    "primal", :mod:`~pyomo_robocop.solve.warm_start`)."""

    status: str
    message: str
    objective: float | None
    relaxed_objective: float | None
    delta: float
    residual: Residual
    iterations: int
    trace: pd.DataFrame
    certificate: Certificate
    seconds: float
    last_run: IpoptRun | None = None
    delta_path: pd.DataFrame | None = None  # rule="barrier_in_run": δ's changes inside the run
    rule: str = ""
    warm_start: str = ""  # how the steps were warm-started: "multipliers" or "primal" ("auto" resolved)

    @property
    def success(self) -> bool:
        return self.status == "optimal"

    def to_dict(self) -> dict[str, Any]:
        """Strict-JSON form (non-finite numbers as None; ``last_run`` without Ipopt's log)."""
        run = self.last_run
        return strict_json(
            {
                "status": self.status,
                "message": self.message,
                "objective": self.objective,
                "relaxed_objective": self.relaxed_objective,
                "delta": self.delta,
                "residual": residual_dict(self.residual),
                "iterations": self.iterations,
                "trace": self.trace,
                "certificate": self.certificate.to_dict(),
                "seconds": self.seconds,
                "last_run": None
                if run is None
                else {
                    "status": run.status,
                    "message": run.message,
                    "iterations": run.iterations,
                    "objective": run.objective,
                    "timing": run.timing,
                    "executable": run.executable,
                    "nl_write": run.nl_write,
                },
                "delta_path": self.delta_path,
                "rule": self.rule,
                "warm_start": self.warm_start,
            }
        )


def solve_mpcc(
    model: pe.Block, relaxation: str | None = None, *, preset: str | None = None, **options: Any
) -> MpccResult:
    """Solve an MPCC by a sequence of relaxed NLPs with decreasing δ (module docstring).

    ``model``: a Pyomo model with ``Complementarity`` components, transformed here with ``relaxation``
    (default ``"scholtes"``) and ``transform_options`` (e.g. ``group_by``, ``weights``) — or already
    transformed (then ``relaxation`` must be its own or None).  ``preset`` a name in
    :data:`~pyomo_robocop.solve.mpcc_options.PRESETS`; ``options`` the loop's options
    (:func:`~pyomo_robocop.solve.mpcc_options.mpcc_options`: every name and domain there; Ipopt's own
    options as ``options={...}``), checked before the model is touched.  Returns an :class:`MpccResult`;
    the model holds the returned point.
    """
    return solve_mpcc_config(model, mpcc_options(preset, relaxation=relaxation, **options))


def solve_mpcc_config(model: pe.Block, config: ConfigDict) -> MpccResult:
    """:func:`solve_mpcc` with options already checked by :func:`mpcc_options`."""
    start = time.perf_counter()
    exe = config.executable or find_ipopt()
    config = resolve_fallback(config, exe)
    warm_start = warm_start_mode(model, config.warm_start)
    if warm_start != config.warm_start:
        config = config()
        config.warm_start = warm_start
    in_run = config.rule == "barrier_in_run"
    library = require_library(exe) if in_run else None
    record = _relaxation_record(model, config)
    declare_suffixes(model)
    variables = list(model.component_data_objects(pe.Var, descend_into=True))
    # where δ enters row bodies or the objective every step would be a full write anyway
    cache = own = None
    if config.nl_cache and record.delta_in_bounds and not in_run:
        if isinstance(config.nl_cache, NlCache):  # the caller's, kept across calls (Resolver)
            if config.nl_cache.model is not model:
                raise ComplementarityError("solve_mpcc: nl_cache is an NlCache of another model")
            cache = config.nl_cache
        else:
            # its live process from (and back into) the idle ones of this file structure: a sweep's next loop
            # on a model of the same structure starts none
            cache = own = NlCache(model, exe, record, live=config.persistent, share=True)
    base = {**DEFAULT_IPOPT, **config.options}
    initial = save_point(model, variables, first_delta(config))
    state = LoopState(model, record, config, exe, base, variables, initial, cache, start)
    try:
        with progress_display(config.progress):
            if in_run:
                run_in_one(state, library)
            else:
                run_outer_loop(state)
            res = finish(state)
        restore_eliminated(model)  # robocop.compact's variables: their expressions' values at the point
    finally:
        if own is not None:
            own.close()  # the loop's live ipopt process, if any
    obj, relaxed = objective_values(model, record)
    rule = config.rule if isinstance(config.rule, str) else "callable"
    return MpccResult(
        state.status,
        state.message,
        obj,
        relaxed,
        float(record.delta.value),
        res,
        state.iterations,
        pd.DataFrame(state.rows),
        state.certificate,
        time.perf_counter() - start,
        state.last_run,
        state.delta_path,
        rule,
        config.warm_start,
    )


def _relaxation_record(model: pe.Block, config: ConfigDict) -> Relaxation:
    """The model's relaxation record, transforming it first if it has none; a different ``relaxation`` (or
    ``transform_options``) for an already transformed model is an error, not ignored."""
    record = get_relaxation(model)
    if record is None:
        pe.TransformationFactory("robocop.complementarity").apply_to(
            model, relaxation=config.relaxation or "scholtes", **config.transform_options
        )
        return get_relaxation(model)
    if config.relaxation is not None and config.relaxation != record.relaxation:
        raise ComplementarityError(
            f"{model.name} is already transformed with relaxation={record.relaxation!r}; it cannot be solved "
            f"with relaxation={config.relaxation!r}: pass relaxation={record.relaxation!r} (or None), or build "
            "the model again"
        )
    if config.transform_options:
        raise ComplementarityError(
            f"{model.name} is already transformed; transform_options={dict(config.transform_options)} would "
            "change nothing: drop them, or build the model again"
        )
    return record


# -- optimal-control front end --------------------------------------------------------------------------
def solve_ocp_mpcc(tr: Any, relaxation: str | None = None, *, preset: str | None = None, **options: Any) -> Any:
    """Solve a transcribed problem with complementarity pairs by :func:`solve_mpcc`.

    Pairs are grouped per finite element for ``scholtes_sum`` and the penalty forms weight each pair by
    its element width h_t (PyRoboCOP's ``compl=2`` term h_t·Σφ/δ).  ``preset`` and ``options`` as for
    :func:`solve_mpcc`; ``compact`` ("auto", the default) applies ``robocop.compact`` first to the models of
    ``OCP.switched`` and ``robocop.fesd`` on the direct layout (:func:`_compacts`).
    Returns a :class:`~pyomo_robocop.results.Result`: status ``"optimal"`` only when
    Ipopt converged and the residual is ≤ ``tol``; ``Result.info`` holds ``mpcc`` (the :class:`MpccResult`),
    ``trace``, ``certificate``, ``residual``, ``delta``, ``relaxation`` and ``rule`` (its name, or "callable").
    """
    from pyomo_robocop.results.result import Result

    config = mpcc_options(preset, relaxation=relaxation, **options)
    model = tr.model
    if _compacts(tr, config.compact):
        try:
            pe.TransformationFactory("robocop.compact").apply_to(model)
        except CompactError:
            if config.compact is True:
                raise  # "auto" solves the model as it is (robocop.compact leaves a refused model untouched)
    if get_relaxation(model) is None:
        transform = _ocp_transform_options(tr, config.relaxation or "scholtes")
        transform.update(config.transform_options)
        pe.TransformationFactory("robocop.complementarity").apply_to(
            model, relaxation=config.relaxation or "scholtes", **transform
        )
        config.transform_options = {}
    out = solve_mpcc_config(model, config)
    timing = {**tr.timing, "solve_total": out.seconds}
    info = {
        "mpcc": out,
        "trace": out.trace,
        "certificate": out.certificate,
        "residual": out.residual.value,
        "delta": out.delta,
        "relaxation": get_relaxation(model).relaxation,
        "rule": out.rule,
        "relaxed_objective": out.relaxed_objective,
        "scheme": tr.scheme,
        "ncolloc": tr.ncolloc,
    }
    result = Result.from_transcription(tr, out.status, out.message, out.objective, out.iterations, timing, info)
    # a mode-sequence transcription adds physical time, the mode index and the durations
    return tr.annotate(result) if hasattr(tr, "annotate") else result


def _compacts(tr: Any, given: str | bool) -> bool:
    """Whether :func:`solve_ocp_mpcc` applies ``robocop.compact`` first: ``compact=True``, or "auto" on the
    nonsmooth routes (the models whose δ steps start from the point only: ``OCP.switched``, ``robocop.fesd``)
    of the direct layout; never twice, nor to a model already relaxed."""
    if get_compact(tr.model) is not None or get_relaxation(tr.model) is not None or given is False:
        return False
    if given == "auto":
        return tr.method == "direct" and warm_start_mode(tr.model, "auto") == "primal"
    return True


def _ocp_transform_options(tr: Any, relaxation: str) -> dict[str, Any]:
    """Per-element grouping, and the element width h_t as each pair's weight for the penalty forms; nothing
    for a model without the transcription's own pairs (``tr.block.cc``)."""
    if tr.block.component("cc") is None:
        return {}
    times = tr.data.times

    def weight(cdata: Any) -> float:
        element = _element_of(tr, cdata.index()[:-1])
        return float(times[element + 1] - times[element])

    transform: dict[str, Any] = {"group_by": "index_prefix"}
    if relaxation in PENALTY_RELAXATIONS:
        transform["weights"] = weight
    return transform


def _element_of(tr: Any, key: tuple) -> int:
    """Finite element of a complementarity index prefix ((e, k) direct, (t,) pyomo.dae)."""
    if tr.method == "direct":
        return int(key[0])
    t = key[0]
    for pt in tr.points:
        if pt.key == t:
            return min(pt.element, tr.sizes.T - 1)
    raise ComplementarityError(f"complementarity index {key} matches no discretisation point")
