#!/usr/bin/env python
"""Throughput of the sweep runner: twenty-step MuJoCo walks per second with 1 and with 2 jobs.

Each run is one full controller-in-the-loop walk of the default gait (20 steps,
no trajectory recording, as in the sweeps), executed through
:func:`walker_mj.runner.tasks.run_tasks`.  Prints runs/s for each job count,
the speed-up, and the projected time of 1000 runs (goal: <= 5 minutes on the
2-core machine).

    .venv/bin/python scripts/bench_sweep.py [--runs 24] [--steps 20] [--jobs 1 2]
"""

from __future__ import annotations

import argparse
import os
import time

from walker_mj.gait.gaitfile import default_gait
from walker_mj.runner.tasks import run_tasks
from walker_mj.robust.sweeps import run_case


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=24, help="walks per job count (default 24)")
    ap.add_argument("--steps", type=int, default=20, help="steps per walk (default 20)")
    ap.add_argument("--jobs", type=int, nargs="+", default=[1, 2], help="job counts to compare (default 1 2)")
    args = ap.parse_args()
    gait = default_gait()
    # tiny, distinct plant changes so the walks are not literally identical (all still walk)
    tasks = [
        {"gait": gait, "case": {"n_steps": args.steps, "plant": {"torso.mass": 1.0 + 0.001 * (i % 5)}}}
        for i in range(args.runs)
    ]
    run_case(gait, {"n_steps": 1})  # warm-up (imports, first compile)
    rows = []
    for jobs in args.jobs:
        t0 = time.perf_counter()
        res = run_tasks(run_case, tasks, jobs=jobs, label=f"bench jobs={jobs}", progress=False)
        dt = time.perf_counter() - t0
        ok = sum(r["status"] == "ok" for r in res)
        steps = sum(r["steps"] for r in res)
        rows.append((jobs, dt, args.runs / dt, ok, steps))
    base = rows[0][2]
    load = os.getloadavg()
    print(
        f"machine: {os.cpu_count()} CPUs (shared; load average {load[0]:.1f} {load[1]:.1f} {load[2]:.1f}); "
        f"{args.runs} walks of {args.steps} steps per job count"
    )
    print(f"{'jobs':>4} {'wall[s]':>8} {'runs/s':>7} {'steps/s':>8} {'speed-up':>8} {'1000 runs[min]':>14} {'ok':>5}")
    for jobs, dt, rps, ok, steps in rows:
        print(
            f"{jobs:>4} {dt:>8.2f} {rps:>7.2f} {steps / dt:>8.1f} {rps / base:>8.2f} {1000 / rps / 60:>14.2f} "
            f"{ok:>3}/{args.runs}"
        )
    best = max(r[2] for r in rows)
    goal = 1000 / best <= 300
    print(
        f"goal 1000 x {args.steps}-step runs <= 5 min: {'met' if goal else 'NOT met'} "
        f"(best measured {1000 / best / 60:.2f} min)"
    )
    # the machine is shared: the fastest single run (best of 3) projects what 2 idle cores would give
    single = []
    for _ in range(3):
        t0 = time.perf_counter()
        run_case(gait, {"n_steps": args.steps})
        single.append(time.perf_counter() - t0)
    t1 = min(single)
    print(
        f"fastest single run {t1:.3f} s -> idle-machine projection: {1 / t1:.2f} runs/s per core, "
        f"1000 runs on 2 idle cores in {1000 * t1 / 2 / 60:.2f} min"
    )


if __name__ == "__main__":
    main()
