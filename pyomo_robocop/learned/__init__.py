"""Trained models in Pyomo models: a Gaussian-process posterior mean and a dense neural network.

Two routes (``compiled=`` of :func:`gp_expression` and :func:`network_expressions`), with the same values and
exact first and second derivatives on both:

* compiled (``"auto"``, the default, when a C compiler and ASL's ``funcadd.h`` exist): the parameters are
  written as C and compiled into AMPL imported functions, one per output, cached per user by a hash of the
  parameters (:mod:`.compiled`, :mod:`.c_source`); the model holds ``ExternalFunction`` calls, the ``.nl``
  file one call per point, and Ipopt evaluates compiled code;
* expressions (``compiled=False``, or ``"auto"`` without a compiler): ordinary Pyomo algebra, which the
  ``.nl`` file carries and the ASL differentiates exactly.  The forms below are those of this route; the
  compiled functions evaluate the same formulas.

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

* :func:`gp_expression`, :func:`network_expressions` — outputs (compiled calls or expressions, above) of
  given input expressions (Pyomo expressions, variables, numbers or the
  :class:`~pyomo_robocop.model.symbolic.Sym` objects a user class receives in ``constraint``/``objective``;
  Sym in → Sym out).  Smooth networks only.
* :func:`gp_block`, :func:`network_block` — a Pyomo ``Block`` for any model (``m.f = gp_block(gp, [m.x,
  m.y])``, then use ``m.f.output``); the network block holds the ReLU variables and pairs.
* :func:`network_residuals` — ReLU networks inside a user class: the ReLU outputs and slacks are the
  class's algebraic variables y, the function returns the outputs and the residual rows to write into
  ``c``; :meth:`DenseNetwork.complementarity_info` gives the pairs for ``get_complementarity_info``.

Each model also evaluates itself in numpy (:meth:`GaussianProcess.predict`, :meth:`DenseNetwork.forward`)
and saves/loads as ``.npz``.

Modules: :mod:`~pyomo_robocop.learned.gp` (Gaussian process), :mod:`~pyomo_robocop.learned.network` (dense
network), :mod:`~pyomo_robocop.learned._inputs` (the argument checks and input handling both share),
:mod:`~pyomo_robocop.learned.c_source` (their C source), :mod:`~pyomo_robocop.learned.compiled` (route, build,
cache).
"""

from pyomo_robocop.learned.compiled import LearnedCompileError
from pyomo_robocop.learned.gp import GaussianProcess, gp_block, gp_expression
from pyomo_robocop.learned.network import (
    ACTIVATIONS,
    SMOOTH,
    DenseNetwork,
    network_block,
    network_expressions,
    network_residuals,
)

__all__ = [
    "ACTIVATIONS",
    "SMOOTH",
    "DenseNetwork",
    "GaussianProcess",
    "LearnedCompileError",
    "gp_block",
    "gp_expression",
    "network_block",
    "network_expressions",
    "network_residuals",
]
