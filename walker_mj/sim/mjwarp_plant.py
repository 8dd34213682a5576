"""MuJoCo Warp as a :class:`~walker_mj.walk.plant.ContactPlant` of the one walking loop: one world of a batch.

:class:`MjwarpPlant` is world ``world`` of :class:`~walker_mj.sim.mjwarp_world.Worlds`, its feet :class:`MjwarpFeet`
(the touch sensors and foot geoms of MuJoCo C's MJCF).  A first contact is found by MuJoCo C's rule
(:func:`walker_mj.sim.contact.step_releasing`: the contact step redone from the saved state without the old stance
foot).  Physics steps go through the batch's ``clock`` (:mod:`walker_mj.sim.mjwarp_batch`): alone, a step of the one
world; in a batch, the next ``mjw.step`` of all worlds.
"""

from __future__ import annotations

import numpy as np

from walker_mj.sim.mjwarp_world import Worlds, versions
from walker_mj.walk.plant import ContactPlant, Feet, Touchdown


class MjwarpFeet(Feet):
    """The feet of one MJWarp world, on the ids of the MuJoCo C walker it was built from."""

    def __init__(self, worlds: Worlds, world: int, walker, layout) -> None:
        self.w, self.i, self.layout = worlds, world, layout
        self.geom, self.touch, self.rho = walker.foot_geom, walker.touch_adr, walker.foot_radius

    @property
    def time(self) -> float:
        return self.w.time(self.i)

    def normal_force(self, leg: int) -> float:
        return self.w.sensor(self.i, self.touch[leg])

    def force(self, leg: int):
        return self.w.geom_force(self.i, self.geom[leg])

    def rolling_x(self, leg: int) -> float:
        x = float(self.w.geom_xpos(self.i, self.geom[leg])[0])
        return x + self.rho * self.layout.foot_angle(self.w.qpos(self.i), leg)

    def bottom(self, leg: int) -> float:
        return float(self.w.geom_xpos(self.i, self.geom[leg])[2]) - self.rho

    def normal_velocity(self, leg: int) -> float:
        return self.layout.foot_normal_velocity(self.w.qpos(self.i), self.w.qvel(self.i), leg)

    def enable(self, leg: int, on: bool) -> None:
        self.w.set_collision(self.i, self.geom[leg], on)


class MjwarpPlant(ContactPlant):
    """World ``world`` of ``worlds`` (the batch of ``walker``'s model) behind the loop's seam; ``walker``: the MuJoCo
    C walker the model was compiled for (:class:`~walker_mj.sim.mujoco_robot.RobotWalker`: ids, layout, settings,
    control substeps); ``clock``: steps the batch (default: ``worlds`` itself, a one-world batch's clock)."""

    engine, label = "mjwarp", "MJWarp"

    def __init__(self, worlds: Worlds, world: int, walker, clock=None) -> None:
        super().__init__(walker, None, walker.r, walker.foot_radius, worlds.dt, walker.substeps, walker.layout)
        self.feet = MjwarpFeet(worlds, world, walker, self.layout)
        self.w, self.i, self.clock = worlds, world, clock or worlds
        self.rk4 = walker.settings.integrator == "rk4"

    def start(self, q0, dq0) -> None:
        qpos, qvel = self.layout.resting_state(q0, dq0)
        self.w.reset(self.i, qpos, qvel)
        self.feet.enable(0, True)
        self.feet.enable(1, False)
        self.clock.forward(self.i)

    def qpos(self) -> list:
        return self.w.qpos(self.i).tolist()

    def qvel(self) -> list:
        return self.w.qvel(self.i).tolist()

    def set_motors(self, *tau: float) -> None:
        self.w.set_ctrl(self.i, tau)

    def step(self, n: int = 1) -> None:
        for _ in range(n):
            self.clock.step(self.i)

    def _begun(self, leg: int) -> bool:
        """MuJoCo C's rule (:func:`walker_mj.sim.contact.contact_begun`): the touch sensor after the step, and for
        RK4 a foot inside the floor at the step's end state."""
        return self.feet.touching(leg) or (self.rk4 and self.layout.foot_bottom(self.w.qpos(self.i), leg) < 0.0)

    def step_watching(self, new_leg: int, old_leg: int, release: bool):
        before = (self.time, self.w.qpos(self.i), self.w.qvel(self.i))
        saved = self.w.save(self.i) if release else None
        self.clock.step(self.i)
        if not self._begun(new_leg):
            return None
        if release:
            self.w.restore(self.i, saved)
            self.feet.enable(old_leg, False)
            self.clock.step(self.i)
        return before

    def friction(self) -> float | None:
        return self.walker.effective.get("contact", {}).get("friction")

    def info(self) -> dict:
        clock = float(self.w.view(self.w.d.time)[self.i])
        return {
            "mujoco": self.walker.effective,
            "mjwarp": {
                **versions(),
                "device": self.w.device,
                "nworld": self.w.nworld,
                "precision": "float32",
                "clock": "n * timestep in float64 (the plant's step count)",
                "mjwarp_clock": clock,
                "mjwarp_clock_drift": clock - self.time,
                "foot_switch": "per-world geom_margin (MJWarp filters contype pairs when the model is put)",
            },
        }


def isolated_impact(plant, gait) -> dict:
    """The isolated impact from the gait's ideal pre-impact state on any contact ``plant`` (MJWarp's or MuJoCo C's):
    passive, the old stance foot released, ended by the loop's rule (:class:`~walker_mj.walk.plant.Touchdown`);
    dq+ [rad/s] against the ideal impact map's (``dq_plus_error``: the norm of the difference over the ideal's),
    ``duration`` [s] and whether it ``timed_out``."""
    qm, dqm = np.asarray(gait.q_minus, float), np.asarray(gait.dq_minus, float)
    _, dq_ideal, _ = gait.model().impact(qm, dqm)
    plant.start(qm, dqm)
    feet, lay = plant.feet, plant.layout
    feet.enable(1, True)
    feet.enable(0, False)
    plant.set_motors(*(0.0,) * lay.n_motors)
    td = Touchdown(leg=1, t_first=plant.time, v_approach=lay.foot_normal_velocity(plant.qpos(), plant.qvel(), 1))
    while True:
        plant.step(1)
        if td.update(feet, plant.dt):
            break
    _, dq = lay.state(plant.qpos(), plant.qvel(), 1)
    dq_ideal = np.asarray(dq_ideal, float)
    return {
        "dq_plus": dq.tolist(),
        "dq_plus_ideal": dq_ideal.tolist(),
        "dq_plus_error": float(np.linalg.norm(dq - dq_ideal) / np.linalg.norm(dq_ideal)),
        "duration": float(td.duration),
        "timed_out": bool(td.timed_out),
    }
