#!/usr/bin/env python3
"""Write the MJCF (robot and scene) and the URDF of a described robot into models/<name>/.

The files are generated from the description (walker_mj/data/robots/<name>.json or a
description file) by walker_mj.robot.mjcf and walker_mj.robot.urdf;
tests/test_robot_crosscheck.py checks that the committed ones are what this writes.

Usage: .venv/bin/python scripts/make_robot_models.py rabbit [--out models/rabbit]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # run from a checkout without installing


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("robot", help="a shipped robot name (rabbit, three-link) or a description file")
    parser.add_argument("--out", help="folder (default models/<name>)")
    args = parser.parse_args()

    from walker_mj.exceptions import WalkerError
    from walker_mj.robot import load_robot
    from walker_mj.robot.mjcf import write_models
    from walker_mj.robot.urdf import write_urdf
    from walker_mj.sim.mujoco_settings import MujocoSettings

    try:
        robot = load_robot(args.robot)
        out = Path(args.out) if args.out else ROOT / "models" / robot.name
        paths = write_models(robot, out, MujocoSettings.from_mjcf()) + [write_urdf(robot, out / f"{robot.name}.urdf")]
    except (WalkerError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for path in paths:
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
