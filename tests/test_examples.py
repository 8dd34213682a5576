"""The examples run as documented: the HZD and the user-PD controllers walk the Gymnasium environment."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

pytest.importorskip("gymnasium")

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _example(name: str):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("name", ["env_hzd", "env_pd"])
def test_example_walks_a_few_steps(name, capsys):
    """Each example walks 4 steps and exits 0 with status ok."""
    assert _example(name).main(["--steps", "4"]) == 0
    assert "status: ok; 4 steps" in capsys.readouterr().out


@pytest.mark.slow
@pytest.mark.parametrize("name", ["env_hzd", "env_pd"])
def test_example_walks_20_steps(name, capsys):
    """Each example walks the documented 20 steps and exits 0 with status ok."""
    assert _example(name).main(["--steps", "20"]) == 0
    assert "status: ok; 20 steps" in capsys.readouterr().out
