"""``walker-mj recommend``: the cheapest MuJoCo settings whose walk of a gait stays within a tolerance of the rigid
orbit, predicted by the compliant theory and verified by a few MuJoCo walks (:mod:`walker_mj.study.recommend`).

Prints the candidates (prediction, and MuJoCo's walk where it ran) and the recommendation; ``--out`` writes the same as
JSON (refused if it exists unless ``--force``).  Exit code 0 with a recommendation, 1 without, 2 on bad input."""

from __future__ import annotations

import argparse
import sys

from walker_mj.cli.common import add_gait_argument, comma_list, pos_float, pos_int, resolve_robot_gait, step_count
from walker_mj.exceptions import ArgumentError
from walker_mj.util.atomic import atomic_write_json, check_writable


def _ms_list(text: str) -> tuple:
    positive = "expected positive numbers of ms"
    return comma_list(text, lambda v: float(v) * 1e-3, "numbers of ms", lambda v: 0 < v < float("inf"), positive)


def _ratio_list(text: str) -> tuple:
    return tuple(v * 1e3 for v in _ms_list(text))


def _count_list(text: str) -> tuple:
    return comma_list(text, int, "counts", lambda v: v >= 0, "expected counts >= 0")


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``recommend`` sub-command."""
    p = sub.add_parser(
        "recommend",
        help="the cheapest MuJoCo settings within a tolerance of the rigid orbit (compliant theory, checked in MuJoCo)",
    )
    add_gait_argument(p)
    p.add_argument(
        "--tolerance", type=pos_float, default=0.5, help="largest steady error [%%] of period, dq1-, step length"
    )
    p.add_argument("--timesteps", type=_ms_list, help="candidate timesteps [ms] (default 1,0.5,0.25,0.2)")
    p.add_argument("--timeconsts", type=_ms_list, help="candidate solref time constants [ms] (default 0.5,1,2,5)")
    p.add_argument("--dampratios", type=_ratio_list, help="candidate solref damping ratios (default 1,6)")
    p.add_argument("--noslip", type=_count_list, help="candidate NoSlip sweep counts (default 0,5)")
    p.add_argument("--steps", type=step_count, default=16, help="steps per walk (default 16; the last 6 averaged)")
    p.add_argument("--verify", type=pos_int, default=3, help="MuJoCo walks at most, cheapest first (default 3)")
    p.add_argument("--out", metavar="FILE", help="also write the result as JSON")
    p.add_argument("--force", action="store_true", help="overwrite an existing --out file")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Search, print the table, write the JSON."""
    from walker_mj.study.recommend import Search, recommend, table  # imports the engines: not at CLI start

    changes = {
        k: getattr(args, k) for k in ("timesteps", "timeconsts", "dampratios", "noslip") if getattr(args, k) is not None
    }
    search = Search(tolerance=args.tolerance, steps=args.steps, verify=args.verify, **changes)
    search.check()
    if search.steps > 200:
        raise ArgumentError("--steps: at most 200 for a search (each candidate walks them)")
    gait = resolve_robot_gait(args)  # --robot's gait (any robot), on the generic stack
    out = check_writable(args.out, args.force) if args.out is not None else None
    say = None if args.quiet else (lambda msg: print(f"[recommend] {msg}", file=sys.stderr, flush=True))
    result = recommend(gait, search, progress=say)
    print(table(result))
    if out is not None:
        from walker_mj.provenance import stamp

        atomic_write_json(out, {**result, "gait": str(args.gait), "provenance": stamp()}, force=True)
        print(f"wrote {out}")
    return 0 if result["recommended"] is not None else 1
