"""Every ```python block of the guide (docs/guide/*.md) runs verbatim, on its own, and its asserts hold."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
GUIDE = ROOT / "docs" / "guide"
BLOCKS = [
    pytest.param(block, id=f"{page.stem}-{i}")
    for page in sorted(GUIDE.glob("*.md"))
    for i, block in enumerate(re.findall(r"```python\n(.*?)```", page.read_text(), re.S))
]


def test_the_guide_has_its_pages():
    pages = {p.name for p in GUIDE.glob("*.md")}
    assert {"README.md", "class-protocol.md", "ocp.md", "relaxations.md", "mode-sequences.md"} <= pages
    index = (GUIDE / "README.md").read_text()
    linked = set(re.findall(r"\]\(([\w-]+\.md)\)", index))
    unlinked = sorted(pages - linked - {"README.md"})
    assert not unlinked, f"pages the index does not link: {unlinked}"
    assert all((GUIDE / name).exists() for name in linked), "the index links a page that does not exist"


@pytest.mark.parametrize("block", BLOCKS)
def test_block_runs_verbatim(block, ipopt, monkeypatch):
    monkeypatch.chdir(ROOT)  # as the guide says: from the repository's root (blocks read tests/data/...)
    exec(compile(block, "<guide block>", "exec"), {"__name__": "__guide__"})
