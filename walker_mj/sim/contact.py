"""The MuJoCo contact code of the walker: one module for the walk, the impact study and the ground-force study.

:func:`geom_force` (the floor's force on a geom, world (x, z) [N]); :class:`Feet` (per-foot queries on one
:class:`~walker_mj.sim.mujoco_robot.RobotWalker`: touch sensor, rolling contact point, height of the sphere's lowest
point, its normal velocity, collision switch); :func:`step_releasing` (one physics step that, if the impacting foot
touches the floor in it, is redone with the old stance foot's collision off: the ideal impact's assumption that the
old stance foot leaves without an impulse; the impact's end and the guard are :mod:`walker_mj.walk.plant`'s).

The rolling contact point: a sphere of radius rho rolling without slip on the floor keeps ``x_centre + rho * phi``
constant (phi: the leg's absolute angle, counter-clockwise seen from -y), so its change while the foot is on the
floor is its true slip.
"""

from __future__ import annotations

import mujoco
import numpy as np

from walker_mj.walk import plant
from walker_mj.walk.plant import LIFT  # noqa: F401  (re-exported: the contact engines' one threshold)


def geom_force(model: mujoco.MjModel, data: mujoco.MjData, geom: int, buf: np.ndarray | None = None) -> np.ndarray:
    """World (x, z) contact force on ``geom``, summed over its contacts [N] (after mj_forward / mj_step)."""
    fx = fz = 0.0
    if data.ncon:
        buf = np.zeros(6) if buf is None else buf
        con = data.contact
        geoms, frames = con.geom, con.frame
        for i in range(data.ncon):
            g1, g2 = geoms[i]
            if g1 == geom or g2 == geom:
                mujoco.mj_contactForce(model, data, i, buf)
                f = frames[i]  # contact frame rows: normal, tangents; the force of geom1 on geom2
                sign = 1.0 if g2 == geom else -1.0
                fx += sign * (f[0] * buf[0] + f[3] * buf[1] + f[6] * buf[2])
                fz += sign * (f[2] * buf[0] + f[5] * buf[1] + f[8] * buf[2])
    return np.array([fx, fz])


class Feet(plant.Feet):
    """MuJoCo's contact queries and switches of both feet of one walker: a
    :class:`~walker_mj.sim.mujoco_robot.RobotWalker` (or any walker with its ids, ``model``, ``data`` and ``layout``,
    the robot's :class:`~walker_mj.walk.layout.PlanarLayout`)."""

    def __init__(self, walker) -> None:
        self.walker, self.layout = walker, walker.layout
        self.model, self.data = walker.model, walker.data
        self.rho, self.geom, self.touch = walker.foot_radius, walker.foot_geom, walker.touch_adr
        self._buf = np.zeros(6)

    @property
    def time(self) -> float:
        return float(self.data.time)

    def normal_force(self, leg: int) -> float:
        return float(self.data.sensordata[self.touch[leg]])

    def touching(self, leg: int) -> bool:
        return self.data.sensordata[self.touch[leg]] > 0.0

    def force(self, leg: int) -> np.ndarray:
        return geom_force(self.model, self.data, self.geom[leg], self._buf)

    def rolling_x(self, leg: int) -> float:
        """Rolling-corrected contact point ``x_centre + rho * phi`` [m] (phi: the last link's absolute angle,
        counter-clockwise from straight down, seen from -y): constant while the sphere rolls without slip."""
        return float(self.data.geom_xpos[self.geom[leg], 0]) + self.rho * self.layout.foot_angle(self.data.qpos, leg)

    def bottom(self, leg: int) -> float:
        return float(self.data.geom_xpos[self.geom[leg], 2]) - self.rho

    def normal_velocity(self, leg: int) -> float:
        return self.layout.foot_normal_velocity(self.data.qpos, self.data.qvel, leg)

    def enable(self, leg: int, on: bool) -> None:
        self.walker.set_foot_collision(leg, on)


class Rewinder:
    """Saves and restores MuJoCo's integration state (for :func:`step_releasing`)."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        self.model, self.data = model, data
        self.sig = mujoco.mjtState.mjSTATE_INTEGRATION
        self.buf = np.zeros(mujoco.mj_stateSize(model, self.sig))

    def save(self) -> None:
        mujoco.mj_getState(self.model, self.data, self.buf, self.sig)

    def restore(self) -> None:
        mujoco.mj_setState(self.model, self.data, self.buf, self.sig)


def contact_begun(feet: Feet, leg: int) -> bool:
    """After a physics step: whether the floor's force on ``leg``'s foot acted in that step.

    Euler and the implicit integrators compute the contact once, at the step's start state, so the touch sensor read
    after the step says whether the force acted.  RK4 also evaluates it at the stage states up to the step's end, so a
    foot in the floor at the end state (its kinematics recomputed here) took part too: otherwise the contact begins
    unseen inside one step and the next step's start, recorded as pre-impact, already carries part of the impact
    (dq1- scattered by up to 30 % at 1 ms)."""
    if feet.touching(leg):
        return True
    if feet.model.opt.integrator != mujoco.mjtIntegrator.mjINT_RK4:
        return False
    mujoco.mj_kinematics(feet.model, feet.data)
    return feet.bottom(leg) < 0.0


def step_releasing(feet: Feet, rewinder: Rewinder, new_leg: int, old_leg: int, release: bool = True):
    """One physics step watching for the first contact of ``new_leg``'s foot: None if the floor's force did not act
    on the foot in it (:func:`contact_begun`), else ``(t, qpos, qvel)`` of the state before the step, the last one
    before the contact force begins (the pre-impact state).  With ``release`` the contact step is redone with
    ``old_leg``'s collision off, so the old stance foot takes no part in the impact (even 20 us of its loaded contact
    during the impact shifts the new swing leg's rate by several %)."""
    m, d = feet.model, feet.data
    before = (float(d.time), d.qpos.copy(), d.qvel.copy())
    if release:
        rewinder.save()
    mujoco.mj_step(m, d)
    if not contact_begun(feet, new_leg):
        return None
    if release:
        rewinder.restore()
        feet.enable(old_leg, False)
        mujoco.mj_step(m, d)
    return before
