"""Front end: a PyRoboCOP user class → the complete discretised model, everything the class declares included.

:func:`pyomo_robocop.model.transcribe` builds the plain model (states, residuals, complementarity pairs,
objective); the polytopes of a class with ``get_objects_info`` are a transformation of that model
(:func:`pyomo_robocop.transform.collision.add_user_objects`, the KKT blocks of ``robocop.collision``).
:func:`transcribe` composes the two, so the pipeline stays one-way: ``model`` never imports ``transform``.
"""

from __future__ import annotations

import time
from typing import Any

from pyomo.common.gc_manager import PauseGC

from pyomo_robocop.model import control_grid, transcription
from pyomo_robocop.model.collocation import collocation_options
from pyomo_robocop.model.transcription import Transcription
from pyomo_robocop.problem import ProblemError, has_hook
from pyomo_robocop.transform.collision import add_user_objects
from pyomo_robocop.transform.collision_records import CollisionAvoidance, get_collision


def transcribe(
    problem: Any,
    scheme: str = "radau",
    ncp: int = 1,
    method: str = "direct",
    collision: dict[str, Any] | None = None,
    common_subexpressions: bool = False,
    *,
    hold_controls: int | dict[int, int] | None = None,
    roots: str | None = None,
    ncolloc: int | None = None,
) -> Transcription:
    """Build and discretise the Pyomo model of a PyRoboCOP-style problem, with its collision blocks.

    ``scheme``, ``ncp`` (deprecated spellings ``roots``, ``ncolloc``), ``method``, ``common_subexpressions`` as for
    :func:`pyomo_robocop.model.transcribe`; ``collision``: options for the polytope-distance blocks of a class
    with ``get_objects_info`` (``separation``, ``smoothing``, ``slack``, ``start``, ``name`` of
    :func:`~pyomo_robocop.transform.collision.add_user_objects`), added at every collocation point.  Returns
    a :class:`~pyomo_robocop.model.transcription.Transcription` (``tr.timing["build"]`` includes the blocks;
    the record is ``get_collision(tr.block)[-1]``); raises :class:`~pyomo_robocop.problem.ProblemError` on a
    malformed class, or for ``collision`` options without objects.  ``hold_controls=m`` (or ``{index: m}``):
    piecewise-constant controls over intervals of ``m`` elements (:mod:`pyomo_robocop.model.control_grid`).
    """
    scheme, ncp = collocation_options(scheme, ncp, roots, ncolloc)
    objects = has_hook(problem, "get_objects_info")
    if collision and not objects:
        raise ProblemError(
            f"collision options {sorted(collision)} given, but {type(problem).__name__} has no get_objects_info()"
        )
    tr = transcription.transcribe(
        problem, scheme, ncp, method, common_subexpressions=common_subexpressions, ignore_objects=True
    )
    if objects:
        start = time.perf_counter()
        with PauseGC():  # as the build of the model itself (model/transcription.py)
            add_user_objects(tr, **(collision or {}))
        tr.timing["build"] += time.perf_counter() - start
    if hold_controls is not None:
        control_grid.hold_controls(tr, hold_controls)
    return tr


def transcribe_with_objects(
    problem: Any,
    scheme: str = "radau",
    ncp: int = 1,
    method: str = "direct",
    *,
    roots: str | None = None,
    ncolloc: int | None = None,
    **collision: Any,
) -> tuple[Transcription, CollisionAvoidance]:
    """:func:`transcribe` of a class with polytopes, ``collision`` given as keywords; returns
    ``(tr, record)`` with ``record`` the :class:`~pyomo_robocop.transform.collision_records.CollisionAvoidance`
    of its blocks.  Raises :class:`~pyomo_robocop.problem.ProblemError` when the class has no objects."""
    if not has_hook(problem, "get_objects_info"):
        raise ProblemError(f"{type(problem).__name__} has no get_objects_info(): there are no objects to add")
    scheme, ncp = collocation_options(scheme, ncp, roots, ncolloc, where="transcribe_with_objects")
    tr = transcribe(problem, scheme, ncp, method=method, collision=collision)
    return tr, get_collision(tr.block)[-1]
