"""Gaussian-process posterior mean as Pyomo expressions (the package docstring gives the expanded form)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pyomo.environ as pe
from pyomo.core.expr import NegationExpression, ProductExpression, SumExpression, UnaryFunctionExpression

from pyomo_robocop.learned._inputs import _array, _inputs, _named, _positive, _scalar, _vector, load_npz, save_npz
from pyomo_robocop.learned.c_source import gp_source
from pyomo_robocop.learned.compiled import compiled_calls
from pyomo_robocop.model.symbolic import Sym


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
        save_npz(
            path,
            "gp",
            self,
            X=self.X.astype(dtype),
            alpha=self.alpha.astype(dtype),
            lengthscales=self.lengthscales,
            signal=self.signal,
            **extra,
        )

    @classmethod
    def load(cls, path: str | Path) -> GaussianProcess:
        f = load_npz(path, "gp", "a Gaussian process")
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


def gp_expression(gp: GaussianProcess, inputs: Any, compiled: bool | str = "auto") -> Any:
    """Posterior mean of ``gp`` at ``inputs`` (d Pyomo expressions/variables/numbers or Sym); a :class:`Sym`
    when any input is one (for user-class code).

    ``compiled``: ``"auto"`` (default) a call of the compiled AMPL function when a C compiler and ASL's
    ``funcadd.h`` are available, else the expression; ``True`` the call or a
    :class:`~pyomo_robocop.learned.compiled.LearnedCompileError`; ``False`` the named Pyomo expression."""
    raw, symbolic = _inputs(inputs, gp.n_inputs, "GaussianProcess")
    calls = compiled_calls(
        compiled,
        f"GaussianProcess ({gp.n_points} points)",
        "gp",
        _gp_parts(gp),
        raw,
        lambda prefix: _gp_c(gp, prefix),
        1,
    )
    if calls is not None:
        return Sym(calls[0]) if symbolic else calls[0]
    # w_j = z_j / ℓ_j and S = ½|w|²: named, so the .nl file holds them once, not once per training point
    w = [
        _named((x - s) * (1.0 / (c * ell)))
        for x, s, c, ell in zip(raw, gp.input_shift, gp.input_scale, gp.lengthscales)
    ]
    S = _named(0.5 * sum(wj**2 for wj in w))
    mean = _named(gp.output_shift + (gp.output_scale * gp.signal) * _gp_sum(gp, w, S))
    return Sym(mean) if symbolic else mean


def _gp_parts(gp: GaussianProcess) -> list:
    """Everything the compiled mean depends on (hashed to name its library)."""
    return [
        gp.X,
        gp.alpha,
        gp.lengthscales,
        gp.signal,
        gp.input_shift,
        gp.input_scale,
        gp.output_scale,
        gp.output_shift,
    ]


def _gp_c(gp: GaussianProcess, prefix: str) -> str:
    b, a, sign = _gp_tables(gp)
    return gp_source(
        prefix,
        shift=gp.input_shift,
        coef=1.0 / (gp.input_scale * gp.lengthscales),
        b=np.asarray(b),
        a=np.asarray(a).reshape(len(b), gp.n_inputs),
        sign=np.asarray(sign),
        out_shift=gp.output_shift,
        out_gain=gp.output_scale * gp.signal,
    )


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
