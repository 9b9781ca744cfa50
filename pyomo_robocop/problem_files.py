"""Load a PyRoboCOP problem-class file as it is: :func:`load_problem_file`.

PyRoboCOP's own class files were written for NumPy 1.x: they use names NumPy 2 removed (``np.Infinity``,
``np.infty``, ``np.NaN`` …), often import scipy, and build expressions with ``np.linalg.norm``.  The loader
executes such a file as a fresh module whose ``import numpy`` (and ``from numpy import …``) gives a
*module-local* proxy of numpy that adds the removed names (:data:`REMOVED_ALIASES`, only those the installed
NumPy lacks); the global ``numpy`` module is not touched, so nothing else in the process sees the aliases.
A missing scipy is reported with the extra that provides it (``pip install pyomo-robocop[pyrobocop]``).

A zero-norm start (``np.linalg.norm(v)`` with ``v = 0`` at the initial guess: ``sqrt'(0)`` cannot be evaluated)
is handled by the runner, not here: a run that fails at its first evaluation is retried once from a start
nudged off the singular point (:mod:`pyomo_robocop.solve.ipopt`).
"""

from __future__ import annotations

import builtins
import inspect
import itertools
import sys
import types
from pathlib import Path
from typing import Any

import numpy as np

from pyomo_robocop.errors import RobocopError
from pyomo_robocop.problem import REQUIRED_METHODS

#: names NumPy 2 removed that PyRoboCOP-era files use, and what they meant
REMOVED_ALIASES: dict[str, Any] = {
    "Infinity": np.inf,
    "infty": np.inf,
    "Inf": np.inf,
    "PINF": np.inf,
    "NINF": -np.inf,
    "NaN": np.nan,
    "NAN": np.nan,
    "PZERO": 0.0,
    "NZERO": -0.0,
    "float_": np.float64,
    "complex_": np.complex128,
    "unicode_": np.str_,
    "string_": np.bytes_,
    "row_stack": np.vstack,
    "product": np.prod,
    "cumproduct": np.cumprod,
    "sometrue": np.any,
    "alltrue": np.all,
    "round_": np.round,
}

_counter = itertools.count()


class ProblemFileError(RobocopError, ImportError):
    """A problem file could not be loaded; the message names the file and what to do."""


class _NumpyProxy(types.ModuleType):
    """numpy as one loaded file sees it: every numpy name, plus the removed aliases numpy lacks."""

    def __init__(self) -> None:
        super().__init__("numpy", np.__doc__)
        self.__dict__["_missing"] = {k: v for k, v in REMOVED_ALIASES.items() if not _has(np, k)}

    def __getattr__(self, name: str) -> Any:
        missing = self.__dict__["_missing"]
        if name in missing:
            return missing[name]
        return getattr(np, name)

    def __dir__(self) -> list[str]:
        return sorted(set(dir(np)) | set(self.__dict__["_missing"]))


def _has(module: Any, name: str) -> bool:
    """Whether ``module.name`` exists (NumPy 2 raises AttributeError for the removed names)."""
    try:
        getattr(module, name)
    except AttributeError:
        return False
    return True


def numpy_for_files() -> types.ModuleType:
    """The numpy proxy :func:`load_problem_file` hands to a file (for inspection and tests)."""
    return _NumpyProxy()


def _importer(proxy: types.ModuleType):
    """An ``__import__`` that gives ``proxy`` for ``numpy`` and Python's own import for everything else."""
    real = builtins.__import__

    def load(name, globals=None, locals=None, fromlist=(), level=0):
        if level == 0 and (name == "numpy" or (name.startswith("numpy.") and not fromlist)):
            real(name, globals, locals, fromlist, level)  # the submodule is imported for real
            return proxy
        return real(name, globals, locals, fromlist, level)

    return load


def load_module(path: str | Path) -> types.ModuleType:
    """Execute the Python file ``path`` as a new module with the numpy proxy (module docstring); its folder is
    on ``sys.path`` while it runs, so files beside it can be imported.  Raises :class:`ProblemFileError`."""
    path = Path(path).resolve()
    if not path.is_file():
        raise ProblemFileError(f"{path}: no such file")
    name = f"pyomo_robocop_file_{next(_counter)}_{path.stem}"
    module = types.ModuleType(name)
    module.__file__ = str(path)
    namespace = dict(builtins.__dict__)
    namespace["__import__"] = _importer(numpy_for_files())
    module.__dict__["__builtins__"] = namespace
    sys.modules[name] = module  # dataclasses and pickling look classes up by their module
    sys.path.insert(0, str(path.parent))
    try:
        exec(compile(path.read_text(), str(path), "exec"), module.__dict__)
    except ModuleNotFoundError as err:
        sys.modules.pop(name, None)
        hint = " — install the extra: pip install 'pyomo-robocop[pyrobocop]'" if err.name == "scipy" else ""
        raise ProblemFileError(f"{path}: imports {err.name!r}, which is not installed{hint}") from err
    except Exception:
        sys.modules.pop(name, None)
        raise
    finally:
        sys.path.remove(str(path.parent))
    return module


def problem_classes(module: types.ModuleType) -> list[type]:
    """The classes defined in ``module`` that have every required method of the protocol (spec §1)."""
    return [
        obj
        for obj in vars(module).values()
        if inspect.isclass(obj)
        and obj.__module__ == module.__name__
        and all(callable(getattr(obj, m, None)) for m in REQUIRED_METHODS)
    ]


def load_problem_file(path: str | Path, class_name: str | None = None) -> type:
    """The problem class of a PyRoboCOP class file, loaded as it is (module docstring).

    ``class_name``: the class to return; by default the file's only class with the protocol's required
    methods.  Returns the class (instantiate it with its own arguments).  Raises :class:`ProblemFileError`
    when the file cannot be loaded, the class is missing, or the choice is ambiguous."""
    module = load_module(path)
    if class_name is not None:
        cls = getattr(module, class_name, None)
        if not inspect.isclass(cls):
            raise ProblemFileError(f"{path}: no class {class_name!r} (classes: {_names(problem_classes(module))})")
        return cls
    found = problem_classes(module)
    if len(found) != 1:
        what = "no class" if not found else f"{len(found)} classes ({_names(found)})"
        raise ProblemFileError(
            f"{path}: {what} with the methods {', '.join(REQUIRED_METHODS)}; pass class_name=... to choose"
        )
    return found[0]


def _names(classes: list[type]) -> str:
    return ", ".join(c.__name__ for c in classes) or "none"
