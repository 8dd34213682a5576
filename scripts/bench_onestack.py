#!/usr/bin/env python3
"""The seed's walker through the generic stack against its closed form, side by side in one run (issue 30; the
design's wall time against another checkout: ``scripts/bench_optimize.py``).

Ideal engine per step: the default gait walked by the closed-form engine (compiled kernel, sim/kernel.py)
and, packed as a generic gait (:mod:`walker_mj.gait.planar_seed`), by the generic engine (compiled phase,
sim/planar_compiled.py), at matched settings (the seed's gains, rtol = atol = 1e-9) and through
``walker_mj.simulate`` at each engine's own defaults (not matched: the generic engine's gains are 400/40, its
tolerance 1e-10); start-up taken out ((t(1 + steps) - t(1)) / steps), best of ``--repeat`` taken round-robin;
the period and dq1- of the last step of each.

Prints the provenance (versions, CPU) and the load average.  Usage:
    .venv/bin/python scripts/bench_onestack.py [--steps 20] [--repeat 3]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without installing


import walker_mj  # noqa: E402
from walker_mj.control.gains import DEFAULT_GAINS  # noqa: E402
from walker_mj.gait.gaitfile import default_gait  # noqa: E402
from walker_mj.gait.planar_seed import seed_gait_doc  # noqa: E402
from walker_mj.gait.robot_gait import robot_gait  # noqa: E402
from walker_mj.provenance import made_with  # noqa: E402
from walker_mj.robot import load_robot  # noqa: E402
from walker_mj.sim.ideal import simulate_ideal  # noqa: E402
from walker_mj.sim.planar_ideal import simulate_planar  # noqa: E402

MATCHED_TOL = 1e-9
"""rtol = atol of both ideal engines at matched settings (the closed-form engine's defaults)."""

THREE_LINK_JSON = Path(walker_mj.__file__).parent / "data" / "robots" / "three_link.json"


def _timed(fn, repeat: int) -> float:
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _engine_runs(g, rg) -> dict:
    """name -> (steps -> (status, last period [s], last dq1- [rad/s])): the engines at matched settings (the seed's
    gains, rtol = atol = 1e-9, the closed-form engine's defaults) and through the API at each one's own defaults."""
    q, dq = rg.post_impact_state()
    q0, dq0 = g.post_impact_state()
    ctrl, kp, kd = g.controller(), DEFAULT_GAINS.kp, DEFAULT_GAINS.kd

    def closed(n):
        r = simulate_ideal(g.model(), ctrl, q0, dq0, n)
        return r.status, r.steps[-1].period, r.steps[-1].dq1_minus

    def generic(n):
        w = simulate_planar(rg.hzd, q, dq, steps=n, kp=kp, kd=kd, mu=rg.mu, rtol=MATCHED_TOL, atol=MATCHED_TOL)
        return w.status, w.periods[-1], float(w.dq_minus[-1][0])

    def api(gait):
        def run(n):
            r = walker_mj.simulate(gait, engine="ideal", steps=n)
            return r.status, r.steps[-1].period, r.steps[-1].dq1_minus

        return run

    return {
        f"closed form, sim/kernel.py (kp {kp:g}, kd {kd:g}, tol {MATCHED_TOL:g})": closed,
        f"generic, sim/planar_compiled.py (kp {kp:g}, kd {kd:g}, tol {MATCHED_TOL:g})": generic,
        "closed form through walker_mj.simulate (its defaults: kp 3200, kd 320, tol 1e-9)": api(g),
        "generic through walker_mj.simulate (its defaults: kp 400, kd 40, tol 1e-10)": api(rg),
    }


def ideal_side_by_side(steps: int, repeat: int) -> None:
    g = default_gait()
    robot = load_robot(str(THREE_LINK_JSON))
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "default_as_generic.json"
        path.write_text(json.dumps(seed_gait_doc(g, robot)))
        runs = _engine_runs(g, robot_gait(robot, path))
        for run in runs.values():  # warm up: numba's compile and the caches
            run(2)
        per_step, last = {}, {}
        for _ in range(repeat):  # round-robin: a shared machine's load falls on every run alike
            for name, run in runs.items():
                t1 = _timed(lambda: run(1), 1)
                tn = _timed(lambda: run(1 + steps), 1)
                per_step[name] = min(per_step.get(name, math.inf), (tn - t1) / steps)
        for name, run in runs.items():
            last[name] = run(steps)
    for name in runs:
        status, period, dq1 = last[name]
        print(
            f"ideal, {name}: {1e3 * per_step[name]:.2f} ms per step; status {status}, last period "
            f"{period:.12f} s, dq1- {dq1:.12f} rad/s"
        )
    names = list(runs)
    for a, b in ((names[0], names[1]), (names[2], names[3])):
        print(
            f"ideal: speed generic / closed form = {per_step[a] / per_step[b]:.2f}x (> 1: generic faster) for "
            f"'{b}' against '{a}'; period rel. diff {last[b][1] / last[a][1] - 1:+.2e}, dq1- rel. diff "
            f"{last[b][2] / last[a][2] - 1:+.2e}"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    print(made_with())
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")
    ideal_side_by_side(args.steps, args.repeat)
    print(f"load average {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
