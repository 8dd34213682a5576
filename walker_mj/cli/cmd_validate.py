"""``walker-mj validate``: the project's validation claims as a suite, run on the installed engines.

Prints one row per claim (measured against the committed value of the installed engine version, the
tolerance and the docs' target) and writes the JSON (``--out``, refused if it exists unless ``--force``).
Exit code 0 when every claim run passed (or has no committed value yet), 1 when one failed, 2 on bad input.
"""

from __future__ import annotations

import argparse
import sys
from walker_mj.exceptions import WalkerError
from walker_mj.robot import load_robot
from walker_mj.robot.identity import robot_sha256
from walker_mj.validate.claims import CLAIMS_OF
from walker_mj.util.atomic import atomic_write_json, check_writable


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``validate`` sub-command."""
    p = sub.add_parser(
        "validate", help="run the validation claims and compare with the committed figures (pass/fail table, JSON)"
    )
    which = p.add_mutually_exclusive_group()
    which.add_argument("--fast", action="store_true", help="the fast subset (the default; about 1-2 min)")
    which.add_argument("--full", action="store_true", help="every claim (Drake's walks too; several minutes)")
    which.add_argument("--claims", metavar="NAMES", help="comma-separated claim or measure names (see --list)")
    p.add_argument("--list", action="store_true", help="list the claims, their settings and tolerances; run nothing")
    p.add_argument(
        "--reference",
        metavar="FILE",
        help="compare every claim with this suite output instead of the committed ones (reports/versions/*.json)",
    )
    p.add_argument("--out", default="out/validate.json", metavar="FILE", help="JSON output (default out/validate.json)")
    p.add_argument("--force", action="store_true", help="overwrite an existing --out file")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.set_defaults(func=run)


def _list(robot: str) -> int:
    from walker_mj.validate.suite import robot_claims

    for c in robot_claims(robot):
        tol = f"{c.tol:g}{' (relative)' if c.relative else (' ' + c.unit if c.unit not in ('', 'count') else '')}"
        print(
            f"{c.name} [{'fast' if c.fast else 'full'}, {c.engine}]: {c.title}\n    settings: {c.settings}\n"
            f"    tolerance {tol}: {c.why}\n    stated in: {c.source}"
        )
    return 0


def validated_robot(args: argparse.Namespace) -> str:
    """The name of ``--robot``'s robot whose claims run: a robot of :data:`~walker_mj.validate.claims.CLAIMS_OF` by its
    name or by its physics (the same sha256: ``three-link-described``, ``three_link.json``), else the name in a
    description file (a shipped robot's name with other physics is refused: its claims do not hold)."""
    if getattr(args, "other_robot", False):
        raise WalkerError("--other-robot: validate runs a robot's own claims on its own gait")
    spec = getattr(args, "robot", None) or "three-link"
    if spec in CLAIMS_OF:
        return spec
    robot = load_robot(spec)
    sha = robot_sha256(robot)
    same = [name for name in CLAIMS_OF if robot_sha256(load_robot(name)) == sha]
    if same:
        return same[0]
    try:
        load_robot(robot.name)
    except Exception:  # noqa: BLE001 - not a shipped robot's name: it has no claims (said by robot_claims)
        return robot.name
    raise WalkerError(
        f"--robot {spec}: robot '{robot.name}' differs from the shipped one (another sha256): its claims do not hold"
    )


def run(args: argparse.Namespace) -> int:
    """Run the selected claims; print the table; write the JSON."""
    from walker_mj.validate.references import load_output
    from walker_mj.validate.suite import robot_claims, run_suite, select, table

    robot = validated_robot(args)
    robot_claims(robot)  # a robot without claims: one line, before anything runs
    if args.list:
        return _list(robot)
    names = None
    if args.claims is not None:
        names = [n.strip() for n in args.claims.split(",") if n.strip()]
        if not names:
            raise WalkerError("--claims is empty")
    claims = select(names, full=args.full, robot=robot)
    if args.reference is not None:
        load_output(args.reference)  # one error line now, not after the runs
    out = check_writable(args.out, args.force)
    say = None if args.quiet else (lambda msg: print(msg, file=sys.stderr, flush=True))
    doc = run_suite(claims, reference=args.reference, progress=say)
    doc["selection"] = "claims" if names else ("full" if args.full else "fast")
    atomic_write_json(out, doc, force=True)
    print(table(doc))
    print(f"wrote {out}")
    return 1 if doc["summary"]["fail"] else 0
