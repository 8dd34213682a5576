"""RABBIT through the one walking loop: its layout against the engines' own kinematics, walks in every engine
against the designed orbit, its knee limits, and the --robot front doors."""

from __future__ import annotations

import json
import math

import mujoco
import numpy as np
import pytest

import walker_mj
from walker_mj.cli.main import main as cli_main
from walker_mj.gait.library import resolve_gait
from walker_mj.model.planar import PlanarModel
from walker_mj.robot import load_robot, three_link_description
from walker_mj.sim.mujoco_robot import RobotWalker
from walker_mj.walk.layout import PlanarLayout

RABBIT = load_robot("rabbit")
KNEES = [4, 6]
"""qpos columns of knee_0 and knee_1 in RABBIT's generated MJCF."""


@pytest.fixture(scope="module")
def gait():
    return resolve_gait(RABBIT)


def _random_states(n: int, nq: int, seed: int = 3):
    rng = np.random.default_rng(seed)
    return [(rng.uniform(-0.6, 0.6, nq), rng.uniform(-2.0, 2.0, nq)) for _ in range(n)]


def test_three_link_guard_and_stance_foot_are_the_closed_forms():
    """The generic layout on the three-link description: the guard passes where the closed form's swing foot is
    ARM_DISTANCE ahead, and the stance foot read back is where the state put it (1e-12 m), at random states."""
    from oracle.three_link import ThreeLinkModel
    from walker_mj.model.floating import floating_qpos, floating_qvel
    from walker_mj.walk.records import ARM_DISTANCE

    p, rng = walker_mj.WalkerParams(), np.random.default_rng(7)
    lay, oracle = PlanarLayout(PlanarModel(three_link_description(p)), 0.001), ThreeLinkModel(p)
    for _ in range(40):
        q = np.array([rng.uniform(-0.5, 0.5), rng.uniform(-1.2, 1.2), math.pi + rng.uniform(-0.5, 0.5)])
        dq, foot, stance = rng.uniform(-2, 2, 3), rng.uniform(-1, 1, 2), int(rng.integers(2))
        x, v = floating_qpos(lay.model, q, foot, stance), floating_qvel(lay.model, q, dq, (0.0, 0.0), stance)
        s = lay.read(x, v, stance)
        assert lay.guard_passed(s) == (oracle.swing_foot(q)[0] >= ARM_DISTANCE)
        np.testing.assert_allclose(lay.stance_foot(s), foot, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", ["rabbit", "three-link"])
def test_layout_agrees_with_mujoco_kinematics(name):
    """The layout (RABBIT's, the three-link walker's) against MuJoCo's own kinematics at random states: foot sphere
    height and rolling point (1e-12 m), foot vertical velocity against the geom's finite difference (1e-6 m/s), and
    the motors' virtual work."""
    w = RobotWalker(load_robot(name))
    lay, m, d = w.layout, w.model, w.data
    for x, v in _random_states(10, m.nq):
        for leg in (0, 1):
            d.qpos[:], d.qvel[:] = x, v
            mujoco.mj_kinematics(m, d)
            g = w.foot_geom[leg]
            assert lay.foot_bottom(x, leg) == pytest.approx(d.geom_xpos[g, 2] - w.foot_radius, abs=1e-12)
            assert lay.rolling_x(x, leg) == pytest.approx(
                d.geom_xpos[g, 0] + w.foot_radius * lay.foot_angle(x, leg), abs=1e-12
            )
            h = 1e-7
            d.qpos[:] = x + h * v
            mujoco.mj_kinematics(m, d)
            z1 = d.geom_xpos[g, 2]
            d.qpos[:] = x - h * v
            mujoco.mj_kinematics(m, d)
            assert lay.foot_normal_velocity(x, v, leg) == pytest.approx((z1 - d.geom_xpos[g, 2]) / (2 * h), abs=1e-6)
        for stance in (0, 1):
            q, dq = lay.state(x, v, stance)
            u = np.arange(1.0, 1.0 + lay.n_u)
            # the motors' virtual work equals the controller's: tau . dpsi = u . dq[1:]
            tau = np.array(lay.motors(u, stance))
            assert tau @ v[3:] == pytest.approx(u @ dq[1:], abs=1e-10)


def test_rabbit_starts_resting_on_its_foot(gait):
    """At the designed post-impact state the stance foot sphere rests on the floor (1e-15 m) and reads back as that
    state (1e-12)."""
    w = RobotWalker(RABBIT)
    q0, dq0 = gait.post_impact_state()
    w.set_resting_state(q0, dq0)
    assert abs(w.foot_bottom(0)) < 1e-15
    q, dq = w.seed_state(0)
    np.testing.assert_allclose(q, q0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(dq, dq0, rtol=0, atol=1e-12)


def _check_walk(run, gait, n: int, period_tol: float = 0.01) -> None:
    T = gait.reference().period
    per = run.column("period")
    assert run.status == "ok" and len(per) == n, run.message
    assert np.abs(per / T - 1.0).max() < period_tol, per
    _check_knees(run)


def _check_knees(run) -> None:
    """Knees never hyperextend: the knee angle stays at or below its upper limit 0 (0.5 mrad of soft-limit give)."""
    upper = max(j.upper for j in RABBIT.joints if j.name == "knee")
    assert run.traj["qpos"][:, KNEES].max() <= upper + 5e-4


def test_rabbit_mujoco_walk_tracks_the_ideal_orbit(gait):
    """Five steps in MuJoCo at the matched contact through walker_mj.simulate: ok, every period within 1 % of the
    designed orbit's, dq- within 1 % of max |dq-|, knees within their limits."""
    run = walker_mj.simulate(robot="rabbit", engine="mujoco", steps=5)
    _check_walk(run, gait, 5)
    scale = np.abs(gait.dq_minus).max()
    assert max(np.abs(np.array(s.dq_minus) - gait.dq_minus).max() for s in run.steps) < 0.01 * scale


def test_rabbit_ideal_engine_walks_the_designed_orbit(gait):
    """The ideal engine through walker_mj.simulate: ok, periods equal to the zero dynamics' to 1e-8, steps of the
    designed length (1e-8 m); the orbit it walks keeps both knees within their limits."""
    run = walker_mj.simulate(robot="rabbit", engine="ideal", steps=3)
    assert run.status == "ok"
    ref = gait.reference()
    np.testing.assert_allclose(run.column("period"), ref.period, rtol=1e-8)
    np.testing.assert_allclose(run.column("step_length"), ref.step_length, rtol=0, atol=1e-8)
    knee = [j for j in RABBIT.joints if j.name == "knee"][0]
    angles = gait.model().motor_angles(gait.orbit["q"])[:, 1::2]  # stance and swing knee on the orbit's grid
    assert angles.max() <= knee.upper and angles.min() >= knee.lower


@pytest.mark.slow
def test_rabbit_mujoco_walks_100_steps_on_the_orbit(gait):
    """100 steps in MuJoCo at the matched contact: ok, every period within 1 % of the ideal orbit's."""
    _check_walk(walker_mj.simulate(robot="rabbit", engine="mujoco", steps=100), gait, 100)


@pytest.mark.slow
def test_rabbit_at_mujoco_defaults_has_an_honest_status(gait):
    """30 steps at MuJoCo's default settings: a status that is ok only if every period is within 1 % of the orbit's
    (measured: other_orbit, periods up to 42 % long)."""
    run = walker_mj.simulate(robot="rabbit", engine="mujoco", steps=30, settings="mujoco-default")
    per = run.column("period")
    off = len(per) < 30 or np.abs(per / gait.reference().period - 1.0).max() > 0.01
    if off:
        assert run.status != "ok", run.message
    _check_knees(run)


@pytest.mark.slow
def test_rabbit_drake_walks_30_steps(gait):
    """30 steps in Drake (same MJCF, contact mapped from it): ok, every period within 1 % of the orbit's."""
    pytest.importorskip("pydrake")
    _check_walk(walker_mj.simulate(robot="rabbit", engine="drake", steps=30), gait, 30)


def test_drake_rabbit_has_mujocos_mass_matrix_and_limits():
    """Drake's RABBIT from the same MJCF: mass matrix equal to MuJoCo's, rotor inertia included (1e-10), and the
    knees' limits those of the description."""
    pytest.importorskip("pydrake")
    from walker_mj.sim.drake_model import DrakeWalker

    dw, mw = DrakeWalker(robot=RABBIT), RobotWalker(RABBIT)
    M = np.zeros((7, 7))
    for x, v in _random_states(3, 7):
        dw.set_qpos_qvel(x, v)
        mw.data.qpos[:], mw.data.qvel[:] = x, v
        mujoco.mj_forward(mw.model, mw.data)
        mujoco.mj_fullM(mw.model, mw.data, M)
        np.testing.assert_allclose(dw.mass_matrix(), M, rtol=0, atol=1e-10)
    knee = [j for j in RABBIT.joints if j.name == "knee"][0]
    for leg in (0, 1):
        J = dw.plant.GetJointByName(f"knee_{leg}")
        assert (J.position_lower_limits()[0], J.position_upper_limits()[0]) == (knee.lower, knee.upper)


@pytest.mark.parametrize("engine", ["mujoco", "drake"])
def test_knee_limit_stops_a_hyperextending_knee(engine):
    """A knee driven into hyperextension (+8 rad/s at -0.05 rad, robot in the air, 0.1 s) stops at its limit
    (within 0.01 rad) in every contact engine."""
    if engine == "drake":
        pytest.importorskip("pydrake")
        from walker_mj.sim.drake_model import DrakeWalker

        w = DrakeWalker(robot=RABBIT)
        get, step, n = w.qpos, w.step, int(round(0.1 / w.dt))
    else:
        w = RobotWalker(RABBIT)
        get, n = (lambda: w.data.qpos.copy()), int(round(0.1 / w.model.opt.timestep))

        def step():
            mujoco.mj_step(w.model, w.data)

    x, v = np.zeros(7), np.zeros(7)
    x[1], x[4], v[4] = 1.0, -0.05, 8.0  # the hip 1 m higher: no floor contact
    if engine == "drake":
        w.set_qpos_qvel(x, v)
    else:
        w.data.qpos[:], w.data.qvel[:] = x, v
    peak = -math.inf
    for _ in range(n):
        step()
        peak = max(peak, float(get()[4]))
    assert peak < 0.01
    assert peak > -0.05  # it did move towards the limit


def test_rabbit_trajectory_export_keeps_every_coordinate(tmp_path):
    """simulate --robot rabbit --traj writes all five q and dq columns and the four u (not the three-link's 3 and 2)."""
    out = tmp_path / "t.csv"
    assert (
        cli_main(["simulate", "--robot", "rabbit", "--engine", "mujoco", "--steps", "1", "--quiet", "--traj", str(out)])
        == 0
    )
    header = out.read_text().splitlines()[0].split(",")
    for name in ("q1", "q5", "dq5", "u2", "u5", "qpos6"):
        assert name in header, header


def test_bad_robots_are_one_error_line(tmp_path, capsys):
    """Unknown robot names, bad description files and commands that cannot take a robot: exit 2, one line."""
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"name": "x"}))
    cases = [
        ["simulate", "--robot", "bunny"],
        ["simulate", "--robot", str(bad)],
        ["simulate", "--robot", str(tmp_path / "missing.json")],
        ["sweep", "mismatch", "--robot", "rabbit", "--push-max", "3"],
        ["simulate", "--robot", "rabbit", "--gait", "speed-0.60"],
        ["evaluate", "--robot", "rabbit", "--seed-f", *["0.1"] * 8],  # the seed's vector: a three-link gait
        ["demo", "--robot", "rabbit", "--out", str(tmp_path / "demo")],  # demo walks the seed's default gait only
    ]
    for argv in cases:
        assert cli_main(argv) == 2, argv
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("walker-mj: error:"), (argv, err)
    with pytest.raises(ValueError, match="robot"):
        walker_mj.simulate(robot="bunny")
    with pytest.raises(ValueError, match="gait"):
        walker_mj.simulate(walker_mj.load_gait("default"), robot="rabbit")


