"""A live ipopt process that keeps one model: the persistent driver (``robocop-ipopt-server``).

``scripts/provision_ipopt.sh`` builds, beside the ipopt executable, ``robocop-ipopt-server``
(``scripts/ipopt_driver/robocop_server.cpp``): Ipopt's AMPL driver that reads a ``.nl`` file once and then solves
it again and again, each request bringing Ipopt's options and new *values* — start point, variable and row
bounds, the start of the row duals and bound multipliers — and each reply the status, iterations, objective and
solution.  No new process, no new ``.nl``, no ``.sol`` per solve.  :class:`IpoptServer` is one such process:

* it owns a folder (the ``.nl``, its log), its environment (an explicit dictionary) and its pipes; requests and
  replies are binary arrays in the ``.nl``/``.sol`` files' own conventions (signs, "no value" as NaN);
* one request at a time: a lock serialises concurrent callers (threads never share a request in flight);
* a wall-clock ``time_limit`` per solve kills the process (and all it started) when no reply came in time; a
  process that died (a signal, an exit, a killed time limit) is reported once as such, and the next
  :meth:`IpoptServer.solve` starts a new one from the same ``.nl``;
* :meth:`IpoptServer.close` (also run when the object is garbage collected or the interpreter exits) ends the
  process and removes the folder.

:class:`~pyomo_robocop.solve.nl_cache.NlCache` decides *what* to send (the values of its cached file) and turns a
:class:`ServerReply` into an :class:`~pyomo_robocop.solve.ipopt.IpoptRun` (:mod:`pyomo_robocop.solve.live`).
"""

from __future__ import annotations

import fcntl
import functools
import os
import select
import shutil
import signal
import struct
import subprocess
import tempfile
import threading
import time
import weakref
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pyomo_robocop.solve.executable import IpoptExecutable

SERVER_NAME = "robocop-ipopt-server"
_REQUEST = 0x51434252  # "RBCQ"
_REPLY = 0x41434252  # "RBCA"
_SOLVE, _QUIT = 1, 2
# magic, application status, solver return, iterations, objective, length of Ipopt's output
_REPLY_HEAD = struct.Struct("=IiiidQ")


def find_server(exe: IpoptExecutable) -> str | None:
    """The persistent driver built with ``exe`` (beside it, as ``make`` installs it), or None."""
    return _server_beside(exe.path)


@functools.lru_cache(maxsize=64)
def _server_beside(path: str) -> str | None:
    beside = Path(path).resolve().with_name(SERVER_NAME)
    return str(beside) if beside.is_file() and os.access(beside, os.X_OK) else None


@dataclass
class ServerReply:
    """One solve's answer: ``app_status`` Ipopt's ApplicationReturnStatus, ``solver_return`` its SolverReturn
    (-1: no point reported), ``iterations``, ``objective``; ``x``, ``duals``, ``zl``, ``zu`` in the ``.sol``
    file's conventions (None without a point); ``log`` Ipopt's output of this solve; ``seconds`` the round trip;
    ``timed_out`` (killed at the time limit) and ``died`` (why the process ended, '' while it lives)."""

    app_status: int | None
    solver_return: int
    iterations: int
    objective: float
    x: np.ndarray | None
    duals: np.ndarray | None
    zl: np.ndarray | None
    zu: np.ndarray | None
    log: str
    seconds: float
    timed_out: bool = False
    died: str = ""


class _Process:
    """The child and its pipes (separate from :class:`IpoptServer` so that its finaliser holds no cycle)."""

    def __init__(self, path: str, nl_path: str, folder: str, env: dict[str, str]):
        self.log_path = os.path.join(folder, "output.log")
        self.seen = 0
        self.owner = os.getpid()  # a forked copy of this object must leave the parent's child alone
        cmd_r, self.cmd_w = os.pipe()
        self.res_r, res_w = os.pipe()
        for fd in (self.cmd_w, res_w):
            _widen(fd)
        try:
            with open(self.log_path, "ab") as log:
                self.proc = subprocess.Popen(
                    [path, nl_path, str(res_w)],
                    cwd=folder,
                    env=env,
                    stdin=cmd_r,
                    stdout=log,
                    stderr=subprocess.STDOUT,
                    pass_fds=(res_w,),
                    start_new_session=True,
                )
        except BaseException:
            for fd in (self.cmd_w, self.res_r):
                os.close(fd)
            raise
        finally:
            os.close(cmd_r)
            os.close(res_w)

    def new_output(self) -> str:
        """What the child printed itself (ASL's messages; Ipopt's come with the reply) since the last call."""
        try:
            size = os.stat(self.log_path).st_size
            if size <= self.seen:
                return ""
            with open(self.log_path, "rb") as fh:
                fh.seek(self.seen)
                data = fh.read(size - self.seen)
        except OSError:
            return ""
        self.seen += len(data)
        return data.decode("utf-8", errors="replace")

    def kill(self) -> None:
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        self.proc.wait()

    def end(self) -> None:
        """Ask the child to quit, kill it if it does not at once, close the pipes (in the process that
        started it; a forked copy only forgets it)."""
        if os.getpid() != self.owner:
            return
        try:
            os.write(self.cmd_w, struct.pack("=II", _REQUEST, _QUIT))
            self.proc.wait(timeout=1.0)
        except (OSError, subprocess.TimeoutExpired):
            pass
        self.kill()
        for fd in (self.cmd_w, self.res_r):
            try:
                os.close(fd)
            except OSError:
                pass


