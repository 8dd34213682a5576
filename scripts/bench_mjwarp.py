"""MJWarp's throughput against MuJoCo C on all CPU cores, measured side by side in one run.

Usage (from the repository root, with the ``[warp]`` extra)::

    python scripts/bench_mjwarp.py --quick            # about 1-2 minutes on this 2-core CPU
    python scripts/bench_mjwarp.py --device cuda      # on a GPU machine: under 5 minutes

Prints worlds x physics steps per second of

* physics alone: the three-link walker's generated MJCF (matched contact, noslip off) from the
  default gait's post-impact state with the motors held, ``nworld`` worlds in one ``mjw.step`` (on a GPU through a captured CUDA graph) against
  ``mj_step`` of as many worlds spread over all CPU cores (one process per core);
* the closed loop: ``nworld`` walks of one step of the default gait as the worlds of one MJWarp batch
  (:mod:`walker_mj.sim.mjwarp_batch`, the one walking loop per world) against the same walks in MuJoCo C on all
  cores;

and their ratios, with the device, the CPU model and the load average.  Without a GPU it runs on the CPU and says so.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import sys
import time
from pathlib import Path


sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without installing

SETTINGS = {"noslip_iterations": 0}


def _default_gait():
    """The default gait as every engine walks it: a RobotGait on ``three_link.json`` (its generated MJCF)."""
    from walker_mj.gait.gaitfile import default_gait
    from walker_mj.gait.robot_gait import as_robot_gait

    return as_robot_gait(default_gait())


def c_model():
    from walker_mj.sim.mjwarp_batch import walker_of
    from walker_mj.sim.mjwarp_engine import settings_of

    gait = _default_gait()
    w = walker_of(gait, settings_of(SETTINGS)[0])
    q0, dq0 = gait.post_impact_state()
    w.set_resting_state(q0, dq0)
    return w


def _c_physics(args) -> float:
    """Seconds for ``worlds`` x ``steps`` mj_step in one process."""
    import mujoco

    worlds, steps = args
    w = c_model()
    datas = [mujoco.MjData(w.model) for _ in range(worlds)]
    for d in datas:
        d.qpos[:], d.qvel[:] = w.data.qpos, w.data.qvel
    t0 = time.perf_counter()
    for d in datas:
        mujoco.mj_step(w.model, d, steps)
    return time.perf_counter() - t0


def _c_walk(n: int) -> float:
    import walker_mj

    t0 = time.perf_counter()
    for _ in range(n):
        walker_mj.simulate("default", engine="mujoco", steps=1, settings=SETTINGS)
    return time.perf_counter() - t0


def c_rate(worlds: int, steps: int, cores: int) -> float:
    """MuJoCo C's worlds x steps per second over ``cores`` processes."""
    share = [(worlds // cores + (i < worlds % cores), steps) for i in range(cores)]
    with mp.get_context("spawn").Pool(cores) as pool:
        pool.map(_c_physics, [(1, 10)] * cores)  # start-up and model compile outside the timing
        t0 = time.perf_counter()
        pool.map(_c_physics, share)
        wall = time.perf_counter() - t0
    return worlds * steps / wall


def warp_rate(nworld: int, steps: int, dev: str) -> float:
    """MJWarp's worlds x steps per second: ``nworld`` worlds, ``steps`` mjw.step (a CUDA graph on a GPU)."""
    from walker_mj.sim.mjwarp_world import Worlds

    w = c_model()
    worlds = Worlds(w.model, nworld, dev)
    for i in range(nworld):
        worlds.reset(i, w.data.qpos, w.data.qvel)
    worlds.sync()  # the states written on the host go to the device
    wp, mjw = worlds.wp, worlds.mjw
    with wp.ScopedDevice(dev):
        for _ in range(3):  # compile, load, warm up
            mjw.step(worlds.m, worlds.d)
        wp.synchronize()
        if dev.startswith("cuda"):
            with wp.ScopedCapture() as cap:
                mjw.step(worlds.m, worlds.d)
            t0 = time.perf_counter()
            for _ in range(steps):
                wp.capture_launch(cap.graph)
        else:
            t0 = time.perf_counter()
            for _ in range(steps):
                mjw.step(worlds.m, worlds.d)
        wp.synchronize()
    return nworld * steps / (time.perf_counter() - t0)


def warp_walk(nworld: int) -> float:
    """Seconds for ``nworld`` one-step walks of the default gait as the worlds of one MJWarp batch."""
    from walker_mj.sim.mjwarp_engine import run_many, settings_of

    gait = _default_gait()
    st = settings_of(SETTINGS)[0]
    t0 = time.perf_counter()
    runs = run_many(gait, 1, [st] * nworld)
    wall = time.perf_counter() - t0
    bad = [r.status for r in runs if r.n_steps != 1]
    if bad:
        print(f"  (warning: {len(bad)} walk(s) did not finish their step: {bad[:3]})")
    return wall


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small sizes (this CPU: about 1-2 minutes)")
    ap.add_argument("--device", default=None, help="Warp device: cpu or cuda (default: Warp's default)")
    ap.add_argument("--no-loop", action="store_true", help="physics alone (skip the closed-loop walks)")
    args = ap.parse_args(argv)
    from walker_mj.provenance import stamp
    from walker_mj.sim import mjwarp_world
    from walker_mj.exceptions import WalkerError

    try:
        mjwarp_world.set_device(args.device)
        dev = mjwarp_world.device()
    except WalkerError as exc:
        print(f"bench_mjwarp: error: {exc}", file=sys.stderr)
        return 2
    gpu = dev.startswith("cuda")
    cores = os.cpu_count() or 1
    st = stamp()
    print(f"device: {dev}{'' if gpu else ' (no GPU here: MJWarp runs on the CPU)'}; CPU: {st['cpu']}, {cores} cores")
    print(f"load average at start: {os.getloadavg()[0]:.2f}; {mjwarp_world.versions()}, MuJoCo {st['mujoco']}")
    sizes = [1024, 4096, 16384] if gpu else ([1, 16, 64] if args.quick else [1, 16, 64, 256])
    steps = (200 if args.quick else 1000) if gpu else (50 if args.quick else 200)
    c_work = 4e5 if args.quick else 2e6  # MuJoCo C's worlds x steps per measurement (about 1 s per core or more)
    print("\nphysics alone (worlds x steps per second)")
    print(f"{'nworld':>7} {'MJWarp':>12} {'MuJoCo C':>12} {'ratio':>8}")
    for n in sizes:
        rw = warp_rate(n, steps, dev)
        worlds = max(n, cores)
        rc = c_rate(worlds, max(100, int(c_work // worlds)), cores)
        print(f"{n:>7} {rw:>12.4g} {rc:>12.4g} {rw / rc:>8.3g}", flush=True)
    if not args.no_loop:
        n = 4 if args.quick else 16
        if gpu:
            n = 256
        print(f"\nclosed loop: {n} one-step walks of the default gait (the one walking loop per world)")
        tw = warp_walk(n)
        with mp.get_context("spawn").Pool(cores) as pool:
            t0 = time.perf_counter()
            pool.map(_c_walk, [n // cores + (i < n % cores) for i in range(cores)])
            tc = time.perf_counter() - t0
        print(f"MJWarp batch {tw:.1f} s, MuJoCo C on {cores} cores {tc:.1f} s: MJWarp/C throughput {tc / tw:.3g}")
    print(f"load average at end: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
