"""Learned models compiled to AMPL imported functions: the route, the build and the per-user cache.

A trained model's C source (:mod:`.c_source`) is compiled with the system C compiler (``$CC``, else ``cc``
or ``gcc``; ``-O2 -shared -fPIC``) against ASL's ``funcadd.h`` (``$ROBOCOP_FUNCADD_INCLUDE``, else Debian's
``/usr/include/ampl-netlib-solvers`` from ``libamplsolver-dev``) into a shared library named by the hash of
the model's parameters and the generator version, in the user's cache (``$ROBOCOP_LEARNED_CACHE``, else
``$XDG_CACHE_HOME/pyomo-robocop/learned`` or ``~/.cache/pyomo-robocop/learned``; a folder owned by the user
and writable by nobody else, since the libraries found there are loaded into the solver).  A library already
in the cache is used as it is; a build writes to a temporary name and renames, so concurrent builds (threads or
processes) are safe.  The model then holds ``ExternalFunction`` calls (Pyomo's AMPL external functions) to
that library: Pyomo evaluates them through ctypes, the ``.nl`` writer names the library and
:func:`~pyomo_robocop.solve.ipopt.run_ipopt` hands it to the ipopt executable (``PYOMO_AMPLFUNC``).

The route is chosen by ``compiled``: ``True`` (compiled, or a :class:`LearnedCompileError` with the
compiler's message), ``False`` (Pyomo expressions) or ``"auto"`` (compiled when a compiler and the header
exist, else the expressions, with the reason logged once).
"""

from __future__ import annotations

import hashlib
import logging
import os
import shutil
import stat
import subprocess
import tempfile
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pyomo.environ as pe

from pyomo_robocop.errors import RobocopError
from pyomo_robocop.learned.c_source import GENERATOR_VERSION, function_names

LOGGER = logging.getLogger("pyomo_robocop.learned.compiled")

CACHE_ENV = "ROBOCOP_LEARNED_CACHE"
INCLUDE_ENV = "ROBOCOP_FUNCADD_INCLUDE"
HEADER_DIRS = ("/usr/include/ampl-netlib-solvers",)
CFLAGS = ("-O2", "-shared", "-fPIC", "-Werror=implicit-function-declaration")
ROUTES = (True, False, "auto")

_LOCK = threading.Lock()  # guards the memos below and one build per library at a time in this process
_LIBRARIES: dict[tuple, CompiledModel | LearnedCompileError] = {}  # (hash, toolchain, library)
_EXTERNALS: dict[tuple[str, str], Any] = {}
_LOGGED: set[str] = set()


class LearnedCompileError(RobocopError, RuntimeError):
    """A learned model could not be compiled (no compiler or header, a compile error, an unsafe cache)."""


@dataclass(frozen=True)
class Toolchain:
    """The C compiler and the folder holding ``funcadd.h``."""

    compiler: str
    include: Path


@dataclass(frozen=True)
class CompiledModel:
    """A compiled model: the absolute ``library`` path and the AMPL function of each output."""

    library: Path
    functions: tuple[str, ...]

    def calls(self, inputs: Sequence[Any]) -> list:
        """One Pyomo ``ExternalFunction`` expression per output, of the raw ``inputs``."""
        return [_external(self.library, name)(*inputs) for name in self.functions]


def check_route(compiled: Any) -> None:
    if not any(compiled is r or (isinstance(r, str) and compiled == r) for r in ROUTES):
        raise ValueError(f"compiled={compiled!r}: use True, False or 'auto'")


def find_toolchain() -> Toolchain | str:
    """The compiler and ``funcadd.h`` folder, or a sentence saying which one is missing."""
    named = os.environ.get("CC")
    compiler = shutil.which(named) if named else (shutil.which("cc") or shutil.which("gcc"))
    if compiler is None:
        return (
            f"no C compiler ({'$CC = ' + repr(named) + ' not found' if named else 'neither cc nor gcc on PATH'})"
        )
    dirs = [os.environ[INCLUDE_ENV]] if os.environ.get(INCLUDE_ENV) else list(HEADER_DIRS)
    for folder in dirs:
        if (Path(folder) / "funcadd.h").is_file():
            return Toolchain(compiler, Path(folder).resolve())
    return (
        f"no funcadd.h in {', '.join(dirs)} (install Debian's libamplsolver-dev or set ${INCLUDE_ENV} to the "
        "folder holding ASL's funcadd.h)"
    )


