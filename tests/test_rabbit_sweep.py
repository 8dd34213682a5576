"""RABBIT's sweeps from the command (issue 30, item 4): a sweep case of a described robot is walked by the registered
MuJoCo engine (walker_mj.robust.sweeps), its push acts as a push does, its slope tilts gravity, its noise is white
and seeded, its plant mismatch scales the description (the controller's model unchanged), and ``walker-mj sweep KIND
--robot rabbit`` runs with the flat, unpushed walk on the designed orbit."""

from __future__ import annotations

import json

import numpy as np
import pytest

import walker_mj
from walker_mj.cli.main import main
from walker_mj.gait.robot_gait import as_robot_gait
from walker_mj.gait.library import resolve_gait
from walker_mj.robust import basin, sweeps
from walker_mj.robust.perturb import StateNoise, perturbed_robot, plant_fields
from walker_mj.sim.mujoco_robot import RobotWalker
from walker_mj.sim.mujoco_settings import default_settings
from walker_mj.sim.mujoco_robot import tilt_gravity

LIMIT = 100.0
"""The FROST RABBIT problem's motor bound [N m]."""


@pytest.fixture(scope="module")
def gait():
    return resolve_gait(walker_mj.load_robot("rabbit"))


def _walk(gait, impulse: float | None, steps: int = 2):
    push = None if impulse is None else {"step": 1, "phase": 0.5, "impulse": impulse}
    return sweeps.walk_mujoco(gait, {"n_steps": steps, "torque_limit": LIMIT, "push": push})


def test_forward_push_shortens_the_pushed_step_and_backward_lengthens_it(gait):
    """A 5 N s push on the torso at mid-step 1: forward shortens step 1's period, backward lengthens it (each by
    more than 1 %: measured -8 % and +13 % before), pushed once at phase >= 0.5 of step 1."""
    free = _walk(gait, None)
    t0, t1 = free.steps[0].period, free.steps[1].period
    fwd, back = _walk(gait, 5.0), _walk(gait, -5.0)
    for run in (fwd, back):
        assert run.n_steps == 2, run.message
        assert t0 + 0.5 * t1 - 0.01 < run.info["push_time"] < t0 + t1  # mid-step 1
    assert fwd.steps[1].period < 0.99 * t1 and back.steps[1].period > 1.01 * t1
    assert "push_time" not in free.info


def test_the_flat_unpushed_case_walks_the_designed_orbit(gait):
    """The sweep's own case without a perturbation, 12 steps under the 100 N m bound: judged against the designed
    orbit over its last 10 steps, it is ``ok`` (period within 1 % of the zero dynamics')."""
    r = sweeps.run_case(gait, {"n_steps": 12, "torque_limit": LIMIT})
    assert r["status"] == "ok", r["message"]
    assert abs(r["last_period"] / gait.reference().period - 1) < 0.01
    assert r["peak_motor_torque"] < LIMIT and r["saturated_ticks"] == 0


def test_slope_tilts_gravity_keeping_its_magnitude():
    """A 3 deg uphill slope: gravity turned by 3 deg about y toward -x, |g| unchanged (the floor stays z = 0)."""
    w = RobotWalker(walker_mj.load_robot("rabbit"), default_settings())
    g0 = np.array(w.model.opt.gravity)
    tilt_gravity(w.model, 3.0)
    g = np.array(w.model.opt.gravity)
    assert np.linalg.norm(g) == pytest.approx(np.linalg.norm(g0), rel=1e-15)
    assert np.degrees(np.arctan2(-g[0], -g[2])) == pytest.approx(3.0, abs=1e-12)


