"""Off-screen rendering of walking runs through the scene's side camera, and mp4 output.

A run (:class:`~walker_mj.walk.records.RunResult` of either engine) is replayed kinematically in the MuJoCo scene: for
every video frame time ``t_k = k / fps`` the last recorded state at or before ``t_k`` is written into ``MjData`` (from
``traj["qpos"]`` when the run recorded MuJoCo positions, else from the analytic coordinates ``q``, ``stance`` and
``foot_x`` through :func:`walker_mj.model.floating.floating_qpos`), so the video plays in real time.  The scene is the
robot's generated MJCF (:func:`load_scene`), the seed's walker's included.  The camera is the scene's ``side`` camera
(``mode="trackcom"``: it follows the robot's centre of mass).

Software rendering (Mesa llvmpipe behind EGL on a machine without a GPU) is dominated by a few render features;
:class:`RenderSettings` turns the costly ones off by default (see ``docs/rendering.md`` and
``scripts/bench_render.py``).

Videos are written with mediapy, which is pointed at the ffmpeg binary shipped by imageio-ffmpeg, into a temporary file
that is renamed onto the output only when complete."""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path
from typing import Callable, Iterable, Iterator
import time

import numpy as np

from walker_mj.exceptions import RenderError, WalkerError
from walker_mj.render.backend import INSTALL_HINT, ensure_backend
from walker_mj.render.ghost import KEY_RGB, GhostFigure
from walker_mj.render.timeline import frame_times, sample_indices
from walker_mj.robot.description import THREE_LINK, load_robot
from walker_mj.model.floating import floating_qpos
from walker_mj.util.atomic import atomic_path
from walker_mj.util.progress import Progress

CAMERA = "side"
"""Name of the tracking side camera in ``models/scene.xml``."""


BACKDROP_RGBA = (0.146, 0.246, 0.342, 1.0)
"""Colour of the flat backdrop that replaces the skybox: lit by the scene's lights it renders
as about (44, 74, 103) / 255, the mean of the gradient skybox seen through the side camera."""


@dataclasses.dataclass(frozen=True)
class RenderSettings:
    """Render features; the defaults are the fast choices for software rendering.

    Costs measured on Mesa llvmpipe at 640x480 (``scripts/bench_render.py``,
    ``docs/rendering.md``).

    Attributes:
        shadows: Shadow mapping (a shadow-map pass per frame): ~2x.
        reflections: Floor reflection (the scene drawn a second time): ~1.5x.
        skybox: The gradient skybox, a cube-map texture look-up for every pixel: ~1.3x
            once the above are off.
        haze: Haze at the horizon (drawn only with the skybox).
        offsamples: Multisampling of the off-screen buffer (visual/quality
            offsamples, MuJoCo's default 4): ~2x, 0 = off.
        backdrop: Without the skybox, the RGBA of a flat, untextured rectangle drawn
            far behind the scene, facing the camera (about free); None: black.
    """

    shadows: bool = False
    reflections: bool = False
    skybox: bool = False
    haze: bool = False
    offsamples: int = 0
    backdrop: tuple | None = BACKDROP_RGBA

    @classmethod
    def mujoco_defaults(cls) -> "RenderSettings":
        """MuJoCo's own defaults (everything on, 4x multisampling)."""
        return cls(shadows=True, reflections=True, skybox=True, haze=True, offsamples=4, backdrop=None)


FAST = RenderSettings()
"""The settings used for videos (see :class:`RenderSettings`)."""


