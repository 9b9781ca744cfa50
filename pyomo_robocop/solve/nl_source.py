"""Where the ipopt runner's ``.nl`` file comes from, and how the ``.sol`` file goes back into the model.

An *NL source* writes the model's ``.nl`` file to a path it is given and returns an :class:`NlFile`: the
writer's symbol map (``v0``, ``c0``, ``o0`` … → the model's components, for reading the ``.sol``), the
variables in the file's order and the external-function libraries the file calls.  Two sources exist:

* :class:`PyomoNlWriter` — Pyomo's NL writer (``pyomo.repn.plugins.nl_writer.NLWriter``, ``WriterFactory('nl')``)
  in the configuration of its legacy call interface, the one ``SolverFactory('ipopt')`` writes through: no scaling,
  no linear presolve, trivial rows kept.  The file is byte for byte the one SolverFactory writes.
* :class:`~pyomo_robocop.solve.nl_cache.NlCache` — the same file, rewritten only in its value segments between
  solves that differ only in values.

:func:`load_sol` reads the ``.sol`` (:mod:`~pyomo_robocop.solve.sol_file`, else Pyomo's reader
``ReaderFactory(ResultsFormat.sol)``) and loads the point and the import suffixes (``dual``, ``ipopt_zL_out``
…) as ``SolverFactory('ipopt').solve`` + ``load_from`` do.
"""

from __future__ import annotations

import io
import logging
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from functools import partial
from typing import Any, Protocol

import pyomo.environ as pe
from pyomo.common.errors import InvalidValueError
from pyomo.common.fileutils import find_library
from pyomo.core.base.suffix import active_import_suffix_generator
from pyomo.opt import ReaderFactory, ResultsFormat, SolverResults
from pyomo.repn.plugins.nl_writer import NLWriter

from pyomo_robocop._pyomo_compat import load_sol_results, nl_symbol_map
from pyomo_robocop.errors import RobocopError
from pyomo_robocop.solve.sol_file import load_sol_fast


class _QuietThread(logging.Filter):
    """Drops the records of the threads inside :func:`quiet_pyomo`; other threads log as usual."""

    def __init__(self) -> None:
        super().__init__()
        self.local = threading.local()

    def filter(self, record: logging.LogRecord) -> bool:
        if not getattr(self.local, "depth", 0):
            return True
        self.local.dropped.append(record.getMessage())
        return False


_QUIET = _QuietThread()
# the loggers of the writer's warnings (suffix keys not in the file …) and of load_from's (a non-optimal point)
for _name in ("pyomo.repn.plugins.nl_writer", "pyomo.repn.util", "pyomo.repn.ampl", "pyomo.core"):
    logging.getLogger(_name).addFilter(_QUIET)


@contextmanager
def quiet_pyomo() -> Iterator[list[str]]:
    """Pyomo's warnings from writing the file and loading the point stay quiet in this thread, as on the
    SolverFactory route (``LoggingIntercept`` would swap the loggers' handlers for every thread at once);
    yields the list of the messages kept back."""
    depth = getattr(_QUIET.local, "depth", 0)
    if not depth:
        _QUIET.local.dropped = []
    _QUIET.local.depth = depth + 1
    try:
        yield _QUIET.local.dropped
    finally:
        _QUIET.local.depth -= 1


class NlWriteError(RobocopError, ValueError):
    """The model cannot be written as an ``.nl`` file (e.g. no variable appears in it)."""


class SolReadError(RobocopError, ValueError):
    """The ``.sol`` file the executable left could not be read."""


@dataclass
class NlFile:
    """What a source wrote: ``symbol_map`` (the writer's labels → components), ``variables`` in the file's order,
    ``libraries`` (external-function libraries, absolute paths where found), ``how`` it was made
    (``"solverfactory"`` for Pyomo's writer; ``"full"`` / ``"cached"`` for the cache) and ``seconds`` it took."""

    symbol_map: Any  # a SymbolMap, or a function that makes one (made at the first symbols())
    variables: list = field(default_factory=list)
    libraries: list[str] = field(default_factory=list)
    how: str = ""
    seconds: float = 0.0
    rows: list | None = None  # the file's rows in order, where the source knows them (else from symbol_map)

    def symbols(self) -> Any:
        """The writer's symbol map (made now if the source left it to be made on first use)."""
        if callable(self.symbol_map):
            self.symbol_map = self.symbol_map()
        return self.symbol_map

    def file_rows(self) -> list:
        """The file's rows (``c0``, ``c1`` … of the symbol map) in order."""
        if self.rows is None:
            by_symbol = self.symbols().bySymbol
            count = sum(1 for label in by_symbol if label[:1] == "c" and label[1:].isdigit())
            self.rows = [by_symbol[f"c{i}"] for i in range(count)]
        return self.rows


class NlSource(Protocol):
    """Anything that writes ``model``'s ``.nl`` file for the runner."""

    model: pe.Block

    def write_nl(self, path: str) -> NlFile: ...


