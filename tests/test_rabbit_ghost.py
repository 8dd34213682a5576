"""RABBIT's ideal ghost: the ideal walk's trajectory from the designed orbit, the ghost's points on the MuJoCo robot
replaying it (knees included), drawn over the robot, and ``render --robot rabbit --ghost``."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import walker_mj
from walker_mj.cli.main import main as cli_main
from walker_mj.gait.library import resolve_gait
from walker_mj.model.floating import floating_qpos
from walker_mj.sim.mujoco_robot import RobotWalker

pytest.importorskip("walker_mj.render.ghost")


@pytest.fixture(scope="module")
def gait():
    return resolve_gait(walker_mj.load_robot("rabbit"))


@pytest.fixture(scope="module")
def ideal(gait):
    return walker_mj.simulate(robot="rabbit", engine="ideal", steps=3)


def test_ideal_trajectory_follows_the_walk(gait, ideal):
    """The ideal walk's trajectory: time from 0 to the last touchdown, non-decreasing; each step ends at the step's
    own q- (1e-9 rad: the orbit's grid end against the integrated step's, measured 1.3e-12) with the swing foot on the
    floor (1e-9 m, measured 2e-14), the next step's stance foot where it landed (1e-9 m), the stance leg alternating."""
    tr, model = ideal.traj, gait.model()
    assert ideal.status == "ok" and tr["t"][0] == 0.0 and np.all(np.diff(tr["t"]) >= 0.0)
    assert tr["t"][-1] == pytest.approx(ideal.steps[-1].t_touchdown, abs=1e-12)
    ends = np.flatnonzero(np.diff(tr["stance"])).tolist() + [len(tr["t"]) - 1]
    assert len(ends) == 3 and tr["stance"][ends].tolist() == [0, 1, 0]
    for k, i in enumerate(ends):
        rec = ideal.steps[k]
        np.testing.assert_allclose(tr["q"][i], rec.q_minus, rtol=0, atol=1e-9)
        foot = model.swing_foot(tr["q"][i])
        assert abs(foot[1]) < 1e-9
        if i + 1 < len(tr["t"]):
            assert tr["foot_x"][i + 1] == pytest.approx(tr["foot_x"][i] + foot[0], abs=1e-9)


def test_ghost_points_are_the_mujoco_robots_replaying_the_walk(gait, ideal):
    """The ghost's hip, knees, torso centre of mass and feet equal the MuJoCo robot's bodies posed at the same
    states (1e-9 m): its hip and knee frames, the torso's centre of mass, the foot spheres' centres rho up the shins."""
    from walker_mj.render.ghost import GhostFigure
    from walker_mj.render.video import frame_times

    w = RobotWalker(gait.plant)
    m, d, model, rho = w.model, w.data, gait.model(), w.foot_radius
    times = frame_times(float(ideal.traj["t"][-1]), 10.0)
    ghost = GhostFigure.from_run(ideal, times, model)
    assert ghost.legs.shape == (len(times), 2, 3, 3)
    idx = np.searchsorted(ideal.traj["t"], times, side="right") - 1
    body = {n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n) for n in ("torso", "tibia_0", "tibia_1")}
    for k, i in enumerate(idx):
        stance = int(ideal.traj["stance"][i])
        d.qpos[:] = floating_qpos(model, ideal.traj["q"][i], (ideal.traj["foot_x"][i], 0.0), stance)
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        np.testing.assert_allclose(ghost.hip[k], d.xpos[body["torso"]], atol=1e-9)
        np.testing.assert_allclose(ghost.torso[k], d.xipos[body["torso"]], atol=1e-9)
        for leg in (0, 1):
            knee, foot = ghost.legs[k, leg, 1], ghost.legs[k, leg, 0]
            np.testing.assert_allclose(knee, d.xpos[body[f"tibia_{leg}"]], atol=1e-9)
            centre = foot + rho * (knee - foot) / np.linalg.norm(knee - foot)
            np.testing.assert_allclose(centre, d.geom_xpos[w.foot_geom[leg]], atol=1e-9)


def test_ghost_is_drawn_over_the_robot(gait, ideal):
    """Replaying the ideal walk as robot and ghost, the ghost changes some pixels (visible over the robot), few of
    them (thin: under 5 % of the frame)."""
    from walker_mj.render.ghost import GhostFigure
    from walker_mj.render.video import render_qpos

    w = RobotWalker(gait.plant)
    times = np.array([0.3])
    i = int(np.searchsorted(ideal.traj["t"], 0.3, side="right") - 1)
    qpos = floating_qpos(gait.model(), ideal.traj["q"][i], (ideal.traj["foot_x"][i], 0.0), 0)[None]
    figure = GhostFigure.from_run(ideal, times, gait.model())
    plain = next(render_qpos(w.model, qpos, 160, 120, progress=False)).astype(int)
    ghosted = next(render_qpos(w.model, qpos, 160, 120, decorate=figure.decorate, progress=False)).astype(int)
    changed = np.abs(ghosted - plain).sum(axis=-1) > 30
    assert 10 < changed.sum() < 0.05 * changed.size


def test_render_with_the_ghost_writes_the_video(tmp_path):
    """render --robot rabbit --ghost: exit 0 and an mp4 of the walk's frames (1 step at 10 fps)."""
    from oracle.video import probe_video

    out = tmp_path / "rabbit.mp4"
    assert (
        cli_main(
            [
                "render",
                "--robot",
                "rabbit",
                "--ghost",
                "--steps",
                "1",
                "--fps",
                "10",
                "--width",
                "64",
                "--height",
                "48",
                "--quiet",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    n_frames, width, height = probe_video(out)
    assert (width, height) == (64, 48) and n_frames >= 6  # a step of about 0.6 s at 10 fps
