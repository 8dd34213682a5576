"""One MJWarp batch against the same walks one by one: the map's points and RABBIT's worlds (the batch's laws).

A world of a batch must walk as it would alone: its contact fields are its own rows, its law (the
robot-generic compiled one, the seed's walker's with its impact-aware correction, evaluated for all worlds in
one call) gives its own controller's torques,
and the loop's rules run on its own state.  These walks need the [warp] extra, run on the CPU (about 3 ms per
physics step) and are marked slow.
"""

from __future__ import annotations

import importlib.util
import json

import pytest

import walker_mj
from walker_mj.sim import mjwarp_world

HAVE_WARP = importlib.util.find_spec("mujoco_warp") is not None and importlib.util.find_spec("warp") is not None
pytestmark = [
    pytest.mark.skipif(not HAVE_WARP, reason="needs the [warp] extra (mujoco-warp, warp-lang)"),
    pytest.mark.slow,
]

PER_RUN = {"wall_time", "cpu_time", "mjwarp"}
"""A map result's fields of the run itself (its cost, its batch's size), not of the walk."""


def _steps(run) -> str:
    return json.dumps([s.to_dict() for s in run.steps])  # nan-safe: compared as text


def test_map_points_in_one_batch_equal_the_points_one_by_one():
    """Three points of the quick map, 2 steps (their own solref and friction: one batch) give the map results of each
    point walked alone, number for number (statuses, periods, dq1-, slips, bounces, MJWarp's isolated impact)."""
    from walker_mj.study import mjwarp_map

    mjwarp_world.set_device("cpu")
    points = [{"solref": [0.0005, 6.0]}, {"friction": 0.6, "cone": "pyramidal"}, {"solref": [0.02, 1.0]}]
    tasks = [
        {"gait_spec": "default", "point": p, "axis": "batch", "value": k, "n_steps": 2, "tail": 1}
        for k, p in enumerate(points)
    ]
    assert mjwarp_map.groups(tasks, range(3)) == [[0, 1, 2]]
    batch = mjwarp_map.run_points(tasks, progress=False)
    alone = [mjwarp_map.run_points([t], progress=False)[0] for t in tasks]
    assert [r["mjwarp"]["nworld"] for r in batch] == [3, 3, 3] and alone[0]["mjwarp"]["nworld"] == 1
    for b, a in zip(batch, alone):
        assert b["walk"]["steps"] == 2
        strip = lambda r: json.dumps({k: v for k, v in r.items() if k not in PER_RUN}, sort_keys=True)  # noqa: E731
        assert strip(b) == strip(a)
    assert len({r["walk"]["period"] for r in batch}) == 3  # three contacts walked, not one copied


def test_rabbits_worlds_in_one_batch_walk_as_alone():
    """Two RABBIT worlds of one batch (the matched contact and friction 0.8, noslip off), their law the batch's
    robot-generic compiled law: each world's per-step records equal its walk alone (its controller's own law)."""
    from walker_mj.sim.mjwarp_engine import run_many, settings_of

    mjwarp_world.set_device("cpu")
    gait = walker_mj.api.load_gait("default", "rabbit")
    sts = [settings_of(p)[0] for p in ({"noslip_iterations": 0}, {"noslip_iterations": 0, "friction": 0.8})]
    both = run_many(gait, 2, sts)
    alone = [run_many(gait, 2, [st])[0] for st in sts]
    for b, a in zip(both, alone):
        assert b.status == a.status and b.n_steps == a.n_steps == 2
        assert _steps(b) == _steps(a)
    info = both[0].info["mjwarp"]
    assert info["nworld"] == 2 and info["batch_law_calls"] > 500  # the batch's law served the control periods