def legacy_config(writer: NLWriter) -> Any:
    """The writer configuration of ``NLWriter.__call__``, the interface SolverFactory('ipopt') writes through
    (``pyomo/repn/plugins/nl_writer.py``; SolverFactory passes no io_options)."""
    config = writer.config({})
    config.scale_model = False
    config.linear_presolve = False
    config.skip_trivial_constraints = False
    return config


def write_with_pyomo(model: pe.Block, writer: NLWriter, config: Any, path: str) -> tuple[str, Any]:
    """Write ``model`` with Pyomo's writer to ``path``; returns (the text, the writer's ``NLWriterInfo``).

    The writer's warnings (e.g. suffix keys not in the file) stay quiet, as on the SolverFactory route; a model
    without variables is refused as ``NLWriter.__call__`` refuses it."""
    stream = io.StringIO()
    try:
        with quiet_pyomo() as dropped:
            info = writer.write(model, stream, config=config)
    except InvalidValueError as err:  # e.g. log of a fixed 0: the writer cannot emit the NaN it evaluates to
        reason = " ".join(str(err).split())
        raise NlWriteError(f"{model.name} cannot be written as an .nl file: {reason}") from None
    # Pyomo before 6.9 logs the same evaluation failure and writes on (a NaN constant Ipopt cannot use)
    failed = [m for m in dropped if m.startswith("Exception encountered evaluating expression")]
    if failed:
        reason = " ".join(failed[0].split())
        raise NlWriteError(f"{model.name} cannot be written as an .nl file: {reason}")
    if not info.variables:
        raise NlWriteError(
            f"{model.name}: no variables appear in the model's active constraints or objective; the NL file "
            "interface (and so ipopt) cannot take it"
        )
    text = stream.getvalue()
    with open(path, "w", newline="") as fh:
        fh.write(text)
    return text, info


def libraries(info: Any) -> list[str]:
    """The external-function libraries of a written file, as the writer resolves them (absolute where found)."""
    return [find_library(lib.strip()) or lib.strip() for lib in info.external_function_libraries]


class PyomoNlWriter:
    """The default NL source: Pyomo's writer, as SolverFactory('ipopt') calls it, for every solve.

    ``column_order``: the writer's preferred variable order (a list of variables; the NL format still puts the
    nonlinear variables first, keeping this order within each group); None (the default, as SolverFactory): the
    order of first appearance.  An element-by-element order as CasADi's did not change Ipopt's time per
    iteration beyond noise (``benchmarks/factorisation.py``), so the package keeps the default."""

    def __init__(self, model: pe.Block, column_order: list | None = None):
        self.model = model
        self._writer = NLWriter()
        self._config = legacy_config(self._writer)
        self._config.column_order = column_order

    def write_nl(self, path: str) -> NlFile:
        start = time.perf_counter()
        _, info = write_with_pyomo(self.model, self._writer, self._config, path)
        seconds = time.perf_counter() - start
        # the symbol map is only needed by Pyomo's .sol reader, the fallback of load_sol: made on first use
        symbol_map = partial(nl_symbol_map, self._writer, info)
        return NlFile(symbol_map, info.variables, libraries(info), "solverfactory", seconds, info.constraints)


def load_sol(model: pe.Block, path: str, nl: NlFile) -> bool:
    """Load the ``.sol`` at ``path`` into ``model`` as SolverFactory('ipopt') + ``load_from`` do: the variables'
    values and the active import suffixes.  Returns whether a point was loaded (a ``.sol`` of a failed run
    holds none).  Raises :class:`SolReadError` when the file cannot be read."""
    with open(path) as fh:
        text = fh.read()
    try:
        fast = load_sol_fast(model, text, nl.variables, nl.file_rows())
    except ValueError as err:
        head = text.strip()[:200].replace("\n", " | ")
        raise SolReadError(f"the .sol file could not be read ({err}); it begins: {head!r}") from None
    if fast is not None:
        return fast
    body = text.find("\nOptions\n")
    if body >= 0 and "\n\n" in text[body:].rstrip():
        # Pyomo's reader loops forever on a blank line among the suffixes; after the message none carries anything
        lines = text[body + 1 :].splitlines(keepends=True)
        with open(path, "w") as fh:
            fh.write(text[: body + 1] + "".join(line for line in lines if line.strip()))
    names = [name for name, _ in active_import_suffix_generator(model)]
    try:
        results = ReaderFactory(ResultsFormat.sol)(path, res=SolverResults(), suffixes=names)
        if len(results.solution) == 0:
            return False
        values = results.solution(0).variable
        if len(values) != len(nl.variables):
            raise ValueError(f"it holds {len(values)} variable values, the .nl file has {len(nl.variables)}")
    except (ValueError, IndexError, KeyError, TypeError) as err:
        reason = str(err).split("\n")[0]
        head = text.strip()[:200].replace("\n", " | ")
        raise SolReadError(f"the .sol file could not be read ({reason}); it begins: {head!r}") from None
    results.solver.error_rc = 0
    # Pyomo warns when loading a non-optimal point; the run's status already says what happened
    with quiet_pyomo():
        load_sol_results(model, results, nl.symbols())
    return True