# ---------------------------------------------------------------------- renderer
class SceneRenderer:
    """A :class:`mujoco.Renderer` on a model, with the render settings applied.

    Args:
        model: A compiled scene (:class:`mujoco.MjModel`); its off-screen buffer
            (``visual/global offwidth offheight``) is enlarged if the frame is bigger.
        width, height: Frame size [px].
        settings: Render features.
        scene_option: Optional :class:`mujoco.MjvOption` (e.g. hidden geom groups).

    Raises:
        RenderError: The backend or the GL context cannot start, or the camera is missing.
    """

    def __init__(
        self,
        model,
        width: int = 640,
        height: int = 480,
        settings: RenderSettings = FAST,
        scene_option=None,
    ) -> None:
        ensure_backend()
        import mujoco  # on use: importing this module must not load mujoco before MUJOCO_GL is chosen

        if width < 2 or height < 2:
            raise RenderError(f"frame size must be at least 2x2 pixels, got {width}x{height}")
        self.model = model
        self.settings = settings
        self.width, self.height = int(width), int(height)
        vis = model.vis
        vis.global_.offwidth = max(int(vis.global_.offwidth), self.width)
        vis.global_.offheight = max(int(vis.global_.offheight), self.height)
        vis.quality.offsamples = int(settings.offsamples)
        self._camera_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, CAMERA)
        if self._camera_id < 0:
            raise RenderError(f"the scene has no camera named '{CAMERA}'")
        self.scene_option = scene_option
        try:
            self.renderer = mujoco.Renderer(model, self.height, self.width)
        except Exception as exc:  # GL context or framebuffer failures
            text = str(exc).strip().splitlines()
            raise RenderError(
                f"cannot start the off-screen renderer: {text[0] if text else type(exc).__name__}; {INSTALL_HINT}"
            ) from None
        self._flags = {
            mujoco.mjtRndFlag.mjRND_SHADOW: settings.shadows,
            mujoco.mjtRndFlag.mjRND_REFLECTION: settings.reflections,
            mujoco.mjtRndFlag.mjRND_SKYBOX: settings.skybox,
            mujoco.mjtRndFlag.mjRND_HAZE: settings.haze,
        }

    @property
    def scene(self):
        """The renderer's :class:`mujoco.MjvScene` (extra geoms may be appended after :meth:`update`)."""
        return self.renderer.scene

    def update(self, data) -> None:
        """Build the scene from ``data`` (positions must be current: call mj_forward first)."""
        self.renderer.update_scene(data, CAMERA, scene_option=self.scene_option)
        scene = self.renderer.scene
        flags = scene.flags
        for flag, value in self._flags.items():
            flags[flag] = int(value)
        if not self.settings.skybox and self.settings.backdrop is not None:
            self._add_backdrop(data, scene)

    def _add_backdrop(self, data, scene) -> None:
        """A flat rectangle at 90 % of the far clipping distance, facing the camera, filling the view."""
        import mujoco  # on use: importing this module must not load mujoco before MUJOCO_GL is chosen

        if scene.ngeom >= scene.maxgeom:
            return
        m = self.model
        cid = self._camera_id
        mat = data.cam_xmat[cid].reshape(3, 3)  # columns: camera right, up, backwards
        dist = 0.9 * m.vis.map.zfar * m.stat.extent
        half_h = dist * np.tan(np.deg2rad(m.cam_fovy[cid]) / 2)
        half_w = half_h * self.width / self.height
        g = scene.geoms[scene.ngeom]
        size, centre = np.array([1.5 * half_w, 1.5 * half_h, 0.01 * dist]), data.cam_xpos[cid] - dist * mat[:, 2]
        rgba = np.asarray(self.settings.backdrop, dtype=np.float32)
        mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_BOX, size, centre, mat.ravel(), rgba)
        g.specular, g.shininess, g.reflectance, g.emission = 0.0, 0.0, 0.0, 0.0
        g.category = mujoco.mjtCatBit.mjCAT_DECOR
        scene.ngeom += 1

    def render(self) -> np.ndarray:
        """Render the current scene; (height, width, 3) uint8."""
        return self.renderer.render()

    def frame(self, data) -> np.ndarray:
        """:meth:`update`, then :meth:`render`."""
        self.update(data)
        return self.render()

    def close(self) -> None:
        """Free the GL resources."""
        self.renderer.close()

    def __enter__(self) -> "SceneRenderer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def load_scene(robot=None, settings=None):
    """The scene of ``robot``'s generated MJCF (a :class:`~walker_mj.robot.RobotDescription`, default the three-link
    walker's) under MuJoCo ``settings`` (default the shipped MJCF's), compiled.

    The backend is chosen first, so ``MUJOCO_GL`` is set before mujoco is imported.
    """
    ensure_backend()
    from walker_mj.sim.mujoco_robot import robot_spec  # imports mujoco: only after MUJOCO_GL is chosen

    return robot_spec(robot if robot is not None else load_robot(THREE_LINK), settings).compile()


