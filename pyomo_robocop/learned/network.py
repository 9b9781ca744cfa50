"""Dense feed-forward networks as Pyomo expressions; ReLU layers as complementarity pairs."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pyomo.environ as pe
from pyomo.core.expr import ProductExpression, SumExpression
from pyomo.mpec import Complementarity, complements

from pyomo_robocop.learned._inputs import _array, _inputs, _named, _positive, _vector, load_npz, save_npz
from pyomo_robocop.learned.c_source import network_source
from pyomo_robocop.learned.compiled import compiled_calls
from pyomo_robocop.model.symbolic import Sym

ACTIVATIONS = ("tanh", "sigmoid", "softplus", "relu", "linear")
SMOOTH = ("tanh", "sigmoid", "softplus", "linear")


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
        save_npz(path, "dense", self, activations=np.array(self.activations), **arrays, **extra)

    @classmethod
    def load(cls, path: str | Path) -> DenseNetwork:
        f = load_npz(path, "dense", "a dense network")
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


def network_expressions(net: DenseNetwork, inputs: Any, compiled: bool | str = "auto") -> np.ndarray:
    """Outputs of a smooth network at ``inputs`` as a 1-D object array of Pyomo expressions (of Sym when any
    input is one).  ReLU networks need auxiliary variables: use :func:`network_block` or
    :func:`network_residuals`.

    ``compiled``: ``"auto"`` (default) calls of the compiled AMPL functions (one per output) when a C
    compiler and ASL's ``funcadd.h`` are available, else expressions; ``True`` the calls or a
    :class:`~pyomo_robocop.learned.compiled.LearnedCompileError`; ``False`` named Pyomo expressions (hidden
    units each written once to the ``.nl`` file)."""
    if not net.smooth:
        raise ValueError(
            "network_expressions: this network has ReLU layers, which need auxiliary variables and "
            "complementarity pairs — use network_block(net, inputs) in a Pyomo model, or "
            "network_residuals(net, inputs, y) in a user class"
        )
    raw, symbolic = _inputs(inputs, net.n_inputs, "DenseNetwork")
    sizes = " -> ".join(str(n) for n in (net.n_inputs, *(W.shape[0] for W in net.weights)))
    calls = compiled_calls(
        compiled,
        f"DenseNetwork ({sizes})",
        "net",
        _net_parts(net),
        raw,
        lambda p: network_source(net, p),
        net.n_outputs,
    )
    if calls is None:
        h = [_named(v) for v in _scaled_inputs(net, raw)]
        for W, bias, act in zip(net.weights, net.biases, net.activations):
            h = [_named(_pyomo_act(act, z)) for z in _affine(W, bias, h)]
        calls = _outputs(net, h)
    out = np.empty(net.n_outputs, dtype=object)
    for i, e in enumerate(calls):
        out[i] = Sym(e) if symbolic else e
    return out


def _net_parts(net: DenseNetwork) -> list:
    """Everything the compiled network depends on (hashed to name its library)."""
    return [
        *net.weights,
        *net.biases,
        *net.activations,
        net.input_shift,
        net.input_scale,
        net.output_shift,
        net.output_scale,
    ]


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
