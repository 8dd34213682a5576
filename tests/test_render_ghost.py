"""The ideal ghost in the video: thinner and fainter than the robot, drawn over it pixel-exact, with a colour key."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from walker_mj.render import ghost as gh
from walker_mj.render.backend import ensure_backend


@pytest.fixture(scope="module")
def scene():
    """The seed's walker's scene (its description's generated MJCF), with the render backend chosen first."""
    ensure_backend()
    from walker_mj.render.video import load_scene

    return load_scene()


def _size(model, name: str) -> float:
    return float(model.geom_size[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name), 0])


def test_ghost_is_thinner_and_translucent(scene):
    """Every ghost part is at most half the radius of the robot part it shadows (legs, torso and its hip end), and
    translucent (alpha <= 0.5)."""
    assert gh.LEG_RADIUS <= 0.5 * min(_size(scene, "leg_0_geom"), _size(scene, "torso_geom"))
    assert max(gh.HIP_RADIUS, gh.MASS_RADIUS) <= 0.5 * _size(scene, "torso_geom")
    assert gh.GHOST_RGBA[3] <= 0.5


def test_ghost_plane_is_in_front_of_the_robot(scene):
    """The ghost's plane lies between the side camera and the robot's largest geom (the torso capsule)."""
    cam_y = float(scene.cam_pos[mujoco.mj_name2id(scene, mujoco.mjtObj.mjOBJ_CAMERA, "side"), 1])
    largest = max(float(scene.geom_size[g, 0]) for g in range(scene.ngeom) if scene.geom_group[g] == 2)
    assert largest == _size(scene, "torso_geom")
    assert cam_y < gh.FRONT < -largest - gh.HIP_RADIUS


def test_moved_points_project_to_the_same_pixels(scene):
    """Points moved along the camera ray to the ghost plane land on the same pixels as in the robot's plane (1e-6 px)."""
    from oracle.camera import project

    data = mujoco.MjData(scene)
    data.qpos[:] = [0.4, 0.0, 0.1, 0.3, -0.2]
    mujoco.mj_forward(scene, data)
    cid = mujoco.mj_name2id(scene, mujoco.mjtObj.mjOBJ_CAMERA, "side")
    pts = np.array([[0.2, 0.0, 0.0], [0.6, 0.0, 1.0], [0.45, 0.0, 1.5], [-0.1, 0.0, 0.3]])
    moved = np.array([gh.toward_camera(p, data.cam_xpos[cid]) for p in pts])
    assert np.allclose(moved[:, 1], gh.FRONT)
    assert np.allclose(project(scene, data, moved, 640, 480), project(scene, data, pts, 640, 480), atol=1e-6)


def test_ghost_shows_over_the_robot_where_engines_agree(scene):
    """Replaying one run as robot and ghost, the ghost still changes the pixels on the robot's legs (not hidden inside)."""
    from walker_mj.render.video import render_qpos, run_qpos
    import walker_mj

    run = walker_mj.simulate("default", engine="ideal", steps=1)
    times = np.array([0.4])
    model = walker_mj.api.load_gait("default", None).model()
    qpos = run_qpos(run, times, model)
    figure = gh.GhostFigure.from_run(run, times, model)
    plain = next(render_qpos(scene, qpos, 160, 120, progress=False)).astype(int)
    with_ghost = next(render_qpos(scene, qpos, 160, 120, decorate=figure.decorate, progress=False)).astype(int)
    changed = np.abs(with_ghost - plain).sum(axis=-1) > 30
    assert 10 < changed.sum() < 0.05 * changed.size  # visible, and thin


def test_colour_key_is_drawn_bottom_left():
    """add_caption with a key paints the key's colours in the bottom-left corner and leaves the rest of the frame."""
    from walker_mj.render.video import ROBOT_KEY_RGB, add_caption

    frame = np.zeros((240, 320, 3), dtype=np.uint8)
    out = add_caption(frame.copy(), "", key=[("robot", ROBOT_KEY_RGB), ("ghost", (gh.KEY_RGB,))])
    corner = out[-60:, :120].reshape(-1, 3)
    for rgb in (*ROBOT_KEY_RGB, gh.KEY_RGB):
        assert np.any(np.all(corner == rgb, axis=1)), rgb
    assert not out[:150, 150:].any()
