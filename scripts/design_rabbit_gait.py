"""Design RABBIT's gait at FROST's problem, with and without the rotor inertia, and write the gait files.

    .venv/bin/python scripts/design_rabbit_gait.py [--out DIR]

Prints each design's wall time (both SLSQP stages) and metrics, checked on a 201-point grid without
the design's margins.
"""

from __future__ import annotations

import argparse
import dataclasses
import platform
import sys
from pathlib import Path

import numpy as np
import scipy

from walker_mj.gait.planar_gaitfile import GAIT_DIR, save_planar_gait, without_rotors
from walker_mj.gait.planar_optimize import GaitProblem, evaluate, optimize_gait
from walker_mj.model.planar import PlanarModel
from walker_mj.robot import load_robot


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=GAIT_DIR)
    args = ap.parse_args()
    names = ("rabbit_frost.json", "rabbit_frost_no_rotor.json")
    existing = [str(args.out / name) for name in names if (args.out / name).exists()]
    if existing:
        print(f"error: {', '.join(existing)} exist; remove them or pass --out DIR", file=sys.stderr)
        return 2
    if not args.out.is_dir():
        print(f"error: --out {args.out} is not a folder", file=sys.stderr)
        return 2
    problem = GaitProblem()
    robot = load_robot("rabbit")
    print(
        f"python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}, {platform.processor() or platform.machine()}"
    )
    for rotors, name in zip((True, False), names):
        model = PlanarModel(robot if rotors else without_rotors(robot))
        # SLSQP from the symmetric guess converges without the margins; the margins are a refinement from there
        r0 = optimize_gait(model, dataclasses.replace(problem, margin=0.0))
        r = optimize_gait(model, problem, x0=r0["x"])
        r["wall_s"] += r0["wall_s"]
        r["result"].nit += r0["result"].nit
        fine = evaluate(model, GaitProblem(n_grid=201, margin=0.0), r["x"])
        ok = r["result"].success and r["max_eq"] < 1e-8 and r["min_ineq"] > -1e-8
        print(f"rotors={rotors}: {r['result'].message} ({r['result'].nit} iterations, {r['wall_s']:.1f} s wall)")
        print(
            f"  design grid: max |eq| {r['max_eq']:.1e}, min ineq {r['min_ineq']:.1e}; "
            f"201-point grid: max |eq| {np.abs(fine['eq']).max():.1e}, min ineq {fine['ineq'].min():.1e}"
        )
        for k, v in fine["metrics"].items():
            print(f"  {k}: {v:.6g}")
        if not ok:
            print(f"error: the design with rotors={rotors} did not converge; no file written", file=sys.stderr)
            return 1
        save_planar_gait(
            args.out / name,
            robot,
            rotors,
            problem,
            r["x"],
            fine["metrics"],
            {
                "design": {
                    "iterations": int(r["result"].nit),
                    "wall_s": round(r["wall_s"], 1),
                    "method": "scipy SLSQP, exact complex-step Jacobians",
                }
            },
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
