"""Cost of the Gymnasium environment against the controller-in-the-loop engine, side by side.

Walks the same gait the same number of steps (a) with ``run_mujoco`` and (b) through
``WalkerEnv.step`` driven by the same HZD law (its ``scalar()`` fast path), alternating
the two ``--repeat`` times, and prints control periods per second and their ratio.

    python scripts/bench_env.py [--steps 10] [--repeat 3]
"""

from __future__ import annotations

import argparse
import platform
import sys
import time

import numpy as np

from walker_mj.control import controller_for
import walker_mj
from walker_mj.gait.robot_gait import as_robot_gait
from walker_mj.sim.mujoco_sim import simulate_mujoco


def hzd_law(gait):
    """The gait's HZD law on plain floats (its controller's ``scalar()``, the generic law at the gait's gains)."""
    rg = as_robot_gait(gait)
    return controller_for(rg, rg.default_gains).scalar()


def env_walk(env, gait, steps: int) -> int:
    """Control periods used to walk ``steps`` touchdowns through the env."""
    law = hzd_law(gait)
    obs, info = env.reset(seed=0)
    n = 0
    while info["steps"] < steps:
        if info["contact_pending"]:
            action = np.zeros(2)
        else:
            u2, u3 = law(*obs[:6])
            action = np.array([-(u2 + u3), u2])
        obs, _, terminated, truncated, info = env.step(action)
        n += 1
        if terminated or truncated:
            raise SystemExit(f"env walk ended early: {info['status']} {info['message']}")
    return n


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    gait = walker_mj.load_gait("default")
    env = walker_mj.WalkerEnv(gait, reset_noise=0.0)
    rates = {"run_mujoco": [], "WalkerEnv": []}
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        res = simulate_mujoco(gait, args.steps, record_traj=False)
        rates["run_mujoco"].append(res.info["ticks"] / (time.perf_counter() - t0))
        t0 = time.perf_counter()
        n = env_walk(env, gait, args.steps)
        rates["WalkerEnv"].append(n / (time.perf_counter() - t0))
    cpu = platform.processor() or platform.machine()
    print(f"{args.steps} steps of gait 'default', 1 kHz control, 0.2 ms timestep, best of {args.repeat} ({cpu})")
    for name, r in rates.items():
        print(f"  {name:<11} {max(r):9.0f} control periods/s")
    print(f"  ratio WalkerEnv / run_mujoco: {max(rates['WalkerEnv']) / max(rates['run_mujoco']):.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
