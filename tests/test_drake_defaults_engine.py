"""Drake's own defaults from the command line (issue 30, item 4): the registered engine ``drake_defaults`` walks the
three-link walker and a described robot at ``MultibodyPlantConfig()``'s 1 ms lagged contact, and says so."""

from __future__ import annotations

import json

import pytest

import walker_mj
from walker_mj.cli.main import main

pytest.importorskip("pydrake")


@pytest.mark.parametrize("robot", [None, "rabbit"], ids=["three-link", "rabbit"])
def test_drake_defaults_walk_near_the_designed_period(robot):
    """Three steps at Drake's defaults: every step walked, each period within 2 % of the designed orbit's (measured
    0.1-0.6 %), the run recording the defaults' contact (1 ms, lagged)."""
    run = walker_mj.simulate(robot=robot, engine="drake_defaults", steps=3)
    contact = run.info["contact"]
    assert run.n_steps == 3 and contact["label"] == "defaults" and contact["time_step"] == 0.001
    assert contact["approximation"] == "lagged"
    designed = walker_mj.simulate(robot=robot, engine="ideal", steps=1).steps[0].period
    assert all(abs(p / designed - 1) < 0.02 for p in run.column("period"))


def test_cli_simulate_drake_defaults_on_rabbit(tmp_path):
    out = tmp_path / "r.json"
    argv = ["simulate", "--robot", "rabbit", "--engine", "drake_defaults", "--steps", "2", "--quiet"]
    assert main([*argv, "--out", str(out)]) in (0, 3)
    doc = json.loads(out.read_text())
    assert doc["info"]["contact"]["label"] == "defaults" and len(doc["steps"]) == 2
