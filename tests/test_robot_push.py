"""``walker-mj sweep push --robot``: a described robot's push sweep through the registered MuJoCo engine."""

from __future__ import annotations

import json

import numpy as np
import pytest

from walker_mj.cli.main import main as cli_main
from walker_mj.gait.robot_gait import robot_gait
from walker_mj.robot import load_robot
from walker_mj.robust.robot_push import run_robot_push
from walker_mj.robust.sweeps import PUSH_STEP, SweepSpec


def test_rabbit_pushes_land_in_the_pushed_step_and_change_it():
    """Four pushes (+-2.5, +-5 N s at s = 0.5 of step 2, motors <= 100 N m): each is applied inside step 2, changes
    that step's period against the designed orbit (more than 1e-3 relative), and in the opposite sense to the
    backward push of the same size."""
    gait = robot_gait(load_robot("rabbit"))
    spec = SweepSpec(n=2, push_phases=(0.5,), push_max=5.0, steps=3, torque_limit=100.0)
    doc = run_robot_push(gait, spec)
    runs = {r["inputs"]["push"]["impulse"]: r for r in doc["runs"]}
    assert sorted(runs) == [-5.0, -2.5, 2.5, 5.0] and doc["motor_torque_limit"] == 100.0
    T = doc["designed_period"]
    change = {}
    for impulse, r in runs.items():
        assert r["steps"] > PUSH_STEP, r["message"]
        ends = np.cumsum(r["periods"])
        assert ends[PUSH_STEP - 1] < r["push_time"] < ends[PUSH_STEP]
        change[impulse] = r["periods"][PUSH_STEP] / T - 1.0
        assert abs(change[impulse]) > 1e-3
    assert np.sign(change[2.5]) == -np.sign(change[-2.5]) and np.sign(change[5.0]) == -np.sign(change[-5.0])
    assert doc["provenance"]["cpu"] and doc["provenance"]["mujoco"]


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["sweep", "slope", "--robot", "rabbit"], "takes the push sweep only"),
        (["sweep", "push", "--robot", "rabbit", "--jobs", "2"], "--jobs (one process): not available"),
        (["sweep", "push", "--robot", "rabbit", "--controller", "clf-qp"], "--controller clf-qp: not available"),
    ],
)
def test_robot_sweep_bad_input_is_one_line(argv, needle, capsys, tmp_path):
    out = tmp_path / "sw"
    assert cli_main([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("walker-mj: error: ") and needle in err[0], err
    assert not out.exists()


@pytest.mark.slow
def test_rabbit_push_sweep_from_the_cli(tmp_path):
    """The command writes the sweep's JSON and figure; the summary is the largest contiguous ``ok`` impulse."""
    out = tmp_path / "sw"
    assert (
        cli_main(["sweep", "push", "--robot", "rabbit", "--n", "2", "--steps", "12", "--out", str(out), "--quiet"]) == 0
    )
    doc = json.loads((out / "sweep_push.json").read_text())
    assert len(doc["runs"]) == 20 and (out / "sweep_push.png").stat().st_size > 1000
    for direction, sign in (("forward", 1.0), ("backward", -1.0)):
        for ph, best in doc["summary"]["largest_push_survived"][direction].items():
            sel = sorted(
                (abs(r["inputs"]["push"]["impulse"]), r["status"])
                for r in doc["runs"]
                if f"{r['inputs']['push']['phase']:g}" == ph and np.sign(r["inputs"]["push"]["impulse"]) == sign
            )
            assert all(status == "ok" for mag, status in sel if mag <= best)
