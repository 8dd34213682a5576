"""How far a MuJoCo walk's 10-step mean moves when its start moves by round-off: the closed-loop claims' tolerance.

Walks each gait ``--repeat`` times at the matched contact from its post-impact state with the joint rates
scaled by (1 + k eps), k = 0 .. repeat-1, and prints, per gait, the spread (max - min) and the standard
deviation of the steady period and dq1- errors (mean of the last 10 of ``--steps`` steps, against the same
orbit (its zero dynamics' fixed point) the validation claims use).  A spread here is what the same engine, the same code and the
same CPU give for starts that differ at the 1e-12 level, the size of the differences another CPU, BLAS or
an equivalent rewrite makes.  Usage::

    python scripts/walk_wander.py [--repeat 6] [--eps 1e-12] [--steps 40] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from walker_mj.control import controller_for
from walker_mj.gait.gaitfile import Gait, default_gait
from walker_mj.gait.robot_gait import as_robot_gait
from walker_mj.provenance import stamp
from walker_mj.sim.mujoco_robot import RobotWalker
from walker_mj.sim.mujoco_settings import resolve
from walker_mj.sim.mujoco_sim import MujocoOptions, run_mujoco
from walker_mj.validate.measures import ARC_GAITS


def walks(gait: Gait, repeat: int, eps: float, steps: int) -> dict:
    """Period and dq1- errors [%] of ``repeat`` walks from starts scaled by (1 + k eps)."""
    o = as_robot_gait(gait).orbit  # the fixed point of the gait's zero dynamics on the generic model
    T0, d0 = float(o["period"]), float(o["dq"][-1][0])
    q0, dq0 = gait.post_impact_state()
    g = as_robot_gait(gait)  # the description's MJCF, the generic HZD law at the seed's gains
    rows = []
    for k in range(repeat):
        walker = RobotWalker(g.plant, resolve(params=gait.params))
        ctrl = controller_for(g, g.default_gains)
        run = run_mujoco(walker, ctrl, q0, np.asarray(dq0) * (1.0 + k * eps), steps, MujocoOptions(record_traj=False))
        T, d = run.column("period")[-10:], run.column("dq1_minus")[-10:]
        rows.append(
            {
                "status": run.status,
                "period": 100 * (T.mean() - T0) / T0,
                "dq1": 100 * (d.mean() - d0) / abs(d0),
            }
        )
    out = {"walks": rows}
    for key in ("period", "dq1"):
        v = np.array([r[key] for r in rows])
        out[key] = {"spread": float(v.max() - v.min()), "std": float(v.std(ddof=1)), "mean": float(v.mean())}
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=6)
    p.add_argument("--eps", type=float, default=1e-12)
    p.add_argument("--steps", type=int, default=40)
    p.add_argument("--json", default=None)
    args = p.parse_args(argv)
    gaits = {"default": default_gait()} | {
        f"arc {mm} mm": Gait.load(ARC_GAITS / f"rho_{mm}mm.json") for mm in (1, 20, 50)
    }
    t0 = time.perf_counter()
    res = {name: walks(g, args.repeat, args.eps, args.steps) for name, g in gaits.items()}
    print(f"{'gait':>10} {'period spread':>14} {'std':>6} {'dq1- spread':>12} {'std':>6}  (points of %)")
    for name, r in res.items():
        print(
            f"{name:>10} {r['period']['spread']:14.3f} {r['period']['std']:6.3f} {r['dq1']['spread']:12.3f} "
            f"{r['dq1']['std']:6.3f}"
        )
    print(f"{args.repeat} walks per gait, eps {args.eps:g}, {args.steps} steps; {time.perf_counter() - t0:.0f} s")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"args": vars(args), "results": res, "provenance": stamp()}, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
