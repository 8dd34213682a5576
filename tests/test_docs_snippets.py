"""Docs that run: every ```python block of README.md and docs/*.md runs as written, in a folder of its own.

A block that cannot run as written (it needs a cluster, or it shows part of a larger program) is marked
on the line before its fence with ``<!-- excerpt: why -->`` (docs/extending.md); it is then skipped and
the reason must be given.  Each block runs alone (its own imports), in a fresh subprocess in a temporary
folder with ``MUJOCO_GL=egl``; a block that raises, or runs past its timeout, fails the test naming its
file and line.  Blocks that design a gait (:data:`SLOW`) run with ``-m slow``.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
EXCERPT = re.compile(r"<!--\s*excerpt:\s*(\S.*?)\s*-->")
"""The marker of a block not run, with its reason: ``<!-- excerpt: why -->`` on the line before the fence."""

TIMEOUT_S = 120
"""Seconds a block may run (the blocks walk a few steps: each takes seconds)."""


def blocks(path: Path) -> list[tuple[int, str, str | None]]:
    """(line of the fence, code, excerpt reason or None) of every ```python block of ``path``."""
    lines = path.read_text().splitlines()
    found, i = [], 0
    while i < len(lines):
        if lines[i].strip() == "```python":
            start = i
            before = next((ln for ln in reversed(lines[:i]) if ln.strip()), "")
            marker = EXCERPT.search(before)
            i += 1
            while i < len(lines) and lines[i].strip() != "```":
                i += 1
            found.append((start + 1, "\n".join(lines[start + 1 : i]) + "\n", marker.group(1) if marker else None))
        i += 1
    return found


SLOW = "optimize("
"""A block that designs a gait (``walker_mj.optimize``: about 15 s on the loaded 2-core AMD EPYC) runs in the
slow suite (``pytest -m slow``); every other block in the default one."""

CASES = [
    pytest.param(
        page,
        line,
        code,
        reason,
        id=f"{page.relative_to(ROOT)}:{line}",
        marks=[pytest.mark.slow] if SLOW in code and reason is None else [],
    )
    for page in PAGES
    for line, code, reason in blocks(page)
]


def test_the_extractor_finds_blocks_and_markers(tmp_path):
    """A marked block carries its reason, an unmarked one none, another language's block is not taken."""
    page = tmp_path / "p.md"
    page.write_text(
        "text\n\n<!-- excerpt: needs a cluster -->\n```python\nx = 1\n```\n\n```python\ny = 2\n```\n```text\nz\n```\n"
    )
    assert blocks(page) == [(4, "x = 1\n", "needs a cluster"), (8, "y = 2\n", None)]


def test_the_docs_have_blocks_to_run():
    """The pages hold runnable blocks (a broken extractor would pass every page)."""
    assert sum(reason is None for *_, reason in (c.values for c in CASES)) >= 5


@pytest.mark.parametrize(("page", "line", "code", "reason"), CASES)
def test_every_python_block_runs_as_written(page, line, code, reason, tmp_path):
    """The block runs to its end without an exception (or is an excerpt with a stated reason)."""
    if reason is not None:
        pytest.skip(f"excerpt: {reason}")
    env = dict(os.environ, MUJOCO_GL="egl", MPLBACKEND="Agg", PYTHONPATH=str(ROOT))
    script = tmp_path / "snippet.py"
    script.write_text(code)
    try:
        r = subprocess.run(
            [sys.executable, str(script)], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=TIMEOUT_S
        )
    except subprocess.TimeoutExpired:
        pytest.fail(f"{page.name}:{line}: the block ran past {TIMEOUT_S} s")
    tail = "\n".join(r.stderr.strip().splitlines()[-3:])
    assert r.returncode == 0, f"{page.name}:{line}: the block failed:\n{tail}"
