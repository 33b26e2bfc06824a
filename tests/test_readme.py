"""The Python examples of README.md run as written.

Every fenced block whose info string is ``python`` runs, in order, in one namespace (a later
block may use names from an earlier one), with the repository's top directory as the working
directory, as a reader of a fresh clone would run them. A block fenced as ```` ```python skip ````
is not run.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parent.parent / "README.md"
FENCE = re.compile(r"^```([^\n`]*)\n(.*?)^```[ \t]*$", re.DOTALL | re.MULTILINE)


def python_blocks(text: str) -> list[tuple[int, str]]:
    """``(line number, code)`` of every block fenced as ```` ```python ````."""
    blocks = []
    for match in FENCE.finditer(text):
        info = match.group(1).strip().split()
        if info[:1] == ["python"] and "skip" not in info[1:]:
            line = text.count("\n", 0, match.start(2)) + 1
            blocks.append((line, match.group(2)))
    return blocks


def test_fence_parsing():
    text = (
        "x\n```python\na = 1\n```\n```bash\nls\n```\n"
        "```python skip\nb = 2\n```\n```python\nc = a\n```\n"
    )
    assert python_blocks(text) == [(3, "a = 1\n"), (12, "c = a\n")]


def test_readme_examples_run(monkeypatch):
    if not README.exists():
        pytest.skip("README.md is not written yet")
    blocks = python_blocks(README.read_text(encoding="utf-8"))
    assert blocks, "README.md has no ```python example"
    monkeypatch.chdir(README.parent)
    namespace: dict[str, object] = {"__name__": "__readme__"}
    for line, code in blocks:
        # Pad with newlines so that tracebacks point at README.md's own line numbers.
        exec(compile("\n" * (line - 1) + code, str(README), "exec"), namespace)
