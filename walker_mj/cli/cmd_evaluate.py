"""``walker-mj evaluate``: metrics of a gait (JSON on stdout), checked against what they assume, for any robot.

Every gait -- a described robot's (``--robot``), the seed's walker's three-link files, ``seed``, ``--seed-f`` -- is
evaluated on the generic stack (:mod:`walker_mj.cli.evaluate_gait`): the zero dynamics' figures hold only for
impact-invariant virtual constraints, so ``evaluate`` first measures the gait's impact-invariance defect; above the
tolerance it computes the full-order orbit (the fixed point of the full-order Poincare map under the controller in
the generic ideal engine) and reports its figures, with ``figures_from`` naming the source of each block.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from walker_mj.api import load_gait
from walker_mj.cli.common import check_output, nonneg_int, print_json, step_count
from walker_mj.cli.evaluate_gait import Evaluation, evaluate_to_dict
from walker_mj.exceptions import GaitError
from walker_mj.gait.library import three_link_file
from walker_mj.gait.planar_gaitfile import gait_problem
from walker_mj.gait.planar_invariance import invariance_defect
from walker_mj.gait.gaitfile import seed_hzd
from walker_mj.gait.robot_gait import as_robot_gait
from walker_mj.gait.library import problem_of, seed_f_gait
from walker_mj.util.atomic import atomic_write_json


def _simulate_steps(text: str) -> int:
    """argparse type of ``--simulate``: 0 (off) or a number of steps (:func:`step_count`)."""
    return 0 if nonneg_int(text) == 0 else step_count(text)


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``evaluate`` sub-command."""
    p = sub.add_parser("evaluate", help="print a gait's closed-form metrics as JSON (gait file or seed vector)")
    p.add_argument(
        "gait",
        nargs="?",
        default=None,
        help="gait JSON file, or 'default', 'seed' or a library gait 'speed-0.40' .. 'speed-1.00' (omit when "
        "giving --seed-f)",
    )
    p.add_argument(
        "--seed-f",
        type=float,
        nargs=8,
        default=None,
        metavar="F",
        help="the seed's 8-vector f = [q1-, dq1-, alpha_2..4, gamma_2..4] [rad, rad/s]",
    )
    p.add_argument(
        "--simulate",
        type=_simulate_steps,
        default=0,
        metavar="N",
        help="also walk N steps of the full-order closed-loop model from the fixed point and report the last step",
    )
    p.add_argument(
        "--poincare",
        action="store_true",
        help="also compute the full-order Poincare fixed point and eigenvalues (a few seconds; "
        "always done for a gait that is not impact invariant)",
    )
    p.add_argument(
        "--torque-basis",
        choices=("motor", "seed"),
        default="motor",
        help="basis of 'cost' and 'max_torque': the hip motors (default) or the seed's (u2, u3); "
        "both are reported as cost_<basis>, max_torque_<basis>",
    )
    p.add_argument("--out", default=None, metavar="FILE", help="write the JSON to this file (default: stdout)")
    p.add_argument("--force", action="store_true", help="overwrite an existing --out file")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr (errors are still reported)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Execute ``evaluate``."""
    check_output(args.out, args.force)
    ev = evaluation(args)
    quiet = getattr(args, "quiet", False)
    defect = invariance_defect(ev.hzd)
    if not defect.holds():
        print(
            f"[evaluate] the gait is NOT impact invariant (defect {defect.worst:.3g}): its zero dynamics' figures do "
            "not hold; computing the full-order orbit...",
            file=sys.stderr,
        )
    elif (args.simulate or args.poincare) and not quiet:
        print("[evaluate] full-order checks running...", file=sys.stderr)
    return _write(args, evaluate_to_dict(ev, args.simulate, args.poincare, args.torque_basis))


def evaluation(args: argparse.Namespace) -> Evaluation:
    """The gait the command line names, as :class:`~walker_mj.cli.evaluate_gait.Evaluation`: ``--seed-f`` or a
    three-link gait file (a name of the seed's walker's, or a file) with its own Bezier coefficients on the
    description of its parameters, else the gait (:func:`walker_mj.api.load_gait`) on its own."""
    if (args.gait is None) == (args.seed_f is None) and args.robot is None:
        raise GaitError("give either a gait file (or 'default'/'seed') or --seed-f with 8 numbers")
    if args.seed_f is not None:
        if args.robot is not None:
            raise GaitError(f"--seed-f: the seed's 8-vector is a gait of the three-link walker, not of {args.robot}")
        if not np.all(np.isfinite(args.seed_f)):
            raise GaitError("--seed-f values must be finite")
        gait, stated = seed_f_gait(args.seed_f)
    else:
        gait = three_link_file(args.robot, args.gait or "default")
        if gait is None:
            g = load_gait(args.gait or "default", args.robot, args.other_robot)
            return Evaluation(g.hzd, gait_problem(g.doc), g, g.name)
        stated = float(gait.dq_minus[0])  # the file's stored pre-impact rate (the seed's: as it states it)
    try:
        walker = as_robot_gait(gait)
    except GaitError:  # no periodic orbit: the figures say so, no walk starts
        walker = None
    return Evaluation(seed_hzd(gait), problem_of(gait), walker, gait.name or "unnamed", stated)


def _write(args: argparse.Namespace, out: dict) -> int:
    """The JSON on stdout, or into ``--out``; then the one-line verdict on stderr (its exit code)."""
    if args.out:
        atomic_write_json(args.out, out, force=True)
    else:
        print_json(out)
    code, line = verdict(out)
    print(line, file=sys.stderr)
    return code


def verdict(out: dict) -> tuple[int, str]:
    """(exit code, one line) of an evaluation: 0 when the gait has a periodic orbit and violates none of
    its design constraints, 3 when it has no periodic orbit or violates one (docs/cli.md)."""
    name = out.get("name") or out.get("gait") or "unnamed"
    problems = []
    if not out.get("periodic_orbit_exists"):
        problems.append("no periodic orbit")
    bad = out.get("violations") if out.get("impact_invariant") else None
    if bad:
        problems.append(f"violates its design constraints ({', '.join(map(str, bad))})")
    if out.get("full_order_poincare", {}).get("exists") is False:
        problems.append("no fixed point of the full-order map")
    sim = out.get("full_order_simulation")
    if sim and sim.get("status") != "ok":
        problems.append(f"its full-order simulation is {sim.get('status')} after {sim.get('n_steps')} step(s)")
    if problems:
        return 3, f"walker-mj: verdict: gait '{name}' is not a walking gait: {'; '.join(problems)}"
    invariant = "impact invariant" if out.get("impact_invariant") else "full-order orbit (not impact invariant)"
    return 0, f"walker-mj: verdict: gait '{name}' ok: periodic orbit, {invariant}, no design constraint violated"