def render_keyframe(
    model,
    key: str = "home",
    width: int = 160,
    height: int = 120,
    settings: RenderSettings = FAST,
    scene_option=None,
    qpos_offset=None,
) -> np.ndarray:
    """One ``width`` x ``height`` frame of the compiled scene at keyframe ``key`` (the golden frame and the tests use
    ``home``), ``qpos_offset`` added to its qpos; a RenderError for no such keyframe."""
    import mujoco  # on use: importing this module must not load mujoco before MUJOCO_GL is chosen

    kid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, key)
    if kid < 0:
        raise RenderError(f"the scene has no keyframe named '{key}'")
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, kid)
    if qpos_offset is not None:
        data.qpos[:] += np.asarray(qpos_offset, dtype=float)
    mujoco.mj_forward(model, data)
    with SceneRenderer(model, width, height, settings, scene_option=scene_option) as rnd:
        return rnd.frame(data).copy()


# ---------------------------------------------------------------------- runs -> frames
def run_qpos(result, times: np.ndarray, model) -> np.ndarray:
    """MuJoCo qpos (len(times), nq) of a :class:`~walker_mj.walk.records.RunResult` at the frame times [s]: the
    run's own ``qpos``, else its analytic ``q`` mapped to the generated MJCF's coordinates by ``model``, its
    :class:`~walker_mj.model.planar.PlanarModel` (:func:`~walker_mj.model.floating.floating_qpos`); a RenderError for
    a run without a trajectory."""
    traj = result.traj
    t = np.asarray(traj.get("t", ()), dtype=float)
    if t.size == 0:
        raise RenderError(f"the {result.engine} run has no trajectory to render")
    idx = sample_indices(t, times)
    if "qpos" in traj and np.asarray(traj["qpos"]).shape[0] == t.size:
        return np.asarray(traj["qpos"], dtype=float)[idx]
    q = np.asarray(traj["q"], dtype=float)[idx]
    stance = np.asarray(traj["stance"]).astype(int)[idx]
    foot_x = np.asarray(traj["foot_x"], dtype=float)[idx]
    foot_z = np.asarray(traj["foot_z"], dtype=float)[idx] if "foot_z" in traj else np.zeros(idx.size)
    return np.array([floating_qpos(model, q[k], (foot_x[k], foot_z[k]), int(stance[k])) for k in range(idx.size)])


ROBOT_KEY_RGB = ((217, 140, 51), (89, 179, 89), (64, 115, 191))
"""The MuJoCo robot's leg 0, leg 1 and torso colours (:data:`walker_mj.robot.mjcf.COLOURS`) for the key."""