def test_evaluate_reports_the_rabbit_orbit(capsys):
    """evaluate --robot rabbit: the zero dynamics' period and speed recomputed from the file agree with its design
    metrics (1e-6 relative: 401 against 41 nodes)."""
    assert cli_main(["evaluate", "--robot", "rabbit"]) == 0
    out = json.loads(capsys.readouterr().out)
    zd, design = out["metrics"], out["design_metrics"]
    assert zd["step_period"] == pytest.approx(design["period"], rel=1e-6)
    assert zd["speed"] == pytest.approx(design["speed"], rel=1e-6)


def test_a_users_description_file_walks_like_the_shipped_robot(tmp_path):
    """RABBIT's description saved under another name, with a gait file naming that file, walks two MuJoCo steps
    through simulate(robot=FILE) with the shipped robot's records (equal: the same numbers)."""
    from walker_mj.gait.library import gait_names

    desc = json.loads(RABBIT.to_json())
    desc["name"] = "my_rabbit"
    robot_file = tmp_path / "my_rabbit.json"
    robot_file.write_text(json.dumps(desc))
    doc = json.loads(gait_names(RABBIT)["default"].read_text())
    doc["robot"] = str(robot_file)
    gait_file = tmp_path / "my_gait.json"
    gait_file.write_text(json.dumps(doc))
    mine = walker_mj.simulate(str(gait_file), engine="mujoco", steps=2, robot=str(robot_file))
    ref = walker_mj.simulate(engine="mujoco", steps=2, robot="rabbit")
    assert mine.status == ref.status == "ok" and mine.info["robot"] == "my_rabbit"
    assert [s.to_dict() for s in mine.steps] == [s.to_dict() for s in ref.steps]
