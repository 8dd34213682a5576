"""``walker-mj compare --robot NAME|FILE``: a described robot's engines against its ideal walk
(:mod:`walker_mj.compare.robot_report`), from the ``compare`` options."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from walker_mj.cli.common import check_output, refuse_for_robot, resolve_robot_gait
from walker_mj.cli.mujoco_args import settings_from_args
from walker_mj.compare.robot_report import FILES, RobotCompare, build_robot_report
from walker_mj.exceptions import WalkerError


def command_line(args: argparse.Namespace) -> str:
    """The command as the report records it (the options that change its numbers)."""
    parts = ["walker-mj compare", f"--robot {args.robot}", f"--gait {args.gait}", f"--engines {args.engines}"]
    parts.append(f"--steps {args.steps}")
    if args.controller != "fl":
        parts.append(f"--controller {args.controller}")
    for flag, value in (("--torque-limit", args.torque_limit), ("--contact", args.contact)):
        if value is not None:
            parts.append(f"{flag} {value:g}" if isinstance(value, float) else f"{flag} {value}")
    if args.contact_study:
        parts.append(f"--contact-study --study-steps {args.study_steps}")
    return " ".join(parts)


def run(args: argparse.Namespace, engines: tuple[str, ...], out: Path) -> dict:
    """Walk the robot's gait in ``engines``, write the report into ``out`` and print its table; the report's
    document (:func:`judged` gives what the comparison's verdict reads)."""
    refuse_for_robot(args, **{"--study-json": bool(args.study_json)})
    if args.controller != "fl":
        raise WalkerError(
            f"--controller {args.controller}: a described robot's comparison runs the gait's HZD law (fl)"
        )
    if args.torque_limit is not None and args.controller == "fl":
        raise WalkerError(
            "--torque-limit: the ideal engine of a described robot runs its HZD law unlimited; "
            "--controller clf-qp holds a motor box in every engine"
        )
    for name in FILES:
        check_output(out / name, args.force)
    gait = resolve_robot_gait(args)
    settings = settings_from_args(args)
    spec = RobotCompare(
        steps=args.steps,
        engines=tuple(e for e in engines if e != "ideal"),
        settings=settings,
        slice_steps=args.study_steps if args.contact_study else None,
        torque_limit=args.torque_limit,
        controller=args.controller,
        command=command_line(args),
    )
    if "drake" in engines:
        from walker_mj.sim.drake_model import require_drake

        require_drake()
    note = (lambda s: None) if args.quiet else (lambda s: print(s, file=sys.stderr))
    note(f"[compare] robot '{gait.plant.name}', gait '{gait.name}', engines {', '.join(engines)} -> {out}/")
    doc = build_robot_report(gait, out, spec, progress=note)
    print(f"{'walk':<28} {'status':<12} {'steps':>5} {'max period err':>15} {'last period err':>16}")
    for r in doc["rows"]:
        last = "—" if r["last_period_error"] is None else f"{100 * r['last_period_error']:+.2f} %"
        print(f"{r['case']:<28} {r['status']:<12} {r['steps']:>5} {100 * r['max_period_error']:>13.2f} % {last:>16}")
    return doc


def judged(doc: dict) -> dict:
    """label -> (status, message) of the walks at the settings given (not the slice's MuJoCo-defaults row)."""
    return {r["case"]: (r["status"], r["message"]) for r in doc["rows"] if r["judged"]}
