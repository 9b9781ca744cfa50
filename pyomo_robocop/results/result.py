"""Solution of an optimal-control problem: trajectories as pandas DataFrames, status, timing, plot, disk IO."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from itertools import chain
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyomo.environ as pe

from pyomo_robocop._pyomo_compat import var_values
from pyomo_robocop.results.codec import decode, encode
from pyomo_robocop.results.complementarity import pair_layout, pairs_table, plot_complementarity
from pyomo_robocop.results.figures import finish, pyplot


@dataclass
class Result:
    """What a solve produced.

    ``status``   ``"optimal"`` only when Ipopt converged (and, for MPCCs, the complementarity residual is
                 within tolerance); otherwise the failing reason (``max_iterations``, ``acceptable``,
                 ``infeasible``, ``failed``, ``error``, ``time_limit``); ``message`` says more.
    ``objective`` final objective value; ``iterations`` Ipopt iterations (summed over solves).
    ``states``   DataFrame indexed by time, one column per state at every discretisation point, plus the
                 columns ``element`` and ``point`` (index inside the element, 0 = its left boundary).
    ``derivatives``, ``algebraic``, ``controls``  DataFrames at the collocation points, with the same
                 ``element``/``point`` columns.
    ``parameters`` Series; ``timing`` seconds by phase (build, discretise, solve_total, …).
    ``names``    the variables' names, ``{"x": [...], "y": [...], "u": [...]}``: those given to
                 :class:`~pyomo_robocop.OCP` or by a class's ``get_names()`` (:mod:`pyomo_robocop.problem`),
                 else ``x0 …``, ``y0 …``, ``u0 …`` (parameters ``p0 …``); derivative columns are ``"d" + name``.
                 Slacks the package added for path inequalities are in ``info["slacks"]``, not ``algebraic``.
    (A solved model's result takes its values at the solve and makes these tables when first read.)
    ``complementarity`` for problems with pairs, one row per pair and collocation point (index ``time``):
                 ``pair`` (``"a ⊥ b"`` in the names above), the sides ``a`` and ``b`` measured from their bounds,
                 ``product``, ``min``, ``element``, ``point`` (:mod:`pyomo_robocop.results.complementarity`);
                 None without pairs.  :meth:`plot_complementarity` draws it.
    """

    status: str
    message: str
    objective: float | None
    iterations: int | None
    states: pd.DataFrame
    derivatives: pd.DataFrame
    algebraic: pd.DataFrame
    controls: pd.DataFrame
    parameters: pd.Series
    timing: dict[str, float] = field(default_factory=dict)
    info: dict[str, Any] = field(default_factory=dict)
    names: dict[str, list[str]] = field(default_factory=dict)
    complementarity: pd.DataFrame | None = None

    def __getattribute__(self, name: str) -> Any:
        value = object.__getattribute__(self, name)
        if value.__class__ is Deferred:  # made on first reading, then kept
            value = value.value()
            object.__setattr__(self, name, value)
        return value

    def __getstate__(self) -> dict[str, Any]:
        return {name: getattr(self, name) for name in self.__dataclass_fields__}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)

    @property
    def success(self) -> bool:
        return self.status == "optimal"

    @property
    def final_state(self) -> np.ndarray:
        """State at the final time, shape (n_d,)."""
        return self.states[self._columns("x", self.states)].iloc[-1].to_numpy(dtype=float)

    def _columns(self, key: str, df: pd.DataFrame) -> list[str]:
        """The columns of variable kind ``key`` (``x``, ``u``) in ``df``; by pattern for results without names."""
        if key in self.names:
            return list(self.names[key])
        return list(df.filter(regex=rf"^{key}\d+$").columns)

    def summary(self) -> str:
        """A few lines: status, objective, iterations, final state, time split."""
        times = ", ".join(f"{k} {v:.3f} s" for k, v in self.timing.items())
        obj = "n/a" if self.objective is None else f"{self.objective:.10g}"
        return (
            f"status: {self.status} ({self.message})\nobjective: {obj}   iterations: {self.iterations}\n"
            f"final state: {np.array2string(self.final_state, precision=8)}\ntime: {times}"
        )

    # construction ---------------------------------------------------------------------------------------
    @classmethod
    def from_transcription(
        cls,
        tr: Any,
        status: str,
        message: str,
        objective: float | None,
        iterations: int | None,
        timing: dict[str, float],
        info: dict[str, Any] | None = None,
        read: Any = None,
    ) -> Result:
        """Read the trajectories out of a solved :class:`~pyomo_robocop.model.transcription.Transcription`.

        The values are taken now (the model may be solved again later); the DataFrames are made from them the
        first time they are read (:class:`Deferred`), so a re-solve whose caller reads one control pays for
        neither pandas nor the frames it does not read.  ``read``: a function giving the values of a list of
        variables, when they are not the model's (a solve that kept its point out of the model)."""
        b, s = tr.block, tr.sizes
        names = getattr(tr.data, "names", None) or {k: [f"{k}{i}" for i in range(n)] for k, n in _sizes(s)}
        layout = _layout(tr)
        values = {kind: _values(columns, width, read) for kind, (columns, width) in layout["columns"].items()}
        if read is None:
            params = np.array([pe.value(b.p[i]) for i in range(s.n_p)], dtype=float)
        else:
            params = np.array(read([b.p[i] for i in range(s.n_p)]), dtype=float)
        at_colloc = layout["at_colloc"]
        algebraic = Deferred(_frame, values["y"], at_colloc, names["y"])
        info = dict(info or {})
        slacks = list(names.get("slacks", []))
        if slacks:
            # the package's own slacks of path inequalities are not the user's algebraic variables
            frame = algebraic.value()
            info["slacks"] = frame[[*slacks, "element", "point"]].copy()
            algebraic = frame.drop(columns=slacks)
        pairs = layout["pairs"]
        return cls(
            status,
            message,
            objective,
            iterations,
            Deferred(_frame, values["x"], layout["at_points"], names["x"]),
            Deferred(_frame, values["dx"], at_colloc, [f"d{n}" for n in names["x"]]),
            algebraic,
            Deferred(_frame, values["u"], at_colloc, names["u"]),
            Deferred(pd.Series, params, index=names["p"], dtype=float),
            dict(timing),
            info,
            {key: list(names[key]) for key in ("x", "y", "u")},
            Deferred(pairs_table, pairs, names, values["y"]) if pairs is not None else None,
        )

    @classmethod
    def from_model(cls, model: Any, time: Any = None, outcome: Any = None, controls: Any = ()) -> Result:
        """A Result read from any solved pyomo.dae model (:mod:`pyomo_robocop.results.from_model`)."""
        from pyomo_robocop.results.from_model import result_from_model

        return result_from_model(cls, model, time, outcome, controls)

    # plotting -------------------------------------------------------------------------------------------
    def plot(self, path: str | Path | None = None, title: str | None = None):
        """Draw states and controls against time; save to ``path`` (PNG) when given. Returns the figure."""
        plt = pyplot(path)
        xs = self.states[self._columns("x", self.states)]
        us = self.controls[self._columns("u", self.controls)]
        fig, axes = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
        for col in xs:
            axes[0].plot(xs.index, xs[col], label=col)
        for col in us:
            axes[1].step(us.index, us[col], where="pre", label=col)
        axes[0].set_ylabel("states")
        axes[1].set_ylabel("controls")
        axes[1].set_xlabel("time")
        for ax in axes:
            ax.grid(True, alpha=0.3)
            ax.legend(loc="best", fontsize="small", ncol=max(1, (len(xs.columns) + 5) // 6))
        obj = "" if self.objective is None else f"J = {self.objective:.8g}"
        return finish(fig, path, f"{title + ': ' if title else ''}{self.status}  {obj}")

    def plot_complementarity(self, path: str | Path | None = None, title: str | None = None):
        """Draw each pair's two sides and their product against time (PNG at ``path`` when given)."""
        return plot_complementarity(self.complementarity, path, title)

    # disk -----------------------------------------------------------------------------------------------
    FRAMES = ("states", "derivatives", "algebraic", "controls")

    def save(self, path: str | Path) -> Path:
        """Write the result as one strict JSON file and return its path.

        Floats round-trip exactly; NaN and ±inf, DataFrames (``info["trace"]``), dataclasses and objects with a
        ``to_dict()`` method (the MPCC loop's record) are encoded as :mod:`pyomo_robocop.results.codec` says.
        Raises :class:`~pyomo_robocop.results.codec.ResultEncodingError` naming an entry it cannot write."""
        path = Path(path)
        payload = {
            "status": self.status,
            "message": self.message,
            "objective": self.objective,
            "iterations": self.iterations,
            "timing": self.timing,
            "info": self.info,
            "parameters": self.parameters,
            "names": self.names,
            **{name: getattr(self, name) for name in self.FRAMES},
            "complementarity": self.complementarity,
        }
        text = json.dumps({k: encode(v, k) for k, v in payload.items()}, allow_nan=False)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
        return path

    @classmethod
    def load(cls, path: str | Path) -> Result:
        """Read a result written by :meth:`save` (``info`` objects come back as dicts of their fields)."""
        payload = json.loads(Path(path).read_text())
        frames = {name: _read_frame(payload[name]) for name in cls.FRAMES}
        parameters = decode(payload["parameters"])
        if not isinstance(parameters, pd.Series):  # files written before the codec: a plain {name: value}
            parameters = pd.Series(parameters, dtype=float)
        return cls(
            decode(payload["status"]),
            decode(payload["message"]),
            decode(payload["objective"]),
            decode(payload["iterations"]),
            parameters=parameters,
            timing=decode(payload["timing"]),
            info=decode(payload["info"]),
            names=decode(payload.get("names", {})),
            complementarity=decode(payload.get("complementarity")),
            **frames,
        )


class Deferred:
    """A value made when first read: ``function(*args, **kwargs)`` (the arguments hold numbers, not the model)."""

    __slots__ = ("function", "args", "kwargs")

    def __init__(self, function: Any, *args: Any, **kwargs: Any):
        self.function, self.args, self.kwargs = function, args, kwargs

    def value(self) -> Any:
        return self.function(*self.args, **self.kwargs)


def _layout(tr: Any) -> dict[str, Any]:
    """Where a transcription's trajectories are: per kind (``x`` at ``tr.points``; ``dx``, ``y``, ``u`` at the
    collocation points) its variables point by point and their number per point; the points' places
    (:func:`_places`) and the pairs' :func:`~pyomo_robocop.results.complementarity.pair_layout`.  Made once per
    transcription (its points and components never change; a re-solve makes a result at every solve)."""
    layout = tr.__dict__.get("_result_layout")
    if layout is None:
        s, colloc = tr.sizes, tr.collocation_points
        parts = [tr.point_vars(pt) for pt in colloc]
        layout = {
            "columns": {
                "x": ([tr.state_vars(pt) for pt in tr.points], s.n_d),
                "dx": ([p[1] for p in parts], s.n_d),
                "y": ([p[2] for p in parts], s.n_a),
                "u": ([p[3] for p in parts], s.n_u),
            },
            "at_points": _places(tr.points, [pt.time for pt in tr.points]),
            "at_colloc": _places(colloc, [tr.collocation_time(pt) for pt in colloc]),
            "pairs": pair_layout(tr),
        }
        tr.__dict__["_result_layout"] = layout
    return layout


def _values(columns: list[list], width: int, read: Any = None) -> np.ndarray:
    """The values of ``columns`` (one list of variables or expressions per point) as a (points, width) array,
    NaN where a value is unset or undefined; ``read`` gives a list's values instead of the model."""
    items = list(chain.from_iterable(columns))
    flat = var_values(items) if read is None else read(items)
    if flat is None:
        flat = [_value(v) for v in items]
    return np.array(flat, dtype=float).reshape(len(columns), width)


def _places(points: list, times: list[float]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(time, element, point) of each point: the index and the two integer columns of a trajectory frame."""
    return (
        np.asarray(times, dtype=float),
        np.array([pt.element for pt in points], dtype=np.int64),
        np.array([pt.k for pt in points], dtype=np.int64),
    )


def _frame(
    values: np.ndarray, places: tuple[np.ndarray, np.ndarray, np.ndarray], labels: list[str]
) -> pd.DataFrame:
    """A trajectory frame: one column per label, then ``element`` and ``point``, indexed by ``time``."""
    times, element, point = places
    data = {label: values[:, j] for j, label in enumerate(labels)}
    data["element"], data["point"] = element, point
    return pd.DataFrame(data, index=pd.Index(times, name="time"))


def _value(v: Any) -> float | None:
    """A variable's value as it stands (None when unset), an expression's evaluated (None if undefined)."""
    if getattr(v, "is_variable_type", None) is not None and v.is_variable_type():
        return v.value
    return pe.value(v, exception=False)


def _sizes(s: Any) -> list[tuple[str, int]]:
    return [("x", s.n_d), ("y", s.n_a), ("u", s.n_u), ("p", s.n_p)]


def _read_frame(part: dict) -> pd.DataFrame:
    if "$frame" in part:
        return decode(part)
    # files written before the codec: index, columns, data rows
    df = pd.DataFrame(
        part["data"], index=pd.Index(part["index"], name="time", dtype=float), columns=part["columns"]
    )
    for col in df.columns:
        df[col] = df[col].astype(int if col in ("element", "point", "mode") else float)
    return df
