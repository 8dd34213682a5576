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

from walker_mj.cli.common import THREE_LINK, check_output
from walker_mj.exceptions import ArgumentError
from walker_mj.gait.planar_gaitfile import save_planar_gait, without_rotors
from walker_mj.gait.planar_optimize import GaitProblem, design, summary
from walker_mj.gait.robot_gait import check_walkable
from walker_mj.gait.library import design_problem
from walker_mj.model.planar import PlanarModel
from walker_mj.params import WalkerParams
from walker_mj.robot import load_robot
from walker_mj.robot.description import three_link_description

PROBLEM_OPTIONS = {
    "speed": "speed",
    "torque_limit": "torque_max",
    "torque_basis": "torque_basis",
    "degree": "degree",
    "clearance": "clearance",
    "clearance_phase": "clearance_phase",
    "mu": "mu",
    "step_time": "step_time",
    "touchdown_vx_max": "touchdown_vx_max",
    "touchdown_vy_max": "touchdown_vy_max",
    "constraints": "constraints",
}
"""Command-line option -> :class:`~walker_mj.gait.planar_optimize.GaitProblem` field."""


def problem_from_args(args: argparse.Namespace, base: GaitProblem | None = None) -> GaitProblem:
    """The design problem: ``base`` (default: FROST's defaults), changed by the options given."""
    changes = {field: getattr(args, opt) for opt, field in PROBLEM_OPTIONS.items() if getattr(args, opt) is not None}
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


def _failed(r: dict) -> int:
    """Say in one line that the design failed (no gait written); exit code 1."""
    print(
        f"walker-mj: optimisation failed: {r['result'].message} (max |eq| {r['max_eq']:.1e}, "
        f"min ineq {r['min_ineq']:.1e}); no gait written",
        file=sys.stderr,
    )
    return 1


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
    robot = design_robot_of(args)
    problem = problem_from_args(args, design_problem(robot))
    check_walkable(robot)  # a design the engines could not walk is refused before the work (legs of > 3 links, ...)
    r = design(PlanarModel(without_rotors(robot) if args.no_rotors else robot), problem, maxiter=args.maxiter)
    print(summary(r, robot.name), file=sys.stderr)
    if not r["ok"]:
        return _failed(r)
    extra = {
        "design": {
            "iterations": r["iterations"],
            "wall_s": round(r["wall_s"], 2),
            "method": "scipy SLSQP, exact complex-step Jacobians (walker-mj optimize)",
        },
        "name": args.name or (Path(args.out).stem if args.out else "optimized"),
    }
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(args.out) if args.out else Path(tmp) / "gait.json"
        save_planar_gait(path, robot, not args.no_rotors, problem, r["x"], r["fine"]["metrics"], extra, args.force)
        if not args.out:
            sys.stdout.write(path.read_text())
    if args.out:
        print(f"[optimize] wrote {args.out}", file=sys.stderr)
    return 0
