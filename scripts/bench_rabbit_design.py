"""RABBIT gait design at FROST's problem, side by side: SLSQP on exact (complex-step) Jacobians and on finite differences.

    .venv/bin/python scripts/bench_rabbit_design.py

Both designs start from the same symmetric guess and run the same two stages (without, then with the
design margins: walker-mj optimize --robot rabbit); prints each one's wall time, iterations, cost, peak
torque, step and period (on the design's 41-node grid), and the ratio of the wall times, with the CPU.
Then the complex-step optimum beside the committed gait (walker_mj/data/gaits/rabbit/rabbit_frost.json)
on the 201-node check grid without margins: cost, peak torque, step, period, constraint residuals, the
zero dynamics' eigenvalue delta^2 and the full-order Poincare map's eigenvalues (ideal engine, central
differences).  Writes nothing.
"""

from __future__ import annotations

import dataclasses
import os
import platform

import numpy as np
import scipy

from walker_mj.gait.planar_gaitfile import GAIT_DIR, load_planar_gait
from walker_mj.gait.planar_hzd import PlanarZeroDynamics
from walker_mj.gait.planar_optimize import GaitProblem, evaluate, optimize_gait, unpack
from walker_mj.model.planar import PlanarModel
from walker_mj.robot import load_robot
from walker_mj.sim.planar_poincare import poincare_jacobian
from walker_mj.util.machine import cpu_model


def design(model: PlanarModel, problem: GaitProblem, gradients: str) -> dict:
    """The two-stage design; wall time and iterations summed over the stages."""
    r0 = optimize_gait(model, dataclasses.replace(problem, margin=0.0), gradients=gradients)
    r = optimize_gait(model, problem, x0=r0["x"], gradients=gradients)
    r["wall_s"] += r0["wall_s"]
    r["nit"] = r0["result"].nit + r["result"].nit
    return r


def stability(model: PlanarModel, problem: GaitProblem, x: np.ndarray) -> None:
    """Print the gait's figures on the check grid and its eigenvalues."""
    fine = evaluate(model, dataclasses.replace(problem, n_grid=201, margin=0.0), x)
    m = fine["metrics"]
    hzd, _ = unpack(model, problem, x)
    zd = PlanarZeroDynamics.build(hzd, 401)
    q0, dq0, _ = model.impact(zd.q[-1], zd.orbit()["dq"][-1])
    ev = np.linalg.eigvals(poincare_jacobian(hzd, np.r_[q0, dq0]))
    ev = ev[np.argsort(-np.abs(ev))]
    print(
        f"    cost {m['cost_per_step']:.6f} N^2 m^2 s per step ({m['cost_per_distance']:.4f} per m), peak "
        f"{m['peak_torque']:.4f} N m, step {m['step_length']:.6f} m, period {m['period']:.6f} s, "
        f"clearance {m['clearance_mid']:.6f} m, knees {m['min_knee']:.4f} to {m['max_knee']:.4f} rad; "
        f"max |eq| {np.abs(fine['eq']).max():.1e}, min ineq {fine['ineq'].min():.1e}"
    )
    print(
        f"    delta^2 {zd.delta2:.7f}; full-order eigenvalues |.|: {np.abs(ev[0]):.7f} (delta^2 to "
        f"{abs(ev[0] - zd.delta2):.1e}), the other {ev.size - 1} at most {np.abs(ev[1:]).max():.1e}"
    )


def main() -> None:
    print(
        f"CPU: {cpu_model()} ({os.cpu_count()} logical cores, load {os.getloadavg()[0]:.1f}); python "
        f"{platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}"
    )
    model, problem = PlanarModel(load_robot("rabbit")), GaitProblem()
    walls, designs = {}, {}
    for gradients in ("complex-step", "finite-difference"):
        r = designs[gradients] = design(model, problem, gradients)
        m = r["metrics"]
        walls[gradients] = r["wall_s"]
        print(
            f"{gradients:>17}: {r['wall_s']:.1f} s wall, {r['nit']} iterations, {r['result'].message}; "
            f"max |eq| {r['max_eq']:.1e}, min ineq {r['min_ineq']:.1e}; cost {m['cost_per_step']:.4f} N^2 m^2 s, "
            f"peak {m['peak_torque']:.2f} N m, step {m['step_length']:.4f} m, period {m['period']:.4f} s, "
            f"delta^2 {m['delta2']:.6f}"
        )
    print(
        f"ratio finite-difference / complex-step wall time: {walls['finite-difference'] / walls['complex-step']:.1f}x"
    )
    print("check grid (201 nodes, no margins):")
    print("  complex-step optimum:")
    stability(model, problem, designs["complex-step"]["x"])
    _, _, doc = load_planar_gait(GAIT_DIR / "rabbit_frost.json")
    print("  committed gait (rabbit_frost.json):")
    stability(model, problem, np.array(doc["x"]))


if __name__ == "__main__":
    main()
