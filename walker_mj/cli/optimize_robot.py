"""``walker-mj optimize [--robot NAME|FILE]``: a gait for any described robot (legs of 1 to 3 links), the seed's
three-link walker (no ``--robot``) included.

The robot-generic design (:func:`walker_mj.gait.planar_optimize.design`: FROST's RABBIT problem with the
seed's constraint set, exact complex-step Jacobians) on the robot's :class:`~walker_mj.model.planar.PlanarModel`;
the gait file (:mod:`walker_mj.gait.planar_gaitfile`) records the robot's name and the sha256 of its physics, so
that ``simulate --robot FILE --gait GAIT`` walks it (and ``--gait`` alone where the description lies beside it).
Without ``--robot`` the seed's walker (the description of ``--params``, ``--foot-radius``) is designed with the seed's
constraint set (:data:`~walker_mj.gait.seed_design.SEED_PROBLEM`) and written as a three-link gait file
(:func:`~walker_mj.gait.seed_design.as_three_link_gait`: the format every front end reads for the seed's walker).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import tempfile
from pathlib import Path

from walker_mj.cli.common import check_output, print_json, refuse_for_robot
from walker_mj.exceptions import ArgumentError
from walker_mj.gait.planar_gaitfile import save_planar_gait, without_rotors
from walker_mj.gait.planar_optimize import GaitProblem, design, summary
from walker_mj.gait.robot_gait import check_walkable
from walker_mj.gait.seed_design import METRICS_GRID, SEED_PROBLEM, designed_gait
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


def run_robot(args: argparse.Namespace) -> int:
    """Execute ``optimize --robot``."""
    refuse_for_robot(
        args,
        **{
            "--params": args.params is not None,
            "--foot-radius": args.foot_radius is not None,
            "--robust": args.robust,
            "--name (the gait's name is its file's stem)": args.name is not None,
            "--other-robot (a design is the given robot's)": getattr(args, "other_robot", False),
        },
    )
    check_output(args.out, args.force)
    problem = problem_from_args(args)
    robot = load_robot(args.robot)
    model = PlanarModel(without_rotors(robot) if args.no_rotors else robot)
    check_walkable(robot)  # a design the engines could not walk is refused before the work (legs of > 3 links, ...)
    r = design(model, problem, maxiter=args.maxiter)
    print(summary(r, robot.name), file=sys.stderr)
    if not r["ok"]:
        return _failed(r)
    extra = {
        "design": {
            "iterations": r["iterations"],
            "wall_s": round(r["wall_s"], 2),
            "method": "scipy SLSQP, exact complex-step Jacobians (walker-mj optimize --robot)",
        }
    }
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(args.out) if args.out else Path(tmp) / "gait.json"
        save_planar_gait(path, robot, not args.no_rotors, problem, r["x"], r["fine"]["metrics"], extra, args.force)
        if not args.out:
            sys.stdout.write(path.read_text())
    if args.out:
        print(f"[optimize] wrote {args.out}", file=sys.stderr)
    return 0


def run_three_link(args: argparse.Namespace) -> int:
    """Execute ``optimize`` for the seed's walker (no ``--robot``): the generic design, a three-link gait file."""
    check_output(args.out, args.force)
    params = WalkerParams.from_json(args.params) if args.params else WalkerParams()
    if args.foot_radius is not None:
        params = params.replace(foot_radius=args.foot_radius)
    problem = problem_from_args(args, SEED_PROBLEM)  # --robust: the shipped gaits' settings, SEED_PROBLEM itself
    robot = three_link_description(params)
    check_walkable(robot)
    model = PlanarModel(without_rotors(robot) if args.no_rotors else robot)
    r = design(model, problem, maxiter=args.maxiter)
    print(summary(r, robot.name), file=sys.stderr)
    if not r["ok"]:
        return _failed(r)
    name = args.name or (Path(args.out).stem if args.out else "optimized")
    gait = designed_gait(model, problem, r, params, name)
    m = gait.metrics
    print(
        f"[optimize] result: cost {m['cost']:.3f} N^2 m s per m ({problem.torque_basis} basis; motor "
        f"{m['cost_motor']:.3f}, seed {m['cost_seed']:.3f}), period {m['step_period']:.4f} s, peak torque "
        f"{m['max_torque']:.2f} N m, as the gait file states them ({METRICS_GRID}-node zero dynamics)",
        file=sys.stderr,
    )
    if args.out:
        gait.save(args.out, force=True)
        print(f"[optimize] wrote {args.out}", file=sys.stderr)
    else:
        print_json(gait.to_dict())
    return 0
