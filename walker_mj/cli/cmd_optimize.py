"""``walker-mj optimize [--robot NAME|FILE]``: a gait for any described robot (legs of 1 to 3 links), the seed's
three-link walker (the default, or the walker of ``--params``, ``--foot-radius``) included, by one path.

The robot-generic design (:func:`walker_mj.gait.planar_optimize.design`, exact complex-step Jacobians) on the
robot's :class:`~walker_mj.model.planar.PlanarModel` under its default problem
(:func:`~walker_mj.gait.library.design_problem`: the seed's constraint set for the seed's walker, FROST's for RABBIT
and any robot the index does not list) changed by the options; the gait file (:mod:`walker_mj.gait.planar_gaitfile`)
records the robot's name and the sha256 of its physics, so that ``simulate --gait GAIT`` walks it on that robot.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import tempfile
from pathlib import Path

from walker_mj.cli.common import THREE_LINK, check_output, nonneg_float, parse_float, pos_float, pos_int
from walker_mj.exceptions import ArgumentError
from walker_mj.gait.planar_gaitfile import save_planar_gait, without_rotors
from walker_mj.gait.planar_optimize import CONSTRAINT_SETS, GaitProblem, design, summary
from walker_mj.gait.robot_gait import check_walkable
from walker_mj.gait.library import design_problem
from walker_mj.model.planar import PlanarModel
from walker_mj.params import WalkerParams
from walker_mj.robot import load_robot
from walker_mj.robot.description import three_link_description


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``optimize`` sub-command."""
    p = sub.add_parser(
        "optimize",
        help="design a periodic gait (SLSQP on the generic HZD, the robot's default problem: the seed's walker, or --robot)",
    )
    p.add_argument("--params", help="WalkerParams JSON file (default: the standard parameters)")
    p.add_argument(
        "--foot-radius",
        type=nonneg_float,
        help="radius of the rolling arc feet [m], written into the gait's parameters "
        "(default: the --params file's, else 0 = point feet)",
    )
    p.add_argument("--speed", type=pos_float, help="required average speed [m/s] (default 0.6; RABBIT: 0.75)")
    p.add_argument(
        "--torque-limit",
        type=pos_float,
        help="bound on each motor's torque [N m] (default 40; RABBIT: 100)",
    )
    p.add_argument(
        "--torque-basis",
        choices=("motor", "seed"),
        help="basis of the torque bound and of the cost: 'motor' (each motor's torque; the seed's walker: "
        "tau_stance = -(u2+u3), tau_swing = u2; default) or 'seed' (the torques on the actuated coordinates q[1:]: "
        "the seed's u2, u3)",
    )
    p.add_argument(
        "--degree",
        type=pos_int,
        help="Bezier degree M >= 3 (default 8: see docs/gait_design.md; RABBIT: 5)",
    )
    p.add_argument(
        "--clearance",
        type=nonneg_float,
        help="peak swing-foot clearance past mid-stance [m] (default 0.05; --constraints frost, RABBIT's "
        "default: at least this high at --clearance-phase, default 0.1)",
    )
    p.add_argument("--mu", type=pos_float, help="friction coefficient to respect (default 0.45; RABBIT: 0.6)")
    p.add_argument(
        "--touchdown-vx-max",
        type=pos_float,
        help="bound on |horizontal swing-foot speed| at touchdown [m/s] (default 0.5; RABBIT: none)",
    )
    p.add_argument(
        "--touchdown-vy-max",
        type=pos_float,
        help="bound on the downward swing-foot speed at touchdown [m/s] (default 0.8; RABBIT: none)",
    )
    p.add_argument(
        "--robust",
        action="store_true",
        help="the settings of the shipped gaits (motor torques <= 40 N m, mu 0.45, gentle touchdown): the seed's "
        "walker's defaults already; explicit options override them (not with --robot)",
    )
    p.add_argument(
        "--clearance-phase",
        type=parse_float,
        help="--constraints frost: phase s in (0, 1) at which the swing foot is at least --clearance high (default 0.5)",
    )
    p.add_argument(
        "--step-time",
        type=pos_float,
        nargs=2,
        metavar=("MIN", "MAX"),
        help="bounds on the step duration [s] (default 0.3 1.5; RABBIT: 0.25 0.75, FROST's)",
    )
    p.add_argument(
        "--constraints",
        choices=CONSTRAINT_SETS,
        help="the constraint set: seed (the seed's three-link set: clearance profile after mid-stance, cost per "
        "step length; default) or frost (FROST's RABBIT problem, cost per step; RABBIT's default)",
    )
    p.add_argument(
        "--no-rotors",
        action="store_true",
        help="design without the motors' reflected rotor inertia (--robot: the gait file says so)",
    )
    p.add_argument("--maxiter", type=pos_int, default=300, help="SLSQP iteration limit (default 300)")
    p.add_argument("--out", help="gait JSON file to write (default: print the gait to stdout)")
    p.add_argument("--force", action="store_true", help="overwrite an existing --out file")
    p.add_argument(
        "--quiet", action="store_true", help="accepted, no effect: the design prints only its summary (stderr)"
    )
    p.add_argument("--name", help="name written into the gait (default: the --out file's stem, else 'optimized')")
    p.set_defaults(func=run)


