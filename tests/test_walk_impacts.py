"""The walk's impacts against the rigid impact map (walker_mj.compare.walk_impacts), for any robot."""

from __future__ import annotations

import pytest

from walker_mj import engines
from walker_mj.api import load_gait
from walker_mj.compare.walk_impacts import impact_errors
from walker_mj.sim.mujoco_settings import preset


@pytest.mark.parametrize("robot", ["three-link", "rabbit"])
def test_the_ideal_walk_lands_on_the_rigid_map(robot):
    """The ideal engine applies the rigid map itself: its rates at each step's start are that map's dq+ of the
    recorded pre-impact state, to the integrator's tolerance (1e-5; measured 7.9e-7 and 1.1e-6)."""
    g = load_gait("default", robot)
    run = engines.get("ideal").run(g, 4, gains=g.default_gains)
    e = impact_errors(run, g.model(), tail=3)
    assert e["steps"] == 3 and e["dq_plus_error_max"] < 1e-5 and e["duration"] == 0.0, e


def test_mujocos_impacts_meet_the_target_at_the_matched_contact_only():
    """The seed's walker in MuJoCo: within the 5 % target at the matched contact (0.9 ms impacts; measured 2.1 %),
    far off at MuJoCo's own defaults (20 ms impacts; measured 24 %), as the isolated impacts (1.66 % / 28.5 %)."""
    g = load_gait("default", "three-link")
    model, mj = g.model(), engines.get("mujoco")
    matched = impact_errors(mj.run(g, 8, gains=g.default_gains), model, tail=5)
    soft = impact_errors(mj.run(g, 8, gains=g.default_gains, settings=preset("mujoco-default")), model, tail=5)
    assert matched["dq_plus_error"] < 0.05 and matched["duration"] < 2e-3, matched
    assert soft["dq_plus_error"] > 0.10 and soft["duration"] > 1e-2, soft
