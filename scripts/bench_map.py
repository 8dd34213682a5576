"""Settings-map throughput on the Dask runner against the limit set by bare ``mj_step`` on the same cores.

The map side runs settings-map points (:func:`walker_mj.study.measure.measure_point`) on a
local Dask cluster of ``--jobs`` worker processes and counts, in each worker, every physics
step MuJoCo takes for a point (``mujoco.mj_step`` wrapped, plus the compiled quiet ticks' own
count, :data:`walker_mj.sim.mujoco_ticks.COUNTS`: the count costs the map side, not the limit).  The bare side runs, on the same cluster and for each point, just that many
physics steps of the same model at the same settings in one C call
(``mj_step(m, d, nstep=n)``, from the gait's initial state, controls at zero).  Both sides
alternate ``--rounds`` times (map, bare, map, bare, ...) so they see the same machine load;
the script prints points/s of each, the ratio (map / bare, the fraction of the mj_step limit
the map reaches) and the load average.  ``--threads`` adds the map on one process with
``--jobs`` threads (does MuJoCo's release of the GIL make threads enough?).

    python scripts/bench_map.py                   # 14 quick-map points, 6 steps, 2 rounds, 2 workers
    python scripts/bench_map.py --steps 12 --rounds 3 --threads
    python scripts/bench_map.py --robot rabbit    # any robot: its quick map's points
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import mujoco

from walker_mj.runner.cluster import dask_client
from walker_mj.util.machine import cpu_model
from walker_mj.runner.tasks import run_tasks
from walker_mj.study.settings_map import build_tasks, dedupe


def counted_point(**kw) -> dict:
    """One map point (:func:`measure_point`); returns the physics steps it took."""
    from walker_mj.sim import mujoco_ticks
    from walker_mj.study.measure import measure_point

    real, count = mujoco.mj_step, [0]
    kernel0 = mujoco_ticks.COUNTS["physics_steps"]  # the steps the compiled ticks take call MuJoCo's C API

    def counted(m, d, nstep=1):
        count[0] += nstep
        return real(m, d, nstep)

    mujoco.mj_step = counted
    try:
        measure_point(**kw)
    finally:
        mujoco.mj_step = real
    return {"steps": count[0] + mujoco_ticks.COUNTS["physics_steps"] - kernel0}


def bare_steps(gait_spec: str, point: dict, steps: int, robot: str, other_robot: bool) -> dict:
    """``steps`` physics steps of the point's model (the robot's generated MJCF) in one ``mj_step`` call; the call's
    time [s]."""
    from walker_mj.study import backend
    from walker_mj.study.measure import map_gait

    gait = map_gait(gait_spec, robot, other_robot)
    w = backend.robot_walker(point, gait.plant)
    w.set_resting_state(gait.q_minus, gait.dq_minus)
    t0 = time.perf_counter()
    mujoco.mj_step(w.model, w.data, int(steps))
    return {"time": time.perf_counter() - t0}


def _timed(fn, tasks, client) -> float:
    t0 = time.perf_counter()
    run_tasks(fn, tasks, scheduler=client, progress=False, label="bench")
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    ap.add_argument("--steps", type=int, default=6, help="walking steps per point (default 6)")
    ap.add_argument("--rounds", type=int, default=2, help="map/bare alternations (default 2)")
    ap.add_argument("--threads", action="store_true", help="also time the map on threads of one process")
    ap.add_argument("--robot", default="three-link", help="robot name or description file (default three-link)")
    args = ap.parse_args()
    robot = {"robot": args.robot, "other_robot": False}
    tasks, _ = dedupe(build_tasks(["default"], True, args.steps, min(2, args.steps - 1), robot=robot))
    load0 = os.getloadavg()[0]
    with dask_client(args.jobs) as client:
        counts = run_tasks(counted_point, tasks, scheduler=client, progress=False, label="bench")  # warm-up + count
        bare = [
            {"gait_spec": t["gait_spec"], "point": t["point"], "steps": c["steps"], **robot}
            for t, c in zip(tasks, counts)
        ]
        walls = {"map": [], "bare": []}
        for _ in range(args.rounds):
            walls["map"].append(_timed(counted_point, tasks, client))
            walls["bare"].append(_timed(bare_steps, bare, client))
    n, total = len(tasks), sum(c["steps"] for c in counts)
    rate = {k: n / statistics.median(v) for k, v in walls.items()}
    print(
        f"CPU: {cpu_model()}, {os.cpu_count()} cores; MuJoCo {mujoco.__version__}; load average "
        f"{load0:.1f} at start, {os.getloadavg()[0]:.1f} at end (the cores are shared)"
    )
    print(
        f"{n} quick-map points of robot {args.robot}'s default gait, {args.steps} steps each, {total} physics steps in all; "
        f"{args.jobs} Dask worker processes, {args.rounds} rounds (median)"
    )
    print(f"map  : {rate['map']:.3f} points/s   (walls {', '.join(f'{w:.1f}' for w in walls['map'])} s)")
    print(
        f"bare : {rate['bare']:.3f} points/s   (walls {', '.join(f'{w:.1f}' for w in walls['bare'])} s; "
        f"{total / statistics.median(walls['bare']):.0f} mj_step/s)"
    )
    threads = []
    print(f"ratio map / bare mj_step limit: {rate['map'] / rate['bare']:.2f}", flush=True)
    if args.threads:
        with dask_client(args.jobs, processes=False) as client:
            run_tasks(counted_point, tasks[:1], scheduler=client, progress=False, label="bench")
            threads = [_timed(counted_point, tasks, client) for _ in range(args.rounds)]
    if threads:
        print(
            f"threads ({args.jobs} in one process): {n / statistics.median(threads):.3f} points/s, "
            f"{statistics.median(walls['map']) / statistics.median(threads):.2f}x the processes' rate"
        )


if __name__ == "__main__":
    main()
