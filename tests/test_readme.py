"""The README's code blocks run as written and give the numbers they claim."""

import re
from pathlib import Path

import pytest

README = (Path(__file__).resolve().parents[1] / "README.md").read_text()
BLOCKS = re.findall(r"```python\n(.*?)```", README, re.S)


def test_class_protocol_example(ipopt, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # it writes pendulum.png into the working directory
    namespace = {}
    exec(BLOCKS[0], namespace)
    assert namespace["res"].status == "optimal"
    assert namespace["res"].objective == pytest.approx(19.88562742, rel=1e-8)
    assert (tmp_path / "pendulum.png").exists()


def test_pythonic_example(ipopt):
    namespace = {}
    exec(BLOCKS[1], namespace)  # complete on its own: imports included
    assert namespace["res"].status == "optimal"
    # the ω̇ row divided by I instead of multiplied: same NLP up to row scaling, same optimum
    assert namespace["res"].objective == pytest.approx(19.88562742, rel=1e-6)


def test_contacts_block(ipopt):
    namespace = {}
    exec(BLOCKS[2], namespace)
    out, results = namespace["out"], namespace["results"]
    assert out.status == "optimal" and out.objective == pytest.approx(1.0, abs=1e-6)
    assert out.residual.value <= 1e-8
    assert namespace["check_optimal_termination"](results)


def test_every_block_is_tested():
    assert len(BLOCKS) == 3
