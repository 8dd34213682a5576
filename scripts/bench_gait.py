#!/usr/bin/env python
"""Benchmark the gait design: one candidate evaluation [ms] and full optimisations from f0 [s].

Runs on one core (BLAS threads pinned to 1).  Prints:

* the time of one evaluation of a candidate (closed-form fixed point, every
  constraint and the cost), median of many;
* evaluations and time per optimisation from f0 with the tangent Jacobians
  (:mod:`walker_mj.gait.gradients`) and with forward differences, side by side;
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
        print(
            f"one evaluation (degree {M}, {prob.settings.grid}-point grid, fixed point + all constraints + cost): "
            f"median {1e3 * np.median(times):.3f} ms, 95th percentile {1e3 * np.percentile(times, 95):.3f} ms"
        )

    problems = [
        ("CLI default (M=8, 5 cm clearance, mu 0.6)", DesignSettings(degree=8)),
        ("shipped default gait (robust, 0.6 m/s)", dataclasses.replace(ROBUST_SETTINGS, speed=0.6)),
    ]
    if not args.quick:
        for M in (4, 6, 8, 10):
            for clr in (0.0, 0.02, 0.05):
                problems.append(
                    (
                        f"anchor A: v>=0.5, |u|<=40, M={M}, clearance {clr:.2f}",
                        DesignSettings(degree=M, speed_min=0.5, torque_limit=40.0, clearance=clr),
                    )
                )
                problems.append(
                    (
                        f"anchor B: v=1.0, |u|<=37, M={M}, clearance {clr:.2f}",
                        DesignSettings(degree=M, speed=1.0, torque_limit=37.0, clearance=clr),
                    )
                )
    _gradients_side_by_side(problems[:2], args.repeat)
    if args.quick:
        return 0
    # headline: the full optimisation from f0, repeated (the machine may be shared: report min and median)
    for name, st in problems[:2]:
        ts = []
        for _ in range(args.repeat):
            res = optimize_gait(settings=st)
            ts.append(res.seconds)
        print(
            f"full optimisation from f0, {name}: min {min(ts):.2f} s, median {np.median(ts):.2f} s over "
            f"{args.repeat} runs ({'all constraints met' if res.success else 'FAILED'}, cost "
            f"{res.gait.metrics['cost']:.1f})"
        )

    print(f"\n{'problem':<52} {'ok':>3} {'time[s]':>8} {'iter':>5} {'evals':>6} {'cost':>9} {'speed':>6} {'|u|max':>7}")
    for name, st in problems:
        res = optimize_gait(settings=st)
        m = res.gait.metrics
        print(
            f"{name:<52} {'yes' if res.success else 'NO':>3} {res.seconds:8.2f} {res.n_iter:5d} {res.n_eval:6d} "
            f"{m['cost']:9.1f} {m['speed']:6.3f} {m['max_torque']:7.1f}",
            flush=True,
        )
        if not res.success:
            print(f"    ({res.message[:110]})")
    return 0


def _gradients_side_by_side(problems, repeat: int) -> None:
    """Evaluations and time per optimisation from f0, tangent Jacobians vs forward differences, same run.

    Evaluations are counted over every problem an optimisation builds (the degree homotopy included);
    "tangent passes" are the forward-mode Jacobian passes (walker_mj.gait.gradients)."""
    from walker_mj.gait.optimize import GaitProblem, optimize_gait

    made: list = []
    init = GaitProblem.__init__

    def counting_init(self, *a, **k):
        init(self, *a, **k)
        made.append(self)

    GaitProblem.__init__ = counting_init
    old = GaitProblem.gradients
    print(f"\nload average: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(
        f"{'problem':<44} {'Jacobians':>10} {'ok':>3} {'evals':>6} {'tangent':>8} {'wall[s]':>8} {'CPU[s]':>7} "
        f"{'cost':>14}"
    )
    try:
        for name, st in problems:
            res_by = {}
            for mode in ("fd", "tangent"):
                GaitProblem.gradients = mode
                best = (np.inf, np.inf, None, 0, 0)
                for _ in range(repeat):
                    made.clear()
                    t0, c0 = time.perf_counter(), time.process_time()
                    res = optimize_gait(settings=st)
                    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
                    if wall < best[0]:
                        best = (wall, cpu, res, sum(p.n_eval for p in made), sum(p.n_tangent for p in made))
                wall, cpu, res, nev, ntan = best
                res_by[mode] = (nev, wall, res.gait.metrics["cost"])
                print(
                    f"{name[:44]:<44} {mode:>10} {'yes' if res.success else 'NO':>3} {nev:6d} {ntan:8d} "
                    f"{wall:8.2f} {cpu:7.2f} {res.gait.metrics['cost']:14.8f}"
                )
            (n_fd, t_fd, c_fd), (n_t, t_t, c_t) = res_by["fd"], res_by["tangent"]
            print(
                f"{'':<44} {'ratio':>10}     {n_fd / max(n_t, 1):5.1f}x fewer evaluations, time x{t_t / t_fd:.2f}, "
                f"cost difference {abs(c_t - c_fd) / abs(c_fd):.1e} (relative)"
            )
    finally:
        GaitProblem.gradients = old
        GaitProblem.__init__ = init


if __name__ == "__main__":
    sys.exit(main())
