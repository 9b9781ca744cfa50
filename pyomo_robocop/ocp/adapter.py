"""The PyRoboCOP class protocol (spec §1) over an :class:`~pyomo_robocop.ocp.OCP`, and its free final time.

:class:`ProtocolAdapter` is what :meth:`OCP.problem` returns: the transcription, the checks and the solvers see
an ordinary problem class.  With a free final time (``OCP(T=..., tf=(lb, ub))``) the adapter states the
time-scaled problem on τ ∈ [0, 1]: t = t_f·τ, the parameter ``tf`` (last in ``p``) is t_f, every derivative
is dx/dτ = t_f·f(v) and the running cost is t_f·L(v) (the Radau/Gauss quadrature over τ).  A state's rate
bounds ``lb ≤ ẋ ≤ ub`` then become bounded slacks on f(v) (the physical rate).  :class:`FreeTimeTranscription`
turns a result of that problem back into physical time (the index ``time`` = t_f·τ, a column ``tau``,
physical derivatives).  A mode sequence of one mode (:func:`~pyomo_robocop.transcribe_modes`) is the class
protocol's own way to a free final time; it forces a side of every complementarity pair, so the OCP scales
here instead and keeps its pairs.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from numbers import Real
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd
import pyomo.environ as pe

from pyomo_robocop.model.grid import set_time_scale
from pyomo_robocop.model.symbolic import unwrap
from pyomo_robocop.model.transcription import Transcription
from pyomo_robocop.ocp.checks import FreeTime, guess_values
from pyomo_robocop.problem import ProblemError

if TYPE_CHECKING:
    from pyomo_robocop.ocp.verbs import OCP

FINAL_TIME = "tf"  # the name of a free final time in v, in Result.parameters and on a Resolver


class ProtocolAdapter:
    """The PyRoboCOP protocol (spec §1) over an :class:`OCP` (module docstring)."""

    def __init__(self, ocp: OCP):
        self.ocp = o = ocp
        self.free: FreeTime | None = o.free_tf
        # with a free final time a finite rate bound is a slack on the physical rate f(v) (module docstring)
        self.rate_slacks = [
            (i, f"rate#{s.name}", r)
            for i, (s, r) in enumerate(zip(o._states, o._rates))
            if self.free and _finite(r)
        ]
        self.algebraic = list(o._algebraic) + [_Slack(name, *r) for _, name, r in self.rate_slacks]
        self.n_d, self.n_a, self.n_u = len(o._states), len(self.algebraic), len(o._controls)
        self.n_p = len(o._params) + (self.free is not None)
        self.n_cc = len(o._pairs)
        rates = [(-np.inf, np.inf) if self.free else r for r in o._rates]
        self._lb, self._ub = (
            np.array(
                [getattr(s, side) for s in o._states]
                + [r[k] for r in rates]
                + [getattr(y, side) for y in self.algebraic]
                + [getattr(u, side) for u in o._controls],
                dtype=float,
            )
            for k, side in enumerate(("lb", "ub"))
        )

    # -- the time ---------------------------------------------------------------------------------------
    def _final_time(self, params) -> Any:
        return params[self.n_p - 1, 0] if self.free else float(self.ocp.times[-1])

    def node_times(self) -> np.ndarray:
        """The physical times of the nodes t_0 … t_T at the guess (t_f·τ with the guess of t_f)."""
        return self.ocp.times * (self.free.init if self.free else 1.0)

    def _namespace(self, t, x, y, u, params) -> _Values:
        o = self.ocp
        v = _Values(t=t * params[self.n_p - 1, 0], tf=params[self.n_p - 1, 0]) if self.free else _Values(t=t)
        for group, values in ((o._states, x), (self.algebraic, y), (o._controls, u)):
            for var, value in zip(group, values):
                setattr(v, var.name, value)
        for i, var in enumerate(o._params):
            setattr(v, var.name, params[i, 0])
        return v

    # -- data hooks -------------------------------------------------------------------------------------
    def get_info(self):
        return self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc, len(self.ocp.times) - 1, self.ocp.times, 0, 0

    def bounds(self, t):
        return self._lb, self._ub

    def bounds_finaltime(self):
        return [e[0] for e in self.ocp._end], [e[1] for e in self.ocp._end]

    def initialpoint(self, t):
        """The guess at node t (its element index): arrays over the nodes by entry, functions at t's time; an
        array over the points of one scheme is placed exactly by :meth:`OCP.transcribe` (here: interpolated)."""
        nodes = self.node_times()
        at = nodes[t : t + 1]

        def value(var):
            init = var.init
            if isinstance(init, np.ndarray) and init.size not in (1, len(nodes)):
                return float(np.interp(at[0], np.linspace(nodes[0], nodes[-1], init.size), init))
            return float(guess_values(f"{var.name}: init", init, at, nodes)[0])

        o = self.ocp
        return (
            [value(s) for s in o._states],
            np.zeros(self.n_d),
            [value(y) for y in self.algebraic],
            [value(u) for u in o._controls],
        )

    def initialcondition(self):
        return list(self.ocp._start)

    def bounds_params(self):
        lb, ub = [p.lb for p in self.ocp._params], [p.ub for p in self.ocp._params]
        if self.free:
            lb, ub = lb + [self.free.lb], ub + [self.free.ub]
        return lb, ub

    def initialpoint_params(self):
        return [p.init for p in self.ocp._params] + ([self.free.init] if self.free else [])

    def get_complementarity_info(self):
        names = [y.name for y in self.algebraic]
        first = [names.index(a) for a, _ in self.ocp._pairs]
        second = [names.index(b) for _, b in self.ocp._pairs]
        return first, [0] * self.n_cc, second, [0] * self.n_cc

    # -- functions --------------------------------------------------------------------------------------
    def objective(self, t, x, xdot, y, u, params):
        v = self._namespace(t, x, y, u, params)
        density = sum((_evaluate(L, v, "add_objective(running=...)") for L in self.ocp._running), 0.0)
        return params[self.n_p - 1, 0] * density if self.free else density

    def objective_mayer(self, x0, xf, params):
        tf = self._final_time(params)
        v = _Values(t=tf, tf=tf) if self.free else _Values(t=tf)
        for i, s in enumerate(self.ocp._states):
            setattr(v, s.name, xf[i, 0])
        for i, p in enumerate(self.ocp._params):
            setattr(v, p.name, params[i, 0])
        return sum((_evaluate(M, v, "add_objective(terminal=...)") for M in self.ocp._terminal), 0.0)

    def constraint(self, c, t, x, xdot, y, u, params):
        o = self.ocp
        v = self._namespace(t, x, y, u, params)
        rates = [_evaluate(o._dynamics[s.name], v, f"set_der({s.name!r}, ...)") for s in o._states]
        for i, rate in enumerate(rates):
            c[i] = xdot[i] - (params[self.n_p - 1, 0] * rate if self.free else rate)
        for j, (label, g, slack) in enumerate(o._equations):
            value = _evaluate(g, v, label)
            if isinstance(value, Real):
                raise ProblemError(f"{label}: g(v) is the constant {value}; it must depend on the variables")
            c[self.n_d + j] = value if slack is None else value - getattr(v, slack)
        for j, (i, slack, _) in enumerate(self.rate_slacks, start=self.n_d + len(o._equations)):
            c[j] = rates[i] - getattr(v, slack)

    def get_names(self) -> dict[str, list[str]]:
        """The names given to :class:`OCP` (the optional ``get_names`` hook of :mod:`pyomo_robocop.problem`)."""
        o = self.ocp
        return {
            "x": [s.name for s in o._states],
            "y": [y.name for y in self.algebraic],
            "u": [u.name for u in o._controls],
            "p": [p.name for p in o._params] + ([FINAL_TIME] if self.free else []),
            "slacks": list(o._slacks) + [name for _, name, _ in self.rate_slacks],
        }


@dataclass
class _Slack:
    name: str
    lb: float
    ub: float
    init: float = 0.0


def _finite(pair: tuple[float, float]) -> bool:
    return bool(np.isfinite(pair[0]) or np.isfinite(pair[1]))


@dataclass
class FreeTimeTranscription(Transcription):
    """A :class:`Transcription` of a time-scaled OCP (τ ∈ [0, 1]); ``block.p[final_time_index]`` is t_f."""

    final_time_index: int = 0

    def __post_init__(self) -> None:
        set_time_scale(self.block, self.final_time_var)  # read by robocop.fesd: its lengths are fractions of τ

    @property
    def final_time_var(self) -> Any:
        return self.block.p[self.final_time_index]

    def time_scale(self) -> float:
        """t_f at the model's current point: physical time = t_f·τ, physical rate = (dx/dτ)/t_f."""
        return float(pe.value(self.final_time_var))

    def annotate(self, result: Any) -> Any:
        """``result`` (of this transcription) in physical time: every frame's index ``time`` = t_f·τ with the
        column ``tau`` first, derivatives as physical rates dx/dt; ``info["tf"]`` the final time."""
        tf = float(result.parameters[FINAL_TIME])
        # the trajectories, the pairs' frame (where the Result has one) and the package's slacks
        frames = [getattr(result, name, None) for name in ("states", "derivatives", "algebraic", "controls")]
        frames += [getattr(result, "complementarity", None), result.info.get("slacks")]
        for df in frames:
            if isinstance(df, pd.DataFrame):
                tau = df.index.to_numpy(dtype=float)
                df.insert(0, "tau", tau)
                df.index = pd.Index(tf * tau, name="time", dtype=float)
        rates = [f"d{n}" for n in result.names.get("x", [])]
        result.derivatives[rates] = result.derivatives[rates] / tf
        result.info["tf"] = tf
        return result


