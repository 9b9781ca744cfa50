"""User problem class → discretised Pyomo model.

:func:`transcribe` builds an ordinary Pyomo ``ConcreteModel`` ``m`` with one block ``m.ocp``, in one of two
layouts (``method=``):

``"direct"`` (default) — the reference's NLP layout (spec §2.2–§2.8), written straight into Pyomo:
    ``x[e, k, i]`` (k = 0 … K: the element's left state and its collocation points), ``xf[i]`` final state,
    ``dxdt[e, k, i]``, ``y[e, k, i]``, ``u[e, k, i]`` (k = 1 … K), ``p[i]``; rows ``deriv`` (state-derivative
    relations), ``continuity``, ``dae`` (user residuals).  Same variables, rows and bounds as PyRoboCOP, so
    Ipopt takes the same path and reaches the same local optima.

``"pyomo.dae"`` — a ``ContinuousSet`` ``t`` and ``DerivativeVar`` ``dxdt``, discretised by pyomo.dae's
    ``dae.collocation`` (Radau, Legendre) or ``dae.finite_difference`` (implicit/explicit Euler); ``x``,
    ``y``, ``u`` are indexed ``[t, i]``.  The element-boundary copies of the state are merged with the
    previous collocation point, so the NLP is smaller but not identical to the reference's.

Both layouts carry ``dae`` (residuals at the collocation points), ``cc`` (pyomo.mpec ``Complementarity``
for declared pairs, relaxed by ``robocop.complementarity``), ``running_cost`` (Σ_e Σ_k h·w_k·L — the
scheme's own quadrature), ``mayer_cost`` and ``objective``.  User bounds become *variable* bounds (rows
cost Ipopt 53–71 % more time), the initial state is fixed.  After :func:`transcribe` the model is plain
Pyomo: add constraints to ``tr.block`` freely.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pyomo.environ as pe
from pyomo.common.gc_manager import PauseGC
from pyomo.dae import ContinuousSet, DerivativeVar
from pyomo.mpec import Complementarity, complements

from pyomo_robocop.model.collocation import (
    collocation_options,
    collocation_roots,
    lagrange_tables,
    quadrature_weights,
)
from pyomo_robocop.model.common import share_calls
from pyomo_robocop.model.grid import set_element_grid
from pyomo_robocop.model.symbolic import Sym, call_constraint, unwrap, wrap_array
from pyomo_robocop.problem import ProblemData, ProblemError, Sizes, has_hook

METHODS = ("direct", "pyomo.dae")

_PYOMO_SCHEME = {
    "radau": ("dae.collocation", "LAGRANGE-RADAU"),
    "legendre": ("dae.collocation", "LAGRANGE-LEGENDRE"),
    "implicit_euler": ("dae.finite_difference", "BACKWARD"),
    "explicit_euler": ("dae.finite_difference", "FORWARD"),
}


@dataclass(frozen=True)
class Point:
    """One discretisation point.

    ``time``; ``element`` e and ``k`` (0 = the element's left state, 1 … K its collocation points, the
    final state is element T, k 0); ``collocation`` is True where residuals and running cost are imposed;
    ``key`` indexes the point's variables in the block (a time for pyomo.dae, ``(e, k)`` for direct).
    """

    time: float
    element: int
    k: int
    collocation: bool
    key: Any


@dataclass
class Transcription:
    """A discretised optimal-control model and the map from its points to the user's elements.

    ``model`` the Pyomo ConcreteModel, ``block`` its ``ocp`` block; ``points`` the points that carry a state
    (in time order; for the direct layout the copies x_{e,0} of Radau/Euler are left out, they equal the
    previous point); ``weights`` the quadrature weights; ``timing`` seconds spent in build and discretise.
    """

    model: pe.ConcreteModel
    problem: Any
    data: ProblemData
    scheme: str
    ncolloc: int
    method: str
    points: list[Point]
    weights: np.ndarray
    timing: dict[str, float] = field(default_factory=dict)

    @property
    def block(self) -> pe.Block:
        return self.model.ocp

    @property
    def sizes(self) -> Sizes:
        return self.data.sizes

    @property
    def collocation_points(self) -> list[Point]:
        return [pt for pt in self.points if pt.collocation]

    def state_vars(self, pt: Point) -> list:
        """The n_d state variables at ``pt``."""
        b, n = self.block, self.sizes.n_d
        if self.method == "direct" and pt.element == self.sizes.T:
            return [b.xf[i] for i in range(n)]
        key = pt.key if isinstance(pt.key, tuple) else (pt.key,)
        return [b.x[(*key, i)] for i in range(n)]

    def collocation_time(self, pt: Point) -> float:
        """Time handed to objective/constraint at ``pt``: its collocation time (explicit Euler: the start
        of the element, where its residuals are evaluated)."""
        if self.scheme == "explicit_euler":
            return float(self.data.times[pt.element])
        return float(pt.time)

    def point_vars(self, pt: Point) -> tuple[list, list, list, list]:
        """(x, xdot, y, u) variables seen by the user functions at collocation point ``pt``.

        Explicit Euler evaluates the residuals and the cost with the element's *left* state (spec §2.5).
        """
        b, s = self.block, self.sizes
        key = pt.key if isinstance(pt.key, tuple) else (pt.key,)
        if self.scheme == "explicit_euler" and self.method == "direct":
            x = [b.x[pt.element, 0, i] for i in range(s.n_d)]
        else:
            x = self.state_vars(pt)
        return (
            x,
            [b.dxdt[(*key, i)] for i in range(s.n_d)],
            [b.y[(*key, i)] for i in range(s.n_a)],
            [b.u[(*key, i)] for i in range(s.n_u)],
        )


def transcribe(
    problem: Any,
    scheme: str = "radau",
    ncp: int = 1,
    method: str = "direct",
    common_subexpressions: bool = False,
    ignore_objects: bool = False,
    *,
    roots: str | None = None,
    ncolloc: int | None = None,
) -> Transcription:
    """Build and discretise the Pyomo model of a PyRoboCOP-style problem.

    ``scheme``: ``"radau"``, ``"legendre"``, ``"implicit_euler"``, ``"explicit_euler"`` (alias ``"explicit"``);
    ``ncp``: collocation points per element (1–5; 1 for the Euler schemes) — pyomo.dae's names; PyRoboCOP's
    ``roots``/``ncolloc`` still work, with a ``DeprecationWarning``; ``method``: ``"direct"``
    or ``"pyomo.dae"`` (module docstring); ``common_subexpressions=True``: a nonlinear
    intermediate result that one ``constraint()`` call references more than once becomes an entry of
    ``tr.block.common`` (a named Expression, which ASL evaluates once per point) instead of being written out
    at every reference — fewer evaluations, but rounding-level changes to Ipopt's path
    (:mod:`pyomo_robocop.model.common` says when it pays).  Returns a :class:`Transcription`; raises
    :class:`~pyomo_robocop.problem.ProblemError` on a malformed class.

    Polytopes (``get_objects_info``) are not this layer's: their collision blocks are a transformation
    (``robocop.collision``), and :func:`pyomo_robocop.transcribe` adds them to this model.  Here a class
    that declares them raises :class:`~pyomo_robocop.problem.ProblemError` rather than losing them
    silently, unless ``ignore_objects=True`` (the model without the blocks).
    """
    if has_hook(problem, "get_objects_info") and not ignore_objects:
        raise ProblemError(
            f"{type(problem).__name__} declares polytopes (get_objects_info()), which "
            "pyomo_robocop.model.transcribe does not add: call pyomo_robocop.transcribe (the same model with "
            "the collision blocks), or pass ignore_objects=True to build it without them"
        )
    scheme, ncolloc = collocation_options(scheme, ncp, roots, ncolloc)
    if method not in METHODS:
        raise ValueError(f"method={method!r} is not one of {', '.join(METHODS)}")
    start = time.perf_counter()
    # the build allocates ~10 objects per variable and expression node; Python's cyclic collector would rescan
    # the growing model again and again (median of 5, one process: quadrotor 0.220 s -> 0.083 s paused)
    with PauseGC():
        tr, discretise_seconds = _assemble(problem, scheme, ncolloc, method, common_subexpressions)
    total = time.perf_counter() - start
    tr.timing = {"build": total - discretise_seconds, "discretise": discretise_seconds}
    return tr


def _assemble(
    problem: Any,
    scheme: str,
    ncolloc: int,
    method: str,
    common_subexpressions: bool = False,
) -> tuple[Transcription, float]:
    """The model of :func:`transcribe` and the seconds its discretisation took."""
    data = ProblemData(problem)
    m = pe.ConcreteModel(name=type(problem).__name__)
    m.ocp = pe.Block()
    weights = quadrature_weights(collocation_roots(scheme, ncolloc))
    build = _build_direct if method == "direct" else _build_pyomo_dae
    points, discretise_seconds = build(m, data, scheme, ncolloc)
    tr = Transcription(m, problem, data, scheme, ncolloc, method, points, weights)
    set_element_grid(m.ocp, scheme, ncolloc, data.times)
    if method == "direct":
        _set_direct_bounds_and_guess(tr)
    else:
        _set_dae_bounds_and_guess(tr)
    _add_residuals(tr, common_subexpressions)
    _add_complementarity(tr)
    _add_objective(tr)
    return tr, discretise_seconds


# -- direct layout (spec §2) ----------------------------------------------------------------------------
def _build_direct(m: pe.ConcreteModel, data: ProblemData, scheme: str, K: int) -> tuple[list[Point], float]:
    b, s, times = m.ocp, data.sizes, data.times
    T = s.T
    b.elements = pe.RangeSet(0, T - 1)
    b.nodes = pe.RangeSet(0, K)
    b.colloc = pe.RangeSet(1, K)
    b.x = pe.Var(b.elements, b.nodes, range(s.n_d))
    b.xf = pe.Var(range(s.n_d))
    b.dxdt = pe.Var(b.elements, b.colloc, range(s.n_d))
    b.y = pe.Var(b.elements, b.colloc, range(s.n_a))
    b.u = pe.Var(b.elements, b.colloc, range(s.n_u))
    b.p = pe.Var(range(s.n_p))
    start = time.perf_counter()
    D, ell1 = lagrange_tables(scheme, K)
    h = np.diff(times)

    def deriv(blk, e, k, i):
        inv_h = 1.0 / float(h[e])
        return -b.dxdt[e, k, i] + sum((float(D[j, k - 1]) * inv_h) * b.x[e, j, i] for j in range(K + 1)) == 0

    def continuity(blk, e, i):
        nxt = b.xf[i] if e == T - 1 else b.x[e + 1, 0, i]
        if scheme == "legendre":
            return -nxt + sum(float(ell1[j]) * b.x[e, j, i] for j in range(K + 1)) == 0
        return -nxt + b.x[e, K, i] == 0

    b.deriv = pe.Constraint(b.elements, b.colloc, range(s.n_d), rule=deriv)
    b.continuity = pe.Constraint(b.elements, range(s.n_d), rule=continuity)
    seconds = time.perf_counter() - start

    roots = collocation_roots(scheme, K)
    points = []
    for e in range(T):
        if scheme == "legendre" or e == 0:
            points.append(Point(float(times[e]), e, 0, False, (e, 0)))
        for k in range(1, K + 1):
            # explicit Euler: residuals at the element start, the state x_{e,1} is reached at its end
            t_k = times[e + 1] if scheme == "explicit_euler" else times[e] + h[e] * roots[k - 1]
            points.append(Point(float(t_k), e, k, True, (e, k)))
    if scheme == "legendre":
        points.append(Point(float(times[T]), T, 0, False, None))
    return points, seconds


def _set_direct_bounds_and_guess(tr: Transcription) -> None:
    """Bounds and guess exactly as spec §2.6–§2.7."""
    b, d, s = tr.block, tr.data, tr.sizes
    n_d, T, K = s.n_d, s.T, tr.ncolloc
    blocks = _column_blocks(tr)
    for e in range(T):
        state_bounded = tr.scheme == "legendre"  # x_{e,0}: Legendre → bounds(e), Radau/Euler → free copy
        for i in range(n_d):
            var = b.x[e, 0, i]
            if state_bounded:
                _set_var(var, d.lb[e, i], d.ub[e, i], d.guess[e, i])
            else:
                _set_var(var, -np.inf, np.inf, d.guess[e, i])
            for k in range(1, K + 1):
                _set_var(b.x[e, k, i], d.lb[e, i], d.ub[e, i], d.guess[e, i])
        for k in range(1, K + 1):
            for comp, sl in blocks:
                for i, col in enumerate(range(sl.start, sl.stop)):
                    _set_var(comp[e, k, i], d.lb[e, col], d.ub[e, col], d.guess[e, col])
    for i in range(n_d):
        _set_var(b.xf[i], d.final_lb[i], d.final_ub[i], d.guess[T, i])
        b.x[0, 0, i].fix(float(d.x_init[i]))
    _set_params(tr)


# -- pyomo.dae layout -----------------------------------------------------------------------------------
def _build_pyomo_dae(m: pe.ConcreteModel, data: ProblemData, scheme: str, K: int) -> tuple[list[Point], float]:
    b, s = m.ocp, data.sizes
    b.t = ContinuousSet(initialize=[float(v) for v in data.times])
    b.x = pe.Var(b.t, range(s.n_d))
    b.dxdt = DerivativeVar(b.x, wrt=b.t)
    b.y = pe.Var(b.t, range(s.n_a))
    b.u = pe.Var(b.t, range(s.n_u))
    b.p = pe.Var(range(s.n_p))
    start = time.perf_counter()
    transformation, pyomo_scheme = _PYOMO_SCHEME[scheme]
    options = {"nfe": s.T, "wrt": b.t, "scheme": pyomo_scheme}
    if transformation == "dae.collocation":
        options["ncp"] = K
    pe.TransformationFactory(transformation).apply_to(m, **options)
    seconds = time.perf_counter() - start
    return _classify_points(sorted(b.t), data.times, scheme, K), seconds


def _classify_points(pts: list[float], times: np.ndarray, scheme: str, K: int) -> list[Point]:
    T = len(times) - 1
    per_element = K + 1 if scheme == "legendre" else K
    if len(pts) != T * per_element + 1:
        raise ProblemError(
            f"the discretised time set has {len(pts)} points, expected {T * per_element + 1}; element widths "
            f"below 1e-6 collide with pyomo.dae's rounding of collocation times"
        )
    out = []
    for j, tj in enumerate(pts):
        if j == len(pts) - 1 and scheme in ("radau", "implicit_euler"):
            out.append(Point(tj, T - 1, K, True, tj))  # the end of the last element is its K-th point
        elif j == len(pts) - 1:
            out.append(Point(tj, T, 0, False, tj))
        elif scheme == "legendre":
            out.append(Point(tj, j // per_element, j % per_element, j % per_element != 0, tj))
        elif scheme == "explicit_euler":
            out.append(Point(tj, j, 0, True, tj))
        elif j == 0:
            out.append(Point(tj, 0, 0, False, tj))
        else:
            out.append(Point(tj, (j - 1) // K, (j - 1) % K + 1, True, tj))
    return out


def _set_dae_bounds_and_guess(tr: Transcription) -> None:
    """Spec §2.6–§2.7 mapped onto merged points: x(t_j) is both x_{j-1,K} and the copy x_{j,0}."""
    d, s = tr.data, tr.sizes
    n_d, T = s.n_d, s.T
    blocks = _column_blocks(tr)
    for j, pt in enumerate(tr.points):
        if j == 0:
            lb, ub, row = np.full(n_d, -np.inf), np.full(n_d, np.inf), 0
        elif tr.scheme == "legendre":
            # x_{e,k} carries bounds(e); the final state only the final bounds
            lb, ub, row = (
                (d.final_lb, d.final_ub, T)
                if pt.element == T
                else (d.lb[pt.element, :n_d], d.ub[pt.element, :n_d], pt.element)
            )
        else:
            # x(t_j) ends element j-1 (bounds(j-1)); at j = T it also meets the final bounds
            e = j - 1 if tr.scheme == "explicit_euler" else pt.element
            lb, ub, row = d.lb[e, :n_d], d.ub[e, :n_d], e
            if j == len(tr.points) - 1:
                lb, ub, row = np.maximum(lb, d.final_lb), np.minimum(ub, d.final_ub), T
                if (lb > ub).any():
                    i = int(np.flatnonzero(lb > ub)[0])
                    raise ProblemError(
                        f"final state x[{i}]: bounds_finaltime() interval [{d.final_lb[i]}, {d.final_ub[i]}] "
                        f"does not meet bounds(t={e}) interval [{d.lb[e, i]}, {d.ub[e, i]}]"
                    )
        for i, var in enumerate(tr.state_vars(pt)):
            _set_var(var, lb[i], ub[i], d.guess[row, i])
        if pt.collocation:
            e = pt.element
            for comp, sl in blocks:
                for i, col in enumerate(range(sl.start, sl.stop)):
                    _set_var(comp[pt.key, i], d.lb[e, col], d.ub[e, col], d.guess[e, col])
    for i, var in enumerate(tr.state_vars(tr.points[0])):
        var.fix(float(d.x_init[i]))
    _set_params(tr)


# -- shared by both layouts -----------------------------------------------------------------------------
def _column_blocks(tr: Transcription) -> tuple:
    b, s = tr.block, tr.sizes
    n_d, n_a = s.n_d, s.n_a
    return (
        (b.dxdt, slice(n_d, 2 * n_d)),
        (b.y, slice(2 * n_d, 2 * n_d + n_a)),
        (b.u, slice(2 * n_d + n_a, s.n_var)),
    )


def _set_var(var, lb: float, ub: float, guess: float) -> None:
    var.setlb(None if np.isinf(lb) else float(lb))
    var.setub(None if np.isinf(ub) else float(ub))
    var.set_value(float(guess), skip_validation=True)


def _set_params(tr: Transcription) -> None:
    d = tr.data
    for i in range(tr.sizes.n_p):
        _set_var(tr.block.p[i], d.p_lb[i], d.p_ub[i], d.p_guess[i])


def final_state_vars(tr: Transcription) -> list:
    """The final-state variables (the reference's x_{T,0})."""
    if tr.method == "direct":
        return [tr.block.xf[i] for i in range(tr.sizes.n_d)]
    return tr.state_vars(tr.points[-1])


def _params(tr: Transcription) -> Any:
    """Parameters as the reference passes them: an (n_p, 1) object array, or [] when n_p = 0."""
    n_p = tr.sizes.n_p
    if n_p == 0:
        return []
    params = np.empty((n_p, 1), dtype=object)
    for i in range(n_p):
        params[i, 0] = Sym(tr.block.p[i])
    return params


def _user_arrays(tr: Transcription, pt: Point) -> tuple[np.ndarray, ...]:
    return tuple(wrap_array(v) for v in tr.point_vars(pt))


def _add_residuals(tr: Transcription, common_subexpressions: bool = False) -> None:
    s = tr.sizes
    params = _params(tr)
    calls = []
    for pt in tr.collocation_points:
        t_user = tr.collocation_time(pt)
        c = call_constraint(tr.problem, s, t_user, _user_arrays(tr, pt), params)
        values = []
        for r in range(s.n_res):
            value = unwrap(c[r], f"constraint(t={t_user:g}) residual {r}")
            if isinstance(value, float):
                raise ProblemError(
                    f"constraint(t={t_user:g}) residual {r} is the constant {value}: write every one of the "
                    f"{s.n_res} residuals into c[0 … {s.n_res - 1}] (assigning a new array to c writes nothing)"
                )
            values.append(value)
        calls.append(values)
    if common_subexpressions:
        calls = share_calls(tr.block, "common", calls)
    residuals = {(pt.key, r): v for pt, values in zip(tr.collocation_points, calls) for r, v in enumerate(values)}
    keys = list(residuals)
    tr.block.dae = pe.Constraint(keys, rule=lambda blk, *index: residuals[_split_key(index)] == 0)


def _split_key(index: tuple) -> tuple:
    """Constraint index (key..., r) → (key, r), with key a time or an (e, k) pair."""
    *key, r = index
    return (key[0] if len(key) == 1 else tuple(key)), r


def _add_complementarity(tr: Transcription) -> None:
    """One pyomo.mpec pair per declared pair and collocation point, each side measured from its bound; with
    several points per element also the cross pairs ``cc_cross`` (:func:`_add_cross_complementarity`)."""
    pairs = tr.data.complementarity
    if pairs is None:
        return
    var1, flag1, var2, flag2 = pairs
    sides = {}
    for pt in tr.collocation_points:
        y = tr.point_vars(pt)[2]
        e = pt.element
        for i in range(len(var1)):
            sides[pt, i] = (_side(tr, y, e, var1[i], flag1[i]), _side(tr, y, e, var2[i], flag2[i]))
    table = {(pt.key, i): pair for (pt, i), pair in sides.items()}
    tr.block.cc = Complementarity(list(table), rule=lambda blk, *index: complements(*table[_split_key(index)]))
    if tr.ncolloc > 1:
        _add_cross_complementarity(tr, sides, len(var1))


def _add_cross_complementarity(tr: Transcription, sides: dict, n_pairs: int) -> None:
    """0 ≤ G_i(t_j) ⊥ H_i(t_k) ≥ 0 for every two different collocation points j, k of one element: with the
    pairs at each point this keeps the active side of every pair the same at all points of an element, so an
    element holds one smooth piece of the dynamics and a switch can only happen at an element boundary (the
    cross complementarity of Nurkanović et al.'s FESD).  Indexed by (key_j..., key_k..., i)."""
    by_element: dict[int, list] = {}
    for pt in tr.collocation_points:
        by_element.setdefault(pt.element, []).append(pt)
    table = {}
    for points in by_element.values():
        for pj in points:
            for pk in points:
                if pj is not pk:
                    for i in range(n_pairs):
                        table[(*_flat(pj.key), *_flat(pk.key), i)] = (sides[pj, i][0], sides[pk, i][1])
    tr.block.cc_cross = Complementarity(list(table), rule=lambda blk, *index: complements(*table[index]))


def _flat(key: Any) -> tuple:
    return tuple(key) if isinstance(key, tuple) else (key,)


def _side(tr: Transcription, y: list, e: int, index: int, flag: int):
    d, col = tr.data, 2 * tr.sizes.n_d + index
    bound = d.ub[e, col] if flag else d.lb[e, col]
    if np.isinf(bound):
        raise ProblemError(
            f"complementarity: y[{index}] is measured from its {'upper' if flag else 'lower'} bound, which "
            f"bounds(t={e}) leaves infinite"
        )
    return (y[index] <= float(bound)) if flag else (y[index] >= float(bound))


def _add_objective(tr: Transcription) -> None:
    b, s, problem = tr.block, tr.sizes, tr.problem
    params = _params(tr)
    times = tr.data.times
    terms = []
    for pt in tr.collocation_points:
        e = pt.element
        k = 0 if tr.scheme.endswith("euler") else pt.k - 1
        t_user = tr.collocation_time(pt)
        density = unwrap(problem.objective(t_user, *_user_arrays(tr, pt), params), f"objective(t={t_user:g})")
        terms.append(float((times[e + 1] - times[e]) * tr.weights[k]) * density)
    b.running_cost = pe.Expression(expr=sum(terms))
    mayer = 0.0
    if has_hook(problem, "objective_mayer"):
        # x0 is element 0's whole (n_d, K+1) state matrix, xf an (n_d, 1) column (spec §1.7)
        first = _element0_states(tr)
        x0 = np.empty((s.n_d, len(first)), dtype=object)
        for col, states in enumerate(first):
            x0[:, col] = wrap_array(states)
        xf = wrap_array(final_state_vars(tr)).reshape(s.n_d, 1)
        mayer = unwrap(problem.objective_mayer(x0, xf, params), "objective_mayer()")
    b.mayer_cost = pe.Expression(expr=mayer)
    b.objective = pe.Objective(expr=b.running_cost + b.mayer_cost, sense=pe.minimize)


def _element0_states(tr: Transcription) -> list[list]:
    if tr.method == "direct":
        return [[tr.block.x[0, k, i] for i in range(tr.sizes.n_d)] for k in range(tr.ncolloc + 1)]
    return [tr.state_vars(pt) for pt in tr.points[: tr.ncolloc + 1]]
