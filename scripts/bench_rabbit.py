"""RABBIT per walking step, side by side in one run: the ideal engine and MuJoCo with the controller in the loop.

    .venv/bin/python scripts/bench_rabbit.py [--steps N] [--repeats R] [--cli-steps K]

Both walk the committed gait (walker_mj/data/gaits/rabbit/rabbit_frost.json) from its post-impact fixed
point under the same feedback-linearising law (kp 400, kd 40).  The ideal engine is
:func:`walker_mj.sim.planar_ideal.simulate_planar`, ``method="compiled"`` (the whole phase in numba) and,
for scale, ``"reference"`` (solve_ivp on the numpy law); MuJoCo's loop is the one function
:func:`mujoco_loop` (the one walking loop through ``walker_mj.simulate``, matched contact); bare ``mj_step`` calls for one period give the floor under any MuJoCo loop.  The
compiled phase is compiled (or loaded from numba's cache) before timing.  Prints the best of R wall
times per step of each, the ratios, and the CPU.

Then RABBIT's MuJoCo walk through the command line, start-up taken out: ``walker-mj simulate --robot rabbit
--engine mujoco --steps N`` as separate processes for N = 1 and N = 1 + K (round robin, best of R), with the
compiled quiet ticks (:class:`walker_mj.sim.mujoco_ticks.QuietTicks`) and with every tick in Python
(``WALKER_MJ_NO_JIT``), against bare ``mj_step`` on the same compiled model (the walk's own RobotWalker at its
settings, zero control from the designed post-impact state, both feet colliding: the robot falls, so its contacts
are not the walk's) over the physics steps between the two walks' simulated times:

    ratio = t_bare(those physics steps) / (t_cli(1 + K) - t_cli(1)).

The same in one process, without the processes' start-up noise: the one walking loop (``walker_mj.walk.walk`` on a
:class:`~walker_mj.sim.mujoco_plant.MujocoPlant`) for K steps with the compiled ticks and with every tick in Python
(the compiled law and layout still), against bare mj_step over the walk's own physics steps, alternated.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np

from walker_mj.gait.planar_gaitfile import GAIT_DIR, load_planar_gait
from walker_mj.gait.planar_hzd import PlanarZeroDynamics
from walker_mj.sim.planar_ideal import simulate_planar
from walker_mj.util.machine import cpu_model

ROOT = Path(__file__).resolve().parent.parent
SCENE = ROOT / "models" / "rabbit" / "scene.xml"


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


def cli_walk(n: int, out: Path, env: dict) -> tuple[float, float]:
    """(wall s, simulated s) of one ``walker-mj simulate --robot rabbit --engine mujoco`` process of ``n`` steps."""
    cmd = [sys.executable, "-m", "walker_mj.cli.main", "simulate", "--robot", "rabbit", "--engine", "mujoco"]
    cmd += ["--steps", str(n), "--out", str(out), "--quiet", "--force"]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"bench_rabbit: {' '.join(cmd[2:])} exited {proc.returncode}: {proc.stderr.strip()[-300:]}")
    return wall, float(json.loads(out.read_text())["info"]["sim_time"])


def bare_robot_steps(n_phys: int, repeats: int) -> float:
    """Best wall time [s] of ``n_phys`` bare mj_step calls on RABBIT's walk model (matched settings), zero control
    from the designed post-impact state, both feet colliding."""
    import walker_mj
    from walker_mj.robot import load_robot
    from walker_mj.sim.mujoco_robot import RobotWalker

    w = RobotWalker(load_robot("rabbit"))
    q0, dq0 = walker_mj.api.load_gait("default", "rabbit").post_impact_state()
    best = math.inf
    for _ in range(repeats):
        mujoco.mj_resetData(w.model, w.data)
        w.set_foot_collision(0, True)
        w.set_foot_collision(1, True)
        w.set_resting_state(q0, dq0)
        t0 = time.perf_counter()
        mujoco.mj_step(w.model, w.data, n_phys)
        best = min(best, time.perf_counter() - t0)
    return best


def cli_section(steps: int, repeats: int) -> None:
    """The command line's MuJoCo walk against bare mj_step (module docstring), compiled ticks and Python loop."""
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=str(ROOT))
    env.pop("WALKER_MJ_NO_JIT", None)
    envs = {"compiled quiet ticks": env, "every tick in Python": dict(env, WALKER_MJ_NO_JIT="1")}
    best = {(k, n): math.inf for k in envs for n in (1, 1 + steps)}
    sim = {}
    with tempfile.TemporaryDirectory() as tmp:
        cli_walk(1, Path(tmp) / "warm.json", env)  # numba's cache filled before timing
        for _ in range(repeats):
            for kind, e in envs.items():
                for n in (1, 1 + steps):
                    wall, sim[n] = cli_walk(n, Path(tmp) / f"walk{n}.json", e)
                    best[kind, n] = min(best[kind, n], wall)
    from walker_mj.robot import load_robot
    from walker_mj.sim.mujoco_robot import RobotWalker

    dt = float(RobotWalker(load_robot("rabbit")).model.opt.timestep)
    n_phys = int(round((sim[1 + steps] - sim[1]) / dt))
    bare = bare_robot_steps(n_phys, repeats)
    print(
        f"walker-mj simulate --robot rabbit --engine mujoco, {steps} extra steps ({sim[1 + steps] - sim[1]:.2f} s "
        f"simulated, {n_phys} physics steps of {1e3 * dt:.2f} ms), start-up taken out, best of {repeats}:"
    )
    print(f"  {'bare mj_step over the same physics steps':>55}: {bare:7.3f} s")
    for kind in envs:
        loop = best[kind, 1 + steps] - best[kind, 1]
        print(
            f"  {kind:>55}: {loop:7.3f} s ({1 + steps} steps {best[kind, 1 + steps]:.2f} s, 1 step "
            f"{best[kind, 1]:.2f} s); ratio bare / CLI {bare / loop:.2f}"
        )


