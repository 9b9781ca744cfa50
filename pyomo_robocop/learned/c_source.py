"""C source of a trained model as AMPL imported functions (ASL's ``funcadd`` interface).

:func:`gp_source` and :func:`network_source` write one C file per model: the trained parameters as ``static
const`` arrays, an ``evaluate`` routine that computes every output, its gradient and (when asked) its Hessian
at one input point, and one AMPL function per scalar output registered by ``funcadd_ASL``.  The outputs share
the work of one point through a per-thread cache of the last input: ASL asks for each output (and for value,
gradient and Hessian) separately, and the first call computes what all of them need.

Derivatives follow ``funcadd.h``: ``al->derivs[i]`` = ∂f/∂x_i, ``al->hes[i + j(j+1)/2]`` = ∂²f/∂x_i∂x_j for
i ≤ j (ASL's packed upper triangle); the Hessian is computed only when ``al->hes`` is set.  The formulas are
those of the expression route (:mod:`.gp`, :mod:`.network`), so both give the same numbers; softplus is
computed as ``max(z, 0) + log1p(exp(-|z|))``, the same function without the overflow of ``log(1 + exp z)``.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

GENERATOR_VERSION = "1"  # part of every library's hash: change it when the generated C changes

_FRAME = """\
/* pyomo-robocop learned model, generator {version}: {what} (generated, do not edit) */
#include <math.h>
#include <string.h>
/* plain C library calls, not funcadd.h's redirections through AmplExports */
#define No_AE_redefs
#include "funcadd.h"

#define NIN {n_in}
#define NOUT {n_out}
#define NH (NIN * (NIN + 1) / 2)

typedef struct {{
    int level; /* -1 empty, 0 values, 1 + gradients, 2 + Hessians */
    double x[NIN];
    double f[NOUT];
    double g[NOUT][NIN];
    double h[NOUT][NH];
}} point_cache;

/* per thread: Pyomo calls through ctypes without the GIL */
static _Thread_local point_cache cache = {{-1}};

{body}

static real output(arglist *al, int k)
{{
    int level = al->hes ? 2 : (al->derivs ? 1 : 0);
    if (al->nr != NIN || al->n != NIN) {{
        al->Errmsg = "{prefix}: expects {n_in} real arguments";
        return NAN;
    }}
    if (cache.level < level || memcmp(cache.x, al->ra, sizeof cache.x) != 0) {{
        memcpy(cache.x, al->ra, sizeof cache.x);
        evaluate(&cache, level);
        cache.level = level;
    }}
    if (al->derivs)
        memcpy(al->derivs, cache.g[k], sizeof cache.g[k]);
    if (al->hes)
        memcpy(al->hes, cache.h[k], sizeof cache.h[k]);
    return cache.f[k];
}}

{functions}

void funcadd(AmplExports *ae)
{{
{registrations}
}}
"""


def function_names(prefix: str, n_out: int) -> list[str]:
    """The AMPL function name of each output: ``<prefix>_<k>``."""
    return [f"{prefix}_{k}" for k in range(n_out)]


def _frame(prefix: str, what: str, n_in: int, n_out: int, body: str) -> str:
    names = function_names(prefix, n_out)
    functions = "\n".join(
        f"static real {name}(arglist *al) {{ return output(al, {k}); }}" for k, name in enumerate(names)
    )
    registrations = "\n".join(
        f'    ae->Addfunc("{name}", (rfunc){name}, FUNCADD_REAL_VALUED, NIN, NULL, ae);' for name in names
    )
    return _FRAME.format(
        version=GENERATOR_VERSION,
        what=what,
        prefix=prefix,
        n_in=n_in,
        n_out=n_out,
        body=body,
        functions=functions,
        registrations=registrations,
    )


def _numbers(values: Iterable[float]) -> str:
    # repr is the shortest string that reads back to the same double: the C constants are the parameters exactly
    return ", ".join(repr(float(v)) for v in values)


def _array(name: str, arr: np.ndarray) -> str:
    arr = np.asarray(arr, dtype=float)
    if arr.ndim == 1:
        return f"static const double {name}[{arr.shape[0]}] = {{{_numbers(arr)}}};"
    rows = ",\n    ".join("{" + _numbers(row) + "}" for row in arr)
    return f"static const double {name}[{arr.shape[0]}][{arr.shape[1]}] = {{\n    {rows}}};"


# -- Gaussian process -----------------------------------------------------------------------------------------
_GP_BODY = """\
#define NPTS {n_points}
{arrays}
static const double OUT_SHIFT = {out_shift}, OUT_GAIN = {out_gain};

