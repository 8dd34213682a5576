"""Design and walk arc-footed described robots on the generic stack (docs/robots.md, "Arc feet").

    .venv/bin/python scripts/arc_generic_check.py [--steps N] [--engines ideal,mujoco,drake] [--out DIR]

Cases: the seed's walker (``three_link.json``) with arcs of 0.1 m, designed by ``walker-mj optimize --robot FILE
--constraints seed`` at the default gait's settings, and RABBIT with arcs of 5 cm, designed with FROST's set (the
defaults).  Each description and gait is written under ``--out`` (a fresh temporary folder by default); per engine
it prints the status and the mean period of the last 5 steps against the designed orbit's, MuJoCo at the matched
contact (the generated MJCF's own), Drake with its contact mapped from it; then the engine versions and CPU
(:mod:`walker_mj.provenance`) and the load average.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
from pathlib import Path

import walker_mj
from walker_mj.cli.main import main as cli_main
from walker_mj.gait.library import resolve_gait
from walker_mj.provenance import stamp

ROBOTS = Path(walker_mj.__file__).parent / "data" / "robots"
SEED_SET = ["--constraints", "seed", "--speed", "0.6", "--torque-limit", "40", "--mu", "0.45", "--clearance", "0.05"]
SEED_SET += ["--degree", "8", "--touchdown-vx-max", "0.5", "--touchdown-vy-max", "0.8", "--step-time", "0.3", "1.5"]
CASES = {"three_link": (0.1, SEED_SET), "rabbit": (0.05, [])}
"""Description file stem -> (arc radius [m], optimize options)."""


def arc_description(stem: str, rho: float, folder: Path) -> Path:
    """The shipped description ``stem`` with arc feet of radius rho, written to ``folder``."""
    doc = json.loads((ROBOTS / f"{stem}.json").read_text())
    doc["name"] = f"{stem}_arc"
    doc["foot"] = {"type": "arc", "source": "arc_generic_check", "radius": {"value": rho, "source": "the check"}}
    path = folder / f"{stem}_arc.json"
    path.write_text(json.dumps(doc, indent=2))
    return path


def row(stem: str, folder: Path, engines: list[str], steps: int) -> str:
    rho, options = CASES[stem]
    robot_file = arc_description(stem, rho, folder)
    gait_file = folder / f"{stem}_arc_gait.json"
    if cli_main(["optimize", "--robot", str(robot_file), *options, "--out", str(gait_file), "--force"]) != 0:
        return f"| {stem}, arcs of {rho:g} m | design failed |"
    g = resolve_gait(walker_mj.load_robot(str(robot_file)), gait_file)
    ref = g.reference().period
    cells = []
    for engine in engines:
        run = walker_mj.simulate(g, engine=engine, steps=steps)
        tail = run.steps[-5:]
        mean = sum(s.period for s in tail) / len(tail) if tail else float("nan")
        cells.append(f"{engine} {run.status}, {100 * (mean / ref - 1):+.3f} %")
    return f"| {stem}, arcs of {rho:g} m | {ref:.4f} s | " + " | ".join(cells) + " |"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--engines", default="ideal,mujoco,drake")
    ap.add_argument("--out", default=None, help="folder for the descriptions and gaits (default: a temporary one)")
    args = ap.parse_args()
    engines = args.engines.split(",")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(args.out) if args.out else Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        load = os.getloadavg()[0]
        for stem in CASES:
            print(row(stem, folder, engines, args.steps))
    print(stamp(), f"load average {load:.1f} -> {os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
