"""The README's Python examples run as written, so that they cannot rot.

Every fenced block marked ```python in README.md is executed, in a folder
where ``runs/seed0`` is a trained (quick) run, except a block that carries
the comment ``# not run by the tests``.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"
SKIP = "# not run by the tests"


def python_blocks(text: str) -> list[tuple[int, str]]:
    """(line number, code) of each ```python block of ``text``."""
    blocks = []
    for m in re.finditer(r"^```python[ \t]*\n(.*?)^```[ \t]*$", text, flags=re.S | re.M):
        blocks.append((text.count("\n", 0, m.start()) + 1, m.group(1)))
    return blocks


def test_python_blocks_are_found_and_skipped_as_marked():
    text = "a\n```python\nx = 1\n```\n```bash\nls\n```\n```python\n# not run by the tests\ny = 2\n```\n"
    blocks = python_blocks(text)
    assert [line for line, _ in blocks] == [2, 8]
    assert [SKIP in code for _, code in blocks] == [False, True]


BLOCKS = python_blocks(README.read_text(encoding="utf-8"))


def test_the_readme_has_python_examples():
    assert BLOCKS, "README.md has no ```python block"


@pytest.mark.parametrize("line, code", BLOCKS, ids=[f"README.md:{line}" for line, _ in BLOCKS])
def test_readme_python_block_runs(line, code, quick_run, tmp_path, monkeypatch):
    if SKIP in code:
        pytest.skip(f"README.md:{line} is marked {SKIP!r}")
    (tmp_path / "runs").mkdir()
    (tmp_path / "runs" / "seed0").symlink_to(quick_run, target_is_directory=True)
    monkeypatch.chdir(tmp_path)
    exec(compile(code, f"README.md:{line}", "exec"), {"__name__": "__readme__"})
