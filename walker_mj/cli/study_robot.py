"""``walker-mj study [--quick] --robot NAME|FILE``: a described robot's MuJoCo settings map.

:func:`walker_mj.study.robot_map.run_robot_map` for one gait of the robot (``--gaits``: one name or file, default
its shipped gait), one process; the fine map, ``--resume``, ``--replot``, ``--keep-going``, a Dask scheduler and more
than one gait are refused with one line.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from walker_mj.api import robot_gait_for
from walker_mj.cli.common import check_output, refuse_for_robot
from walker_mj.exceptions import WalkerError
from walker_mj.study.robot_map import FILES, run_robot_map, write_robot_map


def run_robot(args: argparse.Namespace) -> int:
    """Execute ``study --robot``."""
    gaits = [g.strip() for g in (args.gaits or "default").split(",") if g.strip()]
    refuse_for_robot(
        args,
        **{
            "--fine": args.fine,
            "--resume": args.resume,
            "--replot": args.replot,
            "--keep-going": args.keep_going,
            "--scheduler": getattr(args, "scheduler", None) is not None,
            "--gaits with more than one gait": len(gaits) != 1,
        },
    )
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise WalkerError(f"output folder '{out}' is a file")
    for name in FILES:
        check_output(out / name, args.force)
    steps = args.steps or (12 if args.quick else 24)
    tail = args.tail or (4 if args.quick else 8)
    if tail >= steps:
        raise WalkerError(f"--tail ({tail}) must be below --steps ({steps})")
    gait = robot_gait_for(gaits[0], args.robot, allow_other_robot=getattr(args, "other_robot", False))
    note = (lambda s: None) if args.quiet else (lambda s: print(s, file=sys.stderr))
    print(
        f"[study] {'quick ' if args.quick else ''}map of robot '{gait.robot.name}', gait '{gait.name}', {steps} steps, "
        f"one process (--jobs is not used with --robot) -> {out}/",
        file=sys.stderr,
    )
    mp = run_robot_map(gait, args.quick, steps, tail, note)
    command = f"walker-mj study{' --quick' if args.quick else ''} --robot {args.robot} --steps {steps} --tail {tail}"
    path = write_robot_map(mp, out, command)
    bad = sum(r["status"] != "ok" for r in mp["results"])
    print(
        f"[study] {len(mp['results'])} points in {mp['wall_s']:.1f} s wall, {bad} not 'ok' -> {path}", file=sys.stderr
    )
    return 0
