#!/usr/bin/env python
"""The impact-aware outputs (Morris-Grizzle correction) in MuJoCo, against the plain outputs.

Walks the default gait in MuJoCo with the controller in the loop (1 kHz, default
loop options) for each correction phase s_c (``none``: the plain outputs), at two
contacts:

* ``matched``: the MJCF's foot contact (solref 0.5 ms / dampratio 6, solimp
  0.99 0.999 1 mm: the contact study's match to the ideal impact);
* ``mujoco-default``: every option at MuJoCo's default (the ``mujoco-default``
  settings preset), and no scuff status: the soft contact lets the feet sink a few mm.

The robot is the default gait's description's generated MJCF, the law the generic HZD law at the seed's gains.

Per run: the peak motor torque over the steps after the first two (and the
median of the per-step peaks), against the ideal design peak; the step period and
dq1- of the last step against the designed orbit.  No torque limit.

    .venv/bin/python scripts/impact_correction_study.py [--steps 20] [--phases none 0.1 0.2 0.3 0.5] [--json F]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

CONTACTS = ("matched", "mujoco-default")


def make_walker(gait, contact: str):
    """The MuJoCo walker (the gait's description's MJCF) with the named contact preset."""
    from walker_mj.gait.robot_gait import as_robot_gait
    from walker_mj.sim.mujoco_robot import RobotWalker
    from walker_mj.sim.mujoco_settings import preset

    return RobotWalker(as_robot_gait(gait).plant, preset(contact))


def one_run(gait, contact: str, phase: float | None, steps: int) -> dict:
    """One MuJoCo walk; its torque, period and dq1- figures."""
    from walker_mj.gait.robot_gait import as_robot_gait
    from walker_mj.sim.mujoco_sim import MujocoOptions, run_mujoco
    from walker_mj.control import controller_for

    g = as_robot_gait(gait)  # the generic HZD law at the seed's gains
    ctrl = controller_for(g, g.default_gains, correction_phase=phase)
    q0, dq0 = gait.post_impact_state()
    # the soft default contact lets the stance foot sink ~5 mm: the unarmed swing foot then passes
    # mid-stance below the floor plane, so only falls end a run there (no scuff status)
    opt = MujocoOptions(record_traj=False, scuff_depth=None if contact == "mujoco-default" else 5e-3)
    run = run_mujoco(make_walker(gait, contact), ctrl, q0, dq0, steps, opt)
    out = {
        "contact": contact,
        "correction_phase": phase,
        "status": run.status,
        "steps": run.n_steps,
        "message": run.message,
    }
    later = run.steps[2:]
    if later:
        T, dq1 = float(gait.metrics["step_period"]), float(gait.dq_minus[0])
        peaks = [s.peak_torque for s in later]
        out.update(
            {
                "peak_motor_torque": max(peaks),
                "median_step_peak": float(np.median(peaks)),
                "period": later[-1].period,
                "period_error": later[-1].period / T - 1.0,
                "dq1_minus": later[-1].dq1_minus,
                "dq1_minus_error": (later[-1].dq1_minus - dq1) / abs(dq1),
            }
        )
    return out


def main() -> int:
    from walker_mj.gait.gaitfile import default_gait
    from walker_mj.util.atomic import atomic_write_json

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--phases", nargs="+", default=["none", "0.1", "0.2", "0.3", "0.5"])
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    gait = default_gait()
    design = float(gait.metrics["max_torque_motor"])
    print(
        f"default gait: design peak motor torque {design:.2f} N m, period {gait.metrics['step_period']:.4f} s, "
        f"dq1- {gait.dq_minus[0]:.4f} rad/s"
    )
    print(
        f"{'contact':<15} {'s_c':>5} {'status':>9} {'peak[Nm]':>9} {'x design':>8} {'median':>7} "
        f"{'period err':>10} {'dq1- err':>9}",
        flush=True,
    )
    rows = []
    for contact in CONTACTS:
        for text in args.phases:
            phase = None if text == "none" else float(text)
            r = one_run(gait, contact, phase, args.steps)
            rows.append(r)
            if "peak_motor_torque" in r:
                print(
                    f"{contact:<15} {text:>5} {r['status']:>9} {r['peak_motor_torque']:9.1f} "
                    f"{r['peak_motor_torque'] / design:8.2f} {r['median_step_peak']:7.1f} "
                    f"{100 * r['period_error']:+9.2f}% {100 * r['dq1_minus_error']:+8.2f}%",
                    flush=True,
                )
            else:
                print(f"{contact:<15} {text:>5} {r['status']:>9} ({r['message']})", flush=True)
    if args.json:
        atomic_write_json(Path(args.json), {"design_peak_motor_torque": design, "rows": rows}, force=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