class _Values:
    """The namespace ``v`` handed to the user's functions: one attribute per declared variable, ``t`` (the
    physical time) and, with a free final time, ``tf`` (its decision variable)."""

    def __init__(self, **values: Any):
        self.__dict__.update(values)

    def __getattr__(self, name: str) -> Any:
        known = ", ".join(k for k in self.__dict__ if k.isidentifier())
        raise _UnknownName(f"v.{name} is not a declared variable (declared here: {known})")


class _UnknownName(ProblemError, AttributeError):
    """``v.name`` of an undeclared name (an AttributeError too, so ``hasattr(v, ...)`` keeps working)."""


def _evaluate(fn: Callable, v: _Values, what: str) -> Any:
    """fn(v), with the user's mistakes reported against ``what`` (the verb that gave fn)."""
    try:
        value = fn(v)
    except _UnknownName as err:
        raise ProblemError(f"{what}: {err}") from None
    except TypeError as err:  # e.g. a decision variable in an `if`: Sym says so
        raise ProblemError(f"{what}: {err}") from err
    except ProblemError:
        raise
    except Exception as err:
        raise ProblemError(f"{what} raised {type(err).__name__}: {err}") from err
    if value is None:
        raise ProblemError(f"{what} returned None; it must return an expression of v (a missing `return`?)")
    return unwrap(value, what)
