"""``walker-mj simulate``: walk a gait in one engine, print per-step figures."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from walker_mj.cli.common import (
    add_controller_argument,
    add_gain_arguments,
    add_gait_argument,
    add_torque_limit_argument,
    check_output,
    gains_from,
    notes,
    resolve_robot_gait,
    step_count,
)
from walker_mj.cli.mujoco_args import add_settings_args, announce_work, refuse_unused_settings, settings_from_args
from walker_mj.engines import names as engine_names
from walker_mj.gait.gains import DEFAULT_GAINS, PLANAR_GAINS
from walker_mj.exceptions import WalkerError
from walker_mj.util.progress import Progress
from walker_mj.util.atomic import atomic_write_json
from walker_mj import engines
from walker_mj.api import simulate as api_simulate
from walker_mj.sim import contact_figures
from walker_mj.sim.export import check_format, save_trajectory
from walker_mj.walk.outcome import exit_code, verdict_line


SAMPLE_DT = 1e-3
"""The ideal engine's trajectory sampling [s] when ``--plots`` or ``--traj`` asks for one."""


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``simulate`` sub-command."""
    p = sub.add_parser("simulate", help="simulate a gait in the ideal hybrid model, MuJoCo or Drake")
    p.add_argument(
        "--engine", default="ideal", help=f"a registered engine: {', '.join(engine_names())} (default ideal)"
    )
    add_gait_argument(p)
    p.add_argument("--steps", type=step_count, default=10, help="number of steps (default 10)")
    add_gain_arguments(
        p,
        lambda k: (
            f"the gait robot's preset, {getattr(DEFAULT_GAINS, k):g} the seed's walker, "
            f"{getattr(PLANAR_GAINS, k):g} others"
        ),
    )
    add_torque_limit_argument(p)
    add_controller_argument(p)
    p.add_argument(
        "--out",
        "--json",
        dest="json_out",
        metavar="FILE",
        help="write the run's per-step records to this JSON file (--json is the same option)",
    )
    p.add_argument(
        "--traj",
        metavar="FILE",
        help="write the sampled trajectory to this .npz or .csv file (t, q, dq, u, stance, ...)",
    )
    p.add_argument(
        "--plots",
        metavar="FOLDER",
        help="write the phase portrait and joint trajectory PNGs into FOLDER (default: no PNGs)",
    )
    p.add_argument("--no-plots", action="store_true", help="no PNGs (the default; kept for older scripts)")
    p.add_argument("--force", action="store_true", help="overwrite existing outputs")
    add_settings_args(p)
    p.add_argument(
        "--device",
        help="Warp device of the mjwarp engine: cpu or cuda (default: $WALKER_MJ_WARP_DEVICE, else Warp's default)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress on stderr (errors are still reported)")
    p.set_defaults(func=run)


def simulate(
    engine: str,
    gait,
    steps: int,
    kp: float | None = None,
    kd: float | None = None,
    progress=None,
    settings=None,
    torque_limit: float | None = None,
    controller: str = "fl",
    trajectory: bool = False,
):
    """Run one engine on a gait from its post-impact state (:func:`walker_mj.api.simulate`); returns a RunResult.

    Gains default to the gait's (its robot's preset, :data:`~walker_mj.gait.gains.CONTROLLER_PRESETS`); ``settings``
    are the MuJoCo engine's (default: the MJCF's); ``torque_limit`` [N m] saturates both hip motors in every engine
    (None: the settings' limit for MuJoCo, none otherwise) and is recorded in the result's ``info``, with
    ``controller``; ``trajectory``: the ideal engine samples the walk every :data:`SAMPLE_DT` (``--plots``, ``--traj``).
    """
    gains = gains_from(getattr(gait, "default_gains", DEFAULT_GAINS), kp, kd)  # the robot's preset (CONTROLLER_PRESETS)
    run = api_simulate(
        gait,
        engine=engine,
        steps=steps,
        gains=gains,
        progress=progress,
        settings=settings
        if engines.get(engine).takes_settings
        else ({"sample_dt": SAMPLE_DT} if engine == "ideal" and trajectory else None),
        torque_limit=torque_limit,
        controller=controller,
    )
    run.info["controller"] = controller
    run.info["torque_limit"] = (
        torque_limit if torque_limit is not None else run.info.get("mujoco", {}).get("torque_limit")
    )
    return run


def print_table(result) -> None:
    """Per-step period, step length, dq1- and peak motor torque as a table on stdout; a step whose peak reached the
    run's torque limit is marked ``limit``, and the stance foot's bounces, time off the floor and slide per step
    follow where they are not zero (:mod:`walker_mj.sim.contact_figures`), with a line of their largest values."""
    limit = result.info.get("torque_limit")
    extra, extras = contact_figures.columns(result.steps)
    print(
        f"{'step':>4} {'t_touchdown[s]':>14} {'period[s]':>10} {'length[m]':>10} {'dq1-[rad/s]':>12} "
        f"{'peak motor[Nm]':>14}{extra}"
    )
    for s, more in zip(result.steps, extras):
        mark = " limit" if limit is not None and s.peak_torque >= limit * (1 - 1e-9) else ""
        print(
            f"{s.index:>4} {s.t_touchdown:>14.4f} {s.period:>10.4f} {s.step_length:>10.4f} {s.dq1_minus:>12.4f} "
            f"{s.peak_torque:>14.2f}{more}{mark}"
        )
    contact = contact_figures.summary(result.steps)
    if contact:
        print(contact)
    sat = result.info.get("saturation") or {}
    if limit is not None:
        clipped = f"; clipped on {sat['steps']} of {result.n_steps} steps" if sat.get("ticks") else ""
        print(f"motor torque limit: {limit:g} N m{clipped}")
    print(f"status: {result.status}" + (f" ({result.message})" if result.message else ""))


def run(args: argparse.Namespace) -> int:
    """Execute ``simulate``."""
    mujoco_like = engines.get(args.engine).takes_settings  # an unknown engine is one line naming the known ones
    if not mujoco_like:
        refuse_unused_settings(args, f"the {args.engine} engine")
    if args.device is not None:
        if args.engine != "mjwarp":
            raise WalkerError(f"--device is the mjwarp engine's (Warp's device), not the {args.engine} engine's")
        from walker_mj.sim import mjwarp_world

        mjwarp_world.set_device(args.device)
    check_output(args.json_out, args.force)
    if args.traj:
        check_format(args.traj)
        check_output(args.traj, args.force)
    if args.plots and args.no_plots:
        raise WalkerError("--plots and --no-plots contradict each other: give one")
    plot_paths = plot_targets(args) if args.plots else []
    for path in plot_paths:
        check_output(path, args.force)
    gait = resolve_robot_gait(args)
    settings = settings_from_args(args)
    note = notes(args.quiet)
    if args.engine == "mujoco":  # the mjwarp engine checks its own work (walker_mj.sim.mjwarp_engine.check_work)
        announce_work(settings, args.steps, gait, note)
    note(f"simulating {args.steps} steps of gait '{gait.name or args.gait}' in the {args.engine} engine")

    bar = Progress(args.steps, f"{args.engine} steps", enabled=not args.quiet)
    if mujoco_like and not args.quiet:
        print(f"MuJoCo settings ({settings.name}): {settings.text()}", file=sys.stderr)
    result = simulate(
        args.engine,
        gait,
        args.steps,
        args.kp,
        args.kd,
        progress=lambda _msg: bar.update(),
        settings=settings,
        torque_limit=args.torque_limit,
        controller=args.controller,
        trajectory=bool(args.plots or args.traj),
    )
    bar.close()
    for warning in result.info.get("mujoco", {}).get("warnings", []):
        print(f"walker-mj: warning: {warning}", file=sys.stderr)
    print_table(result)
    if result.status != "ok":
        print(verdict_line(args.engine, result.status, result.n_steps, args.steps, result.message), file=sys.stderr)
    if args.json_out:
        atomic_write_json(args.json_out, result.to_dict(), force=True)
    if args.traj:
        save_trajectory(result, args.traj, force=True)
        note(f"trajectory written: {args.traj}")
    if plot_paths:
        from walker_mj.plots import joint_trajectories, phase_portrait

        phase_portrait([result], plot_paths[0], title=f"Phase portrait of q1, {args.engine} engine")
        joint_trajectories(result, plot_paths[1], title=f"Joint trajectories, {args.engine} engine")
        note(f"plots written: {plot_paths[0]}, {plot_paths[1]}")
    return exit_code(result.status)


def plot_targets(args: argparse.Namespace) -> list[Path]:
    """The two PNG paths asked for with ``--plots FOLDER``: ``FOLDER/<stem>_phase.png`` and
    ``FOLDER/<stem>_joints.png``; the stem is the ``--out`` file's stem, else the engine's name."""
    folder = Path(args.plots)
    stem = Path(args.json_out).stem if args.json_out else args.engine
    return [folder / f"{stem}_phase.png", folder / f"{stem}_joints.png"]
