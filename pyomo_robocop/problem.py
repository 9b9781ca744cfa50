"""The PyRoboCOP user-class protocol, read and checked once.

A user problem is a plain Python object with these methods (spec §1):

required
    ``get_info()`` → ``(n_d, n_a, n_u, n_p, n_cc, T, times, nnz_jac, nnz_hess)``
    ``bounds(t)`` → ``(lb, ub)`` over ``[x, xdot, y, u]``; ``t`` is the *element index* 0…T
    ``initialpoint(t)`` → ``(x0, xdot0, y0, u0)``; ``t`` is the element index 0…T
    ``initialcondition()`` → initial state, length ``n_d``
    ``objective(t, x, xdot, y, u, params)`` → running-cost density; ``t`` is a *time*
    ``constraint(c, t, x, xdot, y, u, params)`` writes the ``n_d + n_a - n_cc`` DAE residuals into ``c``
optional
    ``bounds_finaltime()``, ``objective_mayer(x0, xf, params)``, ``bounds_params()``,
    ``initialpoint_params()``, ``get_complementarity_info()``, ``get_objects_info()``,
    ``get_object_vertices(verts, ind, x, xdot, y, u)``,
    ``get_names()`` → a dict, every key optional: ``"x"``, ``"y"``, ``"u"``, ``"p"`` lists of n_d, n_a, n_u,
    n_p names (strings, unique, neither ``element`` nor ``point``), used for result columns
    (derivatives are ``"d" + name``), plot legends, saved files and error messages — default ``x0 …``,
    ``y0 …``, ``u0 …``, ``p0 …``; ``"slacks"`` the ``y`` names that are auxiliary slacks, reported in
    ``Result.info["slacks"]`` instead of ``Result.algebraic``

:class:`ProblemData` calls every data hook once, checks shapes and values, and holds the results as float
arrays (``±inf`` for "unbounded"; the reference's ``±1e30`` is read as infinite, as Ipopt does for
``|b| ≥ 1e19``).  Nothing else in the package re-checks these things.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from pyomo_robocop.errors import RobocopError

INFINITY_THRESHOLD = 1e19  # Ipopt's nlp_lower/upper_bound_inf: larger magnitudes mean "no bound"

REQUIRED_METHODS = ("get_info", "bounds", "initialpoint", "initialcondition", "objective", "constraint")

RESERVED_NAMES = ("element", "point")  # result columns the package writes beside the variables

# the arguments each hook is called with (after self); a class whose method cannot take them is told so
SIGNATURES = {
    "get_info": (),
    "bounds": ("t",),
    "initialpoint": ("t",),
    "initialcondition": (),
    "objective": ("t", "x", "xdot", "y", "u", "params"),
    "constraint": ("c", "t", "x", "xdot", "y", "u", "params"),
    "bounds_finaltime": (),
    "objective_mayer": ("x0", "xf", "params"),
    "bounds_params": (),
    "initialpoint_params": (),
    "get_complementarity_info": (),
    "get_names": (),
}


class ProblemError(RobocopError, ValueError):
    """A user problem class violates the protocol; the message names the method and the entry."""


def has_hook(problem: Any, name: str) -> bool:
    """True when the user class defines the optional method ``name``."""
    return callable(getattr(problem, name, None))


def check_signature(problem: Any, name: str) -> None:
    """Raise :class:`ProblemError` when ``problem.name`` cannot be called with the protocol's arguments."""
    method, args = getattr(problem, name), SIGNATURES[name]
    try:
        signature = inspect.signature(method)
    except (TypeError, ValueError):  # a builtin or C callable: nothing to read, the call will tell
        return
    try:
        signature.bind(*args)
    except TypeError:
        hint = (
            " (the residual array c comes first: constraint(c, t, ...) writes into c)"
            if name == "constraint"
            else ""
        )
        raise ProblemError(
            f"{type(problem).__name__}.{name}{signature} cannot be called as the protocol calls it: expected "
            f"{name}(self{''.join(', ' + a for a in args)}){hint}"
        ) from None


def _as_vector(value: Any, length: int, what: str, allow_inf: bool) -> np.ndarray:
    if value is None:
        raise ProblemError(f"{what} returned None; expected {length} numbers")
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ProblemError(f"{what} must contain numbers only, got {value!r}") from None
    if arr.size != length:
        raise ProblemError(f"{what} has {arr.size} entries, expected {length}")
    bad = np.isnan(arr) if allow_inf else ~np.isfinite(arr)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ProblemError(f"{what}: entry {i} is {arr[i]}; expected a finite number")
    return arr


