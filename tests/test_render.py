"""Off-screen rendering: backend choice, frames that show the robot, mp4 output, ghost, golden frame."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from walker_mj.render.backend import ensure_backend

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "tests" / "data" / "golden_home_160x120.png"
GOLDEN_RMS_TOL = 3.0
"""Largest RMS difference [0-255 grey levels] between a fresh home frame and the golden one."""


def _run(cmd: list[str], env_update: dict | None = None, unset: tuple[str, ...] = (), timeout: float = 120.0):
    env = dict(os.environ)
    for name in unset:
        env.pop(name, None)
    env.update(env_update or {})
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    return subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def scene():
    """The seed's walker's scene (its description's generated MJCF), with the render backend chosen first."""
    ensure_backend()
    from walker_mj.render.video import load_scene

    return load_scene()


@pytest.fixture(scope="module")
def short_ideal():
    """One step of the default gait (on the generic stack) in the ideal engine (gait, RunResult)."""
    from walker_mj.api import load_gait
    from walker_mj.cli.cmd_simulate import simulate

    gait = load_gait("default", None)
    result = simulate("ideal", gait, 1)
    assert result.n_steps == 1
    return gait, result


def _hidden_robot_option():
    import mujoco

    opt = mujoco.MjvOption()
    opt.geomgroup[2] = 0  # the robot's visual geoms are group 2 (walker_mj.robot.mjcf)
    return opt


def test_home_frame_shows_the_robot(scene):
    """The home frame is not blank, and it differs from the robot-less frame in the robot's projected box only."""
    import mujoco

    from oracle.camera import project
    from walker_mj.render.video import render_keyframe

    w, h = 160, 120
    frame = render_keyframe(scene, "home", w, h).astype(float)
    empty = render_keyframe(scene, "home", w, h, scene_option=_hidden_robot_option()).astype(float)
    assert frame.shape == (h, w, 3)
    assert frame.std() > 5.0 and len(np.unique(frame.reshape(-1, 3), axis=0)) > 50  # not blank
    data = mujoco.MjData(scene)
    mujoco.mj_resetDataKeyframe(scene, data, 0)
    mujoco.mj_forward(scene, data)
    r, l = 1.0, 0.5
    pts = project(scene, data, np.array([[0, 0, 0], [0, 0, r], [0, 0, r + l]], dtype=float), w, h)
    c0, c1 = int(np.floor(pts[:, 0].min())) - 4, int(np.ceil(pts[:, 0].max())) + 4
    r0, r1 = int(np.floor(pts[:, 1].min())) - 4, int(np.ceil(pts[:, 1].max())) + 3
    assert 0 <= c0 < c1 <= w and 0 <= r0 < r1 <= h, "robot projects into the frame"
    changed = np.abs(frame - empty).sum(axis=2) > 30
    inside = np.zeros_like(changed)
    inside[r0:r1, c0:c1] = True
    assert changed[inside].mean() > 0.1, "the robot covers a good part of its box"
    assert changed[~inside].mean() < 0.002, "nothing changes outside the robot's box"
    # the robot's pixels stand out from the background (mean colour distance)
    assert np.abs(frame - empty).sum(axis=2)[changed].mean() > 60


def test_golden_frame_rms(scene):
    """A fresh home frame matches the golden frame within the RMS tolerance, and a 0.1 m shift of the robot does not."""
    import mediapy

    from walker_mj.render.video import render_keyframe

    golden = mediapy.read_image(GOLDEN)[..., :3].astype(float)
    frame = render_keyframe(scene, "home", 160, 120).astype(float)
    rms = float(np.sqrt(np.mean((frame - golden) ** 2)))
    assert rms < GOLDEN_RMS_TOL, (
        f"home frame differs from {GOLDEN.name}: RMS {rms:.2f} (regenerate with scripts/make_golden_frame.py after an intended change)"
    )
    moved = render_keyframe(scene, "home", 160, 120, qpos_offset=[0.1, 0, 0, 0, 0]).astype(float)
    assert float(np.sqrt(np.mean((moved - golden) ** 2))) > GOLDEN_RMS_TOL, "the tolerance detects a 0.1 m shift"


def test_frame_times_real_time():
    """Frames are 1/fps apart from t=0 to the run's end, and each takes the last sample at or before its time."""
    from walker_mj.render.video import frame_times, sample_indices

    times = frame_times(1.0, 30.0)
    assert len(times) == 31 and np.allclose(np.diff(times), 1 / 30) and times[-1] == pytest.approx(1.0)
    t = np.arange(0.0, 1.0005, 1e-3)
    idx = sample_indices(t, times)
    assert np.all(t[idx] <= times + 1e-9) and np.all(times - t[idx] < 1e-3 + 1e-9)


def test_ghost_coincides_with_replayed_robot(scene, short_ideal):
    """The ghost's world points of a run equal the MuJoCo robot's foot and hip sites and torso centre of mass
    replaying that run (1e-9 m)."""
    import mujoco

    from walker_mj.render.ghost import GhostFigure
    from walker_mj.render.video import frame_times, run_qpos

    gait, result = short_ideal
    times = frame_times(float(result.traj["t"][-1]), 30.0)
    ghost = GhostFigure.from_run(result, times, gait.model())
    qpos = run_qpos(result, times, gait.model())
    data = mujoco.MjData(scene)
    site = {
        n: mujoco.mj_name2id(scene, mujoco.mjtObj.mjOBJ_SITE, n) for n in ("foot_0_site", "foot_1_site", "hip_site")
    }
    torso = mujoco.mj_name2id(scene, mujoco.mjtObj.mjOBJ_BODY, "torso")
    for k, qp in enumerate(qpos):
        data.qpos[:] = qp
        mujoco.mj_kinematics(scene, data)
        np.testing.assert_allclose(ghost.legs[k, 0, 0], data.site_xpos[site["foot_0_site"]], atol=1e-9)
        np.testing.assert_allclose(ghost.legs[k, 1, 0], data.site_xpos[site["foot_1_site"]], atol=1e-9)
        np.testing.assert_allclose(ghost.hip[k], data.site_xpos[site["hip_site"]], atol=1e-9)
        np.testing.assert_allclose(ghost.torso[k], data.xipos[torso], atol=1e-9)


def test_short_render_writes_matching_mp4(tmp_path, short_ideal):
    """A short render (with ghost) writes one mp4 whose decoded frame count and size match, and no temporary file."""
    from oracle.video import decode_video, probe_video
    from walker_mj.render.video import frame_times, load_scene, render_run

    gait, result = short_ideal
    out = tmp_path / "short.mp4"
    scene, model = load_scene(gait.plant), gait.model()
    info = render_run(result, out, scene, model, width=96, height=64, fps=20.0, ghost=result, progress=False)
    expected = len(frame_times(float(result.traj["t"][-1]), 20.0))
    assert info.n_frames == expected
    assert probe_video(out) == (expected, 96, 64)
    frames = decode_video(out, max_frames=2)
    assert frames.shape == (2, 64, 96, 3) and frames.std() > 5.0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["short.mp4"]


def test_interrupted_video_leaves_no_file(tmp_path):
    """A frame source that fails part-way leaves neither the mp4 nor a temporary file."""
    from walker_mj.render.video import write_video

    def frames():
        for k in range(5):
            yield np.full((32, 48, 3), 40 * k, dtype=np.uint8)
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        write_video(tmp_path / "cut.mp4", frames(), 10.0, (32, 48))
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow  # the default suite stays under 5 minutes; run with -m slow
def test_render_cli_ideal_with_ghost(tmp_path):
    """`walker-mj render --engine ideal --ghost` exits 0 and writes an mp4 of the requested size."""
    from oracle.video import probe_video

    out = tmp_path / "cli.mp4"
    proc = _run(
        [
            sys.executable,
            "-m",
            "walker_mj.cli.main",
            "render",
            "--engine",
            "ideal",
            "--ghost",
            "--steps",
            "1",
            "--width",
            "64",
            "--height",
            "48",
            "--fps",
            "10",
            "--out",
            str(out),
        ]
    )
    assert proc.returncode == 0, proc.stderr
    n, w, h = probe_video(out)
    assert (w, h) == (64, 48) and n >= 3
    again = _run([sys.executable, "-m", "walker_mj.cli.main", "render", "--engine", "ideal", "--out", str(out)])
    assert again.returncode == 2 and "--force" in again.stderr and "Traceback" not in again.stderr


@pytest.mark.parametrize(
    "argv",
    [
        ["--width", "101"],
        ["--height", "8"],
        ["--fps", "0"],
        ["--fps", "1000"],
        ["--engine", "bullet"],
        ["--out", "video.avi"],
    ],
)
def test_render_cli_bad_input_one_line(argv, tmp_path):
    """Bad render arguments give one error line and exit code 2, never a traceback."""
    args = list(argv) if "--out" in argv else list(argv) + ["--out", str(tmp_path / "x.mp4")]
    proc = _run([sys.executable, "-m", "walker_mj.cli.main", "render", *args])
    assert proc.returncode == 2
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert not (tmp_path / "x.mp4").exists()


def test_missing_backend_message(tmp_path):
    """A backend that cannot start gives exit 2 and one line naming the Debian packages, and writes nothing."""
    out = tmp_path / "none.mp4"
    proc = _run(
        [sys.executable, "-m", "walker_mj.cli.main", "render", "--engine", "ideal", "--steps", "1", "--out", str(out)],
        env_update={"MUJOCO_GL": "no-such-backend"},
    )
    assert proc.returncode == 2
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, proc.stderr
    assert "libegl1 libegl-mesa0 libgl1-mesa-dri" in lines[0] and "libosmesa6" in lines[0]
    assert not out.exists()


def test_egl_failure_falls_back_then_names_packages():
    """With EGL broken (no vendor library) and no OSMesa, both are tried and the error names both package sets."""
    import ctypes.util

    if ctypes.util.find_library("OSMesa"):
        pytest.skip("OSMesa is installed here: the fallback would succeed")
    code = (
        "from walker_mj.render.backend import ensure_backend\n"
        "from walker_mj.exceptions import RenderError\n"
        "try:\n    ensure_backend()\nexcept RenderError as e:\n    print(e)\n"
    )
    proc = _run(
        [sys.executable, "-c", code],
        env_update={"__EGL_VENDOR_LIBRARY_FILENAMES": "/nonexistent/egl.json"},
        unset=("MUJOCO_GL",),
    )
    assert "MUJOCO_GL=egl" in proc.stdout and "MUJOCO_GL=osmesa" in proc.stdout, proc.stdout + proc.stderr
    assert "libegl1 libegl-mesa0 libgl1-mesa-dri" in proc.stdout and "libosmesa6" in proc.stdout


def test_backend_after_mujoco_was_imported():
    """Rendering works when mujoco was imported before the backend was chosen (no MUJOCO_GL): a non-blank frame."""
    code = (
        "import mujoco\n"
        "from walker_mj.render.video import load_scene, render_keyframe\n"
        "img = render_keyframe(load_scene(), 'home', 64, 48)\n"
        "print('STD', float(img.std()))\n"
    )
    proc = _run([sys.executable, "-c", code], unset=("MUJOCO_GL", "PYOPENGL_PLATFORM"))
    assert proc.returncode == 0, proc.stderr
    std = float(proc.stdout.split("STD")[-1])
    assert std > 5.0
