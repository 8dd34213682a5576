"""MuJoCo as a :class:`~walker_mj.walk.plant.ContactPlant` of the one walking loop: the feet are
:class:`~walker_mj.sim.contact.Feet`, a first contact is found by :func:`~walker_mj.sim.contact.step_releasing` (the
contact step redone without the old stance foot), MuJoCo's warnings end a walk as ``diverged``.
"""

from __future__ import annotations

import mujoco

from walker_mj.sim import mujoco_ticks
from walker_mj.sim.contact import Feet, Rewinder, step_releasing
from walker_mj.sim.mujoco_robot import RobotWalker
from walker_mj.walk.plant import ContactPlant


def mujoco_warnings(d: mujoco.MjData) -> list[str]:
    """Names of the MuJoCo warnings raised so far."""
    return [mujoco.mjtWarning(i).name for i in range(int(mujoco.mjtWarning.mjNWARNING)) if d.warning[i].number > 0]


class MujocoPlant(ContactPlant):
    """A robot's generated MJCF (:class:`~walker_mj.sim.mujoco_robot.RobotWalker`) behind the loop's seam."""

    engine, label = "mujoco", "MuJoCo"

    def __init__(self, walker: RobotWalker) -> None:
        dt = float(walker.model.opt.timestep)
        super().__init__(walker, Feet(walker), walker.r, walker.foot_radius, dt, walker.substeps, walker.layout)
        self.m, self.d = walker.model, walker.data
        self.rew = Rewinder(walker.model, walker.data)

    def start(self, q0, dq0) -> None:
        mujoco.mj_resetData(self.m, self.d)
        self.feet.enable(0, True)
        self.feet.enable(1, False)
        self.walker.set_resting_state(q0, dq0)
        mujoco.mj_kinematics(self.m, self.d)  # the feet's positions at the start (geom_xpos), not mj_resetData's zeros

    def qpos(self) -> list:
        return self.d.qpos.tolist()

    def qvel(self) -> list:
        return self.d.qvel.tolist()

    def set_motors(self, *tau: float) -> None:
        self.d.ctrl[:] = tau

    def step(self, n: int = 1) -> None:
        mujoco.mj_step(self.m, self.d, n)

    def step_watching(self, new_leg: int, old_leg: int, release: bool):
        return step_releasing(self.feet, self.rew, new_leg, old_leg, release)

    def accelerator(self, walk):
        return mujoco_ticks.accelerator(walk)

    def warnings(self) -> list[str]:
        return mujoco_warnings(self.d)

    def friction(self) -> float | None:
        return self.walker.effective.get("contact", {}).get("friction")

    def was_reset(self) -> bool:
        # MuJoCo counts these warnings when it resets the data (it keeps the counts through the reset)
        return any(self.d.warning[int(getattr(mujoco.mjtWarning, w))].number > 0 for w in mujoco_ticks.RESET_WARNINGS)

    def info(self) -> dict:
        return {"mujoco": self.walker.effective}
