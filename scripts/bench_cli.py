#!/usr/bin/env python3
"""A MuJoCo walk through the command line against bare mj_step over the same simulated time, start-up taken out.

Runs ``walker-mj simulate --engine mujoco --steps N --out FILE --quiet`` for ``N = 1`` and
``N = 1 + --steps`` (separate processes, round robin, best of ``--repeat``), and bare
``mj_step`` on the walk's model (the seed's description) for the physics steps between the two walks' simulated
times (from their JSON); then the same walks in one process (no process start-up noise).  The figure of merit, printed with the CPU:

    ratio = t_bare(physics of the extra steps) / (t_cli(1 + steps) - t_cli(1))

i.e. how fast the command walks compared with MuJoCo's physics alone, start-up (imports,
model compile, numba's cached kernel) cancelled.  Not a test: timings depend on the machine.

Usage: .venv/bin/python scripts/bench_cli.py [--steps 40] [--repeat 3] [--no-jit]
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


def _cli(n: int, out: Path, env: dict) -> tuple[float, float]:
    """(wall s, simulated s) of one ``walker-mj simulate --engine mujoco`` process of ``n`` steps."""
    cmd = [
        sys.executable,
        "-m",
        "walker_mj.cli.main",
        "simulate",
        "--engine",
        "mujoco",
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


def _walker():
    """The seed's robot gait and its MuJoCo walker at MuJoCo's default settings (the walk's model)."""
    import walker_mj
    from walker_mj.sim.mujoco_robot import RobotWalker

    gait = walker_mj.api.load_gait("default", None)
    return gait, RobotWalker(gait.plant)


def _bare(n_phys: int, repeat: int) -> float:
    """Best wall time of ``n_phys`` bare mj_step calls on the walk's model (the seed's robot description at MuJoCo's
    default settings; zero control from the designed post-impact state, both feet on)."""
    import mujoco

    gait, w = _walker()
    q0, dq0 = gait.post_impact_state()
    best = math.inf
    for _ in range(repeat):
        mujoco.mj_resetData(w.model, w.data)
        w.set_foot_collision(0, True)
        w.set_foot_collision(1, True)
        w.set_resting_state(q0, dq0)
        t0 = time.perf_counter()
        mujoco.mj_step(w.model, w.data, n_phys)
        best = min(best, time.perf_counter() - t0)
    return best


def _in_process(steps: int, repeat: int, dt: float) -> None:
    """The same walks in this process (``walker_mj.simulate``, as the command calls it), 1 and 1 + ``steps`` steps
    alternated, against bare mj_step over the physics steps between them: the process start-up's noise taken out."""
    import walker_mj

    walker_mj.simulate("default", engine="mujoco", steps=1)  # numba's cache loaded before timing
    best, sim = {1: math.inf, 1 + steps: math.inf}, {}
    for _ in range(repeat):
        for n in best:
            t0 = time.perf_counter()
            run = walker_mj.simulate("default", engine="mujoco", steps=n)
            best[n] = min(best[n], time.perf_counter() - t0)
            sim[n] = float(run.info["sim_time"])
    n_phys = int(round((sim[1 + steps] - sim[1]) / dt))
    bare, loop = _bare(n_phys, repeat), best[1 + steps] - best[1]
    print(
        f"in this process, walker_mj.simulate: the {steps} extra steps {loop:.2f} s ({run.status}), bare mj_step "
        f"{bare:.2f} s over their {n_phys} physics steps; ratio bare / loop {bare / loop:.2f}"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=40, help="extra walking steps measured (default 40)")
    parser.add_argument("--repeat", type=int, default=3, help="repetitions, best taken (default 3)")
    parser.add_argument("--no-jit", action="store_true", help="set WALKER_MJ_NO_JIT (the Python loop, for reference)")
    args = parser.parse_args(argv)
    if args.steps < 1 or args.repeat < 1:
        print("bench_cli: --steps and --repeat must be >= 1", file=sys.stderr)
        return 2
    from walker_mj.util.machine import cpu_model as cpu_name

    load = os.getloadavg()[0]
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=str(ROOT))
    if args.no_jit:
        env["WALKER_MJ_NO_JIT"] = "1"
    best = {1: math.inf, 1 + args.steps: math.inf}
    sim = {}
    with tempfile.TemporaryDirectory() as tmp:
        for rep in range(args.repeat):
            for n in best:
                wall, sim[n] = _cli(n, Path(tmp) / f"walk{n}.json", env)
                best[n] = min(best[n], wall)
            print(
                f"repeat {rep + 1}/{args.repeat}: " + ", ".join(f"{n} steps {best[n]:.2f} s" for n in best),
                file=sys.stderr,
            )
    import mujoco

    dt = float(_walker()[1].model.opt.timestep)
    n_phys = int(round((sim[1 + args.steps] - sim[1]) / dt))
    bare = _bare(n_phys, args.repeat)
    loop = best[1 + args.steps] - best[1]
    print(
        f"CPU: {cpu_name()} (load {load:.1f} at start); MuJoCo {mujoco.__version__}; timestep {dt * 1e3:.3f} ms; "
        f"{'Python loop (WALKER_MJ_NO_JIT)' if args.no_jit else 'compiled quiet ticks'}"
    )
    print(
        f"walker-mj simulate --engine mujoco: {1 + args.steps} steps {best[1 + args.steps]:.2f} s, 1 step "
        f"{best[1]:.2f} s (best of {args.repeat}); the {args.steps} extra steps: {loop:.2f} s for "
        f"{sim[1 + args.steps] - sim[1]:.2f} s simulated ({n_phys} physics steps)"
    )
    print(f"bare mj_step over the same physics steps: {bare:.2f} s")
    print(f"ratio bare / CLI (start-up taken out): {bare / loop:.2f}   (goal >= 0.90)")
    if args.no_jit:
        os.environ["WALKER_MJ_NO_JIT"] = "1"
    _in_process(args.steps, args.repeat, dt)
    print(f"load average at the end: {os.getloadavg()[0]:.1f} ({os.cpu_count()} logical cores)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
