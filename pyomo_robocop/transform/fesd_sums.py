"""``robocop.fesd`` with ``cross_complementarity="sum"``: the switch-detection pairs summed per side, nosnoc's
``SUM_LAMBDAS_COMPLEMENT_WITH_EVERY_THETA``.

The pairs form (``"pairs"``, the default) has one condition per two points: G(e, j) ⊥ H(e, j) at every point,
G(e, j) ⊥ H(e, k) between the points of an element (the transcription's ``cc_cross``) and G(e, j) ⊥ H(e − 1, end)
across the boundary — n_s(n_s + 1) rows per pair and element after relaxation.  The summed form keeps one per
point:

    0 ≤ G(e, j) ⊥ Σ_H(e) ≥ 0,   Σ_H(e) = H(e − 1, end) + Σ_k H(e, k)   (element 0: Σ_k H(0, k)),

n_s rows per pair and element.  At δ = 0 the two say the same: every term of Σ_H is ≥ 0, so
G(e, j)·Σ_H(e) = Σ G(e, j)·H(·) = 0 exactly when each product is 0 — the per-point pair, the cross pairs and the
boundary pair included.  Relaxed they differ: G·Σ_H ≤ δ bounds the sum of the products by δ, where the pairs
form lets each product reach δ (a tighter set for the same δ, and fewer, denser rows).

Σ_H(e) and Σ_G(e) = Σ_j G(e, j) are variables (``h_sum``, ``g_sum``, each with its defining linear row), so
each relaxed row is a product of two variables and no auxiliary is needed.  The step equilibration's
ν_e = Π_i (Σ_G,i(e − 1)·Σ_G,i(e) + Σ_H,i(e − 1)·Σ_H,i(e)) — the same ν as the pairs form's — is a variable
``nu`` too, so the objective's term ρ·ν/(ν + σ)·Δh² couples three variables and not every θ and λ of two
elements: a sparser Hessian (8214 → ~2700 nonzeros on the 60-element motor).
"""

from __future__ import annotations

from typing import Any

import pyomo.environ as pe
from pyomo.mpec import Complementarity, complements

from pyomo_robocop.transform.fesd_layout import Layout, side_value


def add_summed_pairs(blk: pe.Block, layout: Layout) -> None:
    """Σ_G, Σ_H per pair and element, the pairs G(e, j) ⊥ Σ_H(e); the layout's own conditions deactivated."""
    keys = list(layout.pairs)
    n_elements = len(layout.nominal) - 1
    index = [(p, e) for p, key in enumerate(keys) for e in range(n_elements) if layout.pairs[key][e]]
    g_sum, h_sum = {}, {}
    for p, e in index:
        points = layout.pairs[keys[p]]
        g_sum[p, e] = sum(side_value(G) for G, _ in points[e])
        h_sum[p, e] = sum(side_value(H) for _, H in points[e])
        if e > 0 and points[e - 1]:
            h_sum[p, e] = h_sum[p, e] + side_value(points[e - 1][-1][1])
    blk.sums = pe.Set(initialize=index, dimen=2, ordered=True)
    blk.g_sum = pe.Var(blk.sums, bounds=(0.0, None), initialize=lambda b, p, e: _start(g_sum[p, e]))
    blk.h_sum = pe.Var(blk.sums, bounds=(0.0, None), initialize=lambda b, p, e: _start(h_sum[p, e]))
    blk.g_sum_def = pe.Constraint(blk.sums, rule=lambda b, p, e: b.g_sum[p, e] == g_sum[p, e])
    blk.h_sum_def = pe.Constraint(blk.sums, rule=lambda b, p, e: b.h_sum[p, e] == h_sum[p, e])
    table = {}
    for p, e in index:
        for j, (G, _) in enumerate(layout.pairs[keys[p]][e]):
            table[p, e, j] = (G, blk.h_sum[p, e] >= 0)
    for cdata in layout.conditions:
        cdata.deactivate()
    blk.cross_sum = Complementarity(list(table), rule=lambda b, p, e, j: complements(*table[p, e, j]))


def _start(expr: Any) -> float:
    return max(0.0, float(pe.value(expr, exception=False) or 0.0))


def lifted_indicators(blk: pe.Block, elements: list[int], mode: str, sigma: float) -> dict[int, Any]:
    """The switch indicator of each element e ≥ 1 in ``elements`` on the lifted sums: ν_e a variable ``nu[e]``
    with its row ``nu_def[e]``, then ν/(ν + σ) (``l2_relaxed_scaled``) or ν (``l2_relaxed``); 1 for
    ``heuristic_delta``."""
    if mode == "heuristic_delta":
        return {e: 1.0 for e in elements}
    pairs = sorted({p for p, _ in blk.sums})
    nu = {}
    for e in elements:
        nu[e] = 1.0
        for p in pairs:
            if (p, e) in blk.sums and (p, e - 1) in blk.sums:
                nu[e] = nu[e] * (blk.g_sum[p, e - 1] * blk.g_sum[p, e] + blk.h_sum[p, e - 1] * blk.h_sum[p, e])
    blk.nu = pe.Var(elements, bounds=(0.0, None), initialize=lambda b, e: _start(nu[e]))
    blk.nu_def = pe.Constraint(elements, rule=lambda b, e: b.nu[e] == nu[e])
    if mode == "l2_relaxed_scaled":
        return {e: blk.nu[e] / (blk.nu[e] + sigma) for e in elements}
    return {e: blk.nu[e] for e in elements}