def _infinite(arr: np.ndarray) -> np.ndarray:
    arr = arr.copy()
    arr[arr >= INFINITY_THRESHOLD] = np.inf
    arr[arr <= -INFINITY_THRESHOLD] = -np.inf
    return arr


@dataclass(frozen=True)
class Sizes:
    """Dimensions from ``get_info``: states, algebraic variables, controls, parameters, pairs, elements."""

    n_d: int
    n_a: int
    n_u: int
    n_p: int
    n_cc: int
    T: int

    @property
    def n_var(self) -> int:
        """Length of one point's variable vector ``[x, xdot, y, u]``."""
        return 2 * self.n_d + self.n_a + self.n_u

    @property
    def n_res(self) -> int:
        """Number of user residuals per point: ``n_d + n_a - n_cc``."""
        return self.n_d + self.n_a - self.n_cc

    def label(self, i: int) -> str:
        """Name of entry ``i`` of the vector ``[x, xdot, y, u]`` (for error messages)."""
        for name, size in (("x", self.n_d), ("xdot", self.n_d), ("y", self.n_a), ("u", self.n_u)):
            if i < size:
                return f"{name}[{i}]"
            i -= size
        raise IndexError(i)


class ProblemData:
    """Everything a transcription needs from a user problem, checked.

    Attributes (float arrays, ``±inf`` for no bound):
      ``sizes``; ``times`` (T+1,); ``lb``, ``ub`` (T+1, n_var) from ``bounds(t)``;
      ``guess`` (T+1, n_var) from ``initialpoint(t)``; ``x_init`` (n_d,);
      ``final_lb``, ``final_ub`` (n_d,) — state part of ``bounds(T)`` or ``bounds_finaltime()``;
      ``p_lb``, ``p_ub``, ``p_guess`` (n_p,); ``complementarity`` — ``(var1, flag1, var2, flag2)`` int arrays
      of length n_cc, or ``None``.
    """

    def __init__(self, problem: Any):
        missing = [name for name in REQUIRED_METHODS if not has_hook(problem, name)]
        if missing:
            raise ProblemError(
                f"{type(problem).__name__} lacks the required method(s) {', '.join(missing)} (see spec §1)"
            )
        for name in SIGNATURES:
            if has_hook(problem, name):
                check_signature(problem, name)
        self.problem = problem
        self.sizes, self.times = self._read_info()
        self.names = self._read_names()
        self.lb, self.ub = self._read_bounds()
        self.guess = self._read_initialpoint()
        self.x_init = _as_vector(problem.initialcondition(), self.sizes.n_d, "initialcondition()", False)
        self.final_lb, self.final_ub = self._read_final_bounds()
        self.p_lb, self.p_ub, self.p_guess = self._read_params()
        self.complementarity = self._read_complementarity()

    # ------------------------------------------------------------------------------------------------------
    def _read_info(self) -> tuple[Sizes, np.ndarray]:
        info = self.problem.get_info()
        if info is None or len(info) != 9:
            raise ProblemError(
                f"get_info() must return (n_d, n_a, n_u, n_p, n_cc, T, times, nnz_jac, nnz_hess), got {info!r}"
            )
        names = ("n_d", "n_a", "n_u", "n_p", "n_cc", "T")
        values = []
        for name, value in zip(names, info[:6]):
            if isinstance(value, (bool, np.bool_)) or int(value) != value:
                raise ProblemError(f"get_info(): {name} must be an integer, got {value!r}")
            values.append(int(value))
        sizes = Sizes(*values)
        for name in ("n_d", "n_u", "T"):
            if getattr(sizes, name) <= 0:
                raise ProblemError(f"get_info(): {name} = {getattr(sizes, name)} must be > 0")
        for name in ("n_a", "n_p", "n_cc"):
            if getattr(sizes, name) < 0:
                raise ProblemError(f"get_info(): {name} = {getattr(sizes, name)} must be >= 0")
        if sizes.n_cc > sizes.n_a:
            raise ProblemError(
                f"get_info(): n_cc = {sizes.n_cc} pairs need their variables among the n_a = {sizes.n_a} "
                "algebraic variables"
            )
        times = _as_vector(info[6], sizes.T + 1, "get_info(): times", False)
        widths = np.diff(times)
        if (widths <= 0).any():
            t = int(np.flatnonzero(widths <= 0)[0])
            raise ProblemError(
                f"get_info(): element {t} has non-positive width times[{t + 1}] - times[{t}] = {widths[t]}"
            )
        return sizes, times

    def _read_names(self) -> dict[str, list[str]]:
        s = self.sizes
        lengths = {"x": s.n_d, "y": s.n_a, "u": s.n_u, "p": s.n_p}
        names = {key: [f"{key}{i}" for i in range(n)] for key, n in lengths.items()}
        names["slacks"] = []
        given = self.problem.get_names() if has_hook(self.problem, "get_names") else {}
        if not isinstance(given, dict) or set(given) - {*lengths, "slacks"}:
            raise ProblemError(f"get_names() must return a dict with keys among x, y, u, p, slacks; got {given!r}")
        for key, value in given.items():
            value = list(value)
            if not all(isinstance(v, str) and v for v in value):
                raise ProblemError(f"get_names()[{key!r}] must hold non-empty strings, got {value!r}")
            if key != "slacks" and len(value) != lengths[key]:
                raise ProblemError(f"get_names()[{key!r}] has {len(value)} names, expected {lengths[key]}")
            names[key] = value
        every = [v for key in lengths for v in names[key]]
        clash = sorted({v for v in every if every.count(v) > 1 or v in RESERVED_NAMES})
        if clash:
            raise ProblemError(f"get_names(): {clash} repeated or reserved ({', '.join(RESERVED_NAMES)})")
        unknown = sorted(set(names["slacks"]) - set(names["y"]))
        if unknown:
            raise ProblemError(f"get_names()['slacks'] = {unknown} are not among the y names")
        return names

    def _named(self, key: str, i: int) -> str:
        name = self.names[key][i]
        return "" if name == f"{key}{i}" else f" ({name})"

    def label(self, i: int) -> str:
        """Name of entry ``i`` of ``[x, xdot, y, u]`` for messages: ``x[1]``, or ``x[1] (omega)`` when named."""
        s = self.sizes
        for key, size in (("x", s.n_d), ("xdot", s.n_d), ("y", s.n_a), ("u", s.n_u)):
            if i < size:
                return f"{key}[{i}]{self._named('x' if key == 'xdot' else key, i)}"
            i -= size
        raise IndexError(i)

    def _read_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        n, n_var = self.sizes.T + 1, self.sizes.n_var
        lb, ub = np.empty((n, n_var)), np.empty((n, n_var))
        for t in range(n):
            value = self.problem.bounds(t)
            if value is None or len(value) != 2:
                raise ProblemError(f"bounds(t={t}) must return (lb, ub), got {value!r}")
            lb[t] = _infinite(_as_vector(value[0], n_var, f"bounds(t={t}) lb", True))
            ub[t] = _infinite(_as_vector(value[1], n_var, f"bounds(t={t}) ub", True))
            self._check_order(lb[t], ub[t], f"bounds(t={t})", self.label)
        return lb, ub

    @staticmethod
    def _check_order(lb: np.ndarray, ub: np.ndarray, what: str, label) -> None:
        bad = lb > ub
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise ProblemError(f"{what}: lower bound of {label(i)} is {lb[i]} > upper bound {ub[i]}")

    def _read_initialpoint(self) -> np.ndarray:
        s = self.sizes
        guess = np.empty((s.T + 1, s.n_var))
        for t in range(s.T + 1):
            value = self.problem.initialpoint(t)
            if value is None or len(value) != 4:
                raise ProblemError(f"initialpoint(t={t}) must return (x0, xdot0, y0, u0), got {value!r}")
            x0, xdot0, y0, u0 = value
            # with n_a = 0 whatever is returned for y0 is ignored (reference examples return a dummy entry)
            y0 = _as_vector(y0, s.n_a, f"initialpoint(t={t}) y0", False) if s.n_a else np.empty(0)
            guess[t] = np.concatenate(
                [
                    _as_vector(x0, s.n_d, f"initialpoint(t={t}) x0", False),
                    _as_vector(xdot0, s.n_d, f"initialpoint(t={t}) xdot0", False),
                    y0,
                    _as_vector(u0, s.n_u, f"initialpoint(t={t}) u0", False),
                ]
            )
        return guess

    def _read_final_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        n_d = self.sizes.n_d
        if not has_hook(self.problem, "bounds_finaltime"):
            return self.lb[-1, :n_d].copy(), self.ub[-1, :n_d].copy()
        value = self.problem.bounds_finaltime()
        if value is None or len(value) != 2:
            raise ProblemError(f"bounds_finaltime() must return (lbxf, ubxf), got {value!r}")
        lb = _infinite(_as_vector(value[0], n_d, "bounds_finaltime() lbxf", True))
        ub = _infinite(_as_vector(value[1], n_d, "bounds_finaltime() ubxf", True))
        self._check_order(lb, ub, "bounds_finaltime()", self.label)
        return lb, ub

    def _read_params(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        n_p = self.sizes.n_p
        if n_p == 0:
            return np.empty(0), np.empty(0), np.empty(0)
        for name in ("bounds_params", "initialpoint_params"):
            if not has_hook(self.problem, name):
                raise ProblemError(f"n_p = {n_p} > 0 requires the method {name}()")
        value = self.problem.bounds_params()
        if value is None or len(value) != 2:
            raise ProblemError(f"bounds_params() must return (lbp, ubp), got {value!r}")
        lb = _infinite(_as_vector(value[0], n_p, "bounds_params() lbp", True))
        ub = _infinite(_as_vector(value[1], n_p, "bounds_params() ubp", True))
        self._check_order(lb, ub, "bounds_params()", lambda i: f"p[{i}]{self._named('p', i)}")
        guess = _as_vector(self.problem.initialpoint_params(), n_p, "initialpoint_params()", False)
        return lb, ub, guess

    def _read_complementarity(self) -> tuple[np.ndarray, ...] | None:
        n_cc, n_a = self.sizes.n_cc, self.sizes.n_a
        if n_cc == 0:
            return None
        if not has_hook(self.problem, "get_complementarity_info"):
            raise ProblemError(f"n_cc = {n_cc} > 0 requires the method get_complementarity_info()")
        value = self.problem.get_complementarity_info()
        if value is None or len(value) != 4:
            raise ProblemError(
                f"get_complementarity_info() must return (cc_var1, cc_bnd1, cc_var2, cc_bnd2), got {value!r}"
            )
        names = ("cc_var1", "cc_bnd1", "cc_var2", "cc_bnd2")
        arrays = []
        for name, item in zip(names, value):
            arr = _as_vector(item, n_cc, f"get_complementarity_info() {name}", False)
            if (arr != np.round(arr)).any():
                raise ProblemError(f"get_complementarity_info() {name} must hold integers, got {arr}")
            arr = arr.astype(int)
            if name.startswith("cc_var") and ((arr < 0) | (arr >= n_a)).any():
                raise ProblemError(
                    f"get_complementarity_info() {name} = {arr.tolist()} must index y (0 … {n_a - 1})"
                )
            if name.startswith("cc_bnd") and not np.isin(arr, (0, 1)).all():
                raise ProblemError(
                    f"get_complementarity_info() {name} = {arr.tolist()} must be 0 (from the lower bound) or "
                    "1 (from the upper bound)"
                )
            arrays.append(arr)
        return tuple(arrays)


# -- polytopes (optional hooks get_objects_info / get_object_vertices, spec §4) ---------------------------
class ObjectsInfo(NamedTuple):
    """Checked ``get_objects_info()``: ``n_objects``, per object ``dynamic`` (moves with the variables) and
    ``n_vertices`` (columns of its vertex matrix)."""

    n_objects: int
    dynamic: list[bool]
    n_vertices: list[int]


def _count(value: Any, what: str, minimum: int, why: str = "") -> int:
    if isinstance(value, (bool, np.bool_)) or int(value) != value or int(value) < minimum:
        raise ProblemError(f"get_objects_info(): {what} = {value!r} must be an integer >= {minimum}{why}")
    return int(value)


def read_objects_info(problem: Any) -> ObjectsInfo:
    """The problem's polytopes, checked: ``get_object_vertices`` exists, one flag and one vertex count (≥ 1;
    1 is a point object)
    per object, at least two objects and one of them dynamic.  Raises :class:`ProblemError`."""
    if not has_hook(problem, "get_object_vertices"):
        raise ProblemError(
            "get_objects_info() is defined but get_object_vertices(verts, ind, x, xdot, y, u) is not"
        )
    info = problem.get_objects_info()
    if info is None or len(info) != 3:
        raise ProblemError(f"get_objects_info() must return (n_objects, object_dynamic, n_vertices), got {info!r}")
    n = _count(info[0], "n_objects", 2)
    dynamic = list(np.asarray(info[1]).reshape(-1))
    n_vertices = list(np.asarray(info[2]).reshape(-1))
    if len(dynamic) != n or len(n_vertices) != n:
        raise ProblemError(
            f"get_objects_info(): {len(dynamic)} dynamic flags and {len(n_vertices)} vertex counts for "
            f"n_objects = {n}; give one of each per object"
        )
    for i, flag in enumerate(dynamic):
        if flag not in (True, False, 0, 1):
            raise ProblemError(f"get_objects_info(): object_dynamic[{i}] = {flag!r} must be True or False")
    why = " (1 for a point object)"
    counts = [_count(c, f"n_vertices[{i}]", 1, why) for i, c in enumerate(n_vertices)]
    if not any(dynamic):
        raise ProblemError("get_objects_info(): every object is static, so there is nothing to avoid")
    return ObjectsInfo(n, [bool(f) for f in dynamic], counts)


def object_vertices(problem: Any, ind: int, n: int, x: Any, xdot: Any, y: Any, u: Any, where: str) -> np.ndarray:
    """Object ``ind``'s vertices at one point: calls ``get_object_vertices(verts, ind, x, xdot, y, u)`` with a
    preallocated (3, n) object array of zeros and returns it filled (or the (3, n)/(2, n) array the method
    returned instead).  ``where`` names the point in messages.  Raises :class:`ProblemError` when the method
    fails writing, returns another shape, or leaves ``verts`` all zero."""
    verts = np.zeros((3, n), dtype=object)
    try:
        returned = problem.get_object_vertices(verts, ind, x, xdot, y, u)
    except (IndexError, ValueError) as err:
        raise ProblemError(
            f"get_object_vertices(ind={ind}) at {where} failed writing into verts of shape (3, {n}) "
            f"(n_vertices[{ind}] = {n}): {err}"
        ) from None
    if returned is not None and returned is not verts:
        arr = np.asarray(returned, dtype=object)
        if arr.shape not in ((3, n), (2, n)):
            raise ProblemError(
                f"get_object_vertices(ind={ind}) at {where} returned an array of shape {arr.shape}; expected "
                f"(3, {n}) — or write into verts and return nothing"
            )
        if _all_zero(verts):
            verts = arr
    if _all_zero(verts):
        raise ProblemError(
            f"get_object_vertices(ind={ind}) at {where} left verts all zero: write the vertices into it "
            "(verts[:, k] = ...); assigning a new array to the name verts writes nothing"
        )
    return verts


def _all_zero(verts: np.ndarray) -> bool:
    return all(isinstance(e, (int, float)) and e == 0 for e in verts.flat)


# -- numbers handed to the front ends (OCP verbs, Resolver setters) ------------------------------------------
def is_number(value: Any) -> bool:
    """A real number, not a bool."""
    return isinstance(value, (int, float, np.number)) and not isinstance(value, (bool, np.bool_))


def finite_number(what: str, value: Any) -> float:
    """``value`` as a float; a non-number, NaN or ±inf raises :class:`ProblemError` naming ``what``."""
    if not is_number(value) or not np.isfinite(value):
        raise ProblemError(f"{what} = {_shown(value)} must be a finite number")
    return float(value)


def bound_number(what: str, value: Any, default: float) -> float:
    """A bound as a float: None means ``default`` (infinite); NaN and non-numbers are refused."""
    if value is None:
        return default
    if not is_number(value) or np.isnan(value):
        raise ProblemError(f"{what} = {_shown(value)} must be a number (±inf for none)")
    return float(value)


def _shown(value: Any) -> str:
    """``value`` for a message: numpy scalars as plain numbers (``nan``, not ``np.float64(nan)``)."""
    return repr(value.item()) if isinstance(value, np.generic) else repr(value)
