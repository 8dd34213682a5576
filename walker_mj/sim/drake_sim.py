"""Controller in the loop in Drake: the one walking loop (:mod:`walker_mj.walk.loop`) on Drake's plant.

:class:`DrakePlant` puts :class:`~walker_mj.sim.drake_model.DrakeWalker` behind the loop's seam, so Drake and MuJoCo
are judged by one set of rules and return the same records.  Only the physics step differs: the plant's discrete
update (time step from :class:`~walker_mj.sim.drake_model.DrakeContact`).  Drake computes a step's contact forces from
the state at its start, so a first contact is seen before the step that applies it; the old stance foot is released
then and the step taken without it (MuJoCo's plant redoes the step to the same effect).
"""

from __future__ import annotations

import numpy as np

from walker_mj.exceptions import SimulationError
from walker_mj.sim.drake_model import DrakeWalker
from walker_mj.walk.records import RunResult
from walker_mj.walk import plant
from walker_mj.walk.loop import walk


class DrakeFeet(plant.Feet):
    """The loop's foot queries on a :class:`DrakeWalker` (forces of the next discrete update)."""

    def __init__(self, walker: DrakeWalker) -> None:
        self.w, self.layout = walker, walker.layout

    @property
    def time(self) -> float:
        return float(self.w.time)

    def normal_force(self, leg: int) -> float:
        return max(0.0, float(self.w.foot_forces()[leg, 1]))

    def force(self, leg: int) -> np.ndarray:
        return self.w.foot_forces()[leg].copy()

    def rolling_x(self, leg: int) -> float:
        return self.layout.rolling_x(self.w.qpos(), leg)

    def bottom(self, leg: int) -> float:
        return self.w.foot_bottom(leg)

    def normal_velocity(self, leg: int) -> float:
        return self.layout.foot_normal_velocity(self.w.qpos(), self.w.qvel(), leg)

    def enable(self, leg: int, on: bool) -> None:
        self.w.set_foot_collision(leg, on)


class DrakePlant(plant.ContactPlant):
    """The Drake walker behind the loop's seam; ``control_dt`` a multiple of its time step."""

    engine, label = "drake", "Drake"
    failures = (RuntimeError,)  # Drake's solver failures

    def __init__(self, walker: DrakeWalker, control_dt: float = 1e-3) -> None:
        nsub = int(round(control_dt / walker.dt))
        if nsub < 1 or abs(nsub * walker.dt - control_dt) > 1e-9 * control_dt + 1e-15:
            raise SimulationError(f"control_dt {control_dt} s is not a multiple of Drake's time step {walker.dt} s")
        super().__init__(walker, DrakeFeet(walker), walker.r, walker.foot_radius, walker.dt, nsub, walker.layout)

    def start(self, q0, dq0) -> None:
        w = self.walker
        w.context.SetTime(0.0)
        w.set_foot_collision(0, True)
        w.set_foot_collision(1, False)
        w.set_resting_state(q0, dq0)

    def qpos(self) -> list:
        return self.walker.qpos().tolist()

    def qvel(self) -> list:
        return self.walker.qvel().tolist()

    def set_motors(self, *tau: float) -> None:
        self.walker.set_torques(*tau)

    def step(self, n: int = 1) -> None:
        for _ in range(n):
            self.walker.step()

    def step_watching(self, new_leg: int, old_leg: int, release: bool):
        w = self.walker
        pre = None
        if w.foot_forces()[new_leg, 1] > 0.0:
            pre = (float(w.time), w.qpos().copy(), w.qvel().copy())
            if release:
                w.set_foot_collision(old_leg, False)
        w.step()
        return pre

    def friction(self) -> float | None:
        return self.walker.contact.friction

    def info(self) -> dict:
        return {"contact": self.walker.contact.to_dict()}


def run_drake(walker: DrakeWalker, controller, q0, dq0, n_steps: int, progress=None, reference=None) -> RunResult:
    """Walk ``n_steps`` steps of the Drake walker under ``controller``, from seed state (q0, dq0): the one walking loop
    (:func:`walker_mj.walk.loop.walk`, its default rules) on :class:`DrakePlant` at a 1 kHz control period; the
    arguments are its, with ``walker`` the Drake plant (its state is overwritten)."""
    return walk(DrakePlant(walker), controller, q0, dq0, n_steps, progress=progress, reference=reference)
