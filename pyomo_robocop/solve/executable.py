"""Which ipopt executable is used, decided in one place.

Order: the ``ROBOCOP_IPOPT`` environment variable (a path) — then an ``ipopt`` on ``PATH`` (the user's own)
— then the one ``make`` provisions into the virtualenv (``<venv>/bin/ipopt``, built by
``scripts/provision_ipopt.sh``).  A user's own executable always wins over ours.
"""

from __future__ import annotations

import functools
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

from pyomo_robocop.errors import LOGGER, RobocopError
from pyomo_robocop.solve.process import run_process

ENV_VAR = "ROBOCOP_IPOPT"

INSTALL_HINT = (
    "No ipopt executable was found. Run `make demo` or `make test` in the pyomo-robocop checkout (it builds "
    "one into .venv/bin/ipopt), install one yourself (Debian 13: `apt-get install coinor-ipopt`; conda: "
    "`conda install -c conda-forge ipopt`; or the `idaes get-extensions` binaries), or set the environment "
    f"variable {ENV_VAR}=/path/to/ipopt."
)


class IpoptNotFoundError(RobocopError, RuntimeError):
    """No usable ipopt executable; the message says how to get one."""


@dataclass(frozen=True)
class IpoptExecutable:
    """A located ipopt: its path, where it came from, and its version as a tuple (e.g. (3, 11, 9))."""

    path: str
    source: str
    version: tuple[int, ...]
    banner: str

    @property
    def version_string(self) -> str:
        return ".".join(map(str, self.version))


def _candidates() -> list[tuple[str, str]]:
    found = []
    env = os.environ.get(ENV_VAR)
    if env:
        found.append((env, f"${ENV_VAR}"))
    on_path = shutil.which("ipopt")
    if on_path:
        found.append((on_path, "PATH"))
    venv = Path(sys.prefix) / "bin" / "ipopt"
    if venv.exists():
        found.append((str(venv), "virtualenv"))
    return found


@functools.cache
def _probe(path: str) -> tuple[tuple[int, ...], str]:
    try:
        proc = subprocess.run([path, "-v"], check=False, capture_output=True, text=True, timeout=60)
    except (OSError, subprocess.TimeoutExpired) as err:
        raise IpoptNotFoundError(f"{path} could not be run ({err}). {INSTALL_HINT}") from None
    text = proc.stdout + proc.stderr
    match = re.search(r"Ipopt\s+(\d+)\.(\d+)\.(\d+)", text)
    if not match:
        raise IpoptNotFoundError(f"{path} -v printed no Ipopt version: {text.strip()[:200]!r}. {INSTALL_HINT}")
    line = next(ln for ln in text.splitlines() if "Ipopt" in ln)
    return tuple(int(g) for g in match.groups()), line.strip()


def find_ipopt() -> IpoptExecutable:
    """The ipopt executable to use; raises :class:`IpoptNotFoundError` with install instructions."""
    candidates = _candidates()
    env = os.environ.get(ENV_VAR)
    if env and not (os.path.isfile(env) and os.access(env, os.X_OK)):
        raise IpoptNotFoundError(f"{ENV_VAR}={env!r} is not an executable file. {INSTALL_HINT}")
    if not candidates:
        raise IpoptNotFoundError(INSTALL_HINT)
    path, source = candidates[0]
    version, banner = _probe(path)
    return IpoptExecutable(path, source, version, banner)


# -- the executable's own option list -----------------------------------------------------------------------------
# a one-variable .nl file (min (x - 1)², as Pyomo's writer writes it): the executable prints its documentation
# of every option while it solves it
_PROBE_NL = (
    "g3 1 1 0\t# problem unknown\n 1 0 1 0 0 \t# vars, constraints, objectives, ranges, eqns\n 0 1 0 0 0 0\t# "
    "nonlinear constrs, objs; ccons: lin, nonlin, nd, nzlb\n 0 0\t# network constraints: nonlinear, linear\n"
    " 0 1 0 \t# nonlinear vars in constraints, objectives, both\n 0 0 0 1\t# linear network variables; functions;"
    " arith, flags\n 0 0 0 0 0 \t# discrete variables: binary, integer, nonlinear (b,c,o)\n 0 1 \t# nonzeros in "
    "Jacobian, obj. gradient\n 0 0\t# max name lengths: constraints, variables\n 0 0 0 0 0\t# common exprs: "
    "b,c,o,c1,o1\nO0 0\no5\no0\nv0\nn-1\nn2\nx1\n0 1.0\nr\nb\n3\nk0\nG0 1\n0 0\n"
)
_PROBE_SECONDS = 10.0
_NUMERIC = re.compile(r"^(\w+)\s+(\S+)\s+(<=|<)\s+\(\s*(\S+)\)\s+(<=|<)\s+(\S+)\s*$")
_STRING = re.compile(r'^(\w+)\s+\("(.*)"\)\s*$')
_VALUE = re.compile(r"^\s+- (\S+)")


