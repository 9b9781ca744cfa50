"""Trained models as Pyomo expressions: a Gaussian-process posterior mean and a dense neural network.

The expressions are ordinary Pyomo algebra, so the ``.nl`` file carries them and the ASL differentiates
them exactly (first and second derivatives) — no external function, no finite differences.

**Gaussian process** (:class:`GaussianProcess`): the posterior mean with an RBF/ARD kernel,

    z = (x - input_shift) / input_scale
    m(x) = output_shift + output_scale · signal · Σ_i α_i exp(-½ Σ_j ((X_ij - z_j) / ℓ_j)²)

Written per training point that is N·d squared differences.  We expand the square instead:
``-½|X_i/ℓ - z/ℓ|² = b_i + Σ_j a_ij w_j - S`` with ``w = z/ℓ``, ``a_ij = X_ij/ℓ_j``, ``b_i = -½|a_i|²``,
``S = ½|w|²``, and fold ``log|α_i|`` into ``b_i``.  ``w`` and ``S`` are *named* expressions (written once
as defined variables of the ``.nl`` file, not N times), so each kernel term is one ``exp`` of a d-term
linear form: about d + 3 nodes per training point.  The exponent is the exact kernel exponent (≤ 0), so
nothing overflows far from the data.

**Dense network** (:class:`DenseNetwork`): layers ``h ← act(W h + b)`` with ``tanh``, ``sigmoid``
(written ``½(1 + tanh(z/2))``, stable for any z), ``softplus`` (``log(1 + exp z)``), ``linear`` and
``relu``.  ReLU is not smooth; it is written exactly as the complementarity pair
``0 ≤ y ⊥ y - z ≥ 0`` (so y = max(z, 0)) on auxiliary variables, declared as a pyomo.mpec
``Complementarity`` that ``robocop.complementarity`` relaxes and :func:`~pyomo_robocop.solve_mpcc` solves.

Three ways to use them:

* :func:`gp_expression`, :func:`network_expressions` — expressions of given input expressions (Pyomo
  expressions, variables, numbers or the :class:`~pyomo_robocop.model.symbolic.Sym` objects a user class
  receives in ``constraint``/``objective``; Sym in → Sym out).  Smooth networks only.
* :func:`gp_block`, :func:`network_block` — a Pyomo ``Block`` for any model (``m.f = gp_block(gp, [m.x,
  m.y])``, then use ``m.f.output``); the network block holds the ReLU variables and pairs.
* :func:`network_residuals` — ReLU networks inside a user class: the ReLU outputs and slacks are the
  class's algebraic variables y, the function returns the outputs and the residual rows to write into
  ``c``; :meth:`DenseNetwork.complementarity_info` gives the pairs for ``get_complementarity_info``.

Each model also evaluates itself in numpy (:meth:`GaussianProcess.predict`, :meth:`DenseNetwork.forward`)
and saves/loads as ``.npz``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pyomo.environ as pe
from pyomo.core.base.expression import ScalarExpression
from pyomo.core.expr import NegationExpression, ProductExpression, SumExpression, UnaryFunctionExpression
from pyomo.mpec import Complementarity, complements

from pyomo_robocop.model.symbolic import Sym, _raw

ACTIVATIONS = ("tanh", "sigmoid", "softplus", "relu", "linear")
SMOOTH = ("tanh", "sigmoid", "softplus", "linear")


# -- validation -------------------------------------------------------------------------------------------
def _array(value: Any, name: str, ndim: int, shape: tuple | None = None) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be numeric, got {type(value).__name__}") from None
    if arr.ndim != ndim:
        raise ValueError(f"{name} must be a {ndim}-D array, got shape {arr.shape}")
    if shape is not None and arr.shape != shape:
        raise ValueError(f"{name} has shape {arr.shape}, expected {shape}")
    if not np.isfinite(arr).all():
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise ValueError(
            f"{name} holds a non-finite value ({arr[tuple(bad)]}) at index {tuple(int(i) for i in bad)}"
        )
    return arr


def _vector(value: Any, name: str, d: int, default: float) -> np.ndarray:
    if value is None:
        return np.full(d, default)
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(d, float(arr))
    return _array(arr, name, 1, (d,))


def _positive(arr: np.ndarray, name: str) -> None:
    if (arr <= 0).any():
        i = int(np.flatnonzero(arr <= 0)[0])
        raise ValueError(f"{name}[{i}] = {arr[i]} must be > 0")


def _scalar(value: Any, name: str, positive: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} = {v} must be finite")
    if positive and v <= 0:
        raise ValueError(f"{name} = {v} must be > 0")
    return v


# -- inputs -----------------------------------------------------------------------------------------------
def _inputs(inputs: Any, d: int, what: str) -> tuple[list, bool]:
    """Raw Pyomo expressions/numbers of ``inputs`` and whether any was a Sym (then results are Sym)."""
    if isinstance(inputs, np.ndarray):
        items = list(inputs.reshape(-1))
    elif isinstance(inputs, (list, tuple)):
        items = list(inputs)
    elif hasattr(inputs, "is_indexed") and inputs.is_indexed():
        items = list(inputs.values())
    else:
        items = [inputs]
    if len(items) != d:
        raise ValueError(f"{what} takes {d} inputs, got {len(items)}")
    symbolic = any(isinstance(v, Sym) for v in items)
    return [_raw(v) for v in items], symbolic


def _named(expr: Any) -> ScalarExpression:
    """A named expression outside any block: the .nl writer emits it once, as a defined variable."""
    e = ScalarExpression(expr=expr)
    e.construct()
    return e


# -- Gaussian process ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class GaussianProcess:
    """Posterior mean of a GP with RBF/ARD kernel (module docstring).

    ``X`` (N, d) training inputs in the scaled input space z; ``alpha`` (N,) weights (K + σ_n² I)⁻¹ y;
    ``lengthscales`` (d,) > 0; ``signal`` the kernel prefactor k(z, z) (σ_f² in the usual notation);
    ``input_shift``/``input_scale`` (d,) map a raw input x to z = (x - shift)/scale; the mean is
    ``output_shift + output_scale · Σ α_i k(X_i, z)``.
    """

    X: np.ndarray
    alpha: np.ndarray
    lengthscales: np.ndarray
    signal: float = 1.0
    input_shift: np.ndarray | None = None
    input_scale: np.ndarray | None = None
    output_scale: float = 1.0
    output_shift: float = 0.0

    def __post_init__(self) -> None:
        X = _array(self.X, "GaussianProcess X (training inputs)", 2)
        N, d = X.shape
        if N == 0 or d == 0:
            raise ValueError(f"GaussianProcess X has shape {X.shape}; it needs at least one point and one input")
        alpha = np.asarray(self.alpha, dtype=float).reshape(-1) if np.ndim(self.alpha) == 2 else self.alpha
        alpha = _array(alpha, "GaussianProcess alpha", 1)
        if alpha.shape != (N,):
            raise ValueError(f"GaussianProcess alpha has {alpha.size} entries but X has N = {N} rows")
        ell = _array(np.atleast_1d(np.asarray(self.lengthscales, dtype=float)), "GaussianProcess lengthscales", 1)
        if ell.size == 1 and d > 1:
            ell = np.full(d, ell[0])
        if ell.shape != (d,):
            raise ValueError(f"GaussianProcess lengthscales has {ell.size} entries but X has d = {d} columns")
        _positive(ell, "GaussianProcess lengthscales")
        scale = _vector(self.input_scale, "GaussianProcess input_scale", d, 1.0)
        _positive(scale, "GaussianProcess input_scale")
        object.__setattr__(self, "X", X)
        object.__setattr__(self, "alpha", alpha)
        object.__setattr__(self, "lengthscales", ell)
        object.__setattr__(self, "signal", _scalar(self.signal, "GaussianProcess signal", positive=True))
        object.__setattr__(self, "input_shift", _vector(self.input_shift, "GaussianProcess input_shift", d, 0.0))
        object.__setattr__(self, "input_scale", scale)
        object.__setattr__(self, "output_scale", _scalar(self.output_scale, "GaussianProcess output_scale"))
        object.__setattr__(self, "output_shift", _scalar(self.output_shift, "GaussianProcess output_shift"))

    @property
    def n_points(self) -> int:
        return self.X.shape[0]

    @property
    def n_inputs(self) -> int:
        return self.X.shape[1]

    # numpy ---------------------------------------------------------------------------------------------
    def predict(self, x: Any) -> np.ndarray | float:
        """Posterior mean at raw inputs ``x`` (shape (d,) → float, (M, d) → (M,))."""
        x = np.asarray(x, dtype=float)
        single = x.ndim == 1
        z = (np.atleast_2d(x) - self.input_shift) / self.input_scale
        if z.shape[1] != self.n_inputs:
            raise ValueError(f"predict: inputs have {z.shape[1]} columns, the GP takes {self.n_inputs}")
        a = self.X / self.lengthscales
        w = z / self.lengthscales
        sq = (a**2).sum(1)[None, :] - 2 * w @ a.T + (w**2).sum(1)[:, None]
        mean = self.output_shift + self.output_scale * self.signal * (
            np.exp(-0.5 * np.maximum(sq, 0)) @ self.alpha
        )
        return float(mean[0]) if single else mean

    @classmethod
    def fit(
        cls,
        Z: Any,
        y: Any,
        lengthscales: Any,
        signal: float,
        noise: float,
        *,
        input_shift: Any = None,
        input_scale: Any = None,
        output_scale: float = 1.0,
        output_shift: float = 0.0,
    ) -> GaussianProcess:
        """Posterior-mean GP for given hyperparameters: α = (K + noise·I)⁻¹ (y - shift)/scale.

        ``Z`` (N, d) training inputs already scaled (z), ``y`` (N,) raw targets, ``noise`` the noise variance
        σ_n² (> 0).  Hyperparameter search is left to the caller.
        """
        Z = _array(Z, "fit Z", 2)
        y = _array(np.asarray(y, dtype=float).reshape(-1), "fit y", 1, (Z.shape[0],))
        noise = _scalar(noise, "fit noise", positive=True)
        gp = cls(
            Z, np.zeros(Z.shape[0]), lengthscales, signal, input_shift, input_scale, output_scale, output_shift
        )
        K = gp.kernel(Z, Z) + noise * np.eye(Z.shape[0])
        L = np.linalg.cholesky(K)
        target = (y - gp.output_shift) / gp.output_scale
        alpha = np.linalg.solve(L.T, np.linalg.solve(L, target))  # mean = k*ᵀ α, k* = signal·exp(…)
        return cls(Z, alpha, gp.lengthscales, gp.signal, input_shift, input_scale, output_scale, output_shift)

    def kernel(self, Z1: np.ndarray, Z2: np.ndarray) -> np.ndarray:
        """signal · exp(-½ Σ ((z1 - z2)/ℓ)²) between scaled inputs (M1, d) and (M2, d)."""
        a, b = np.atleast_2d(Z1) / self.lengthscales, np.atleast_2d(Z2) / self.lengthscales
        sq = (a**2).sum(1)[:, None] - 2 * a @ b.T + (b**2).sum(1)[None, :]
        return self.signal * np.exp(-0.5 * np.maximum(sq, 0))

    # save / load ---------------------------------------------------------------------------------------
    def save(self, path: str | Path, dtype: Any = np.float64, **extra: Any) -> None:
        """Write an ``.npz`` (``dtype=np.float32`` halves it; the loaded model is then exactly that one)."""
        np.savez_compressed(
            path,
            kind="gp",
            X=self.X.astype(dtype),
            alpha=self.alpha.astype(dtype),
            lengthscales=self.lengthscales,
            signal=self.signal,
            input_shift=self.input_shift,
            input_scale=self.input_scale,
            output_scale=self.output_scale,
            output_shift=self.output_shift,
            **extra,
        )

    @classmethod
    def load(cls, path: str | Path) -> GaussianProcess:
        with np.load(path) as f:
            if str(f.get("kind", "gp")) != "gp":
                raise ValueError(f"{path} holds a {f['kind']}, not a Gaussian process")
            return cls(
                f["X"].astype(float),
                f["alpha"].astype(float),
                f["lengthscales"],
                float(f["signal"]),
                f["input_shift"],
                f["input_scale"],
                float(f["output_scale"]),
                float(f["output_shift"]),
            )


def _gp_tables(gp: GaussianProcess) -> tuple[list, list, list]:
    """Per-point exponent constants b_i + log|α_i|, coefficients a_i, signs (zero weights dropped)."""
    keep = gp.alpha != 0
    a = gp.X[keep] / gp.lengthscales
    alpha = gp.alpha[keep]
    b = -0.5 * (a**2).sum(1) + np.log(np.abs(alpha))
    return b.tolist(), a.tolist(), np.sign(alpha).tolist()


def _gp_sum(gp: GaussianProcess, w: list, S: Any) -> Any:
    """Σ_i α_i exp(-½|a_i - w|²) as one SumExpression over exp terms (w, S named expressions or Vars)."""
    b, a, sign = _gp_tables(gp)
    minus_S = NegationExpression((S,))
    pos, neg = [], []
    for bi, ai, si in zip(b, a, sign):
        arg = SumExpression([bi, *[ProductExpression((aij, wj)) for aij, wj in zip(ai, w)], minus_S])
        (pos if si > 0 else neg).append(UnaryFunctionExpression((arg,), "exp", math.exp))
    total = SumExpression(pos) if pos else 0.0
    if neg:
        total = total - SumExpression(neg)
    return total


def gp_expression(gp: GaussianProcess, inputs: Any) -> Any:
    """Posterior mean of ``gp`` at ``inputs`` (d Pyomo expressions/variables/numbers or Sym) as a named
    Pyomo expression; a :class:`Sym` when any input is one (for user-class code)."""
    raw, symbolic = _inputs(inputs, gp.n_inputs, "GaussianProcess")
    # w_j = z_j / ℓ_j and S = ½|w|²: named, so the .nl file holds them once, not once per training point
    w = [
        _named((x - s) * (1.0 / (c * ell)))
        for x, s, c, ell in zip(raw, gp.input_shift, gp.input_scale, gp.lengthscales)
    ]
    S = _named(0.5 * sum(wj**2 for wj in w))
    mean = _named(gp.output_shift + (gp.output_scale * gp.signal) * _gp_sum(gp, w, S))
    return Sym(mean) if symbolic else mean


def gp_block(gp: GaussianProcess, inputs: Any) -> pe.Block:
    """A Block computing the posterior mean of ``gp`` at ``inputs`` (d expressions of the model it is
    attached to): Vars ``w[j]`` = scaled inputs / ℓ_j with rows ``w_def``, Expression ``output``."""
    raw, _ = _inputs(inputs, gp.n_inputs, "GaussianProcess")
    b = pe.Block(concrete=True)
    d = gp.n_inputs
    b.w = pe.Var(range(d))
    coef = 1.0 / (gp.input_scale * gp.lengthscales)
    for j in range(d):
        v = pe.value(raw[j], exception=False)
        if v is not None:
            b.w[j].set_value(float((v - gp.input_shift[j]) * coef[j]))
    b.w_def = pe.Constraint(
        range(d), rule=lambda blk, j: blk.w[j] == (raw[j] - gp.input_shift[j]) * float(coef[j])
    )
    b.half_sq = pe.Expression(expr=0.5 * sum(b.w[j] ** 2 for j in range(d)))
    w = [b.w[j] for j in range(d)]
    b.output = pe.Expression(expr=gp.output_shift + (gp.output_scale * gp.signal) * _gp_sum(gp, w, b.half_sq))
    return b


# -- dense network ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class DenseNetwork:
    """A dense feed-forward network ``h ← act_l(W_l h + b_l)``.

    ``weights`` list of (n_out, n_in) arrays, ``biases`` list of (n_out,) arrays, ``activations`` one name
    per layer from :data:`ACTIVATIONS` (a single name applies to all hidden layers, the last layer linear);
    raw input x is scaled z = (x - input_shift)/input_scale, the output is output_shift + output_scale·h.
    """

    weights: Sequence[np.ndarray]
    biases: Sequence[np.ndarray]
    activations: Sequence[str] | str = "tanh"
    input_shift: np.ndarray | None = None
    input_scale: np.ndarray | None = None
    output_shift: np.ndarray | None = None
    output_scale: np.ndarray | None = None

    def __post_init__(self) -> None:
        if len(self.weights) == 0:
            raise ValueError("DenseNetwork needs at least one layer (weights is empty)")
        if len(self.biases) != len(self.weights):
            raise ValueError(
                f"DenseNetwork has {len(self.weights)} weight matrices but {len(self.biases)} bias vectors"
            )
        Ws, bs = [], []
        for i, (W, bias) in enumerate(zip(self.weights, self.biases)):
            W = _array(W, f"DenseNetwork weights[{i}]", 2)
            bias = _array(np.asarray(bias, dtype=float).reshape(-1), f"DenseNetwork biases[{i}]", 1)
            if i > 0 and W.shape[1] != Ws[-1].shape[0]:
                raise ValueError(
                    f"DenseNetwork weights[{i}] has shape {W.shape}: it takes {W.shape[1]} inputs but layer "
                    f"{i - 1} has {Ws[-1].shape[0]} outputs (weights are (n_out, n_in))"
                )
            if bias.shape[0] != W.shape[0]:
                raise ValueError(
                    f"DenseNetwork biases[{i}] has {bias.shape[0]} entries, weights[{i}] has {W.shape[0]} rows"
                )
            Ws.append(W)
            bs.append(bias)
        acts = self.activations
        if isinstance(acts, str):
            acts = [acts] * (len(Ws) - 1) + ["linear"]
        acts = list(acts)
        if len(acts) != len(Ws):
            raise ValueError(f"DenseNetwork has {len(Ws)} layers but {len(acts)} activations")
        for i, act in enumerate(acts):
            if act not in ACTIVATIONS:
                raise ValueError(f"DenseNetwork activations[{i}] = {act!r} is not one of {', '.join(ACTIVATIONS)}")
        n_in, n_out = Ws[0].shape[1], Ws[-1].shape[0]
        scale = _vector(self.input_scale, "DenseNetwork input_scale", n_in, 1.0)
        _positive(scale, "DenseNetwork input_scale")
        object.__setattr__(self, "weights", tuple(Ws))
        object.__setattr__(self, "biases", tuple(bs))
        object.__setattr__(self, "activations", tuple(acts))
        object.__setattr__(self, "input_shift", _vector(self.input_shift, "DenseNetwork input_shift", n_in, 0.0))
        object.__setattr__(self, "input_scale", scale)
        object.__setattr__(
            self, "output_shift", _vector(self.output_shift, "DenseNetwork output_shift", n_out, 0.0)
        )
        object.__setattr__(
            self, "output_scale", _vector(self.output_scale, "DenseNetwork output_scale", n_out, 1.0)
        )

    @property
    def n_inputs(self) -> int:
        return self.weights[0].shape[1]

    @property
    def n_outputs(self) -> int:
        return self.weights[-1].shape[0]

    @property
    def n_relu(self) -> int:
        """Number of ReLU units (each needs one complementarity pair)."""
        return sum(W.shape[0] for W, a in zip(self.weights, self.activations) if a == "relu")

    @property
    def smooth(self) -> bool:
        return all(a in SMOOTH for a in self.activations)

    def forward(self, x: Any) -> np.ndarray:
        """Network output at raw inputs ``x`` ((n_in,) → (n_out,), (M, n_in) → (M, n_out))."""
        x = np.asarray(x, dtype=float)
        h = ((np.atleast_2d(x) - self.input_shift) / self.input_scale).T
        for W, bias, act in zip(self.weights, self.biases, self.activations):
            h = _np_act(act, W @ h + bias[:, None])
        out = (self.output_shift[:, None] + self.output_scale[:, None] * h).T
        return out[0] if x.ndim == 1 else out

    def complementarity_info(self, offset: int = 0) -> tuple[np.ndarray, ...]:
        """Pairs for a user class that uses :func:`network_residuals` with its ReLU variables at
        ``y[offset : offset + 2·n_relu]``: (cc_var1, cc_bnd1, cc_var2, cc_bnd2), both measured from 0."""
        n = self.n_relu
        first = offset + 2 * np.arange(n)
        return first, np.zeros(n, dtype=int), first + 1, np.zeros(n, dtype=int)

    def save(self, path: str | Path, **extra: Any) -> None:
        arrays = {f"W{i}": W for i, W in enumerate(self.weights)}
        arrays.update({f"b{i}": b for i, b in enumerate(self.biases)})
        np.savez_compressed(
            path,
            kind="dense",
            activations=np.array(self.activations),
            input_shift=self.input_shift,
            input_scale=self.input_scale,
            output_shift=self.output_shift,
            output_scale=self.output_scale,
            **arrays,
            **extra,
        )

    @classmethod
    def load(cls, path: str | Path) -> DenseNetwork:
        with np.load(path) as f:
            if str(f.get("kind", "dense")) != "dense":
                raise ValueError(f"{path} holds a {f['kind']}, not a dense network")
            acts = [str(a) for a in f["activations"]]
            n = len(acts)
            return cls(
                [f[f"W{i}"] for i in range(n)],
                [f[f"b{i}"] for i in range(n)],
                acts,
                f["input_shift"],
                f["input_scale"],
                f["output_shift"],
                f["output_scale"],
            )


def _np_act(act: str, z: np.ndarray) -> np.ndarray:
    if act == "tanh":
        return np.tanh(z)
    if act == "sigmoid":
        return 0.5 * (1 + np.tanh(0.5 * z))
    if act == "softplus":
        return np.logaddexp(0.0, z)
    if act == "relu":
        return np.maximum(z, 0.0)
    return z


def _pyomo_act(act: str, z: Any) -> Any:
    if act == "tanh":
        return pe.tanh(z)
    if act == "sigmoid":
        return 0.5 * (1 + pe.tanh(0.5 * z))  # = 1/(1 + e^{-z}), without overflow for z ≪ 0
    if act == "softplus":
        return pe.log(1 + pe.exp(z))
    return z


def _affine(W: np.ndarray, bias: np.ndarray, h: list) -> list:
    """W h + b as one SumExpression per output (zero weights left out)."""
    out = []
    for row, b0 in zip(W.tolist(), bias.tolist()):
        terms = [ProductExpression((w, hj)) for w, hj in zip(row, h) if w != 0.0]
        out.append(SumExpression([b0, *terms]))
    return out


def _scaled_inputs(net: DenseNetwork, raw: list) -> list:
    return [(x - s) * float(1.0 / c) for x, s, c in zip(raw, net.input_shift, net.input_scale)]


def _outputs(net: DenseNetwork, h: list) -> list:
    return [float(s) + float(c) * hj for hj, s, c in zip(h, net.output_shift, net.output_scale)]


def network_expressions(net: DenseNetwork, inputs: Any) -> np.ndarray:
    """Outputs of a smooth network at ``inputs`` as a 1-D object array of named Pyomo expressions (of Sym
    when any input is one).  Hidden units are named expressions, each written once to the ``.nl`` file.
    ReLU networks need auxiliary variables: use :func:`network_block` or :func:`network_residuals`."""
    if not net.smooth:
        raise ValueError(
            "network_expressions: this network has ReLU layers, which need auxiliary variables and "
            "complementarity pairs — use network_block(net, inputs) in a Pyomo model, or "
            "network_residuals(net, inputs, y) in a user class"
        )
    raw, symbolic = _inputs(inputs, net.n_inputs, "DenseNetwork")
    h = [_named(v) for v in _scaled_inputs(net, raw)]
    for W, bias, act in zip(net.weights, net.biases, net.activations):
        h = [_named(_pyomo_act(act, z)) for z in _affine(W, bias, h)]
    out = np.empty(net.n_outputs, dtype=object)
    for i, e in enumerate(_outputs(net, h)):
        out[i] = Sym(e) if symbolic else e
    return out


def network_residuals(net: DenseNetwork, inputs: Any, y: Any) -> tuple[np.ndarray, list]:
    """A (ReLU) network inside a user class.

    ``y``: the 2·n_relu algebraic variables reserved for the ReLU units, ordered (output_0, slack_0,
    output_1, slack_1, …); give them lower bounds 0 in ``bounds`` and declare the pairs of
    :meth:`DenseNetwork.complementarity_info`.  Returns ``(outputs, residuals)``: the network outputs
    (object array) and the n_relu residuals ``slack - (output - z)`` to write into ``c``.
    """
    raw, symbolic = _inputs(inputs, net.n_inputs, "DenseNetwork")
    ys, _ = _inputs(y, 2 * net.n_relu, "network_residuals y (ReLU output and slack per unit)")
    h = [_named(v) for v in _scaled_inputs(net, raw)]
    residuals, used = [], 0
    for W, bias, act in zip(net.weights, net.biases, net.activations):
        z = _affine(W, bias, h)
        if act == "relu":
            new = []
            for zj in z:
                out, slack = ys[2 * used], ys[2 * used + 1]
                residuals.append(slack - (out - zj))
                new.append(out)
                used += 1
            h = new
        else:
            h = [_named(_pyomo_act(act, zj)) for zj in z]
    wrap = Sym if symbolic else (lambda e: e)
    out = np.empty(net.n_outputs, dtype=object)
    for i, e in enumerate(_outputs(net, h)):
        out[i] = wrap(e)
    return out, [wrap(r) for r in residuals]


def network_block(net: DenseNetwork, inputs: Any) -> pe.Block:
    """A Block computing ``net`` at ``inputs`` (n_in expressions of the model it is attached to).

    Smooth layers are Expressions ``h{l}[j]``; a ReLU layer l has Vars ``relu{l}[j] ≥ 0`` and
    ``slack{l}[j] ≥ 0`` with rows ``slack = relu - z`` and pairs ``cc{l}[j]: 0 ≤ relu ⊥ slack ≥ 0``
    (pyomo.mpec; relax with ``robocop.complementarity``).  Outputs: Expression ``output[i]``.
    The ReLU variables start at the network's values at the inputs' current values (when they have one).
    """
    raw, _ = _inputs(inputs, net.n_inputs, "DenseNetwork")
    b = pe.Block(concrete=True)
    h: list = _scaled_inputs(net, raw)
    for layer, (W, bias, act) in enumerate(zip(net.weights, net.biases, net.activations)):
        z = _affine(W, bias, h)
        idx = range(len(z))
        if act == "relu":
            relu = pe.Var(idx, bounds=(0, None))
            slack = pe.Var(idx, bounds=(0, None))
            b.add_component(f"relu{layer}", relu)
            b.add_component(f"slack{layer}", slack)
            b.add_component(
                f"relu_def{layer}",
                pe.Constraint(idx, rule=lambda blk, j, s=slack, r=relu, z=z: s[j] == r[j] - z[j]),
            )
            b.add_component(
                f"cc{layer}",
                Complementarity(idx, rule=lambda blk, j, s=slack, r=relu: complements(r[j] >= 0, s[j] >= 0)),
            )
            for j in idx:
                v = pe.value(z[j], exception=False)
                if v is not None:
                    relu[j].set_value(max(v, 0.0))
                    slack[j].set_value(max(v, 0.0) - v)
            h = [relu[j] for j in idx]
        else:
            e = pe.Expression(idx, rule=lambda blk, j, a=act, z=z: _pyomo_act(a, z[j]))
            b.add_component(f"h{layer}", e)
            h = [e[j] for j in idx]
    outs = _outputs(net, h)
    b.output = pe.Expression(range(net.n_outputs), rule=lambda blk, i: outs[i])
    return b
