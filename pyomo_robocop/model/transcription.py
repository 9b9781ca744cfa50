"""User problem class → discretised Pyomo DAE block.

:func:`transcribe` builds an ordinary Pyomo model ``m`` with one block ``m.ocp``:

``t``      ContinuousSet over the user's ``times`` (element boundaries), collocation points added by pyomo.dae
``x``      Var[t, i]  differential states (i < n_d)
``dxdt``   DerivativeVar of ``x`` — the reference's separate ``xdot`` variable
``y``      Var[t, i]  algebraic variables;  ``u`` Var[t, i] controls;  ``p`` Var[i] time-invariant parameters
``dae``    Constraint[t, r]  the user residuals, active at the collocation points only
``cc``     pyomo.mpec Complementarity[t, i] for declared pairs (relaxed by ``robocop.complementarity``)
``running_cost``  Expression: Σ_elements Σ_k h·w_k·L(t_k, …) (the scheme's own quadrature)
``mayer_cost``    Expression;  ``objective``  Objective = running_cost + mayer_cost

Discretisation is pyomo.dae's (``dae.collocation`` for Radau/Legendre, ``dae.finite_difference`` for the two
Euler schemes).  Bounds of the user become *variable* bounds (rows cost Ipopt 53–71 % more time), the initial
state is fixed, and variables at points where the scheme imposes no residual (t = 0 for Radau, element
boundaries for Legendre, the final point for explicit Euler) take part in no constraint; the ``.nl`` writer
drops them.  After :func:`transcribe` the model is plain Pyomo: add constraints to ``tr.block`` freely.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pyomo.environ as pe
from pyomo.dae import ContinuousSet, DerivativeVar
from pyomo.mpec import Complementarity, complements

from pyomo_robocop.model.collocation import canonical_scheme, collocation_roots, quadrature_weights
from pyomo_robocop.model.symbolic import Sym, unwrap, wrap_array
from pyomo_robocop.problem import ProblemData, ProblemError, Sizes, has_hook

_PYOMO_SCHEME = {
    "radau": ("dae.collocation", "LAGRANGE-RADAU"),
    "legendre": ("dae.collocation", "LAGRANGE-LEGENDRE"),
    "implicit_euler": ("dae.finite_difference", "BACKWARD"),
    "explicit_euler": ("dae.finite_difference", "FORWARD"),
}


@dataclass(frozen=True)
class Point:
    """One discretisation point: its time, element, index inside the element (0 = left boundary)."""

    time: float
    element: int
    k: int
    collocation: bool  # True where the user residuals and the running cost are imposed


@dataclass
class Transcription:
    """A discretised optimal-control model and the map from its points to the user's elements.

    ``model`` is the Pyomo ConcreteModel, ``block`` its ``ocp`` block, ``points`` every time point in order,
    ``weights`` the quadrature weights (length ncolloc), ``timing`` seconds spent in build and discretise.
    """

    model: pe.ConcreteModel
    problem: Any
    data: ProblemData
    scheme: str
    ncolloc: int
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


def transcribe(problem: Any, roots: str = "radau", ncolloc: int = 1) -> Transcription:
    """Build and discretise the Pyomo model of a PyRoboCOP-style problem.

    ``roots``: ``"radau"``, ``"legendre"``, ``"implicit_euler"``, ``"explicit_euler"`` (alias ``"explicit"``);
    ``ncolloc``: collocation points per element (1–5; 1 for the Euler schemes).
    Returns a :class:`Transcription`; raises :class:`~pyomo_robocop.problem.ProblemError` on a malformed class.
    """
    scheme = canonical_scheme(roots, ncolloc)
    start = time.perf_counter()
    data = ProblemData(problem)
    s = data.sizes
    if s.n_cc > 0 and ncolloc > 1:
        raise ProblemError(
            f"complementarity pairs (n_cc = {s.n_cc}) need ncolloc = 1: the relaxation is defined per element "
            "with one collocation point (spec §1.9)"
        )
    m = pe.ConcreteModel(name=type(problem).__name__)
    m.ocp = b = pe.Block()
    b.t = ContinuousSet(initialize=[float(v) for v in data.times])
    b.x = pe.Var(b.t, range(s.n_d))
    b.dxdt = DerivativeVar(b.x, wrt=b.t)
    b.y = pe.Var(b.t, range(s.n_a))
    b.u = pe.Var(b.t, range(s.n_u))
    b.p = pe.Var(range(s.n_p))
    built = time.perf_counter()

    transformation, pyomo_scheme = _PYOMO_SCHEME[scheme]
    options = {"nfe": s.T, "wrt": b.t, "scheme": pyomo_scheme}
    if transformation == "dae.collocation":
        options["ncp"] = ncolloc
    pe.TransformationFactory(transformation).apply_to(m, **options)
    discretised = time.perf_counter()

    points = _classify_points(sorted(b.t), data.times, scheme, ncolloc)
    tr = Transcription(
        m, problem, data, scheme, ncolloc, points, quadrature_weights(collocation_roots(scheme, ncolloc))
    )
    _set_bounds_and_guess(tr)
    _add_residuals(tr)
    _add_complementarity(tr)
    _add_objective(tr)
    done = time.perf_counter()
    tr.timing = {"build": (built - start) + (done - discretised), "discretise": discretised - built}
    return tr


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
        if j == len(pts) - 1:
            # final point: the end of the last element (a collocation point only for Radau/implicit Euler)
            out.append(Point(tj, T - 1, per_element, scheme in ("radau", "implicit_euler")))
        elif scheme == "legendre":
            out.append(Point(tj, j // per_element, j % per_element, j % per_element != 0))
        elif scheme == "explicit_euler":
            out.append(Point(tj, j, 0, True))
        elif j == 0:
            out.append(Point(tj, 0, 0, False))
        else:
            out.append(Point(tj, (j - 1) // K, (j - 1) % K + 1, True))
    return out


def _bound(value: float) -> float | None:
    return None if np.isinf(value) else float(value)


def _state_bounds_row(tr: Transcription, j: int, pt: Point) -> tuple[np.ndarray, np.ndarray, int]:
    """Bounds and guess row of x at point j (spec §2.6): returns (lb, ub, element whose guess is used)."""
    d, n_d, T = tr.data, tr.sizes.n_d, tr.sizes.T
    last = j == len(tr.points) - 1
    if tr.scheme == "legendre":
        # every x_{t,k} carries bounds(t), the final state only the final bounds
        if last:
            return d.final_lb, d.final_ub, T
        return d.lb[pt.element, :n_d], d.ub[pt.element, :n_d], pt.element
    # Radau/Euler: x(t_j), j >= 1, is the last point of element j-1 (bounds(j-1)); the reference's copy
    # variable x_{j,0} is unbounded, and at j = T it meets the final bounds
    e = pt.element if tr.scheme != "explicit_euler" else j - 1
    if j == 0:
        return np.full(n_d, -np.inf), np.full(n_d, np.inf), 0
    lb, ub = d.lb[e, :n_d], d.ub[e, :n_d]
    if not last:
        return lb, ub, e
    lb, ub = np.maximum(lb, d.final_lb), np.minimum(ub, d.final_ub)
    if (lb > ub).any():
        i = int(np.flatnonzero(lb > ub)[0])
        raise ProblemError(
            f"final state x[{i}]: bounds_finaltime() interval [{d.final_lb[i]}, {d.final_ub[i]}] does not "
            f"meet bounds(t={e}) interval [{d.lb[e, i]}, {d.ub[e, i]}]"
        )
    return lb, ub, T


def _set_bounds_and_guess(tr: Transcription) -> None:
    b, d, s = tr.block, tr.data, tr.sizes
    n_d, n_a = s.n_d, s.n_a
    blocks = (
        (b.dxdt, slice(n_d, 2 * n_d)),
        (b.y, slice(2 * n_d, 2 * n_d + n_a)),
        (b.u, slice(2 * n_d + n_a, s.n_var)),
    )
    for j, pt in enumerate(tr.points):
        lb, ub, e_guess = _state_bounds_row(tr, j, pt)
        for i in range(n_d):
            var = b.x[pt.time, i]
            var.setlb(_bound(lb[i]))
            var.setub(_bound(ub[i]))
            var.set_value(float(d.guess[e_guess, i]), skip_validation=True)
        if not pt.collocation:
            continue
        e = pt.element
        for var_comp, sl in blocks:
            lo, hi, g = d.lb[e, sl], d.ub[e, sl], d.guess[e, sl]
            for i in range(len(g)):
                var = var_comp[pt.time, i]
                var.setlb(_bound(lo[i]))
                var.setub(_bound(hi[i]))
                var.set_value(float(g[i]), skip_validation=True)
    for i in range(s.n_d):
        b.x[tr.points[0].time, i].fix(float(d.x_init[i]))
    for i in range(s.n_p):
        b.p[i].setlb(_bound(d.p_lb[i]))
        b.p[i].setub(_bound(d.p_ub[i]))
        b.p[i].set_value(float(d.p_guess[i]), skip_validation=True)


def _point_arrays(tr: Transcription, t: float) -> tuple[np.ndarray, ...]:
    b, s = tr.block, tr.sizes
    x = wrap_array([b.x[t, i] for i in range(s.n_d)])
    dx = wrap_array([b.dxdt[t, i] for i in range(s.n_d)])
    y = wrap_array([b.y[t, i] for i in range(s.n_a)])
    u = wrap_array([b.u[t, i] for i in range(s.n_u)])
    return x, dx, y, u


def _params(tr: Transcription) -> Any:
    """Parameters as the reference passes them: an (n_p, 1) object array, or [] when n_p = 0."""
    n_p = tr.sizes.n_p
    if n_p == 0:
        return []
    params = np.empty((n_p, 1), dtype=object)
    for i in range(n_p):
        params[i, 0] = Sym(tr.block.p[i])
    return params


def _user_time(tr: Transcription, pt: Point) -> float:
    """Time handed to objective/constraint: the collocation time (explicit Euler: the element start)."""
    return float(pt.time)


def _add_residuals(tr: Transcription) -> None:
    b, s = tr.block, tr.sizes
    params = _params(tr)
    residuals: dict[tuple[float, int], Any] = {}
    for pt in tr.collocation_points:
        c = np.zeros((s.n_res, 1), dtype=object)
        tr.problem.constraint(c, _user_time(tr, pt), *_point_arrays(tr, pt.time), params)
        for r in range(s.n_res):
            value = unwrap(c[r], f"constraint(t={pt.time:g}) residual {r}")
            if isinstance(value, float):
                if value != 0.0:
                    raise ProblemError(
                        f"constraint(t={pt.time:g}) residual {r} is the constant {value}; the residual does "
                        "not depend on any variable (was it written into c, not assigned to a new name?)"
                    )
                raise ProblemError(
                    f"constraint(t={pt.time:g}) left residual {r} unset (0); write every one of the "
                    f"{s.n_res} residuals into c[0 … {s.n_res - 1}]"
                )
            residuals[pt.time, r] = value

    def rule(blk, t, r):
        expr = residuals.get((t, r))
        return pe.Constraint.Skip if expr is None else expr == 0

    b.dae = pe.Constraint(b.t, range(s.n_res), rule=rule)


def _add_complementarity(tr: Transcription) -> None:
    """One pyomo.mpec pair per declared pair and collocation point, each side measured from its bound."""
    pairs = tr.data.complementarity
    if pairs is None:
        return
    b, d = tr.block, tr.data
    var1, flag1, var2, flag2 = pairs
    n_d = tr.sizes.n_d

    def side(t: float, e: int, index: int, flag: int) -> Any:
        col = 2 * n_d + index
        bound = d.ub[e, col] if flag else d.lb[e, col]
        if np.isinf(bound):
            raise ProblemError(
                f"complementarity: y[{index}] is measured from its {'upper' if flag else 'lower'} bound, "
                f"which bounds(t={e}) leaves infinite"
            )
        return (b.y[t, index] <= bound) if flag else (b.y[t, index] >= bound)

    points = {pt.time: pt for pt in tr.collocation_points}

    def rule(blk, t, i):
        pt = points.get(t)
        if pt is None:
            return Complementarity.Skip
        return complements(side(t, pt.element, var1[i], flag1[i]), side(t, pt.element, var2[i], flag2[i]))

    b.cc = Complementarity(b.t, range(len(var1)), rule=rule)


def _add_objective(tr: Transcription) -> None:
    b, s, problem = tr.block, tr.sizes, tr.problem
    params = _params(tr)
    times = tr.data.times
    terms = []
    for pt in tr.collocation_points:
        h = times[pt.element + 1] - times[pt.element]
        k = 0 if tr.scheme.endswith("euler") else pt.k - 1
        density = unwrap(
            problem.objective(_user_time(tr, pt), *_point_arrays(tr, pt.time), params),
            f"objective(t={pt.time:g})",
        )
        terms.append(h * tr.weights[k] * density)
    b.running_cost = pe.Expression(expr=sum(terms))
    mayer = 0.0
    if has_hook(problem, "objective_mayer"):
        first = tr.points[: tr.ncolloc + 1]  # x_{0,0} … x_{0,K}: element 0's state matrix
        x0 = np.empty((s.n_d, len(first)), dtype=object)
        for col, pt in enumerate(first):
            x0[:, col] = _point_arrays(tr, pt.time)[0]
        xf = _point_arrays(tr, tr.points[-1].time)[0].reshape(s.n_d, 1)
        mayer = unwrap(problem.objective_mayer(x0, xf, params), "objective_mayer()")
    b.mayer_cost = pe.Expression(expr=mayer)
    b.objective = pe.Objective(expr=b.running_cost + b.mayer_cost, sense=pe.minimize)
