#!/usr/bin/env python3
"""Cross-check figures of a described robot: its analytic model against MuJoCo and Pinocchio, and its impact map.

Prints the largest residual of each check (walker_mj.compare.dynamics) over random
states, relative to the quantity's scale, and what the reflected rotor inertia adds to
the inertia matrix at the upright pose.  The figures of docs/robots.md.

Usage: .venv/bin/python scripts/robot_crosscheck.py [rabbit|three-link|FILE ...] [--states 200]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without installing


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("robots", nargs="*", default=["rabbit"], help="shipped robot names or description files")
    parser.add_argument("--states", type=int, default=200, help="random states per check")
    args = parser.parse_args()

    import mujoco

    from walker_mj.compare import dynamics as rm
    from walker_mj.exceptions import WalkerError
    from walker_mj.model.planar import PlanarModel
    from walker_mj.robot import load_robot

    try:
        import pinocchio
    except ImportError:
        pinocchio = None
    print(
        f"MuJoCo {mujoco.__version__}, Pinocchio {pinocchio.__version__ if pinocchio else 'not installed'}, "
        f"numpy {np.__version__}; {args.states} random states, both legs as stance"
    )
    for name in args.robots:
        try:
            robot = load_robot(name)
        except WalkerError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        model = PlanarModel(robot)
        states = rm.model_states(model, args.states)
        print(f"\n{robot.name}: n = {model.n}, mass {robot.mass:g} kg")
        rows = {"MuJoCo": rm.mujoco_residuals(robot, states)}
        if pinocchio is not None:
            rows["Pinocchio"] = rm.pinocchio_residuals(robot, states)
        for engine, res in rows.items():
            print(f"  {engine:10s} " + "  ".join(f"{k} {v:.1e}" for k, v in res.items()))
        imp = rm.impact_residuals(model, rm.touchdown_states(model, args.states))
        print("  impact     " + "  ".join(f"{k} {v:.1e}" for k, v in imp.items()))
        q = np.zeros(model.n)
        q[-1] = np.pi
        rotor = model.T.T @ np.diag(model.armature) @ model.T
        print(
            f"  reflected rotor inertia at the upright pose: diag(D) {np.round(np.diag(model.D(q)), 3)}, "
            f"of which rotors {np.round(np.diag(rotor), 3)} kg m^2"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
