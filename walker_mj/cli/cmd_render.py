"""``walker-mj render``: an off-screen video of a walk (MuJoCo by default), optional ghost.

The OpenGL backend is chosen (EGL, else OSMesa; ``MUJOCO_GL`` respected) before mujoco is imported; the run is
simulated, then replayed through the scene's side camera at the video's frame times, so the video plays in real time."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from walker_mj.cli.common import (
    add_controller_argument,
    add_gait_argument,
    add_torque_limit_argument,
    check_output,
    checked,
    notes,
    pos_float,
    pos_int,
    resolve_robot_gait,
    step_count,
)
from walker_mj.cli.mujoco_args import add_settings_args, announce_work, refuse_unused_settings, settings_from_args
from walker_mj import engines
from walker_mj.engines import names as engine_names
from walker_mj.exceptions import RenderError
from walker_mj.render.backend import ensure_backend
from walker_mj.walk.outcome import exit_code, verdict_line

DEFAULT_OUT = "out/render/walk.mp4"
"""Where the video goes without ``--out`` (folders under ``out/`` are created)."""

MAX_SIZE = 4096
"""Largest accepted frame width or height [px]."""
MAX_FPS = 240.0
"""Largest accepted video frame rate [1/s]."""


even_size = checked(
    pos_int,
    lambda v: 16 <= v <= MAX_SIZE and v % 2 == 0,
    f"must be an even number of pixels in [16, {MAX_SIZE}], got {{value}}",
)
"""argparse type: an even frame size in [16, MAX_SIZE] pixels."""


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``render`` sub-command."""
    p = sub.add_parser(
        "render", help="render a walk to an mp4 off-screen (EGL/OSMesa), optionally with the ideal ghost"
    )
    add_gait_argument(p)
    p.add_argument("--steps", type=step_count, default=6, help="number of steps (default 6)")
    p.add_argument(
        "--out", default=DEFAULT_OUT, help=f"output mp4 (default {DEFAULT_OUT}; a folder outside out/ must exist)"
    )
    p.add_argument("--width", type=even_size, default=640, help="frame width [px] (default 640)")
    p.add_argument("--height", type=even_size, default=480, help="frame height [px] (default 480)")
    p.add_argument("--fps", type=pos_float, default=30.0, help="video frame rate [1/s], at most 240 (default 30)")
    p.add_argument(
        "--ghost", action="store_true", help="draw the ideal hybrid model's robot as a translucent second figure"
    )
    p.add_argument(
        "--engine",
        default="mujoco",
        help=f"registered engine drawn as the robot: {', '.join(engine_names())} (default mujoco)",
    )
    add_torque_limit_argument(p)
    add_controller_argument(p)
    p.add_argument("--force", action="store_true", help="overwrite an existing output")
    add_settings_args(p)
    p.add_argument("--quiet", action="store_true", help="no progress on stderr (errors are still reported)")
    p.set_defaults(func=run)


def render_walk(
    gait,
    steps: int,
    out: str | Path,
    frames: tuple = (640, 480, 30.0),
    ghost: bool = False,
    engine: str = "mujoco",
    runs: dict | None = None,
    label: str = "render",
    quiet: bool = False,
    **walk,
):
    """Simulate (unless ``runs``, by engine name, has them) and render the mp4 ``out`` (replaced if it exists);
    returns (VideoInfo, drawn RunResult).

    ``frames`` is (width [px], height [px], frame rate [1/s]); ``ghost`` draws the ideal run as a translucent figure;
    ``engine`` is the one drawn as the robot (a registered engine whose run records a trajectory); ``label`` prefixes
    the progress lines; ``walk`` (``settings``, ``torque_limit``, ``controller``) goes to the simulated runs
    (:func:`walker_mj.cli.cmd_simulate.simulate`).
    """

    note = notes(quiet, f"[{label}] ")
    backend = ensure_backend()  # before anything imports mujoco
    note(f"off-screen backend MUJOCO_GL={backend.name} ({backend.renderer})")
    from walker_mj.cli.cmd_simulate import simulate
    from walker_mj.render.video import load_scene, render_run

    runs = dict(runs or {})
    needed = [engine] + (["ideal"] if ghost and engine != "ideal" else [])
    for name in needed:
        if name not in runs:
            note(f"simulating {steps} steps in the {name} engine")
            runs[name] = simulate(name, gait, steps, **walk)
            note(
                f"{name}: {runs[name].n_steps} steps, status {runs[name].status}"
                + (f" ({runs[name].message})" if runs[name].message else "")
            )
    drawn = runs[engine]
    info = render_run(  # the robot's generated MJCF, under the settings that walked it; the ghost: its model
        drawn,
        out,
        load_scene(gait.plant, walk.get("settings")),
        gait.model(),
        width=frames[0],
        height=frames[1],
        fps=frames[2],
        ghost=runs["ideal"] if ghost else None,
        force=True,
        progress=not quiet,
    )
    size_kb = Path(info.path).stat().st_size / 1024
    note(
        f"wrote {info.path}: {info.n_frames} frames {info.width}x{info.height} at {info.fps:g} fps "
        f"({info.duration:.2f} s, {size_kb:.0f} kB), {info.render_fps:.0f} frames/s rendered+encoded"
    )
    return info, drawn


def _refuse_missing_folder(out: str) -> None:
    """An ``--out`` whose folder does not exist is refused (a mistyped folder is not created silently),
    except under ``out/`` of the working folder, where every command's default outputs go (created)."""
    path = Path(out)
    if path.parent.is_dir() or (not path.is_absolute() and path.parts[0] == "out"):
        return
    raise RenderError(f"the folder of --out '{out}' does not exist ('{path.parent}'): create it first")


def run(args: argparse.Namespace) -> int:
    """Execute ``render``."""
    if not engines.get(args.engine).takes_settings:  # an unknown engine (plugins' read now): one line naming them
        refuse_unused_settings(args, f"a render of the {args.engine} engine")
    if args.fps > MAX_FPS:
        raise RenderError(f"--fps must be at most {MAX_FPS:g}, got {args.fps:g}")
    if not str(args.out).lower().endswith(".mp4"):
        raise RenderError(f"output must be an .mp4 file, got '{args.out}'")
    check_output(args.out, args.force)

    ensure_backend()  # before the settings import mujoco
    settings = settings_from_args(args)
    gait = resolve_robot_gait(args)
    _refuse_missing_folder(args.out)  # after the gait (whose errors come first), before any work
    if args.engine == "mujoco":
        announce_work(settings, args.steps, gait, notes(args.quiet, "[render] "))
    frames = (args.width, args.height, args.fps)
    walk = {"settings": settings, "torque_limit": args.torque_limit, "controller": args.controller}
    _, drawn = render_walk(gait, args.steps, args.out, frames, args.ghost, args.engine, quiet=args.quiet, **walk)
    if drawn.status != "ok":
        print(verdict_line(drawn.engine, drawn.status, drawn.n_steps, args.steps, drawn.message), file=sys.stderr)
    return exit_code(drawn.status)