OPTION_OF = {"torque_max": "torque_limit"}
"""The option of a :class:`~walker_mj.gait.planar_optimize.GaitProblem` field not named after it."""


def problem_from_args(args: argparse.Namespace, base: GaitProblem | None = None) -> GaitProblem:
    """The design problem: ``base`` (default: FROST's defaults), changed by the options given (each sets the
    :class:`~walker_mj.gait.planar_optimize.GaitProblem` field of its name; ``--torque-limit``: ``torque_max``)."""
    given = {f.name: getattr(args, OPTION_OF.get(f.name, f.name), None) for f in dataclasses.fields(GaitProblem)}
    changes = {field: value for field, value in given.items() if value is not None}
    if "step_time" in changes:
        changes["step_time"] = tuple(changes["step_time"])
    try:
        problem = dataclasses.replace(base or GaitProblem(), **changes)
    except ValueError as exc:
        raise ArgumentError(str(exc)) from None
    if problem.constraints == "seed" and "clearance_phase" in changes:
        raise ArgumentError(
            "--clearance-phase: only with --constraints frost (the seed's set bounds the clearance profile past "
            "mid-stance)"
        )
    return problem


def design_robot_of(args: argparse.Namespace):
    """The robot to design for: ``--robot`` (default the seed's walker), or the three-link walker of ``--params``
    and ``--foot-radius``."""
    if args.robust and args.robot is not None:
        raise ArgumentError("--robust: not available with --robot (the shipped gaits' settings: the seed's walker's)")
    if args.params is None and args.foot_radius is None:
        return load_robot(args.robot or THREE_LINK)
    if args.robot is not None:
        raise ArgumentError("--params, --foot-radius: a three-link walker's parameters, not with --robot")
    params = WalkerParams.from_json(args.params) if args.params else WalkerParams()
    return three_link_description(params if args.foot_radius is None else params.replace(foot_radius=args.foot_radius))


def run(args: argparse.Namespace) -> int:
    """Execute ``optimize``: the robot's default problem (:func:`~walker_mj.gait.library.design_problem`) changed by
    the options, the generic design, a robot-generic gait file."""
    if getattr(args, "other_robot", False):
        raise ArgumentError("--other-robot: a design is the given robot's")
    check_output(args.out, args.force)
    beside = None  # a walker of --params/--foot-radius is no shipped robot: its description goes beside the gait
    if args.out and (args.params is not None or args.foot_radius is not None):
        beside = Path(args.out).with_name(f"{Path(args.out).stem}_robot.json")
        check_output(beside, args.force)
    robot = design_robot_of(args)
    problem = problem_from_args(args, design_problem(robot))
    check_walkable(robot)  # a design the engines could not walk is refused before the work (legs of > 3 links, ...)
    r = design(PlanarModel(without_rotors(robot) if args.no_rotors else robot), problem, maxiter=args.maxiter)
    print(summary(r, robot.name), file=sys.stderr)
    if not r["ok"]:
        message = f"{r['result'].message} (max |eq| {r['max_eq']:.1e}, min ineq {r['min_ineq']:.1e})"
        print(f"walker-mj: optimisation failed: {message}; no gait written", file=sys.stderr)
        return 1
    extra = {
        "design": {
            "iterations": r["iterations"],
            "wall_s": round(r["wall_s"], 2),
            "method": "scipy SLSQP, exact complex-step Jacobians (walker-mj optimize)",
        },
        "name": args.name or (Path(args.out).stem if args.out else "optimized"),
        **({"robot": beside.name} if beside else {}),
    }
    if beside:
        robot.save(beside)
        print(f"[optimize] wrote its robot {beside}", file=sys.stderr)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(args.out) if args.out else Path(tmp) / "gait.json"
        save_planar_gait(path, robot, not args.no_rotors, problem, r["x"], r["fine"]["metrics"], extra, args.force)
        if not args.out:
            sys.stdout.write(path.read_text())
    if args.out:
        print(f"[optimize] wrote {args.out}", file=sys.stderr)
    return 0
