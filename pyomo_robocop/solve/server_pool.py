"""Idle persistent ipopt processes, kept for the next model of the same structure (sweeps, repeated solves).

A live :class:`~pyomo_robocop.solve.server.IpoptServer` holds the ASL structure of one ``.nl`` file: its
expressions, Jacobian and Hessian patterns — everything but the values, which every request sends whole (start
point, variable and row bounds, multipliers).  So a process that read one model's file can solve any other
model whose file is the same *apart from its value segments*: in a sweep, each case is a new Pyomo model, but
cases that differ only in an initial state, a bound or a parameter held by bounds write the same expressions.
:class:`~pyomo_robocop.solve.nl_cache.NlCache` with ``share=True`` writes the new model's file as usual, keys it
by a digest of its non-value segments (header, expressions, Jacobian and gradient patterns; a constant that
enters an expression is part of them, so a changed mass or length is a different structure) together with the
driver and the process environment, and takes an idle process of that key from :data:`POOL` instead of starting
one; its :meth:`~pyomo_robocop.solve.nl_cache.NlCache.close` puts the process back.  At most
:attr:`ServerPool.idle_max` processes wait (the oldest is ended first); the rest end with the interpreter.
A process is used by one cache at a time (:meth:`ServerPool.take` removes it), so threads never share one.
"""

from __future__ import annotations

import hashlib
import threading
from collections import OrderedDict
from collections.abc import Iterable

from pyomo_robocop.solve.server import IpoptServer


def structure_key(server: str, env: dict[str, str], segments: Iterable[str]) -> str:
    """The pool's key of a file: the driver, the process environment and the file's non-value ``segments``."""
    digest = hashlib.sha256(server.encode())
    digest.update(repr(sorted(env.items())).encode())
    for text in segments:
        digest.update(len(text).to_bytes(8, "little"))
        digest.update(text.encode())
    return digest.hexdigest()


class ServerPool:
    """Idle :class:`IpoptServer` processes by :func:`structure_key` (module docstring)."""

    def __init__(self, idle_max: int = 2):
        self.idle_max = idle_max
        self._idle: OrderedDict[str, list[IpoptServer]] = OrderedDict()
        self._lock = threading.Lock()
        self.hits = self.misses = 0

    def take(self, key: str) -> IpoptServer | None:
        """An idle process of this structure (now the caller's alone), or None."""
        with self._lock:
            waiting = self._idle.get(key)
            server = waiting.pop() if waiting else None
            if waiting is not None and not waiting:
                del self._idle[key]
            if server is None:
                self.misses += 1
            else:
                self.hits += 1
            return server

    def give(self, key: str, server: IpoptServer) -> None:
        """Keep ``server`` (alive, idle) for the next file of this structure; end the oldest beyond the limit."""
        ended = []
        with self._lock:
            self._idle.setdefault(key, []).append(server)
            self._idle.move_to_end(key)
            while sum(len(v) for v in self._idle.values()) > self.idle_max:
                oldest = next(iter(self._idle))
                ended.append(self._idle[oldest].pop(0))
                if not self._idle[oldest]:
                    del self._idle[oldest]
        for old in ended:
            old.close()

    def clear(self) -> None:
        """End every idle process."""
        with self._lock:
            idle = [server for servers in self._idle.values() for server in servers]
            self._idle.clear()
        for server in idle:
            server.close()

    def __len__(self) -> int:
        with self._lock:
            return sum(len(v) for v in self._idle.values())


POOL = ServerPool()
