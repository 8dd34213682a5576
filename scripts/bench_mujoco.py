#!/usr/bin/env python3
"""Throughput of the controller-in-the-loop MuJoCo walk vs plain mj_step with zero control.

Both run on the same compiled model and timestep, side by side in this process,
each repeated (best of ``--repeat``), and the walk once more with every tick in
Python (``WALKER_MJ_NO_JIT``: the compiled quiet ticks of
:mod:`walker_mj.sim.mujoco_ticks` off).  Figures: physics steps per second and
simulated seconds per wall second; the ratio in-the-loop / plain is the figure of
merit (goal: >= 0.7).  The plain walker falls (zero control), so its contacts are
not the walk's: the ratio says how much of the time the loop adds, not more.  Not a
test: timings depend on the machine and its load.

Usage: .venv/bin/python scripts/bench_mujoco.py [--steps 20] [--repeat 3]
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without installing


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20, help="walking steps per in-the-loop run (default 20)")
    parser.add_argument("--repeat", type=int, default=3, help="repetitions, best taken (default 3)")
    parser.add_argument("--gait", default="default", help="gait file, 'default' or 'seed'")
    parser.add_argument("--controller", default="fl", help="controller in the loop: fl (default) or clf-qp")
    parser.add_argument("--torque-limit", type=float, default=None, help="motor torque limit of the controller [N m]")
    args = parser.parse_args(argv)
    if args.steps < 1 or args.repeat < 1:
        print("bench_mujoco: --steps and --repeat must be >= 1", file=sys.stderr)
        return 2

    import mujoco

    from walker_mj.api import load_gait as resolve_gait
    from walker_mj.control import build_controller
    from walker_mj.exceptions import WalkerError
    from walker_mj.gait.robot_gait import as_robot_gait
    from walker_mj.sim import mujoco_ticks
    from walker_mj.sim.mujoco_robot import RobotWalker
    from walker_mj.sim.mujoco_sim import MujocoOptions, run_mujoco

    try:  # the seed's walker on the generic stack: its description's generated MJCF, the generic law
        gait = as_robot_gait(resolve_gait(args.gait))
        ctrl = build_controller(gait, gait.default_gains, args.controller, args.torque_limit)
    except WalkerError as exc:
        print(f"bench_mujoco: error: {exc}", file=sys.stderr)
        return 2
    walker = RobotWalker(gait.plant)
    m, d = walker.model, walker.data
    dt = m.opt.timestep
    q0, dq0 = gait.post_impact_state()
    opt = MujocoOptions(record_traj=False)
    run_mujoco(walker, ctrl, q0, dq0, 1, opt)  # compiles the numba law and ticks before the timing

    loop_best, plain_best, plain_chunk_best, py_best = math.inf, math.inf, math.inf, math.inf
    n_phys = 0
    for rep in range(args.repeat):
        t0 = time.perf_counter()
        run = run_mujoco(walker, ctrl, q0, dq0, args.steps, opt)
        loop_wall = time.perf_counter() - t0
        if run.status != "ok":
            print(f"bench_mujoco: the walk ended early: {run.status} ({run.message})", file=sys.stderr)
        n_phys = int(round(d.time / dt))  # physics steps the walk took
        loop_best = min(loop_best, loop_wall)

        # the same walk with every tick in Python (the compiled quiet ticks switched off)
        os.environ["WALKER_MJ_NO_JIT"] = "1"
        try:
            t0 = time.perf_counter()
            run_mujoco(walker, ctrl, q0, dq0, args.steps, opt)
            py_best = min(py_best, time.perf_counter() - t0)
        finally:
            os.environ.pop("WALKER_MJ_NO_JIT")

        # plain stepping, same model and timestep, zero control, same start, same number of steps
        mujoco.mj_resetData(m, d)
        walker.set_foot_collision(0, True)
        walker.set_foot_collision(1, True)
        walker.set_resting_state(q0, dq0)
        d.ctrl[:] = 0.0
        t0 = time.perf_counter()
        mujoco.mj_step(m, d, n_phys)
        plain_best = min(plain_best, time.perf_counter() - t0)

        # plain stepping called once per control period (the loop's call pattern, no Python work)
        mujoco.mj_resetData(m, d)
        walker.set_resting_state(q0, dq0)
        nsub = walker.substeps
        t0 = time.perf_counter()
        for _ in range(n_phys // nsub):
            mujoco.mj_step(m, d, nsub)
        plain_chunk_best = min(plain_chunk_best, time.perf_counter() - t0)
        print(f"repeat {rep + 1}/{args.repeat}: loop {loop_wall:.3f} s", file=sys.stderr)

    sim_t = n_phys * dt
    rows = [
        (f"{args.controller} in the loop (1 kHz, ZOH)", loop_best),
        (f"{args.controller} in the loop, every tick in Python", py_best),
        ("plain mj_step, zero control, one call", plain_best),
        (f"plain mj_step, zero control, nstep={walker.substeps} per call", plain_chunk_best),
    ]
    from walker_mj.util.machine import cpu_model

    print(
        f"CPU: {cpu_model()} ({os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}); MuJoCo "
        f"{mujoco.__version__}; compiled quiet ticks: {mujoco_ticks.planar_why_not(ctrl, walker.layout) or 'yes'}"
    )
    print(
        f"model: timestep {dt * 1e3:.3f} ms, {n_phys} physics steps = {sim_t:.2f} s simulated "
        f"({args.steps} walking steps), best of {args.repeat}"
    )
    for name, wall in rows:
        print(f"  {name:<48s} {n_phys / wall / 1e3:8.1f} k steps/s  {sim_t / wall:7.1f} x real time")
    print(f"ratio in-the-loop / plain (one call): {plain_best / loop_best:.2f}   (goal >= 0.70)")
    print(f"ratio in-the-loop / plain (per control period): {plain_chunk_best / loop_best:.2f}")
    print(
        f"ratio Python-loop / plain (one call): {plain_best / py_best:.2f}; compiled / Python loop speed-up "
        f"{py_best / loop_best:.2f}x"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
