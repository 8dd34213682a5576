"""Walk RABBIT's shipped gaits on changed RABBITs with ``--other-robot`` in every engine (docs/robots.md table).

    .venv/bin/python scripts/other_robot_check.py [--steps N] [--engines ideal,mujoco,drake]

For each case prints the orbit recomputed for the robot given (or why it is refused) and, per engine, the status
and the mean period of the last 5 steps against that orbit; then the engine versions and CPU
(:mod:`walker_mj.provenance`) and the load average.
"""

from __future__ import annotations

import argparse
import dataclasses
import os

import walker_mj
from walker_mj.api import load_gait
from walker_mj.exceptions import WalkerError
from walker_mj.gait.planar_gaitfile import without_rotors
from walker_mj.provenance import stamp


def cases() -> dict:
    """(gait, robot) of each case."""
    r = walker_mj.load_robot("rabbit")
    return {
        "RABBIT, torso 24 kg": ("default", dataclasses.replace(r, torso=dataclasses.replace(r.torso, mass=24.0))),
        "RABBIT, torso inertia x3": (
            "default",
            dataclasses.replace(r, torso=dataclasses.replace(r.torso, inertia=3 * r.torso.inertia)),
        ),
        "rabbit_frost_no_rotor on RABBIT": ("rabbit_frost_no_rotor", r),
        "rabbit_frost on RABBIT without rotors": ("default", without_rotors(r)),
    }


def row(name: str, gait: str, robot, engines: list[str], steps: int) -> str:
    try:
        g = load_gait(gait, robot, allow_other_robot=True)
    except WalkerError as exc:
        return f"| {name} | refused: {exc} |"
    ref = g.reference().period
    cells = []
    for engine in engines:
        run = walker_mj.simulate(g, engine=engine, steps=steps)
        tail = run.steps[-5:]
        mean = sum(s.period for s in tail) / len(tail) if tail else float("nan")
        cells.append(f"{engine} {run.status}, {100 * (mean / ref - 1):+.2f} %")
    return f"| {name} | {ref:.4f} s | " + " | ".join(cells) + " |"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=12)
    ap.add_argument("--engines", default="ideal,mujoco,drake")
    args = ap.parse_args()
    engines = args.engines.split(",")
    for name, (gait, robot) in cases().items():
        print(row(name, gait, robot, engines, args.steps))
    print(stamp(), f"load average {os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
