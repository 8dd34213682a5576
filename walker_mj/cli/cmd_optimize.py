"""``walker-mj optimize``: design a gait on the robot-generic HZD (:func:`walker_mj.gait.planar_optimize.design`) for
the seed's three-link walker (the seed's constraint set, a three-link gait file) or, with ``--robot NAME|FILE``, any
described robot."""

from __future__ import annotations

import argparse

from walker_mj.gait.planar_optimize import CONSTRAINT_SETS
from walker_mj.cli.common import parse_float, pos_float, pos_int
from walker_mj.cli.optimize_robot import run


def _nonneg_float(text: str) -> float:
    value = parse_float(text)
    if not (0.0 <= value < float("inf")):
        raise argparse.ArgumentTypeError(f"must be >= 0 and finite, got {text}")
    return value


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``optimize`` sub-command."""
    p = sub.add_parser(
        "optimize",
        help="design a periodic gait (SLSQP on the generic HZD: the seed's walker, or --robot: any described robot)",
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
        "--speed", type=pos_float, default=None, help="required average speed [m/s] (default 0.6; --robot: 0.75)"
    )
    p.add_argument(
        "--torque-limit",
        type=pos_float,
        default=None,
        help="bound on each motor's torque [N m] (default 40; --robot: 100)",
    )
    p.add_argument(
        "--torque-basis",
        choices=("motor", "seed"),
        default=None,
        help="basis of the torque bound and of the cost: 'motor' (each motor's torque; the seed's walker: "
        "tau_stance = -(u2+u3), tau_swing = u2; default) or 'seed' (the torques on the actuated coordinates q[1:]: "
        "the seed's u2, u3)",
    )
    p.add_argument(
        "--degree",
        type=pos_int,
        default=None,
        help="Bezier degree M >= 3 (default 8: see docs/gait_design.md; --robot: default 5)",
    )
    p.add_argument(
        "--clearance",
        type=_nonneg_float,
        default=None,
        help="peak swing-foot clearance past mid-stance [m] (default 0.05; --constraints frost, the --robot "
        "default: at least this high at --clearance-phase, default 0.1)",
    )
    p.add_argument(
        "--mu", type=pos_float, default=None, help="friction coefficient to respect (default 0.45; --robot: 0.6)"
    )
    p.add_argument(
        "--touchdown-vx-max",
        type=pos_float,
        default=None,
        help="bound on |horizontal swing-foot speed| at touchdown [m/s] (default 0.5; --robot: none)",
    )
    p.add_argument(
        "--touchdown-vy-max",
        type=pos_float,
        default=None,
        help="bound on the downward swing-foot speed at touchdown [m/s] (default 0.8; --robot: none)",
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
        default=None,
        help="--constraints frost: phase s in (0, 1) at which the swing foot is at least --clearance high (default 0.5)",
    )
    p.add_argument(
        "--step-time",
        type=pos_float,
        nargs=2,
        default=None,
        metavar=("MIN", "MAX"),
        help="bounds on the step duration [s] (default 0.3 1.5; --robot: 0.25 0.75, FROST's)",
    )
    p.add_argument(
        "--constraints",
        choices=CONSTRAINT_SETS,
        default=None,
        help="the constraint set: seed (the seed's three-link set: clearance profile after mid-stance, cost per "
        "step length; default) or frost (FROST's RABBIT problem, cost per step; the --robot default)",
    )
    p.add_argument(
        "--no-rotors",
        action="store_true",
        help="design without the motors' reflected rotor inertia (--robot: the gait file says so)",
    )
    p.add_argument("--maxiter", type=pos_int, default=300, help="SLSQP iteration limit (default 300)")
    p.add_argument("--out", default=None, help="gait JSON file to write (default: print the gait to stdout)")
    p.add_argument("--force", action="store_true", help="overwrite an existing --out file")
    p.add_argument(
        "--quiet", action="store_true", help="accepted, no effect: the design prints only its summary (stderr)"
    )
    p.add_argument(
        "--name", default=None, help="name written into the gait (default: the --out file's stem, else 'optimized')"
    )
    p.set_defaults(func=run)
