"""``walker-mj simulate``: walk a gait in one engine, print per-step figures."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from walker_mj.cli.common import add_gait_argument, check_output, pos_float, pos_int, resolve_gait
from walker_mj.cli.mujoco_args import add_settings_args, settings_from_args

ENGINES = ("ideal", "mujoco")


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``simulate`` sub-command."""
    p = sub.add_parser("simulate", help="simulate a gait in the ideal hybrid model or in MuJoCo")
    p.add_argument("--engine", default="ideal", help=f"one of {', '.join(ENGINES)} (default ideal)")
    add_gait_argument(p)
    p.add_argument("--steps", type=pos_int, default=10, help="number of steps (default 10)")
    p.add_argument("--kp", type=pos_float, default=3200.0, help="proportional gain [1/s^2] (default 3200)")
    p.add_argument("--kd", type=pos_float, default=320.0, help="derivative gain [1/s] (default 320)")
    p.add_argument("--json", dest="json_out", default=None, help="write the run's records to this JSON file")
    p.add_argument("--plots", default=None,
                   help="folder for the phase portrait and joint trajectory PNGs (default: the --json file's "
                        "folder, else out/simulate)")
    p.add_argument("--no-plots", action="store_true", help="do not write the PNGs")
    p.add_argument("--force", action="store_true", help="overwrite existing outputs")
    add_settings_args(p)
    p.set_defaults(func=run)


def simulate(engine: str, gait, steps: int, kp: float = 3200.0, kd: float = 320.0, progress=None, settings=None):
    """Run one engine on a gait from its post-impact state; returns a RunResult.

    ``progress`` is an optional callable(str) called once per completed step; ``settings``
    the MuJoCo engine's :class:`~walker_mj.sim.mujoco_settings.MujocoSettings` (default: the MJCF's).
    """
    from walker_mj.control.hzd import HZDController
    from walker_mj.model.three_link import ThreeLinkModel

    if engine == "ideal":
        from walker_mj.sim.ideal import simulate_ideal

        model = ThreeLinkModel(gait.params)
        ctrl = HZDController(model, gait.vc, kp=kp, kd=kd)
        q0, dq0 = gait.post_impact_state()
        return simulate_ideal(model, ctrl, q0, dq0, steps, progress=progress)
    from walker_mj.sim.mujoco_sim import simulate_mujoco  # noqa: F401  (added with the MuJoCo engine)

    return simulate_mujoco(gait, steps, kp=kp, kd=kd, progress=progress, settings=settings)


def check_feasible(gait) -> None:
    """Refuse a gait the evaluator flags infeasible (no periodic orbit of its hybrid zero dynamics)."""
    from walker_mj.exceptions import GaitError, WalkerError
    from walker_mj.gait.optimize import evaluate_gait

    try:
        zd, _ = evaluate_gait(gait)
    except WalkerError:
        raise
    except Exception:  # the closed-form check cannot judge this gait: let the simulation report a status
        return
    if not zd.exists:
        raise GaitError(f"gait '{gait.name or 'unnamed'}' is infeasible: its hybrid zero dynamics have no periodic "
                        f"orbit (see 'walker-mj evaluate')")


def print_table(result, stream=None) -> None:
    """Per-step period, step length and dq1- as a table (on ``stream``, default the current stdout)."""
    stream = stream if stream is not None else sys.stdout
    print(f"{'step':>4} {'t_touchdown[s]':>14} {'period[s]':>10} {'length[m]':>10} {'dq1-[rad/s]':>12} "
          f"{'peak|u|[Nm]':>11}", file=stream)
    for s in result.steps:
        print(f"{s.index:>4} {s.t_touchdown:>14.4f} {s.period:>10.4f} {s.step_length:>10.4f} {s.dq1_minus:>12.4f} "
              f"{s.peak_torque:>11.2f}", file=stream)
    print(f"status: {result.status}" + (f" ({result.message})" if result.message else ""), file=stream)


def run(args: argparse.Namespace) -> int:
    """Execute ``simulate``."""
    from walker_mj.exceptions import WalkerError

    if args.engine not in ENGINES:
        raise WalkerError(f"unknown engine '{args.engine}' (choose from {', '.join(ENGINES)})")
    check_output(args.json_out, args.force)
    plot_paths = [] if args.no_plots else plot_targets(args)
    for path in plot_paths:
        check_output(path, args.force)
    settings = settings_from_args(args)
    gait = resolve_gait(args.gait)
    check_feasible(gait)
    print(f"simulating {args.steps} steps of gait '{gait.name or args.gait}' in the {args.engine} engine",
          file=sys.stderr)
    from walker_mj.util.progress import Progress

    bar = Progress(args.steps, f"{args.engine} steps")
    if args.engine == "mujoco":
        print(f"MuJoCo settings ({settings.name}): {settings.text()}", file=sys.stderr)
    result = simulate(args.engine, gait, args.steps, args.kp, args.kd, progress=lambda _msg: bar.update(),
                      settings=settings)
    bar.close()
    for warning in result.info.get("mujoco", {}).get("warnings", []):
        print(f"walker-mj: warning: {warning}", file=sys.stderr)
    print_table(result)
    if result.status != "ok":
        print(f"walker-mj: error: the {args.engine} run ended early after {result.n_steps} of {args.steps} steps: "
              f"{result.status} ({result.message})", file=sys.stderr)
    if args.json_out:
        from walker_mj.util.atomic import atomic_write_json

        atomic_write_json(args.json_out, result.to_dict(), force=True)
    if plot_paths:
        from walker_mj.plots import joint_trajectories, phase_portrait

        phase_portrait([result], plot_paths[0], title=f"Phase portrait of q1, {args.engine} engine")
        joint_trajectories(result, plot_paths[1], title=f"Joint trajectories, {args.engine} engine")
        print(f"plots written: {plot_paths[0]}, {plot_paths[1]}", file=sys.stderr)
    return 0 if result.status == "ok" else 1


def plot_targets(args: argparse.Namespace) -> list[Path]:
    """The two PNG paths: ``<folder>/<stem>_phase.png`` and ``<folder>/<stem>_joints.png``.

    The folder is ``--plots``, else the ``--json`` file's folder, else ``out/simulate``; the
    stem is the JSON file's stem, else the engine's name.
    """
    if args.plots:
        folder = Path(args.plots)
    elif args.json_out:
        folder = Path(args.json_out).parent
    else:
        folder = Path("out") / "simulate"
    stem = Path(args.json_out).stem if args.json_out else args.engine
    return [folder / f"{stem}_phase.png", folder / f"{stem}_joints.png"]
