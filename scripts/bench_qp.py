#!/usr/bin/env python3
"""Per-tick cost of the CLF-QP's solve: the exact solver against QP libraries, side by side, one run.

The problems are the controller's own, at the states of a MuJoCo walk of the default gait under
1.5x the design peak with a 12 N s forward push at mid-stance of step 2 (so the motor box binds
at some ticks), every ``--every``-th control tick.  Each candidate solves every problem (the
3-variable QP in (mu, delta)); the table gives microseconds per solve (best of ``--repeat``)
and the largest difference from the exact solver's mu [rad/s^2] (relative to 1 + |mu|).
Candidates: the exact solver in plain Python (compiled, it runs inside the law: the law's
per-tick cost is timed beside feedback linearisation's); quadprog directly;
qpsolvers over each installed backend (osqp, proxqp, daqp, quadprog).  Not a test: timings
depend on the machine and its load.

Usage: .venv/bin/python scripts/bench_qp.py [--every 5] [--repeat 3]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without installing


def problems(every: int) -> tuple[list[tuple], list[tuple], object, float]:
    """(problems, states, controller, seconds per Python problem build): the CLF-QP problems
    (r, g, h, p, box, planes) at the ticks of a pushed MuJoCo walk, and those states."""
    import numpy as np

    import walker_mj
    from walker_mj.robust.sweeps import PUSH_STEP, setup_case
    from walker_mj.sim.mujoco_sim import run_mujoco

    gait = walker_mj.load_gait("default")
    case = {
        "controller": "clf-qp",
        "torque_limit": 58.215,
        "n_steps": 6,
        "push": {"step": PUSH_STEP, "phase": 0.5, "impulse": 12.0},
    }
    walker, opt, ctrl, hooks = setup_case(gait, case)
    opt.record_traj = True
    run = run_mujoco(walker, ctrl, *gait.post_impact_state(), 6, opt, **hooks)
    states = [(*map(float, qi), *map(float, dqi)) for qi, dqi in zip(run.traj["q"][::every], run.traj["dq"][::every])]
    out = []
    t0 = time.perf_counter()
    for x in states:
        u0, u1, i00, i01, i10, i11, r0, r1, g0, g1, h, box, planes = ctrl.problem(*x)
        out.append(((r0, r1), (g0, g1), h, ctrl.penalty, box, planes))
    build = (time.perf_counter() - t0) / len(states)
    del np
    return out, states, ctrl, build


def dense(prob) -> tuple:
    """The problem as min 1/2 x^T P x + c^T x s.t. G x <= b in x = (mu0, mu1, delta)."""
    import numpy as np

    (r0, r1), (g0, g1), h, p, box, planes = prob
    P = np.diag([2.0, 2.0, 2.0 * p])
    c = np.array([-2.0 * r0, -2.0 * r1, 0.0])
    rows, rhs = [[g0, g1, -1.0]], [h]
    n = len(box)
    for i in range(n):  # the box's edges as half-planes (the polygon's inside on the left or right)
        (x0, y0, _), (x1, y1, _) = box[i], box[(i + 1) % n]
        a0, a1 = y1 - y0, -(x1 - x0)
        xc, yc = box[(i + 2) % n][:2]
        s = 1.0 if a0 * (xc - x0) + a1 * (yc - y0) <= 0 else -1.0
        rows.append([s * a0, s * a1, 0.0])
        rhs.append(s * (a0 * x0 + a1 * y0))
    for a0, a1, b, _ in planes:
        rows.append([a0, a1, 0.0])
        rhs.append(b)
    return P, c, np.array(rows), np.array(rhs)


def candidates() -> dict:
    """name -> solve(prob) returning (mu0, mu1)."""
    from walker_mj.control import qp

    out = {
        "exact (Python)": lambda pr, d: qp.solve(pr[0][0], pr[0][1], pr[1][0], pr[1][1], pr[2], pr[3], pr[4], pr[5])[:2]
    }
    try:
        import quadprog

        out["quadprog (direct)"] = lambda pr, d: tuple(quadprog.solve_qp(d[0], -d[1], -d[2].T, -d[3], 0)[0][:2])
    except ImportError:
        pass
    try:
        import qpsolvers

        for s in ("osqp", "proxqp", "daqp", "quadprog"):
            if s in qpsolvers.available_solvers:
                kw = {"eps_abs": 1e-9, "eps_rel": 1e-9} if s in ("osqp", "proxqp") else {}
                out[f"qpsolvers/{s}"] = (
                    lambda s, kw: lambda pr, d: tuple(qpsolvers.solve_qp(d[0], d[1], d[2], d[3], solver=s, **kw)[:2])
                )(s, kw)
    except ImportError:
        pass
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--every", type=int, default=5, help="take every n-th control tick (default 5)")
    parser.add_argument("--repeat", type=int, default=3, help="repetitions, best taken (default 3)")
    args = parser.parse_args(argv)
    if args.every < 1 or args.repeat < 1:
        print("bench_qp: --every and --repeat must be >= 1", file=sys.stderr)
        return 2
    import warnings

    import walker_mj

    warnings.simplefilter("ignore")  # qpsolvers' dense-to-sparse conversion notes for osqp
    probs, states, ctrl, build = problems(args.every)
    mats = [dense(p) for p in probs]
    cands = candidates()
    exact = [cands["exact (Python)"](p, d) for p, d in zip(probs, mats)]
    fl = walker_mj.load_gait("default").controller(torque_limit=ctrl.torque_limit).scalar()
    print(f"{len(probs)} problems from a pushed MuJoCo walk (default gait, {ctrl.torque_limit:g} N m limit)")
    print("whole control law per tick (numba where installed):")
    for name, law in (("fl (FastHZD, clipped)", fl), ("clf-qp (problem + exact solve)", ctrl.law)):
        best = float("inf")
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            for x in states:
                law(*x)
            best = min(best, time.perf_counter() - t0)
        print(f"  {name:<32s} {1e6 * best / len(states):8.1f} us/tick")
    print(f"the problem built in plain Python: {1e6 * build:.1f} us/tick; the solve alone:")
    print(f"{'solver':<22s} {'us/solve':>10s} {'max |mu - exact| / (1 + |mu|)':>32s}")
    for name, fn in cands.items():
        best = float("inf")
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            sol = [fn(p, d) for p, d in zip(probs, mats)]
            best = min(best, time.perf_counter() - t0)
        err = max(
            max(abs(a - b) for a, b in zip(s, e)) / (1.0 + max(abs(e[0]), abs(e[1])))
            if s[0] is not None
            else float("inf")
            for s, e in zip(sol, exact)
        )
        print(f"{name:<22s} {1e6 * best / len(probs):10.1f} {err:32.2e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
