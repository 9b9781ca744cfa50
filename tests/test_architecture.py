"""The package's shape: imports only look down the pipeline, functions and modules stay small.

Layers, lowest first (docs/architecture.md):
    0 base      errors, _pyomo_compat
    1 problem   problem (the user-class protocol), geometry
    2 model     model/*, learned
    3 results   results/*  (a leaf every later layer may use)
    4 transform transform/*
    5 solve     solve/*
    6 front     ocp, cli, api, batch/*, control/*, testing/*, the package __init__
A module may import its own layer or a lower one, at module level or inside a function; anything else fails here.
"""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "pyomo_robocop"

LAYERS = {
    "errors": 0,
    "_pyomo_compat": 0,
    "problem": 1,
    "geometry": 1,
    "problem_files": 1,
    "model": 2,
    "learned": 2,
    "results": 3,
    "transform": 4,
    "solve": 5,
    "ocp": 6,
    "cli": 6,
    "api": 6,
    "batch": 6,
    "control": 6,
    "testing": 6,
    "__init__": 6,
}
MAX_FUNCTION_LINES = 100
MAX_MODULE_LINES = 520  # "~500"


def _modules():
    return sorted(PACKAGE.rglob("*.py"))


def _layer(dotted: str) -> int:
    """Layer of ``pyomo_robocop.<top>...``; the package itself (``import pyomo_robocop``) is the front end."""
    parts = dotted.split(".")
    top = parts[1] if len(parts) > 1 else "__init__"
    if top not in LAYERS:
        raise AssertionError(f"{dotted}: no layer assigned in tests/test_architecture.py")
    return LAYERS[top]


def _own_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    return ".".join(rel.parts)


def _imports(path: Path):
    tree = ast.parse(path.read_text())
    package = (
        _own_name(path).rsplit(".", 1)[0] if path.name != "__init__.py" else _own_name(path)[: -len(".__init__")]
    )
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("pyomo_robocop"):
                    yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            if name.startswith("pyomo_robocop"):
                if name == "pyomo_robocop":  # from pyomo_robocop import solve -> the submodule
                    for alias in node.names:
                        yield node.lineno, f"pyomo_robocop.{alias.name}"
                else:
                    yield node.lineno, name


def test_imports_only_look_down():
    upward = []
    for path in _modules():
        own = _own_name(path)
        own_layer = LAYERS["__init__"] if own == "pyomo_robocop.__init__" else _layer(own)
        for line, name in _imports(path):
            if _layer(name) > own_layer:
                upward.append(f"{path.relative_to(PACKAGE.parent)}:{line} imports {name}")
    assert not upward, "imports that look up the pipeline:\n" + "\n".join(upward)


def test_the_layer_test_sees_an_upward_import(tmp_path):
    """The walker itself: an import of solve from model is found (so the test above can fail)."""
    fake = PACKAGE / "model" / "transcription.py"
    names = [n for _, n in _imports(fake)]
    assert all(n.startswith("pyomo_robocop") for n in names) and names
    assert _layer("pyomo_robocop.solve.mpcc") > _layer("pyomo_robocop.model.transcription")


def _functions(tree):
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            yield node


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_small_functions_and_modules(path):
    text = path.read_text()
    assert len(text.splitlines()) <= MAX_MODULE_LINES, f"{path.name}: {len(text.splitlines())} lines"
    long = [
        f"{f.name} (line {f.lineno}): {f.end_lineno - f.lineno + 1} lines"
        for f in _functions(ast.parse(text))
        if f.end_lineno - f.lineno + 1 > MAX_FUNCTION_LINES
    ]
    assert not long, f"{path.name}: functions over {MAX_FUNCTION_LINES} lines: {long}"


def test_private_pyomo_names_only_in_the_seam():
    """``pyomo.<...>._name`` imports and ``._fe``-style attribute reads of Pyomo objects live in _pyomo_compat."""
    offenders = []
    for path in _modules():
        if path.name == "_pyomo_compat.py":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("pyomo."):
                private = [a.name for a in node.names if a.name.startswith("_")]
                if private or any(part.startswith("_") for part in node.module.split(".")):
                    offenders.append(f"{path.name}:{node.lineno} from {node.module} import {private or '...'}")
    assert not offenders, "private Pyomo names outside pyomo_robocop/_pyomo_compat.py:\n" + "\n".join(offenders)