def _shutdown(holder: list, folder: str, owner: int) -> None:
    if holder and holder[0] is not None:
        holder[0].end()
        holder[0] = None
    if os.getpid() == owner:  # a forked copy leaves the folder to the process that made it
        shutil.rmtree(folder, ignore_errors=True)


class IpoptServer:
    """One persistent ipopt process on one ``.nl`` file (module docstring).

    ``server``: the driver's path (:func:`find_server`); ``env``: the process's whole environment.  The caller
    writes the file to keep at ``nl_path`` (in the server's own folder) and sets ``n``, ``m``, its numbers of
    variables and rows.  The process starts at the first :meth:`solve` (and again after it died).
    """

    def __init__(self, server: str, env: dict[str, str]):
        self.server, self.env = server, dict(env)
        self.n = self.m = 0
        self.folder = tempfile.mkdtemp(prefix="robocop-ipopt-server-")
        self.nl_path = os.path.join(self.folder, "model.nl")
        self._holder: list = [None]
        self._pid = os.getpid()
        self._lock = threading.Lock()
        self.starts = self.replies = 0
        self._finalizer = weakref.finalize(self, _shutdown, self._holder, self.folder, os.getpid())

    @property
    def alive(self) -> bool:
        """Whether this process's child runs (in a forked copy: never — it starts its own)."""
        proc = self._holder[0]
        return proc is not None and proc.owner == os.getpid() and proc.proc.poll() is None

    def close(self) -> None:
        """End the process and remove its folder."""
        self._finalizer()

    def solve(
        self,
        options_text: str,
        x0: np.ndarray,
        bounds: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
        starts: tuple[np.ndarray | None, np.ndarray | None, np.ndarray | None] = (None, None, None),
        time_limit: float | None = None,
        during: Callable[[], None] | None = None,
    ) -> ServerReply:
        """Solve with these values: ``x0`` (n; NaN: no value), ``bounds`` = (xl, xu, gl, gu) with ±inf for
        none, ``starts`` = (row duals (m), zL (n), zU (n)), each None when not given.  ``during`` is called
        once the request is sent, while ipopt solves (this process would only wait); an ``Exception`` it raises
        is raised again after the reply was read, so the process is left ready for the next request."""
        if not self._finalizer.alive:
            raise RuntimeError("this IpoptServer was closed")
        request = self._request(options_text, x0, bounds, starts)
        failure: Exception | None = None
        with self._lock:
            begin = time.perf_counter()
            if not self.alive:
                self._start()
            proc = self._holder[0]
            try:
                try:
                    _write_all(proc.cmd_w, request)
                except BrokenPipeError:  # it died before taking the request: a new one takes it
                    self._start()
                    proc = self._holder[0]
                    try:
                        _write_all(proc.cmd_w, request)
                    except BrokenPipeError:  # and that one too: it cannot run
                        return self._failed(proc)
                if during is not None:
                    try:
                        during()
                    except Exception as err:  # noqa: BLE001 (raised again below, after the reply)
                        failure = err
                reply = self._read_reply(proc, time_limit, begin)
            except BaseException:  # an interrupt mid-solve leaves the child in an unknown state
                self._drop(proc)
                raise
            reply.seconds = time.perf_counter() - begin
            if not (reply.timed_out or reply.died):
                self.replies += 1
        if failure is not None:
            raise failure
        return reply

    # -- internals -----------------------------------------------------------------------------------------
    def _start(self) -> None:
        if self._holder[0] is not None:
            self._drop(self._holder[0])
        if self._pid != os.getpid():  # a forked copy: its own folder (with the file, if still there) and child
            self._pid = os.getpid()
            old = self.nl_path
            self.folder = tempfile.mkdtemp(prefix="robocop-ipopt-server-")
            self.nl_path = os.path.join(self.folder, "model.nl")
            if os.path.exists(old):
                shutil.copyfile(old, self.nl_path)
            self._finalizer.detach()
            self._holder = [None]
            self._finalizer = weakref.finalize(self, _shutdown, self._holder, self.folder, self._pid)
        self._holder[0] = _Process(self.server, self.nl_path, self.folder, self.env)
        self.starts += 1

    def _drop(self, proc: _Process) -> None:
        proc.end()
        if self._holder[0] is proc:
            self._holder[0] = None

    def _request(self, options_text: str, x0: np.ndarray, bounds: tuple, starts: tuple) -> bytes:
        text = options_text.encode()
        flags = sum(1 << i for i, s in enumerate(starts) if s is not None)
        arrays = [x0, *bounds, *(s for s in starts if s is not None)]
        sizes = [self.n, self.n, self.n, self.m, self.m]
        sizes += [size for size, s in zip((self.m, self.n, self.n), starts) if s is not None]
        for array, size in zip(arrays, sizes):
            if array.shape != (size,):
                raise ValueError(f"IpoptServer.solve: an array of shape {array.shape}, expected ({size},)")
        head = struct.pack("=IIQ", _REQUEST, _SOLVE, len(text)) + text + struct.pack("=I", flags)
        return head + b"".join(np.ascontiguousarray(a, dtype=np.float64).tobytes() for a in arrays)

    def _read_reply(self, proc: _Process, time_limit: float | None, begin: float) -> ServerReply:
        deadline = None if time_limit is None else begin + time_limit
        head = _read_exact(proc.res_r, _REPLY_HEAD.size, deadline)
        if head is None or len(head) < _REPLY_HEAD.size:
            return self._failed(proc, timed_out=head is None)
        magic, app_status, solver_return, iterations, objective, length = _REPLY_HEAD.unpack(head)
        if magic != _REPLY:
            return self._failed(proc, died="a reply without the driver's mark")
        text = _read_exact(proc.res_r, length, deadline)
        if text is None or len(text) < length:
            return self._failed(proc, timed_out=text is None)
        log = text.decode("utf-8", errors="replace") + proc.new_output()
        arrays: list = [None] * 4
        if solver_return >= 0:
            size = 8 * (3 * self.n + self.m)
            body = _read_exact(proc.res_r, size, deadline)
            if body is None or len(body) < size:
                return self._failed(proc, timed_out=body is None)
            flat = np.frombuffer(body, dtype=np.float64)
            n, m = self.n, self.m
            arrays = [flat[:n], flat[n : n + m], flat[n + m : 2 * n + m], flat[2 * n + m :]]
        return ServerReply(app_status, solver_return, iterations, objective, *arrays, log, 0.0)

    def _failed(self, proc: _Process, timed_out: bool = False, died: str = "") -> ServerReply:
        """The child timed out or ended without a (whole) reply: it is killed and dropped."""
        if timed_out:
            proc.kill()
        else:
            try:
                proc.proc.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                proc.kill()
            code = proc.proc.returncode
            died = died or (
                f"it was killed by {signal.Signals(-code).name}"
                if code is not None and code < 0
                else f"it exited with code {code}"
            )
        log = proc.new_output()
        self._drop(proc)
        return ServerReply(None, -1, -1, float("nan"), None, None, None, None, log, 0.0, timed_out, died or "")


_PIPE_BYTES = 1 << 20  # a request or reply of ~100 k numbers fits, so neither side waits for the other to read
_F_SETPIPE_SZ = getattr(fcntl, "F_SETPIPE_SZ", 1031)  # Linux's fcntl for a pipe's buffer size


def _widen(fd: int) -> None:
    """Give the pipe a buffer of :data:`_PIPE_BYTES` (Linux's default 64 KiB holds a request of ~8000
    numbers: a larger one waited for the driver to read); where the system refuses, it stays as it is."""
    try:
        fcntl.fcntl(fd, _F_SETPIPE_SZ, _PIPE_BYTES)
    except OSError:
        pass


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view) :]


def _read_exact(fd: int, size: int, deadline: float | None) -> bytes | None:
    """``size`` bytes from ``fd``; fewer when the writer closed it; None when ``deadline`` passed first."""
    chunks, got = [], 0
    while got < size:
        if deadline is not None:
            left = deadline - time.perf_counter()
            if left <= 0 or not select.select([fd], [], [], left)[0]:
                return None
        chunk = os.read(fd, size - got)
        if not chunk:
            break
        chunks.append(chunk)
        got += len(chunk)
    return b"".join(chunks)
