"""RABBIT gait design at FROST's problem, side by side: SLSQP on exact (complex-step) Jacobians and on finite differences.

    .venv/bin/python scripts/bench_rabbit_design.py

Both designs start from the same symmetric guess and run the same two stages (without, then with the
design margins: scripts/design_rabbit_gait.py); prints each one's wall time, iterations, cost, peak
torque, step and period, and the ratio of the wall times, with the CPU.  Writes nothing.
"""

from __future__ import annotations

import dataclasses
import os
import platform

import numpy as np
import scipy

from walker_mj.gait.planar_optimize import GaitProblem, optimize_gait
from walker_mj.model.planar import PlanarModel
from walker_mj.robot import load_robot
from walker_mj.util.machine import cpu_model


def design(model: PlanarModel, problem: GaitProblem, gradients: str) -> dict:
    """The two-stage design; wall time and iterations summed over the stages."""
    r0 = optimize_gait(model, dataclasses.replace(problem, margin=0.0), gradients=gradients)
    r = optimize_gait(model, problem, x0=r0["x"], gradients=gradients)
    r["wall_s"] += r0["wall_s"]
    r["nit"] = r0["result"].nit + r["result"].nit
    return r


def main() -> None:
    print(f"CPU: {cpu_model()} ({os.cpu_count()} logical cores, load {os.getloadavg()[0]:.1f}); python "
          f"{platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}")
    model, problem = PlanarModel(load_robot("rabbit")), GaitProblem()
    walls = {}
    for gradients in ("complex-step", "finite-difference"):
        r = design(model, problem, gradients)
        m = r["metrics"]
        walls[gradients] = r["wall_s"]
        print(f"{gradients:>17}: {r['wall_s']:.1f} s wall, {r['nit']} iterations, {r['result'].message}; "
              f"max |eq| {r['max_eq']:.1e}, min ineq {r['min_ineq']:.1e}; cost {m['cost_per_step']:.4f} N^2 m^2 s, "
              f"peak {m['peak_torque']:.2f} N m, step {m['step_length']:.4f} m, period {m['period']:.4f} s, "
              f"delta^2 {m['delta2']:.6f}")
    print(f"ratio finite-difference / complex-step wall time: {walls['finite-difference'] / walls['complex-step']:.1f}x")


if __name__ == "__main__":
    main()
