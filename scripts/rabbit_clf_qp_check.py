"""RABBIT's committed gait under the RES-CLF QP with motor boxes above and below the design peak, in the ideal engine.

    .venv/bin/python scripts/rabbit_clf_qp_check.py [--steps N] [--limits L1,L2,...]

For each box L (and no box) and two starts (the designed post-impact state, and that state with dq
perturbed by 0.2 rad/s rms), walks N steps under the CLF-QP and under feedback linearisation (kp 400,
kd 40) and prints: status, steps, the largest |period| and |dq-| difference from feedback
linearisation's walk, the QP's ticks (with a motor bound active, with the CLF condition relaxed), the
largest relaxation and the largest |tau| it applied.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from walker_mj.control.planar_clf_qp import PlanarCLFQP
from walker_mj.gait.planar_gaitfile import GAIT_DIR, load_planar_gait
from walker_mj.gait.planar_hzd import PlanarZeroDynamics
from walker_mj.sim.planar_ideal import simulate_planar


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--limits", default="none,100,24,20,15")
    args = ap.parse_args()
    try:
        limits = [None if v == "none" else float(v) for v in args.limits.split(",")]
    except ValueError:
        print(f"error: --limits must be numbers or 'none', comma-separated, got {args.limits!r}", file=sys.stderr)
        return 2
    if args.steps < 1:
        print("error: --steps must be positive", file=sys.stderr)
        return 2
    hzd, _, doc = load_planar_gait(GAIT_DIR / "rabbit_frost.json")
    zd = PlanarZeroDynamics.build(hzd, 401)
    q0, dq0, _ = hzd.model.impact(zd.q[-1], zd.orbit()["dq"][-1])
    starts = {"fixed point": dq0, "dq perturbed": dq0 + 0.2 * np.random.default_rng(0).standard_normal(dq0.size)}
    print(f"design peak |tau| {doc['metrics']['peak_torque']:.2f} N m; {args.steps} steps")
    for L in limits:
        for name, d0 in starts.items():
            ctrl = PlanarCLFQP(hzd, torque_limit=L)
            t0 = time.perf_counter()
            walk = simulate_planar(hzd, q0, d0, steps=args.steps, controller=ctrl)
            wall = time.perf_counter() - t0
            fl = simulate_planar(hzd, q0, d0, steps=args.steps)
            k = min(len(walk.periods), len(fl.periods))
            dT = np.abs(np.array(walk.periods[:k]) - fl.periods[:k]).max() if k else float("nan")
            ddq = np.abs(np.array(walk.dq_minus[:k]) - fl.dq_minus[:k]).max() if k else float("nan")
            print(
                f"box {'none' if L is None else f'{L:g} N m':>8}, {name:>12}: {walk.status}, {len(walk.periods)} steps; "
                f"vs FL: periods {dT:.1e} s, dq- {ddq:.1e} rad/s; ticks {ctrl.ticks} (bound active "
                f"{ctrl.saturated_ticks}, relaxed {ctrl.relaxed_ticks}, delta max {ctrl.delta_max:.3g}); "
                f"|tau| max {ctrl.tau_peak:.6f} N m (FL {fl.peak_torque:.2f}); {wall:.1f} s wall"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
