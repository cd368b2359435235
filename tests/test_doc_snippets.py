"""Every code block of the README and the documentation runs as written.

The Python blocks of a page run in order in one namespace, in a temporary folder, as a reader
would paste them; the shell blocks run in bash there too, with ``kinsieve`` the command of the
package under test and ``examples/`` beside them. The blocks that install (``pip install``,
``cargo``, ``maturin``) are the fresh-machine commands: they are not run here, and the test
command among them is checked to be the one CI runs, verbatim.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import matplotlib
import pytest

import kinsieve

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
# the written pages: not what a build writes (_build, _generated, the gallery's output)
PAGES = [
    ROOT / "README.md",
    *sorted(
        p
        for p in DOCS.rglob("*.md")
        if not any(part.startswith("_") or part == "auto_examples" for part in p.parts)
    ),
]
FENCE = re.compile(r"^```(\w+)[^\n]*\n(.*?)^```\s*$", re.M | re.S)
SHELL = ("sh", "bash", "shell")
INSTALLS = re.compile(r"\bpip install\b|\bcargo\b|\bmaturin\b")
TEST_COMMAND = 'pip install ".[test]" && cargo test --locked && python -m pytest'


@dataclass(frozen=True)
class Block:
    """One fenced code block: its language, source and first line in its page."""

    language: str
    source: str
    line: int


def blocks(page: Path) -> list[Block]:
    """The fenced code blocks of a Markdown page, in order."""
    text = page.read_text(encoding="utf-8")
    return [
        Block(m.group(1), m.group(2), text.count("\n", 0, m.start()) + 2)
        for m in FENCE.finditer(text)
    ]


def _runnable(page: Path) -> list[Block]:
    return [
        b
        for b in blocks(page)
        if b.language == "python" or (b.language in SHELL and not INSTALLS.search(b.source))
    ]


def _page_id(page: Path) -> str:
    return str(page.relative_to(ROOT))


def _run_shell(block: Block, where: str) -> None:
    package_root = Path(kinsieve.__file__).resolve().parents[1]
    env = {**os.environ, "PYTHONPATH": str(package_root), "MPLBACKEND": "Agg"}
    prelude = f'set -euo pipefail\nkinsieve() {{ "{sys.executable}" -m kinsieve.cli "$@"; }}\n'
    done = subprocess.run(
        ["bash", "-c", prelude + block.source],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert done.returncode == 0, f"{where} failed:\n{done.stdout}\n{done.stderr}"


@pytest.mark.parametrize("page", [p for p in PAGES if _runnable(p)], ids=_page_id)
def test_every_code_block_of_a_page_runs_in_order(page, tmp_path, monkeypatch):
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    (tmp_path / "examples").symlink_to(ROOT / "examples", target_is_directory=True)
    monkeypatch.chdir(tmp_path)
    namespace: dict[str, object] = {"__name__": "__doc_snippet__"}
    try:
        for block in _runnable(page):
            where = f"{_page_id(page)}:{block.line}"
            if block.language == "python":
                exec(compile(block.source, where, "exec"), namespace)
            else:
                _run_shell(block, where)
    finally:
        plt.close("all")


def test_pages_have_code_blocks_to_run():
    # the extractor sees the blocks: a change of fence syntax must not silently run nothing
    assert len(_runnable(ROOT / "README.md")) >= 3
    assert sum(len(_runnable(p)) for p in PAGES) >= 30


def test_the_fresh_machine_test_command_is_the_one_ci_runs():
    readme = [b.source.strip() for b in blocks(ROOT / "README.md") if b.language in SHELL]
    assert TEST_COMMAND in readme
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    assert TEST_COMMAND in ci
