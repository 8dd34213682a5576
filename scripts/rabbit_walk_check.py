"""Walk the committed RABBIT gait 10 steps in the ideal hybrid model and in MuJoCo (the one walking loop).

    .venv/bin/python scripts/rabbit_walk_check.py [GAIT_FILE] [--steps N]

Prints the zero dynamics' period, fixed point and eigenvalue, each engine's status, periods and
dq- error against the designed orbit, and the wall time of each (this machine's CPU, loaded or not).
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

from walker_mj.gait.planar_gaitfile import GAIT_DIR, load_planar_gait
from walker_mj.gait.planar_hzd import PlanarZeroDynamics
from walker_mj.sim.planar_ideal import simulate_planar
import walker_mj


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("gait", nargs="?", type=Path, default=GAIT_DIR / "rabbit_frost.json")
    ap.add_argument("--steps", type=int, default=10)
    args = ap.parse_args()
    if args.steps < 1 or args.steps > 200:
        print("error: --steps must be in 1..200", file=sys.stderr)
        return 2
    if not args.gait.is_file():
        print(f"error: no gait file {args.gait}", file=sys.stderr)
        return 2
    print(f"python {platform.python_version()}, numpy {np.__version__}, mujoco {mujoco.__version__}")
    hzd, _, doc = load_planar_gait(args.gait)
    zd = PlanarZeroDynamics.build(hzd, 401)
    orbit = zd.orbit()
    dqm = orbit["dq"][-1]
    print(
        f"zero dynamics (401 nodes): period {orbit['period']:.9f} s, zeta* {zd.zeta_star:.6f}, "
        f"delta^2 {zd.delta2:.6f}, |dq-| max {np.abs(dqm).max():.4f} rad/s"
    )
    q0, dq0, _ = hzd.model.impact(zd.q[-1], dqm)
    scale = np.abs(dqm).max()
    for name, run in (
        ("ideal", lambda: simulate_planar(hzd, q0, dq0, steps=args.steps)),
        ("mujoco", lambda: walker_mj.simulate(args.gait, engine="mujoco", steps=args.steps, robot=doc["robot"])),
    ):
        t0 = time.perf_counter()
        walk = run()
        wall = time.perf_counter() - t0
        if name == "mujoco":
            walk.periods, walk.dq_minus = walk.column("period"), [np.array(s.dq_minus) for s in walk.steps]
        per = np.array(walk.periods)
        err = max((np.abs(d - dqm).max() / scale for d in walk.dq_minus), default=np.nan)
        print(
            f"{name}: {walk.status}, {len(per)} steps, period {per.min():.6f}-{per.max():.6f} s "
            f"(max rel. error {np.abs(per / orbit['period'] - 1).max():.2e}), "
            f"max |dq- error| / max |dq-| {err:.2e}, wall {wall:.1f} s"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
