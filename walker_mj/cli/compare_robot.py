"""``walker-mj compare --robot NAME|FILE``: a described robot's engines against its designed orbit.

The report of :func:`walker_mj.compare.robot_report.build_robot_report` (each registered engine of ``--engines``
under the gait's own law, MuJoCo at ``--contact`` and the other settings options), one line per engine on stdout,
and the exit code of the worst status (:func:`walker_mj.cli.cmd_compare.verdict`).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from walker_mj.cli.common import check_output, refuse_for_robot, resolve_robot_gait
from walker_mj.cli.mujoco_args import settings_from_args
from walker_mj.compare.robot_report import FILES, MEASURES, build_robot_report
from walker_mj.exceptions import WalkerError
from walker_mj.util.report import pct


def command_line(args: argparse.Namespace) -> str:
    """The command as the report records it."""
    parts = [f"walker-mj compare --robot {args.robot} --gait {args.gait} --engines {args.engines}"]
    parts.append(f"--steps {args.steps}")
    for flag, value in (("--torque-limit", args.torque_limit), ("--contact", args.contact)):
        if value is not None:
            parts.append(f"{flag} {value:g}" if isinstance(value, float) else f"{flag} {value}")
    return " ".join(parts)


def run_robot(args: argparse.Namespace, engine_names: tuple[str, ...], out: Path, verdict) -> int:
    """Execute ``compare --robot``."""
    refuse_for_robot(
        args,
        **{
            "--contact-study": args.contact_study,
            "--study-json": args.study_json is not None,
            "--controller clf-qp": args.controller != "fl",
        },
    )
    gait = resolve_robot_gait(args)
    if "drake" in engine_names:
        from walker_mj.sim.drake_model import require_drake

        require_drake()
    for name in FILES:
        check_output(out / name, args.force)
    settings = settings_from_args(args)
    note = (lambda s: None) if args.quiet else (lambda s: print(s, file=sys.stderr))
    note(f"[compare] robot '{gait.robot.name}', gait '{gait.name}', engines {', '.join(engine_names)} -> {out}/")
    if "mujoco" in engine_names:
        note(f"[compare] MuJoCo settings ({settings.name}): {settings.text()}")
    try:
        m = build_robot_report(
            gait, out, engine_names, args.steps, settings, args.torque_limit, command_line(args), note
        )
    except ValueError as exc:  # an engine's refusal of these settings (e.g. a described robot's MuJoCo options)
        raise WalkerError(str(exc)) from None
    print(f"{'engine':<8} {'status':<12} {'steps':>5} {'period':>9} {'length':>9} {'dq1-':>9}  (steady, vs design)")
    for name, r in m["engines"].items():
        errs = [pct(r["vs_design"][k], sign=True) if r["vs_design"][k] is not None else "-" for k in MEASURES]
        print(f"{name:<8} {r['status']:<12} {r['steps']:>5} {errs[0]:>9} {errs[1]:>9} {errs[2]:>9}")
    return verdict({name: (r["status"], r["message"]) for name, r in m["engines"].items()}, out)
