"""What the next live request will hold, guessed, so that its checks run while ipopt solves.

A live re-solve (:meth:`~pyomo_robocop.solve.nl_cache.NlCache.solve_live`) must send values that are the model's
own, and may use its live process only while the model's structure is that of the cached file.  Reading and
checking all that — the structural fingerprint, every variable's bounds, the warm-start suffixes — walks the whole
model: ~2.5 ms of a 40-element cart-pole re-solve, 8 ms of a pushing δ step, against a solve of 5–100 ms during
which this process only waits for the reply.  So, once a live solve has shown the pattern, the next request is
sent with

* the start point and the rows' bounds read from the model as usual (cheap; δ enters the rows' bounds);
* the variables' bounds of the last request, with the changes its owner announced
  (:meth:`~pyomo_robocop.solve.nl_cache.NlCache.note_bounds`: a :class:`~pyomo_robocop.solve.resolver.Resolver`'s
  new initial state or parameter);
* the multipliers the last solve returned where the last request started from the multipliers the solve before
  returned (a warm re-solve's carried ``dual`` / ``ipopt_z*_in``), and none where it started from none;

and everything is read and checked from the model *while ipopt solves* (:meth:`LiveGuess.check_bounds`,
:meth:`LiveGuess.check_starts`).  When all of
it agrees, the reply is the one the checked request would have had, bit for bit: the same numbers were sent.
When anything differs (a bound changed behind the owner's back, a suffix set by hand, a component added), the
reply is dropped and the request sent again as a plain live solve would send it — one solve's time lost, once:
the guess is used again only after a solve whose request it would have matched.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from pyomo_robocop.solve.live import LIVE_STARTS
from pyomo_robocop.solve.nl_segments import Changed

_NONE, _CARRIED = "none", "carried"


class LiveGuess:
    """The variable bounds and the kind of each start of the last live request (module docstring)."""

    def __init__(self, xl: np.ndarray, xu: np.ndarray, kinds: tuple[str, ...]):
        self.xl, self.xu, self.kinds = xl, xu, kinds

    @classmethod
    def after(cls, xl: np.ndarray, xu: np.ndarray, starts: tuple, loaded: dict) -> LiveGuess | None:
        """The guess for the request after one sent with these bounds and starts (``loaded``: the arrays the
        solve before it had loaded, :attr:`~pyomo_robocop.solve.live.LiveStarts.loaded`); None when a start
        was neither those multipliers nor absent although there were some (a start from elsewhere, or a first
        solve, which had nothing to carry: nothing to guess from)."""
        kinds = []
        for name, start in zip(LIVE_STARTS, starts):
            if start is None and name in loaded:
                kinds.append(_NONE)
            elif name in loaded and start is loaded[name][1]:
                kinds.append(_CARRIED)
            else:
                return None
        return cls(xl.copy(), xu.copy(), tuple(kinds))

    def agrees(self, present: set[str]) -> bool:
        """Whether the start suffixes holding entries (``present``, by name) are those the guess sends."""
        return all((kind != _NONE) == (name in present) for name, kind in zip(LIVE_STARTS, self.kinds))

    def note(self, at: int, lb: float, ub: float) -> None:
        """The variable at file position ``at`` now has these bounds (±inf for none)."""
        self.xl[at], self.xu[at] = lb, ub

    def starts(self, loaded: dict) -> tuple | None:
        """The starts to send: the last solve's multipliers where the last request carried its predecessor's,
        None where it sent none; None (no guess) when a carried start has nothing loaded to carry."""
        out = []
        for name, kind in zip(LIVE_STARTS, self.kinds):
            if kind == _NONE:
                out.append(None)
            elif name in loaded:
                out.append(loaded[name][1])
            else:
                return None
        return tuple(out)

    def check_bounds(self, bounds: tuple[np.ndarray, np.ndarray]) -> None:
        """Raise :class:`~pyomo_robocop.solve.nl_segments.Changed` unless the model's own variable ``bounds``
        are the guessed ones."""
        if not (np.array_equal(bounds[0], self.xl) and np.array_equal(bounds[1], self.xu)):
            raise Changed("a variable's bounds changed without note_bounds")

    @staticmethod
    def check_starts(starts: tuple, sent: tuple) -> None:
        """Raise :class:`Changed` unless the model's own ``starts`` are those ``sent``."""
        for name, own, guessed in zip(LIVE_STARTS, starts, sent):
            if own is guessed:
                continue
            if own is None or guessed is None or not np.array_equal(own, guessed, equal_nan=True):
                raise Changed(f"the start {name!r} is not the one the last solve returned")


def same_environment(now: dict[str, str], then: dict[str, str] | None) -> None:
    """Raise :class:`Changed` when the live process's environment would differ."""
    if now != then:
        raise Changed("the environment of the ipopt process changed")


def noted_bounds(var: Any) -> tuple[float, float]:
    """``var``'s bounds as the request holds them (±inf for none)."""
    lb, ub = var.bounds
    return (-np.inf if lb is None else float(lb)), (np.inf if ub is None else float(ub))