def test_state_noise_on_rabbits_ten_coordinates_is_seeded_white_with_the_stds():
    """On RABBIT's 5 angles and 5 rates: the same seed repeats, the sample std is sigma within 5 % per channel and the
    channels are uncorrelated (|r| < 0.05 over 4000 draws)."""
    a, b = StateNoise(0.01, 0.2, seed=5), StateNoise(0.01, 0.2, seed=5)
    xa = np.array([a(*[0.0] * 10) for _ in range(4000)])
    assert np.array_equal(xa, np.array([b(*[0.0] * 10) for _ in range(4000)]))
    std = xa.std(axis=0) / np.r_[np.full(5, 0.01), np.full(5, 0.2)]
    assert np.all(np.abs(std - 1) < 0.05)
    corr = np.corrcoef(xa.T) - np.eye(10)
    assert np.abs(corr).max() < 0.05


def test_mismatch_scales_rabbits_description_not_the_controllers_model(gait):
    """A torso mass 20 % up and a femur (leg[0]) 10 % longer: MuJoCo's compiled model has the scaled torso mass and the
    length (its centre of mass moved with it), the controller's model is the design's, and an unknown field is
    refused naming the known ones."""
    robot = gait.plant
    fields = plant_fields(robot)
    assert {"torso.mass", "torso.inertia", "leg[0].mass", "leg[0].length", "leg[1].length"} <= set(fields)
    p = perturbed_robot(robot, {"torso.mass": 1.2, "leg[0].length": 1.1})
    assert p.torso.mass == pytest.approx(1.2 * robot.torso.mass, rel=1e-15)
    assert p.leg[0].length == pytest.approx(1.1 * robot.leg[0].length, rel=1e-15)
    assert p.leg[0].com == pytest.approx(1.1 * robot.leg[0].com, rel=1e-15) and p.leg[1] == robot.leg[1]
    w = RobotWalker(p, default_settings())
    masses = sorted(float(m) for m in w.model.body_mass)
    assert any(abs(m - 1.2 * robot.torso.mass) < 1e-9 for m in masses)
    with pytest.raises(walker_mj.WalkerError, match="unknown plant parameter 'm_torso'.*torso.mass"):
        perturbed_robot(robot, {"m_torso": 1.1})
    heavy = sweeps.run_case(gait, {"n_steps": 2, "torque_limit": LIMIT, "plant": {"torso.mass": 1.2}})
    free = sweeps.run_case(gait, {"n_steps": 2, "torque_limit": LIMIT})
    assert heavy["status"] in ("ok", "saturated"), heavy["message"]
    # the same controller on a heavier torso needs more torque
    assert heavy["peak_motor_torque"] > 1.02 * free["peak_motor_torque"]


@pytest.mark.slow
def test_cli_mismatch_sweep_on_rabbit_names_the_description_fields(tmp_path):
    """``sweep mismatch --robot rabbit --n 2 --steps 2``: the one-at-a-time scan covers the description's fields and
    the map is torso mass x the femur's length (leg[0]); the nominal-plant map cell walks."""
    out = tmp_path / "m"
    argv = ["sweep", "mismatch", "--robot", "rabbit", "--n", "2", "--steps", "2", "--jobs", "1", "--quiet"]
    assert main([*argv, "--torque-limit", str(LIMIT), "--out", str(out)]) == 0
    doc = json.loads((out / "sweep_mismatch.json").read_text())
    assert set(doc["summary"]["tolerated_relative_error"]) == set(plant_fields(walker_mj.load_robot("rabbit")))
    nominal = [r for r in doc["runs"] if r["inputs"]["plant"] == {"torso.mass": 1.0, "leg[0].length": 1.0}]
    assert len(nominal) == 1 and nominal[0]["status"] == "ok", nominal[0]["message"]


@pytest.mark.slow
def test_cli_slope_sweep_on_rabbit_walks_the_flat_floor(tmp_path):
    """``sweep slope --robot rabbit --n 2 --steps 12``: three slopes (-4, 0, +4 deg); the flat floor walks ``ok``
    (on the designed orbit), and the JSON names the robot's gait."""
    out = tmp_path / "s"
    argv = ["sweep", "slope", "--robot", "rabbit", "--n", "2", "--steps", "12", "--jobs", "1", "--quiet"]
    assert main([*argv, "--torque-limit", str(LIMIT), "--out", str(out)]) == 0
    doc = json.loads((out / "sweep_slope.json").read_text())
    flat = [r for r in doc["runs"] if r["inputs"]["slope_deg"] == 0.0]
    assert doc["gait"]["name"] == "rabbit_frost" and len(flat) == 1 and flat[0]["status"] == "ok"
    assert doc["robot"]["robot"] == "rabbit" and len(doc["robot"]["robot_sha256"]) == 64


