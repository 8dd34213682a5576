"""``walker-mj robot import FILE --out NAME.json``: a planar biped's URDF or MJCF as a robot description.

The description (:mod:`walker_mj.robot.description`) is written atomically, every value with its source
("imported from FILE, element ..."); the conventions converted are printed and kept in its
``description``.  A file outside the family is one error line saying what does not fit.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from walker_mj.cli.common import check_output
from walker_mj.robot.importer import import_robot


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``robot`` sub-command."""
    p = sub.add_parser(
        "robot",
        help="import a planar biped's URDF or MJCF as a robot description (JSON)",
        usage="%(prog)s import FILE [--out NAME.json] [--name NAME] [--force] [--quiet]",
    )
    p.add_argument("action", metavar="ACTION", choices=("import",), help="import (the one action)")
    p.add_argument("file", metavar="FILE", help="the robot's URDF (.urdf) or MJCF (.xml) file")
    p.add_argument("--out", metavar="NAME.json", help="the description file to write (default out/robots/NAME.json)")
    p.add_argument("--name", help="the robot's name (default: the --out file's stem, else the file's robot)")
    p.add_argument("--force", action="store_true", help="overwrite an existing --out file")
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Execute ``robot import``."""
    out = Path(args.out) if args.out else None
    check_output(out, args.force)
    robot = import_robot(args.file, args.name or (out.stem if out else None))
    if out is None:
        out = Path("out") / "robots" / f"{robot.name}.json"
        check_output(out, args.force)
    out.parent.mkdir(parents=True, exist_ok=True)
    robot.save(out)
    if not args.quiet:
        kind = "arc feet of radius %g m" % robot.foot.radius if robot.foot.kind == "arc" else "point feet"
        print(
            f"robot '{robot.name}': torso and two legs of {robot.n_links} link(s) "
            f"({', '.join(link.name for link in robot.leg)}), {robot.mass:g} kg, {kind} -> {out}"
        )
        print(robot.description, file=sys.stderr)
    return 0
