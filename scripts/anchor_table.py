#!/usr/bin/env python
"""The anchor table, like for like: this project's optima against the public fmincon anchors.

Both anchors (public three-link fmincon designs, periodic only to 1e-2, no
clearance or friction constraints) actuate the two hip motors, so the problems
here bound and cost the motor torques (tau_stance = -(u2 + u3), tau_swing = u2):

* A: average speed >= 0.5 m/s, both motor torques <= 40 N m (anchor cost 296.0; the generic problem states the
  speed exactly: here at 0.5 m/s);
* B: average speed = 1.0 m/s, both motor torques <= 37 N m (anchor cost 423.3).

The anchor costs are the anchors' own gaits evaluated by this project's model and
accurate quadrature (issue 12; their stated 308.9 and 428.8 come from a left
Riemann sum of ode45 output at RelTol 1e-3).  Every row meets every constraint
(friction mu = 0.6, exact periodicity, the clearance named), with the peak motor
torque printed.  The designs are the generic design of the seed's walker
(:func:`walker_mj.gait.library.design_seed_walker`, the seed's constraint set).  ``--seed-basis`` adds the same problems with bound and cost in
the seed's (u2, u3), and their optima's motor figures, for comparison.

    .venv/bin/python scripts/anchor_table.py [--degrees 4 8 10] [--seed-basis] [--json out/anchor_table.json]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ANCHORS = {
    "A": {"speed": 0.5, "torque_limit": 40.0, "anchor_cost": 296.0, "stated": 308.9},
    "B": {"speed": 1.0, "torque_limit": 37.0, "anchor_cost": 423.3, "stated": 428.8},
}
CLEARANCES = (0.0, 0.02, 0.05)


def main() -> int:
    import dataclasses

    from walker_mj.gait.library import SEED_PROBLEM, as_three_link_gait, design_seed_walker
    from walker_mj.params import WalkerParams
    from walker_mj.util.atomic import atomic_write_json

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--degrees", type=int, nargs="+", default=[4, 8, 10])
    ap.add_argument("--seed-basis", action="store_true", help="also the seed-basis problems")
    ap.add_argument("--anchors", nargs="+", default=list(ANCHORS), choices=list(ANCHORS))
    ap.add_argument("--clearances", type=float, nargs="+", default=list(CLEARANCES), help="peak clearances [m]")
    ap.add_argument("--json", default=None, help="write the rows as JSON here")
    args = ap.parse_args()
    bases = ("motor", "seed") if args.seed_basis else ("motor",)
    rows = []
    print(
        f"{'anchor':<6} {'basis':<5} {'M':>2} {'clear':>5} {'ok':>3} {'cost_motor':>10} {'cost_seed':>9} "
        f"{'peak_motor':>10} {'peak_seed':>9} {'speed':>6} {'time[s]':>7}",
        flush=True,
    )
    for key in args.anchors:
        a = ANCHORS[key]
        for basis in bases:
            for M in args.degrees:
                for clr in args.clearances:
                    problem = dataclasses.replace(
                        SEED_PROBLEM, degree=M, clearance=clr, torque_basis=basis, torque_max=a["torque_limit"],
                        speed=a["speed"], mu=0.6, touchdown_vx_max=None, touchdown_vy_max=None,
                    )  # fmt: skip
                    t0 = time.perf_counter()
                    r = design_seed_walker(problem=problem)
                    m = as_three_link_gait(r["model"], problem, r["x"], WalkerParams(), "anchor", {}).metrics
                    row = {
                        "anchor": key,
                        "basis": basis,
                        "degree": M,
                        "clearance": clr,
                        "success": r["ok"],
                        "message": str(r["result"].message),
                        "seconds": time.perf_counter() - t0,
                        **{
                            k: float(m[k])
                            for k in ("cost_motor", "cost_seed", "max_torque_motor", "max_torque_seed", "speed")
                        },
                    }
                    rows.append(row)
                    print(
                        f"{key:<6} {basis:<5} {M:>2} {clr:>5.2f} {'yes' if r['ok'] else 'NO':>3} "
                        f"{row['cost_motor']:>10.1f} {row['cost_seed']:>9.1f} {row['max_torque_motor']:>10.2f} "
                        f"{row['max_torque_seed']:>9.2f} {row['speed']:>6.3f} {row['seconds']:>7.1f}",
                        flush=True,
                    )
                    if args.json:
                        atomic_write_json(Path(args.json), {"anchors": ANCHORS, "rows": rows}, force=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