def test_basin_perturbation_of_the_generic_stack_is_the_closed_forms_for_one_link_legs():
    """For legs of one link the perturbed start of the generic stack (dq[0]+ and the torso's q[-1]+ of its own
    post-impact state) is the closed form's (dq1+ and q3+) to 1e-12: the two impact maps agree."""
    from walker_mj.gait.gaitfile import default_gait

    g = default_gait()
    for a, b in zip(basin.perturbed_state(as_robot_gait(g), 0.3, -0.2), basin.perturbed_state(g, 0.3, -0.2)):
        assert np.abs(a - b).max() <= 1e-12


def test_basin_points_of_the_ideal_engine_converge(gait):
    """Ideal engine, through the registry: the unperturbed start stays on the fixed point (1e-6), and a start 0.3
    rad/s faster with the torso 0.1 rad back comes back to it within tol over 12 steps, its error shrinking."""
    ref = basin.reference_orbit(gait, "ideal")
    still = basin.basin_point(gait, "ideal", 0.0, 0.0, 3, ref, 0.02)
    assert still["converged"] and still["final_error"] < 1e-6
    moved = basin.basin_point(gait, "ideal", -0.3, 0.1, 12, ref, 0.02)
    assert moved["status"] == "ok" and moved["converged"] and moved["final_error"] < 0.1 * moved["first_error"]


@pytest.mark.slow
def test_cli_basin_on_rabbit_ideal_and_mujoco_agree_on_the_corners(tmp_path):
    """``sweep basin --robot rabbit --n 2 --steps 12``: the four corners of the +-0.6 rad/s x +-0.3 rad grid; the
    slower starts converge in MuJoCo (its floor's friction 2) and the faster ones scuff at step 0 in both engines
    (measured). The ideal engine walks the basin on a floor of friction 1.0 (``basin_point``'s mu): the slower start
    with the torso +0.3 rad forward needs 1.054 at t = 0 and reads ``slipping`` there; the other converges."""
    out = tmp_path / "b"
    assert (
        main(
            [
                "sweep",
                "basin",
                "--robot",
                "rabbit",
                "--n",
                "2",
                "--steps",
                "12",
                "--jobs",
                "1",
                "--quiet",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    doc = json.loads((out / "basin.json").read_text())
    runs, identity = doc["runs"], doc["robot"]
    assert identity["robot"] == "rabbit" and identity["reference_orbit"] == "designed"
    by = {(r["inputs"]["engine"], r["inputs"]["d_rate"], r["inputs"]["d_torso"]): r for r in runs}
    slips = ("ideal", -0.6, 0.3)
    assert by[slips]["status"] == "slipping" and "needs friction 1.05" in by[slips]["message"], by[slips]["message"]
    for (engine, rate, torso), r in by.items():
        if (engine, rate, torso) != slips:
            assert r["converged"] == (rate < 0), (engine, rate, torso, r["status"])


@pytest.mark.parametrize(
    "argv,word",
    [(["slope", "--push-max", "5"], "--push-max"), (["push", "--push-phases", "0.5,1.5"], "phases must lie in [0, 1)")],
)
def test_push_range_options_are_checked_in_one_line(argv, word, tmp_path, capsys):
    try:
        rc = main(["sweep", *argv, "--robot", "rabbit", "--out", str(tmp_path / "s")])
    except SystemExit as exc:  # argparse's own usage error
        rc = exc.code
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and word in err[-1] and "error:" in err[-1]
    assert not (tmp_path / "s").exists()
