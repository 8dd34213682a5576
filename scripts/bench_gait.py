#!/usr/bin/env python
"""Benchmark the gait design: one candidate evaluation [ms] and full optimisations from f0 [s].

Runs on one core (BLAS threads pinned to 1).  Prints:

* the time of one evaluation of a candidate (closed-form fixed point, every
  constraint and the cost), median of many;
* for a set of design problems, the time of a full optimisation from the seed's
  f0 (section IV.A.4.d), its iterations, evaluations, cost and whether every
  constraint holds -- including the anchor problems (cost 308.9 at >= 0.5 m/s with
  |u| <= 40 N m, 428.8 at 1.0 m/s with |u| <= 37 N m, public fmincon designs with
  periodicity to 1e-2 and no clearance or friction constraints).

Usage: .venv/bin/python scripts/bench_gait.py [--quick]
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402


def main() -> int:
    from walker_mj.gait.constraints import DesignSettings
    from walker_mj.gait.library import ROBUST_SETTINGS
    from walker_mj.gait.optimize import GaitProblem, optimize_gait, seed_start

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="only the evaluation time and the default problems")
    ap.add_argument("--repeat", type=int, default=3, help="repetitions of the headline optimisations (default 3)")
    args = ap.parse_args()

    # one evaluation
    for M in (4, 8):
        prob = GaitProblem(settings=DesignSettings(degree=M, torque_limit=40.0, speed=0.6))
        x = seed_start(prob.model, M)
        prob.vector(x)
        times = []
        for k in range(400):
            x[1] += 1e-9  # defeat the cache
            t = time.perf_counter()
            prob.vector(x)
            times.append(time.perf_counter() - t)
        print(f"one evaluation (degree {M}, {prob.settings.grid}-point grid, fixed point + all constraints + cost): "
              f"median {1e3 * np.median(times):.3f} ms, 95th percentile {1e3 * np.percentile(times, 95):.3f} ms")

    problems = [
        ("CLI default (M=8, 5 cm clearance, mu 0.6)", DesignSettings(degree=8)),
        ("shipped default gait (robust, 0.6 m/s)", dataclasses.replace(ROBUST_SETTINGS, speed=0.6)),
    ]
    if not args.quick:
        for M in (4, 6, 8, 10):
            for clr in (0.0, 0.02, 0.05):
                problems.append((f"anchor A: v>=0.5, |u|<=40, M={M}, clearance {clr:.2f}",
                                 DesignSettings(degree=M, speed_min=0.5, torque_limit=40.0, clearance=clr)))
                problems.append((f"anchor B: v=1.0, |u|<=37, M={M}, clearance {clr:.2f}",
                                 DesignSettings(degree=M, speed=1.0, torque_limit=37.0, clearance=clr)))
    # headline: the full optimisation from f0, repeated (the machine may be shared: report min and median)
    for name, st in problems[:2]:
        ts = []
        for _ in range(args.repeat):
            res = optimize_gait(settings=st)
            ts.append(res.seconds)
        print(f"full optimisation from f0, {name}: min {min(ts):.2f} s, median {np.median(ts):.2f} s over "
              f"{args.repeat} runs ({'all constraints met' if res.success else 'FAILED'}, cost "
              f"{res.gait.metrics['cost']:.1f})")

    print(f"\n{'problem':<52} {'ok':>3} {'time[s]':>8} {'iter':>5} {'evals':>6} {'cost':>9} {'speed':>6} "
          f"{'|u|max':>7}")
    for name, st in problems:
        res = optimize_gait(settings=st)
        m = res.gait.metrics
        print(f"{name:<52} {'yes' if res.success else 'NO':>3} {res.seconds:8.2f} {res.n_iter:5d} {res.n_eval:6d} "
              f"{m['cost']:9.1f} {m['speed']:6.3f} {m['max_torque']:7.1f}", flush=True)
        if not res.success:
            print(f"    ({res.message[:110]})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
