#!/usr/bin/env python3
"""A MuJoCo walk through the command line against bare mj_step over the same simulated time, start-up taken out.

For each ``--robot`` (default: the seed's three-link walker and RABBIT, side by side in one run) runs
``walker-mj simulate --engine mujoco --robot R --steps N --out FILE --quiet`` for ``N = 1`` and
``N = 1 + --steps`` (separate processes, round robin, best of ``--repeat``), and bare
``mj_step`` on the walk's model (the robot's description) for the physics steps between the two walks' simulated
times (from their JSON); then the same walks in one process (no process start-up noise).  The figure of merit,
printed with the CPU:

    ratio = t_bare(physics of the extra steps) / (t_cli(1 + steps) - t_cli(1))

i.e. how fast the command walks compared with MuJoCo's physics alone, start-up (imports,
model compile, numba's cached kernel) cancelled.  Not a test: timings depend on the machine.

Usage: .venv/bin/python scripts/bench_cli.py [--steps 40] [--repeat 3] [--robot three-link --robot rabbit] [--no-jit]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # run from a checkout without installing


GOALS = {"three-link": 0.90, "rabbit": 0.70}
"""Issue 30's bars (bare mj_step / the CLI's walk)."""


def _cli(robot: str, n: int, out: Path, env: dict) -> tuple[float, float]:
    """(wall s, simulated s) of one ``walker-mj simulate --engine mujoco --robot robot`` process of ``n`` steps."""
    cmd = [
        sys.executable,
        "-m",
        "walker_mj.cli.main",
        "simulate",
        "--engine",
        "mujoco",
        "--robot",
        robot,
        "--steps",
        str(n),
        "--out",
        str(out),
        "--quiet",
        "--force",
    ]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"bench_cli: {' '.join(cmd[2:])} exited {proc.returncode}: {proc.stderr.strip()[-300:]}")
    return wall, float(json.loads(out.read_text())["info"]["sim_time"])


def _walker(robot: str):
    """The robot's default gait and its MuJoCo walker at MuJoCo's default settings (the walk's model)."""
    import walker_mj
    from walker_mj.sim.mujoco_robot import RobotWalker

    gait = walker_mj.api.load_gait("default", robot)
    return gait, RobotWalker(gait.plant)


def _bare(walker, n_phys: int) -> float:
    """Wall time of ``n_phys`` bare mj_step calls on the walk's model (``walker``: the robot's default gait and its
    :class:`RobotWalker` at MuJoCo's default settings; zero control from the designed post-impact state, both feet
    on)."""
    import mujoco

    gait, w = walker
    mujoco.mj_resetData(w.model, w.data)
    w.set_foot_collision(0, True)
    w.set_foot_collision(1, True)
    w.set_resting_state(*gait.post_impact_state())
    t0 = time.perf_counter()
    mujoco.mj_step(w.model, w.data, n_phys)
    return time.perf_counter() - t0


def _round_robin(robot: str, walk, steps: int, repeat: int, label: str) -> tuple[dict, float, int]:
    """Best wall times of ``walk(n) -> (wall s, simulated s)`` for 1 and 1 + ``steps`` steps and of bare mj_step over
    the physics steps between them, the three alternated in each of ``repeat`` rounds (a load that drifts meets them
    all); returns (best walks by n, best bare, physics steps)."""
    walker = _walker(robot)
    dt = float(walker[1].model.opt.timestep)
    best, sim, bare, n_phys = {1: math.inf, 1 + steps: math.inf}, {}, math.inf, 0
    for rep in range(repeat):
        for n in best:
            wall, sim[n] = walk(n)
            best[n] = min(best[n], wall)
        n_phys = int(round((sim[1 + steps] - sim[1]) / dt))
        bare = min(bare, _bare(walker, n_phys))
        print(
            f"{robot} {label} round {rep + 1}/{repeat}: "
            + ", ".join(f"{n} steps {best[n]:.2f} s" for n in best)
            + f", bare {bare:.2f} s",
            file=sys.stderr,
        )
    return best, bare, n_phys


def _in_process(robot: str, steps: int, repeat: int) -> float:
    """The same walks in this process (``walker_mj.simulate``, as the command calls it) against bare mj_step: the
    process start-up's noise taken out."""
    import walker_mj

    def walk(n: int) -> tuple[float, float]:
        t0 = time.perf_counter()
        run = walker_mj.simulate("default", engine="mujoco", steps=n, robot=robot)
        return time.perf_counter() - t0, float(run.info["sim_time"])

    walk(1)  # numba's cache loaded before timing
    best, bare, n_phys = _round_robin(robot, walk, steps, repeat, "in process")
    loop = best[1 + steps] - best[1]
    print(
        f"  in this process, walker_mj.simulate: the {steps} extra steps {loop:.2f} s, bare mj_step "
        f"{bare:.2f} s over their {n_phys} physics steps; ratio bare / loop {bare / loop:.2f}"
    )
    return bare / loop


def _through_cli(robot: str, args, env: dict) -> float:
    """The robot's walks through the command line against bare mj_step; prints them, returns the ratio."""
    with tempfile.TemporaryDirectory() as tmp:
        walk = lambda n: _cli(robot, n, Path(tmp) / f"walk{n}.json", env)  # noqa: E731
        best, bare, n_phys = _round_robin(robot, walk, args.steps, args.repeat, "CLI")
    loop = best[1 + args.steps] - best[1]
    print(f"{robot} (best of {args.repeat} rounds):")
    print(
        f"  walker-mj simulate --engine mujoco --robot {robot}: {1 + args.steps} steps {best[1 + args.steps]:.2f} s, "
        f"1 step {best[1]:.2f} s; the {args.steps} extra steps: {loop:.2f} s for {n_phys} physics steps"
    )
    print(f"  bare mj_step over the same physics steps: {bare:.2f} s")
    goal = GOALS.get(robot)
    print(f"  ratio bare / CLI (start-up taken out): {bare / loop:.2f}" + (f"   (goal >= {goal:.2f})" if goal else ""))
    _in_process(robot, args.steps, args.repeat)
    return bare / loop


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=40, help="extra walking steps measured (default 40)")
    parser.add_argument("--repeat", type=int, default=3, help="repetitions, best taken (default 3)")
    parser.add_argument(
        "--robot", action="append", help="a robot the CLI takes (repeatable; default three-link, rabbit)"
    )
    parser.add_argument("--no-jit", action="store_true", help="set WALKER_MJ_NO_JIT (the Python loop, for reference)")
    args = parser.parse_args(argv)
    if args.steps < 1 or args.repeat < 1:
        print("bench_cli: --steps and --repeat must be >= 1", file=sys.stderr)
        return 2
    import mujoco

    from walker_mj.util.machine import cpu_model as cpu_name

    env = dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=str(ROOT))
    if args.no_jit:
        env["WALKER_MJ_NO_JIT"] = os.environ["WALKER_MJ_NO_JIT"] = "1"
    print(
        f"CPU: {cpu_name()} ({os.cpu_count()} logical cores, load {os.getloadavg()[0]:.1f} at start); "
        f"MuJoCo {mujoco.__version__}; {'Python loop (WALKER_MJ_NO_JIT)' if args.no_jit else 'compiled ticks'}"
    )
    ratios = {robot: _through_cli(robot, args, env) for robot in args.robot or ("three-link", "rabbit")}
    print("ratios bare / CLI: " + ", ".join(f"{r} {v:.2f}" for r, v in ratios.items()))
    print(f"load average at the end: {os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