@dataclass(frozen=True)
class OptionSpec:
    """One option as the executable documents it: ``kind`` ``"number"`` (integer or real) or ``"string"``; for
    numbers the range (None: unbounded; ``*_strict`` for ``<``), for strings the documented ``values``."""

    name: str
    kind: str
    lower: float | None = None
    lower_strict: bool = False
    upper: float | None = None
    upper_strict: bool = False
    values: tuple[str, ...] = ()

    def admits(self, number: float) -> bool:
        if self.lower is not None and (number < self.lower or (self.lower_strict and number == self.lower)):
            return False
        return not (
            self.upper is not None and (number > self.upper or (self.upper_strict and number == self.upper))
        )

    def describe(self) -> str:
        low = "-inf" if self.lower is None else f"{self.lower:g}"
        high = "+inf" if self.upper is None else f"{self.upper:g}"
        return (
            f"{low} {'<' if self.lower_strict else '<='} {self.name} {'<' if self.upper_strict else '<='} {high}"
        )


def parse_option_documentation(text: str) -> dict[str, OptionSpec]:
    """The options in Ipopt's ``print_options_documentation`` output (both 3.11's and 3.14's layout)."""
    out: dict[str, OptionSpec] = {}
    current: str | None = None
    for line in text.splitlines():
        numeric = _NUMERIC.match(line)
        string = _STRING.match(line)
        if numeric:
            name, low, low_op, _, high_op, high = numeric.groups()
            out[name] = OptionSpec(name, "number", _bound(low), low_op == "<", _bound(high), high_op == "<")
            current = None
        elif string:
            current = string.group(1)
            out[current] = OptionSpec(current, "string")
        elif current is not None and (value := _VALUE.match(line)):
            spec = out[current]
            out[current] = OptionSpec(current, "string", values=(*spec.values, value.group(1)))
        elif line and not line[0].isspace():
            current = None
    return out


def _bound(text: str) -> float | None:
    try:
        value = float(text)
    except ValueError:
        return None
    return None if math.isinf(value) else value


class _ProbeTimedOut(Exception):
    """The executable did not answer the options probe within its limit (nothing is cached then)."""


def _probe_run(path: str, option_lines: str, limit: float = _PROBE_SECONDS) -> str:
    """Ipopt's output on the one-variable probe file with ``option_lines`` in its options file; raises
    :class:`_ProbeTimedOut` when it takes longer than ``limit`` seconds."""
    with tempfile.TemporaryDirectory(prefix="robocop-ipopt-options-") as folder:
        nl, opt = os.path.join(folder, "probe.nl"), os.path.join(folder, "ipopt.opt")
        with open(nl, "w") as fh:
            fh.write(_PROBE_NL)
        with open(opt, "w") as fh:
            fh.write(option_lines + "max_iter 0\n")
        env = {**os.environ, "ipopt_options": ""}
        cmd = [path, nl, "-AMPL", f"option_file_name={opt}"]
        outcome = run_process(cmd, folder, env, os.path.join(folder, "log"), limit)
    if outcome.timed_out:
        raise _ProbeTimedOut(f"{path} did not answer the options probe within {limit:g} s")
    return outcome.log


_CATALOGUES: dict[tuple[str, float], dict[str, OptionSpec] | None] = {}  # (path, mtime) → what it documents


def _catalogue(path: str, mtime: float, limit: float) -> dict[str, OptionSpec] | None:
    if (path, mtime) not in _CATALOGUES:  # a timed-out probe raises and leaves nothing here
        found = parse_option_documentation(_probe_run(path, "print_options_documentation yes\n", limit))
        _CATALOGUES[path, mtime] = found if len(found) > 20 else None  # not Ipopt's documentation: no checks
    return _CATALOGUES[path, mtime]


@functools.cache
def _undocumented(path: str, mtime: float, name: str, value: str) -> str | None:
    found = re.search(r"Exception message: (.*not a valid option.*)", _probe_run(path, f"{name} {value}\n"))
    return found.group(1).strip() if found else None


def option_catalogue(exe: IpoptExecutable, time_limit: float | None = None) -> dict[str, OptionSpec] | None:
    """The options ``exe`` documents (name → :class:`OptionSpec`), read once per executable file; None when it
    prints no documentation (then names and values are not checked against it).

    The probe is part of the caller's run: it gets at most a quarter of ``time_limit`` (and 10 s).  An
    executable that does not answer in time is not checked this once (logged) and asked again next time."""
    limit = _PROBE_SECONDS if time_limit is None else min(_PROBE_SECONDS, 0.25 * time_limit)
    try:
        return _catalogue(exe.path, os.stat(exe.path).st_mtime, limit)
    except OSError:
        return None
    except _ProbeTimedOut as err:
        LOGGER.warning("options not checked against the executable's documentation: %s", err)
        return None


def undocumented_option_error(exe: IpoptExecutable, name: str, value: str) -> str | None:
    """Ipopt's own complaint when ``name`` is not an option of ``exe`` at all (None: it takes it, e.g. ``sb``,
    which Ipopt knows without documenting it); asked once per executable and option."""
    try:
        return _undocumented(exe.path, os.stat(exe.path).st_mtime, name, value)
    except (OSError, _ProbeTimedOut):
        return None
