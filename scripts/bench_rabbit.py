"""RABBIT per walking step, side by side in one run: the ideal engine and MuJoCo with the controller in the loop.

    .venv/bin/python scripts/bench_rabbit.py [--steps N] [--repeats R]

Both walk the committed gait (walker_mj/data/gaits/rabbit/rabbit_frost.json) from its post-impact fixed
point under the same feedback-linearising law (kp 400, kd 40).  The ideal engine is
:func:`walker_mj.sim.planar_ideal.simulate_planar`, ``method="compiled"`` (the whole phase in numba) and,
for scale, ``"reference"`` (solve_ivp on the numpy law); MuJoCo's loop is the one function
:func:`mujoco_loop` (the one walking loop through ``walker_mj.simulate``, matched contact); bare ``mj_step`` calls for one period give the floor under any MuJoCo loop.  The
compiled phase is compiled (or loaded from numba's cache) before timing.  Prints the best of R wall
times per step of each, the ratios, and the CPU.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

from walker_mj.gait.planar_gaitfile import GAIT_DIR, load_planar_gait
from walker_mj.gait.planar_hzd import PlanarZeroDynamics
from walker_mj.sim.planar_ideal import simulate_planar
from walker_mj.util.machine import cpu_model

SCENE = Path(__file__).resolve().parent.parent / "models" / "rabbit" / "scene.xml"


def mujoco_loop(steps: int):
    """MuJoCo with the controller in the loop for RABBIT: the one walking loop, from the gait's post-impact state
    at the matched contact (``walker_mj.simulate(robot="rabbit", engine="mujoco")``)."""
    import walker_mj

    return walker_mj.simulate("default", robot="rabbit", engine="mujoco", steps=steps)


MUJOCO_LOOP_NAME = "the one loop, walker_mj.simulate(robot='rabbit')"


def bare_mj_step(period: float, steps: int) -> float:
    """Wall time of round(period / timestep) bare mj_step calls (no controller, ctrl = 0), per step [s]:
    the floor under any MuJoCo loop at this timestep."""
    mj = mujoco.MjModel.from_xml_path(str(SCENE))
    data = mujoco.MjData(mj)
    ticks = round(period / mj.opt.timestep)
    t0 = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_resetData(mj, data)
        for _ in range(ticks):
            mujoco.mj_step(mj, data)
    return (time.perf_counter() - t0) / steps


def per_step(fn, steps: int, repeats: int) -> tuple[float, str]:
    """Best wall time per step over ``repeats`` runs of fn(steps) [s], and the last run's status."""
    best, status = float("inf"), ""
    for _ in range(repeats):
        t0 = time.perf_counter()
        walk = fn(steps)
        best = min(best, (time.perf_counter() - t0) / steps)
        n = len(walk.periods) if hasattr(walk, "periods") else len(walk.steps)
        status = f"{walk.status}, {n} steps"
    return best, status


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=5)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    if args.steps < 1 or args.repeats < 1:
        print("error: --steps and --repeats must be positive", file=sys.stderr)
        return 2
    hzd, _, _ = load_planar_gait(GAIT_DIR / "rabbit_frost.json")
    zd = PlanarZeroDynamics.build(hzd, 401)
    orbit = zd.orbit()
    q0, dq0, _ = hzd.model.impact(zd.q[-1], orbit["dq"][-1])
    simulate_planar(hzd, q0, dq0, steps=1, method="compiled")  # compile (or load the cache) before timing
    print(
        f"CPU: {cpu_model()} ({os.cpu_count()} logical cores, load {os.getloadavg()[0]:.1f} at start); "
        f"python {platform.python_version()}, numpy {np.__version__}, mujoco {mujoco.__version__}"
    )
    print(f"RABBIT, committed gait (period {orbit['period']:.4f} s), {args.steps} steps, best of {args.repeats}")
    rows = [
        ("ideal, compiled phase", lambda k: simulate_planar(hzd, q0, dq0, steps=k, method="compiled")),
        ("ideal, numpy reference", lambda k: simulate_planar(hzd, q0, dq0, steps=k, method="reference")),
        (f"MuJoCo: {MUJOCO_LOOP_NAME}", mujoco_loop),
    ]
    times = {}
    for name, fn in rows:
        times[name], status = per_step(fn, args.steps, args.repeats)
        print(f"  {name:>55}: {1e3 * times[name]:9.2f} ms per step ({status})")
    bare = min(bare_mj_step(orbit["period"], args.steps) for _ in range(args.repeats))
    print(f"  {'bare mj_step for one period (no controller, a floor)':>55}: {1e3 * bare:9.2f} ms per step")
    mj = times[rows[-1][0]]
    print(
        f"ratio MuJoCo / ideal compiled: {mj / times[rows[0][0]]:.1f}x; MuJoCo / ideal reference: "
        f"{mj / times[rows[1][0]]:.1f}x; bare mj_step / ideal compiled: {bare / times[rows[0][0]]:.1f}x"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