/* m = OUT_SHIFT + OUT_GAIN sum_i sign_i exp(B_i + A_i . w - |w|^2/2), w_j = (x_j - SHIFT_j) COEF_j */
static void evaluate(point_cache *c, int level)
{{
    double w[NIN], g[NIN] = {{0}}, h[NH] = {{0}}, r[NIN], S = 0.0, f = 0.0, total = 0.0;
    int i, j, k;
    for (j = 0; j < NIN; j++) {{
        w[j] = (c->x[j] - SHIFT[j]) * COEF[j];
        S += 0.5 * w[j] * w[j];
    }}
    for (i = 0; i < NPTS; i++) {{
        double arg = B[i], e;
        for (j = 0; j < NIN; j++)
            arg += A[i][j] * w[j];
        e = SIGN[i] * exp(arg - S);
        f += e;
        if (level < 1)
            continue;
        for (j = 0; j < NIN; j++) {{
            r[j] = A[i][j] - w[j];
            g[j] += e * r[j];
        }}
        if (level < 2)
            continue;
        total += e;
        for (k = 0; k < NIN; k++)
            for (j = 0; j <= k; j++)
                h[j + k * (k + 1) / 2] += e * r[j] * r[k];
    }}
    c->f[0] = OUT_SHIFT + OUT_GAIN * f;
    for (j = 0; j < NIN; j++)
        c->g[0][j] = OUT_GAIN * g[j] * COEF[j];
    if (level < 2)
        return;
    for (k = 0; k < NIN; k++)
        for (j = 0; j <= k; j++) {{
            int at = j + k * (k + 1) / 2;
            c->h[0][at] = OUT_GAIN * (h[at] - (j == k ? total : 0.0)) * COEF[j] * COEF[k];
        }}
}}
"""


def gp_source(
    prefix: str,
    *,
    shift: np.ndarray,
    coef: np.ndarray,
    b: np.ndarray,
    a: np.ndarray,
    sign: np.ndarray,
    out_shift: float,
    out_gain: float,
) -> str:
    """C source of a GP posterior mean as the AMPL function ``<prefix>_0`` of its d raw inputs:
    ``out_shift + out_gain Σ_i sign_i exp(b_i + a_i·w - ½|w|²)``, ``w = (x - shift)·coef`` (a (N, d))."""
    n_points, n_in = a.shape
    arrays = "\n".join(
        (_array("SHIFT", shift), _array("COEF", coef), _array("B", b), _array("A", a), _array("SIGN", sign))
    )
    body = _GP_BODY.format(
        n_points=n_points, arrays=arrays, out_shift=repr(float(out_shift)), out_gain=repr(float(out_gain))
    )
    return _frame(prefix, f"Gaussian-process mean, {n_points} points, {n_in} inputs", n_in, 1, body)


# -- dense network ------------------------------------------------------------------------------------------
# per activation: a = act(z), d1 = act'(z), d2 = act''(z) (as the expression route writes act, see .network)
_ACTIVATION_C = {
    "tanh": "a = tanh(z); d1 = 1.0 - a * a; d2 = -2.0 * a * d1;",
    "sigmoid": "t = tanh(0.5 * z); a = 0.5 * (1.0 + t); d1 = 0.25 * (1.0 - t * t); d2 = -t * d1;",
    "softplus": (
        "t = exp(-fabs(z)); a = (z > 0.0 ? z : 0.0) + log1p(t);"
        " d1 = z > 0.0 ? 1.0 / (1.0 + t) : t / (1.0 + t); d2 = d1 * (1.0 - d1);"
    ),
}

_LAYER = """\
    /* layer {layer}: {n_prev} -> {n_next}, {act} */
    for (i = 0; i < {n_next}; i++) {{
        double z = b{layer}[i], a, d1 = 1.0, d2 = 0.0, t;
        (void)t;
        for (j = 0; j < {n_prev}; j++)
            z += W{layer}[i][j] * {prev}[j];
        if (level >= 1) {{
            for (p = 0; p < NIN; p++) {{
                double s = 0.0;
                for (j = 0; j < {n_prev}; j++)
                    s += W{layer}[i][j] * J{prev}[j][p];
                J{next}[i][p] = s;
            }}
        }}
        if (level >= 2) {{
            for (p = 0; p < NH; p++) {{
                double s = 0.0;
                for (j = 0; j < {n_prev}; j++)
                    s += W{layer}[i][j] * H{prev}[j][p];
                H{next}[i][p] = s;
            }}
        }}
        {activation}
        {next}[i] = a;
        if (level >= 2 && d2 != 0.0)
            for (q = 0; q < NIN; q++)
                for (p = 0; p <= q; p++) {{
                    int at = p + q * (q + 1) / 2;
                    H{next}[i][at] = d1 * H{next}[i][at] + d2 * J{next}[i][p] * J{next}[i][q];
                }}
        else if (level >= 2 && d1 != 1.0)
            for (p = 0; p < NH; p++)
                H{next}[i][p] *= d1;
        if (level >= 1 && d1 != 1.0)
            for (p = 0; p < NIN; p++)
                J{next}[i][p] *= d1;
    }}