def in_process_section(steps: int, repeats: int) -> None:
    """The one loop in this process against bare mj_step (module docstring)."""
    from walker_mj.control.planar import PlanarHZDController
    from walker_mj.gait.library import resolve_gait
    from walker_mj.robot import load_robot
    from walker_mj.sim.mujoco_plant import MujocoPlant
    from walker_mj.sim.mujoco_robot import RobotWalker
    from walker_mj.walk.loop import walk

    g = resolve_gait(load_robot("rabbit"))
    w = RobotWalker(g.plant)
    plant, ctrl = MujocoPlant(w), PlanarHZDController(g.hzd)
    q0, dq0 = g.post_impact_state()
    walk(plant, ctrl, q0, dq0, 1)  # numba's cache loaded before timing
    best = {"compiled quiet ticks": math.inf, "every tick in Python (compiled law)": math.inf, "bare": math.inf}
    n_phys, status = 0, ""
    for _ in range(repeats):
        t0 = time.perf_counter()
        status = walk(plant, ctrl, q0, dq0, steps).status
        best["compiled quiet ticks"] = min(best["compiled quiet ticks"], time.perf_counter() - t0)
        n_phys = int(round(w.data.time / w.model.opt.timestep))
        os.environ["WALKER_MJ_NO_JIT"] = "1"
        try:
            t0 = time.perf_counter()
            walk(plant, ctrl, q0, dq0, steps)
            key = "every tick in Python (compiled law)"
            best[key] = min(best[key], time.perf_counter() - t0)
        finally:
            os.environ.pop("WALKER_MJ_NO_JIT")
        mujoco.mj_resetData(w.model, w.data)
        w.set_foot_collision(0, True)
        w.set_foot_collision(1, True)
        w.set_resting_state(q0, dq0)
        t0 = time.perf_counter()
        mujoco.mj_step(w.model, w.data, n_phys)
        best["bare"] = min(best["bare"], time.perf_counter() - t0)
    print(f"the one loop in this process, {steps} steps ({status}, {n_phys} physics steps), best of {repeats}:")
    print(f"  {'bare mj_step over the same physics steps':>55}: {best['bare']:7.3f} s")
    for kind in list(best)[:2]:
        print(f"  {kind:>55}: {best[kind]:7.3f} s; ratio bare / loop {best['bare'] / best[kind]:.2f}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=5)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--cli-steps", type=int, default=20, help="extra walking steps of the command-line section")
    args = ap.parse_args()
    if args.steps < 1 or args.repeats < 1 or args.cli_steps < 1:
        print("error: --steps, --repeats and --cli-steps must be positive", file=sys.stderr)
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
    cli_section(args.cli_steps, args.repeats)
    in_process_section(args.cli_steps, args.repeats)
    print(f"load average at the end: {os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