def _font(frame: np.ndarray):
    from PIL import ImageFont  # heavy (video writing): only when a video is made

    size = max(10, frame.shape[0] // 32)
    try:
        return ImageFont.load_default(size=size), size
    except TypeError:  # Pillow < 10.1: fixed-size bitmap font
        return ImageFont.load_default(), size


def add_caption(frame: np.ndarray, text: str, key: list[tuple[str, tuple]] | None = None) -> np.ndarray:
    """Write ``text`` in the top-left corner of ``frame`` (in place, also returned).

    ``key``: optional colour key drawn in the bottom-left corner, one entry per line:
    (label, colours [0-255 RGB], each drawn as a short thick bar before the label).
    """
    from PIL import Image, ImageDraw  # heavy (video writing): only when a video is made

    font, size = _font(frame)
    img = Image.fromarray(frame)
    draw = ImageDraw.Draw(img)
    pad = max(2, size // 3)
    draw.text((pad + 1, pad + 1), text, fill=(0, 0, 0), font=font)
    draw.text((pad, pad), text, fill=(235, 235, 235), font=font)
    for i, (label, colours) in enumerate(reversed(key or [])):
        y = frame.shape[0] - (i + 1) * (size + pad) - pad
        x = pad
        for rgb in colours:
            draw.rectangle((x, y + size // 3, x + size, y + size // 3 + max(2, size // 4)), fill=tuple(rgb))
            x += size + pad // 2
        draw.text((x + pad + 1, y + 1), label, fill=(0, 0, 0), font=font)
        draw.text((x + pad, y), label, fill=(235, 235, 235), font=font)
    frame[...] = np.asarray(img)
    return frame


def render_qpos(
    model,
    qpos: np.ndarray,
    width: int = 640,
    height: int = 480,
    settings: RenderSettings = FAST,
    decorate: Callable[[int, object], None] | None = None,
    progress: bool = True,
    label: str = "render",
    captions: list[str] | None = None,
    key: list[tuple[str, tuple]] | None = None,
) -> Iterator[np.ndarray]:
    """Yield one frame of the compiled scene per row of the (N, nq) ``qpos`` (kinematic replay, side camera).

    ``decorate(k, scene)`` adds geoms to frame k's scene; ``progress``: a bar labelled ``label`` on stderr;
    ``captions``: a text per frame in its top-left corner, with the colour ``key`` (:func:`add_caption`).
    """
    import mujoco  # on use: importing this module must not load mujoco before MUJOCO_GL is chosen

    data = mujoco.MjData(model)
    bar = Progress(len(qpos), label=label, enabled=progress)
    with SceneRenderer(model, width, height, settings) as rnd:
        for k, qp in enumerate(qpos):
            data.qpos[:] = qp
            data.qvel[:] = 0.0
            mujoco.mj_forward(model, data)
            rnd.update(data)
            if decorate is not None:
                decorate(k, rnd.scene)
            frame = rnd.render()
            if captions is not None:
                frame = add_caption(frame, captions[k], key)
            yield frame
            bar.update()
    bar.close()


# ---------------------------------------------------------------------- video files
def write_video(
    path: str | Path,
    frames: Iterable[np.ndarray],
    fps: float,
    shape: tuple[int, int],
    force: bool = True,
    crf: float = 23.0,
) -> Path:
    """Write frames to an H.264 mp4 atomically (temporary file, renamed when complete).

    ``frames``: (height, width, 3) uint8 arrays at ``fps`` [1/s], ``shape`` = (height, width) [px], both even
    (yuv420p, playable everywhere); ``crf``: x264's constant rate factor (lower = better, bigger).  Returns the path.

    Raises:
        RenderError: ffmpeg fails, a frame has the wrong shape, or no frame was given.
    """
    import mediapy  # heavy (video writing): only when a video is made

    height, width = shape
    if height % 2 or width % 2:
        raise RenderError(f"video width and height must be even, got {width}x{height}")
    import imageio_ffmpeg  # heavy (video writing): only when a video is made

    mediapy.set_ffmpeg(imageio_ffmpeg.get_ffmpeg_exe())
    path = Path(path)
    n = 0
    try:
        with atomic_path(path, force=force, suffix=".mp4") as tmp:
            with mediapy.VideoWriter(
                tmp,
                shape=(height, width),
                fps=fps,
                codec="h264",
                crf=crf,
                ffmpeg_args=["-preset", "veryfast", "-movflags", "+faststart"],
            ) as writer:
                for frame in frames:
                    if frame.shape != (height, width, 3):
                        raise RenderError(f"frame {n} has shape {frame.shape}, expected {(height, width, 3)}")
                    writer.add_image(frame)
                    n += 1
            if n == 0:
                raise RenderError("no frames to write")
            os.chmod(tmp, 0o644)  # mkstemp makes 0600 files; a video is for sharing
    except WalkerError:
        raise
    except (RuntimeError, OSError) as exc:
        text = str(exc).strip().splitlines()
        raise RenderError(f"writing '{path}' failed: {text[-1] if text else type(exc).__name__}") from None
    return path


def write_image(path: str | Path, image: np.ndarray, force: bool = True) -> Path:
    """Write a PNG atomically."""
    import mediapy  # heavy (video writing): only when a video is made

    with atomic_path(path, force=force, suffix=".png") as tmp:
        mediapy.write_image(tmp, image)
        os.chmod(tmp, 0o644)
    return Path(path)


# ---------------------------------------------------------------------- the whole job
@dataclasses.dataclass
class VideoInfo:
    """What :func:`render_run` wrote: the mp4's ``path``, ``n_frames`` at ``fps`` [1/s] (``duration`` n_frames / fps
    [s]), of ``width`` x ``height`` [px]; ``render_fps``: frames rendered and encoded per second of wall time;
    ``backend``: the OpenGL backend (e.g. ``egl (llvmpipe ...)``)."""

    path: Path
    n_frames: int
    fps: float
    duration: float
    width: int
    height: int
    render_fps: float
    backend: str


def render_run(
    result,
    out: str | Path,
    model,
    ghost_model,
    width: int = 640,
    height: int = 480,
    fps: float = 30.0,
    ghost=None,
    force: bool = True,
    progress: bool = True,
) -> VideoInfo:
    """Render a run to an mp4 in real time (one frame every 1/fps s of simulated time), captioned with the
    engine(s) and the time; until the end of the longer of the run and the ghost (a run that ended earlier holds
    its last pose).

    Args:
        result: The run drawn as the robot (normally the MuJoCo run), into the mp4 ``out`` (``force``: overwrite).
        model: The compiled MuJoCo scene to draw (:func:`load_scene`).
        ghost_model: The robot's analytic model (:class:`~walker_mj.model.planar.PlanarModel`: the run's
            coordinates, and the ghost's points, see :class:`~walker_mj.render.ghost.GhostFigure`).
        width, height, fps: Frame size [px] (even) and rate [1/s].
        ghost: Optional second run (the ideal hybrid model's) drawn as a translucent figure.
        progress: Progress bar on stderr.
    """
    backend = ensure_backend()
    t = np.asarray(result.traj.get("t", ()), dtype=float)
    if t.size == 0:
        raise RenderError(f"the {result.engine} run has no trajectory to render")
    end = float(t[-1])
    if ghost is not None and np.size(ghost.traj.get("t", ())):
        end = max(end, float(np.asarray(ghost.traj["t"])[-1]))  # a run that ends early holds its last pose
    times = frame_times(end, fps)
    qpos = run_qpos(result, times, ghost_model)
    decorate = key = None
    name = {"mujoco": "MuJoCo", "ideal": "ideal model"}.get(result.engine, result.engine)
    if ghost is not None:
        decorate = GhostFigure.from_run(ghost, times, ghost_model).decorate
        key = [(f"{name} robot (solid)", ROBOT_KEY_RGB), ("ideal hybrid model (thin ghost)", (KEY_RGB,))]
    what = f"{name} (solid)" + (" vs ideal hybrid model (ghost)" if ghost is not None else "")
    captions = [
        f"{what}   t = {tk:5.2f} s" + (f"   ({name} run ended: {result.status})" if tk > t[-1] + 1e-9 else "")
        for tk in times
    ]
    t0 = time.perf_counter()
    label = f"render {Path(out).name}"
    frames = render_qpos(model, qpos, width, height, FAST, decorate, progress, label, captions, key)
    path = write_video(out, frames, fps, (height, width), force=force)
    wall = time.perf_counter() - t0
    return VideoInfo(
        path=path,
        n_frames=len(times),
        fps=float(fps),
        duration=len(times) / float(fps),
        width=width,
        height=height,
        render_fps=len(times) / wall if wall > 0 else float("inf"),
        backend=f"{backend.name} ({backend.renderer})",
    )
