"""Every python block of the chute's how-to pages runs as written."""

import re
from pathlib import Path

import pytest

PAGES = [
    Path(__file__).parent.parent / "docs" / "how-to" / name for name in ("chute.md", "units.md")
]
_BLOCK = re.compile(r"```python\n(.*?)```", re.S)


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_every_python_block_runs(page):
    blocks = _BLOCK.findall(page.read_text(encoding="utf-8"))
    assert blocks, f"{page.name} has no python block"
    for block in blocks:
        exec(compile(block, str(page), "exec"), {})
