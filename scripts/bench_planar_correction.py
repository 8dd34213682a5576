"""RABBIT's MuJoCo walk with and without the impact-aware correction, side by side in one process.

    .venv/bin/python scripts/bench_planar_correction.py [--steps N] [--repeats R] [--phase S_C]

From the designed post-impact state with the joint rates perturbed by (0.5, -0.5, 0.375, -0.375) rad/s (the start of
tests/test_planar_correction.py), N steps of the one walking loop (MuJoCo engine, default settings) under
:class:`~walker_mj.control.planar.PlanarHZDController`: plain; corrected (s_c = S_C) on the compiled ticks; corrected
with every tick in Python (``WALKER_MJ_NO_JIT``: the same compiled law, the loop in Python).  Alternated, best of R
wall times each (the first walk of each, compiling or loading numba's cache, is not timed), with the ratios, the
first step's post-impact peak motor torque (start to s = 0.2) of each, the CPU, the load and the versions.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import mujoco
import numpy as np

from walker_mj import engines
from walker_mj.control.planar import PlanarHZDController
from walker_mj.gait.library import resolve_gait
from walker_mj.robot import load_robot
from walker_mj.util.machine import cpu_model


def _peak(run, T) -> float:
    tau = np.abs(run.traj["u"] @ T.T).max(axis=1)
    first = (run.traj["stance"] == run.traj["stance"][0]) & (run.traj["s"] < 0.2)
    return float(tau[first].max())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=6)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--phase", type=float, default=0.2)
    a = ap.parse_args()
    g = resolve_gait(load_robot("rabbit"))
    q0, dq0 = g.post_impact_state()
    start = (q0, dq0 + 0.5 * np.array([0.0, 1.0, -1.0, 0.75, -0.75]))
    T = np.linalg.inv(g.hzd.model.B_motor[1:])
    run = engines.get("mujoco").run
    cases = {"plain (compiled ticks)": (None, False), "corrected, compiled ticks": (a.phase, False)}
    cases["corrected, Python ticks"] = (a.phase, True)
    best, peaks, status = {k: float("inf") for k in cases}, {}, {}
    for r in range(a.repeats + 1):
        for name, (sc, python) in cases.items():
            if python:
                os.environ["WALKER_MJ_NO_JIT"] = "1"
            else:
                os.environ.pop("WALKER_MJ_NO_JIT", None)
            t = time.perf_counter()
            w = run(g, a.steps, gains=None, controller=PlanarHZDController(g.hzd, correction_phase=sc), start=start)
            dt = time.perf_counter() - t
            if r:
                best[name] = min(best[name], dt)
            peaks[name], status[name] = _peak(w, T), f"{w.status} ({len(w.steps)} steps)"
    os.environ.pop("WALKER_MJ_NO_JIT", None)
    base = best["plain (compiled ticks)"]
    print(f"RABBIT, MuJoCo default settings, {a.steps} steps from the perturbed start, s_c = {a.phase:g}")
    for name in cases:
        print(
            f"  {name:28s} {1e3 * best[name]:8.1f} ms  x{best[name] / base:5.2f} of plain   "
            f"post-impact peak {peaks[name]:6.2f} N m   {status[name]}"
        )
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(
        f"CPU: {cpu_model()}, {os.cpu_count()} cores, load {load:.1f}; mujoco {mujoco.__version__}, "
        f"python {platform.python_version()}, best of {a.repeats}"
    )


if __name__ == "__main__":
    main()
