"""Shared test setup: example problem classes are importable as top-level modules."""

import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture(scope="session")
def ipopt():
    """The ipopt executable the package will use (provisioned by `make test`); fails loudly if missing."""
    from pyomo_robocop import find_ipopt

    return find_ipopt()
