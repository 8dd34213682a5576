"""``walker-mj study --robot NAME|FILE``: a described robot's settings map (:mod:`walker_mj.study.robot_map`), from the
``study`` options."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from walker_mj.cli.common import refuse_for_robot, resolve_robot_gait
from walker_mj.exceptions import WalkerError
from walker_mj.study.robot_map import check_outputs, run_robot_map, write_robot_map


def run(args: argparse.Namespace) -> int:
    """Measure the map of ``--robot``'s gait (``--gaits``: one gait of the robot, default its shipped one)."""
    refuse_for_robot(args, **{"--resume": args.resume, "--replot": args.replot, "--keep-going": args.keep_going})
    if args.quick and args.fine:
        raise WalkerError("--quick and --fine: choose one")
    names = [n.strip() for n in (args.gaits or "default").split(",") if n.strip()]
    if len(names) != 1:
        raise WalkerError(f"--gaits: a described robot's map takes one gait, got {args.gaits!r}")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise WalkerError(f"output folder '{out}' is a file")
    check_outputs(out, args.force)
    args.gait = names[0]
    gait = resolve_robot_gait(args)
    steps = args.steps or (12 if args.quick else 24)
    tail = args.tail or (4 if args.quick else 8)
    if tail >= steps:
        raise WalkerError(f"--tail ({tail}) must be below --steps ({steps})")
    print(
        f"[study] {'quick ' if args.quick else 'fine ' if args.fine else ''}map of robot '{gait.plant.name}', gait "
        f"'{gait.name}', {steps} steps -> {out}/",
        file=sys.stderr,
    )
    doc = run_robot_map(gait, args.quick, args.fine, steps, tail, args.jobs, not args.quiet, args.scheduler)
    path = write_robot_map(doc, out)
    bad = [r for r in doc["results"] if "error" in r]
    print(f"[study] {doc['n_points']} points in {doc['wall_time']:.1f} s -> {path}", file=sys.stderr)
    return 1 if bad else 0
