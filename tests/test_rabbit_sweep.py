"""RABBIT's sweeps from the command (issue 30, item 4): a sweep case of a described robot is walked by the registered
MuJoCo engine (walker_mj.robust.robot_cases), its push acts as a push does, its slope tilts gravity, its noise is the
three-link sweep's, and ``walker-mj sweep KIND --robot rabbit`` runs with the flat, unpushed walk on the designed orbit
and refuses, in one line, the kinds a described robot does not take."""

from __future__ import annotations

import json

import numpy as np
import pytest

import walker_mj
from walker_mj import engines
from walker_mj.cli.main import main
from walker_mj.gait.robot_gait import robot_gait
from walker_mj.robust import robot_basin, sweeps
from walker_mj.robust.robot_cases import StateNoise
from walker_mj.sim.mujoco_robot import RobotWalker
from walker_mj.sim.mujoco_settings import default_settings
from walker_mj.sim.robot_engines import tilt_gravity

LIMIT = 100.0
"""The FROST RABBIT problem's motor bound [N m]."""


@pytest.fixture(scope="module")
def gait():
    return robot_gait(walker_mj.load_robot("rabbit"))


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


def test_state_noise_draws_as_the_three_link_sweeps_noise():
    """For three coordinates the robot-generic noise is the three-link sweep's, draw for draw (one seed)."""
    a, b = StateNoise(0.01, 0.2, seed=5), sweeps._Noise(0.01, 0.2, seed=5)
    state = (0.1, -0.2, 0.3, 1.0, -2.0, 0.5)
    for _ in range(3):
        assert np.allclose(a(*state), b(*state), rtol=0, atol=1e-15)


def test_a_described_robots_walk_refuses_plant_parameters(gait):
    """Plant-parameter scaling is the three-link walker's: refused for a described robot, naming why."""
    with pytest.raises(walker_mj.WalkerError, match="no plant parameters"):
        engines.get("mujoco").run(gait, 1, gains=gait.default_gains, params=object())
    r = sweeps.run_case(gait, {"n_steps": 1, "plant": {"m_torso": 1.1}})
    assert r["status"] == "error" and "description file of its own" in r["message"]


@pytest.mark.parametrize("kind", ["mismatch"])
def test_cli_refuses_the_kinds_a_described_robot_does_not_take(kind, tmp_path, capsys):
    assert main(["sweep", kind, "--robot", "rabbit", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("walker-mj: error:") and f"sweep {kind}" in err[0]
    assert not any(tmp_path.iterdir())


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


def test_basin_perturbation_is_the_three_link_one_for_one_link_legs():
    """For legs of one link the robot-generic perturbation (dq[0]+ and the torso's q[-1]+) is the three-link
    basin's (dq1+ and q3+), to the bit."""
    from walker_mj.gait.gaitfile import default_gait
    from walker_mj.robust import basin

    g = default_gait()
    for a, b in zip(robot_basin.perturbed_state(g, 0.3, -0.2), basin.perturbed_state(g, 0.3, -0.2)):
        assert np.array_equal(a, b)


def test_basin_points_of_the_ideal_engine_converge(gait):
    """Ideal engine, through the registry: the unperturbed start stays on the fixed point (1e-6), and a start 0.3
    rad/s faster with the torso 0.1 rad back comes back to it within tol over 12 steps, its error shrinking."""
    ref = robot_basin.reference_orbit(gait, "ideal")
    still = robot_basin.basin_point(gait, "ideal", 0.0, 0.0, 3, ref, 0.02)
    assert still["converged"] and still["final_error"] < 1e-6
    moved = robot_basin.basin_point(gait, "ideal", -0.3, 0.1, 12, ref, 0.02)
    assert moved["status"] == "ok" and moved["converged"] and moved["final_error"] < 0.1 * moved["first_error"]


@pytest.mark.slow
def test_cli_basin_on_rabbit_ideal_and_mujoco_agree_on_the_corners(tmp_path):
    """``sweep basin --robot rabbit --n 2 --steps 12``: the four corners of the +-0.6 rad/s x +-0.3 rad grid; the
    slower starts converge in both engines and the faster ones scuff at step 0 in both (measured)."""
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
    for (engine, rate, torso), r in by.items():
        assert r["converged"] == (rate < 0), (engine, rate, torso, r["status"])
        assert r["converged"] == by[("ideal" if engine == "mujoco" else "mujoco", rate, torso)]["converged"]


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
