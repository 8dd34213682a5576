"""Measure the wall time per MuJoCo physics step of a whole walk (``mj_step`` plus the loop's
per-step work near touchdown), per integrator: the constants of :mod:`walker_mj.util.limits`
(the MuJoCo work estimate that refuses a walk which cannot finish).

    python scripts/mujoco_step_cost.py [TIMESTEP]

Walks 2 steps of the default gait at TIMESTEP (default 2e-5 s, where the physics steps dominate
the wall time) with each integrator and prints the wall time per physics step.
"""

from __future__ import annotations

import sys
import time

import walker_mj
from walker_mj.sim.mujoco_settings import INTEGRATORS
from walker_mj.util.limits import PHYSICS_STEP_SECONDS


def walk_cost(integrator: str, timestep: float) -> float:
    """Wall time of a 2-step walk divided by its physics steps [s]."""
    t = time.perf_counter()
    run = walker_mj.simulate(
        "default",
        engine="mujoco",
        steps=2,
        settings={"integrator": integrator, "timestep": timestep, "control_dt": 1e-3},
    )
    wall = time.perf_counter() - t
    return wall / (run.info["sim_time"] / run.info["timestep"])


def main() -> None:
    timestep = float(sys.argv[1]) if len(sys.argv) > 1 else 2e-5
    walker_mj.simulate("default", engine="mujoco", steps=1)  # imports and model compile out of the timing
    for name in INTEGRATORS:
        print(
            f"{name:>13}: {1e6 * walk_cost(name, timestep):6.2f} us per physics step at {timestep:g} s "
            f"(limits: {1e6 * PHYSICS_STEP_SECONDS[name]:.1f})"
        )


if __name__ == "__main__":
    main()