def cache_dir() -> Path:
    """The user's library cache (module docstring), created if needed; LearnedCompileError if it is unsafe."""
    if os.environ.get(CACHE_ENV):
        folder = Path(os.environ[CACHE_ENV]).expanduser()
    else:
        base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
        folder = Path(base) / "pyomo-robocop" / "learned"
    folder = folder.resolve()
    try:
        folder.mkdir(parents=True, exist_ok=True, mode=0o700)
        info = folder.stat()
    except OSError as exc:
        raise LearnedCompileError(
            f"cannot create the learned-model cache {folder}: {exc} (set ${CACHE_ENV})"
        ) from exc
    if info.st_uid != os.getuid() or info.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        raise LearnedCompileError(
            f"the learned-model cache {folder} is not owned by this user or is writable by others; its libraries "
            f"would be loaded into the solver. Use a private folder (set ${CACHE_ENV})"
        )
    return folder


def fingerprint(kind: str, parts: Sequence[Any]) -> str:
    """Hex sha256 of the generator version, the compiler flags, ``kind`` and the parameters ``parts``."""
    h = hashlib.sha256(f"{GENERATOR_VERSION}|{' '.join(CFLAGS)}|{kind}".encode())
    for part in parts:
        if isinstance(part, str):
            h.update(b"s" + part.encode())
        else:
            arr = np.ascontiguousarray(part, dtype=np.float64)
            h.update(repr(arr.shape).encode() + arr.tobytes())
    return h.hexdigest()


def build(source: str, library: Path, toolchain: Toolchain) -> None:
    """Compile ``source`` into ``library`` (through a temporary name in the same folder, then renamed)."""
    fd, tmp = tempfile.mkstemp(prefix=library.stem + ".", suffix=".tmp", dir=library.parent)
    os.close(fd)
    c_file = Path(tmp).with_suffix(".c")
    try:
        c_file.write_text(source)
        cmd = [toolchain.compiler, *CFLAGS, f"-I{toolchain.include}", "-o", tmp, str(c_file), "-lm"]
        done = subprocess.run(cmd, check=False, capture_output=True, text=True)
        if done.returncode != 0:
            message = (done.stderr or done.stdout).strip()
            raise LearnedCompileError(f"compiling a learned model failed ({' '.join(cmd)}):\n{message[-4000:]}")
        os.replace(c_file, library.with_suffix(".c"))  # kept beside the library for reading
        os.replace(tmp, library)
    finally:
        for leftover in (tmp, c_file):
            if os.path.exists(leftover):
                os.remove(leftover)


def compile_model(kind: str, parts: Sequence[Any], n_out: int, source: Callable[[str], str]) -> CompiledModel:
    """The compiled library of a model with parameters ``parts`` (built unless cached).

    ``source(prefix)`` returns the C file whose AMPL functions are ``<prefix>_<k>``, k < ``n_out``."""
    key = fingerprint(kind, parts)
    with _LOCK:
        toolchain = find_toolchain()
        if isinstance(toolchain, str):
            raise LearnedCompileError(f"cannot compile a learned model: {toolchain}")
        prefix = f"robocop_{kind}_{key[:16]}"
        library = cache_dir() / f"{prefix}.so"
        memo = (key, toolchain, library)
        known = _LIBRARIES.get(memo)
        if isinstance(known, LearnedCompileError):
            raise known  # a failed build is not retried for every call site
        if known is not None:
            return known
        if not library.is_file():
            LOGGER.info("compiling %s into %s", kind, library)
            try:
                build(source(prefix), library, toolchain)
            except LearnedCompileError as exc:
                _LIBRARIES[memo] = exc
                raise
        compiled = CompiledModel(library, tuple(function_names(prefix, n_out)))
        _LIBRARIES[memo] = compiled
        return compiled


def _external(library: Path, name: str) -> Any:
    # one ExternalFunction per function, shared by every call (the .nl writer declares each once)
    with _LOCK:
        fcn = _EXTERNALS.get((str(library), name))
        if fcn is None:
            fcn = pe.ExternalFunction(library=str(library), function=name)
            fcn.construct()
            _EXTERNALS[(str(library), name)] = fcn
        return fcn


def _log_once(level: int, message: str) -> None:
    if message not in _LOGGED:
        _LOGGED.add(message)
        LOGGER.log(level, message)


def compiled_calls(
    compiled: Any,
    what: str,
    kind: str,
    parts: Sequence[Any],
    inputs: Sequence[Any],
    source: Callable[[str], str],
    n_out: int,
) -> list | None:
    """The outputs of a model at ``inputs`` as compiled-function calls, or None for the expression route.

    ``compiled`` True / False / "auto" (module docstring); ``what`` names the model in messages."""
    check_route(compiled)
    if compiled is False:
        return None
    if compiled == "auto":
        toolchain = find_toolchain()
        if isinstance(toolchain, str):
            _log_once(logging.INFO, f"{what}: evaluated as Pyomo expressions ({toolchain})")
            return None
    try:
        model = compile_model(kind, parts, n_out, source)
    except LearnedCompileError as exc:
        if compiled is True:
            raise
        _log_once(logging.WARNING, f"{what}: evaluated as Pyomo expressions, compiling failed: {exc}")
        return None
    return model.calls(inputs)
