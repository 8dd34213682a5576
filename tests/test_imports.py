"""walker_mj's modules import one another without cycles, at module level and inside functions."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _script():
    spec = importlib.util.spec_from_file_location("import_cycles", ROOT / "scripts" / "import_cycles.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("module_level", [True, False])
def test_no_import_cycle(module_level):
    """No two walker_mj modules import each other, directly or through others (function-level imports too)."""
    mod = _script()
    g = mod.graph(module_level)
    assert len(g) > 100 and sum(map(len, g.values())) > 300  # the graph is the package's, not empty
    assert mod.cycles(g) == []


def test_the_cycle_finder_finds_a_cycle():
    """A three-module cycle and a self-contained pair are reported; a chain is not."""
    cycles = _script().cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"e"}, "e": {"d"}, "f": {"a"}, "g": set()})
    assert cycles == [["a", "b", "c"], ["d", "e"]]
