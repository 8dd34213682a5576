"""``walker-mj optimize``: design a gait on the closed-form zero dynamics (the three-link walker) or, with
``--robot NAME|FILE``, on the robot-generic HZD (:func:`walker_mj.gait.planar_optimize.design`)."""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

from walker_mj.gait.planar_optimize import CONSTRAINT_SETS
from walker_mj.cli.common import check_output, described, parse_float, pos_float, pos_int, print_json
from walker_mj.cli.optimize_robot import refuse_three_link, run_robot
from walker_mj.params import WalkerParams


def _nonneg_float(text: str) -> float:
    value = parse_float(text)
    if not (0.0 <= value < float("inf")):
        raise argparse.ArgumentTypeError(f"must be >= 0 and finite, got {text}")
    return value


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``optimize`` sub-command."""
    p = sub.add_parser(
        "optimize",
        help="design a periodic gait (SLSQP on the closed-form zero dynamics; --robot: on any described robot's HZD)",
    )
    p.add_argument("--params", default=None, help="WalkerParams JSON file (default: the standard parameters)")
    p.add_argument(
        "--foot-radius",
        type=_nonneg_float,
        default=None,
        help="radius of the rolling arc feet [m], written into the gait's parameters "
        "(default: the --params file's, else 0 = point feet)",
    )
    p.add_argument(
        "--speed", type=pos_float, default=None, help="required average speed [m/s] (default: free; --robot: 0.75)"
    )
    p.add_argument(
        "--torque-limit",
        type=pos_float,
        default=None,
        help="bound on each torque [N m] in --torque-basis (default: none; --robot: 100 on each motor's joint torque)",
    )
    p.add_argument(
        "--torque-basis",
        choices=("motor", "seed"),
        default=None,
        help="basis of the torque bound and of the cost: 'motor' (the two hip motors, "
        "tau_stance = -(u2+u3), tau_swing = u2; default) or 'seed' (u2, u3 on q2, q3)",
    )
    p.add_argument(
        "--degree",
        type=pos_int,
        default=None,
        help="Bezier degree M >= 4 (default 8: see docs/gait_design.md; --robot: M >= 3, default 5)",
    )
    p.add_argument(
        "--clearance",
        type=_nonneg_float,
        default=None,
        help="peak swing-foot clearance past mid-stance [m] (default 0.05; --robot: at least this high at "
        "--clearance-phase, default 0.1)",
    )
    p.add_argument("--mu", type=pos_float, default=None, help="friction coefficient to respect (default 0.6)")
    p.add_argument(
        "--touchdown-vx-max",
        type=pos_float,
        default=None,
        help="bound on |horizontal swing-foot speed| at touchdown [m/s] (default: none)",
    )
    p.add_argument(
        "--touchdown-vy-max",
        type=pos_float,
        default=None,
        help="bound on the downward swing-foot speed at touchdown [m/s] (default: none)",
    )
    p.add_argument(
        "--robust",
        action="store_true",
        help="use the settings of the shipped gaits (motor torques <= 40 N m, mu 0.45, gentle touchdown); "
        "explicit options override them",
    )
    p.add_argument(
        "--clearance-phase",
        type=parse_float,
        default=None,
        help="--robot only: phase s in (0, 1) at which the swing foot is at least --clearance high (default 0.5)",
    )
    p.add_argument(
        "--step-time",
        type=pos_float,
        nargs=2,
        default=None,
        metavar=("MIN", "MAX"),
        help="--robot only: bounds on the step duration [s] (default 0.25 0.75, FROST's)",
    )
    p.add_argument(
        "--constraints",
        choices=CONSTRAINT_SETS,
        default=None,
        help="--robot only: the constraint set: frost (FROST's RABBIT problem, cost per step; default) or seed (the "
        "seed's three-link set: clearance profile after mid-stance, cost per step length)",
    )
    p.add_argument(
        "--no-rotors",
        action="store_true",
        help="--robot only: design without the motors' reflected rotor inertia (the gait file says so)",
    )
    p.add_argument("--maxiter", type=pos_int, default=300, help="SLSQP iteration limit (default 300)")
    p.add_argument("--out", default=None, help="gait JSON file to write (default: print the gait to stdout)")
    p.add_argument("--force", action="store_true", help="overwrite an existing --out file")
    p.add_argument("--quiet", action="store_true", help="no per-iteration progress on stderr")
    p.add_argument(
        "--name", default=None, help="name written into the gait (default: the --out file's stem, else 'optimized')"
    )
    p.set_defaults(func=run)


def settings_from_args(args: argparse.Namespace):
    """DesignSettings from the command line."""
    from walker_mj.gait.constraints import DesignSettings
    from walker_mj.gait.library import ROBUST_SETTINGS

    base = ROBUST_SETTINGS if args.robust else DesignSettings(degree=8)
    changes = {}
    for name in (
        "speed",
        "torque_limit",
        "torque_basis",
        "degree",
        "clearance",
        "mu",
        "touchdown_vx_max",
        "touchdown_vy_max",
    ):
        value = getattr(args, name)
        if value is not None:
            changes[name] = value
    return dataclasses.replace(base, **changes)


def run(args: argparse.Namespace) -> int:
    """Execute ``optimize``."""
    from walker_mj.gait.optimize import optimize_gait

    if described(args):
        return run_robot(args)
    refuse_three_link(args)
    check_output(args.out, args.force)
    params = WalkerParams.from_json(args.params) if args.params else WalkerParams()
    if args.foot_radius is not None:
        params = params.replace(foot_radius=args.foot_radius)
    settings = settings_from_args(args)
    progress = None if args.quiet else (lambda line: print(f"[optimize] {line}", file=sys.stderr))
    res = optimize_gait(params, settings, maxiter=args.maxiter, progress=progress)
    m = res.gait.metrics
    b = settings.torque_basis
    print(
        f"[optimize] {'converged' if res.success else 'FAILED'} in {res.n_iter} iterations, "
        f"{res.n_eval} evaluations, {res.seconds:.2f} s: cost {m[f'cost_{b}']:.3f} ({b} basis; motor "
        f"{m['cost_motor']:.3f}, seed {m['cost_seed']:.3f}), speed {m['speed']:.3f} m/s, peak torque "
        f"{m[f'max_torque_{b}']:.1f} N m ({b}; motor {m['max_torque_motor']:.1f}, seed {m['max_torque_seed']:.1f}), "
        f"delta2 {m['delta2']:.3f}",
        file=sys.stderr,
    )
    if not res.success:
        print(f"walker-mj: optimisation failed: {res.message}", file=sys.stderr)
        return 1
    name = args.name or (Path(args.out).stem if args.out else "optimized")
    gait = dataclasses.replace(res.gait, name=name)
    if args.out:
        gait.save(args.out, force=True)
        print(f"[optimize] wrote {args.out}", file=sys.stderr)
    else:
        print_json(gait.to_dict())
    return 0
