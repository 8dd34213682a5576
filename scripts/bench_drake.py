#!/usr/bin/env python3
"""Wall time of the Drake walk against MuJoCo's, side by side in one run.

The same gait, controller (HZD at 1 kHz) and loop rules in MuJoCo (the MJCF's settings,
0.2 ms) and in Drake at both settings of the comparison ("mapped": SAP at 0.2 ms;
"defaults": lagged at 1 ms), each walk through the engine registry (start-up included),
interleaved and repeated (best of ``--repeat``).  Prints the
wall time per engine, simulated seconds per wall second and the ratio Drake / MuJoCo.
Not a test: timings depend on the machine and its load; the ratio is the figure.

Usage: .venv/bin/python scripts/bench_drake.py [--steps 10] [--repeat 2] [--gait default]
"""

from __future__ import annotations

import argparse
import math
import platform
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without installing


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=10, help="walking steps per run (default 10)")
    parser.add_argument("--repeat", type=int, default=2, help="repetitions, best taken (default 2)")
    parser.add_argument("--gait", default="default", help="gait file, 'default' or 'seed'")
    args = parser.parse_args(argv)
    if args.steps < 1 or args.repeat < 1:
        print("bench_drake: error: --steps and --repeat must be >= 1", file=sys.stderr)
        return 2
    from walker_mj import engines
    from walker_mj.api import load_gait as resolve_gait
    from walker_mj.compare.drake_impact import contacts
    from walker_mj.exceptions import WalkerError
    from walker_mj.gait.robot_gait import as_robot_gait
    from walker_mj.sim.mujoco_settings import default_settings
    from walker_mj.util.machine import cpu_model

    try:
        gait = as_robot_gait(resolve_gait(args.gait))
        dts = {"mujoco": default_settings().timestep} | {f"drake_{k}": c.time_step for k, c in contacts(gait).items()}
    except WalkerError as exc:
        print(f"bench_drake: error: {exc}", file=sys.stderr)
        return 2
    names = {"mujoco": "mujoco", "drake_mapped": "drake", "drake_defaults": "drake_defaults"}
    best, sim_t = dict.fromkeys(names, math.inf), {}
    for rep in range(args.repeat):
        for name, engine in names.items():
            t0 = time.perf_counter()
            res = engines.get(engine).run(gait, args.steps, gains=gait.default_gains)
            wall = time.perf_counter() - t0
            if res.status != "ok":
                print(f"bench_drake: error: {name} run ended {res.status} ({res.message})", file=sys.stderr)
                return 1
            best[name] = min(best[name], wall)
            sim_t[name] = sum(s.period for s in res.steps)
            print(f"  repeat {rep + 1}/{args.repeat} {name:<15} {wall:7.2f} s", file=sys.stderr, flush=True)
    print(f"gait '{gait.name}', {args.steps} steps, best of {args.repeat}; CPU: {cpu_model()} ({platform.machine()})")
    print(f"{'engine':<15} {'time step':>10} {'wall [s]':>9} {'sim s / wall s':>15} {'ratio to MuJoCo':>16}")
    for name in names:
        print(
            f"{name:<15} {1e3 * dts[name]:>8.2g}ms {best[name]:>9.2f} {sim_t[name] / best[name]:>15.2f} "
            f"{best[name] / best['mujoco']:>16.1f}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