"""


def network_source(net, prefix: str) -> str:
    """C source of a smooth dense network: output k is the AMPL function ``<prefix>_<k>`` of its raw inputs."""
    n_in, n_out = net.n_inputs, net.n_outputs
    arrays = [_array("SHIFT", net.input_shift), _array("COEF", 1.0 / net.input_scale)]
    arrays += [_array("OUT_SHIFT", net.output_shift), _array("OUT_GAIN", net.output_scale)]
    # h0 = scaled inputs, h<l+1> = layer l's outputs; J (n, NIN) and H (n, NH) their derivatives by x
    sizes = [n_in] + [W.shape[0] for W in net.weights]
    buffers = [
        f"static _Thread_local double h{n}[{size}], Jh{n}[{size}][NIN], Hh{n}[{size}][NH];"
        for n, size in enumerate(sizes)
    ]
    layers = []
    for layer, (W, bias, act) in enumerate(zip(net.weights, net.biases, net.activations)):
        arrays += [_array(f"W{layer}", W), _array(f"b{layer}", bias)]
        layers.append(
            _LAYER.format(
                layer=layer,
                n_prev=W.shape[1],
                n_next=W.shape[0],
                act=act,
                prev=f"h{layer}",
                next=f"h{layer + 1}",
                activation=_ACTIVATION_C.get(act, "a = z;"),
            )
        )
    last = len(sizes) - 1
    body = "\n".join(arrays + buffers) + _NETWORK_EVALUATE.format(layers="".join(layers), last=last)
    return _frame(
        prefix, f"dense network {' -> '.join(map(str, sizes))} ({', '.join(net.activations)})", n_in, n_out, body
    )


_NETWORK_EVALUATE = """

static void evaluate(point_cache *c, int level)
{{
    int i, j, p, q, k;
    for (j = 0; j < NIN; j++) {{
        h0[j] = (c->x[j] - SHIFT[j]) * COEF[j];
        for (p = 0; p < NIN; p++)
            Jh0[j][p] = p == j ? COEF[j] : 0.0;
        for (p = 0; p < NH; p++)
            Hh0[j][p] = 0.0;
    }}
{layers}
    for (k = 0; k < NOUT; k++) {{
        c->f[k] = OUT_SHIFT[k] + OUT_GAIN[k] * h{last}[k];
        if (level >= 1)
            for (p = 0; p < NIN; p++)
                c->g[k][p] = OUT_GAIN[k] * Jh{last}[k][p];
        if (level >= 2)
            for (p = 0; p < NH; p++)
                c->h[k][p] = OUT_GAIN[k] * Hh{last}[k][p];
    }}
}}
"""
