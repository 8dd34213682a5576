"""A described robot in MuJoCo: its generated MJCF (:mod:`walker_mj.robot.mjcf`) compiled under MuJoCo settings.

:class:`RobotWalker` is the MuJoCo model of every robot: the ids the loop reads (foot spheres, their touch sensors and
bodies, motors), the foot collision switch and queries, and the robot's :class:`~walker_mj.walk.layout.PlanarLayout`
for the analytic coordinates.  The robot's XML is written from the description with the settings in it (timestep,
integrator, foot contact, motor limit; the ground slope tilts the compiled gravity: one home,
:class:`~walker_mj.sim.mujoco_settings.MujocoSettings`), and the scene (floor, light, camera) includes it from memory,
so a user's description file needs no files on disk.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from walker_mj.exceptions import SimulationError
from walker_mj.model.planar import PlanarModel
from walker_mj.robot.description import RobotDescription
from walker_mj.robot.mjcf import _foot_radius, robot_xml, scene_xml
from walker_mj.sim.mujoco_settings import FOOT_GEOMS, MujocoSettings, default_settings
from walker_mj.util.mjlog import route_mujoco_warnings
from walker_mj.walk.layout import PlanarLayout

route_mujoco_warnings()  # no MUJOCO_LOG.TXT in the working folder, nothing on stdout

TOUCH_SENSORS = ("foot_0_touch", "foot_1_touch")
"""The feet's touch sensors in the generated MJCF (:mod:`walker_mj.robot.mjcf`)."""


def robot_spec(robot: RobotDescription, settings: MujocoSettings | None = None) -> mujoco.MjSpec:
    """The robot's scene as an :class:`mujoco.MjSpec` (the MJCF generated under ``settings``, default the matched ones)."""
    st = settings if settings is not None else default_settings()
    try:
        return mujoco.MjSpec.from_string(scene_xml(robot), include={f"{robot.name}.xml": robot_xml(robot, st).encode()})
    except Exception as exc:  # mujoco raises ValueError with the XML error
        raise SimulationError(f"cannot load the MJCF of robot '{robot.name}': {exc}") from None


def tilt_gravity(model: mujoco.MjModel, slope_deg: float | None) -> None:
    """A ground slope [deg, positive uphill toward +x] as gravity tilted about y, its magnitude kept (the floor stays
    the z = 0 plane of the contact model)."""
    if slope_deg:
        g, a = float(np.linalg.norm(model.opt.gravity)), math.radians(float(slope_deg))
        model.opt.gravity[:] = (-g * math.sin(a), 0.0, -g * math.cos(a))


class RobotWalker:
    """A described planar biped ``robot`` compiled in MuJoCo under ``settings`` (default: the shipped MJCF's matched
    contact), with the ids and maps the walking loop needs.

    Attributes:
        robot, settings, spec, model, data, layout (:class:`~walker_mj.walk.layout.PlanarLayout`), r (the straight
        leg's length [m]), foot_radius (the foot sphere's [m]), substeps, control_dt, effective, foot_geom / leg_body
        / floor_geom: ids, touch_adr.
    """

    def __init__(self, robot: RobotDescription, settings: MujocoSettings | None = None) -> None:
        if not isinstance(robot, RobotDescription):
            raise TypeError(f"robot must be a RobotDescription, got {type(robot).__name__}")
        self.robot = robot
        self.settings = settings if settings is not None else default_settings()
        self.spec = robot_spec(robot, self.settings)
        try:
            self.model = self.spec.compile()
        except Exception as exc:
            raise SimulationError(f"cannot compile the MJCF of robot '{robot.name}': {exc}") from None
        tilt_gravity(self.model, self.settings.slope_deg)
        self.data = mujoco.MjData(self.model)
        self.r = robot.leg_length
        self.foot_radius = _foot_radius(robot, self.settings)
        self.layout = PlanarLayout(PlanarModel(robot), self.foot_radius)
        self.substeps, self.control_dt, _ = self.settings.control_substeps()
        self.effective = self.settings.effective(self.model)
        m = self.model
        self.foot_geom = tuple(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, n) for n in FOOT_GEOMS)
        sens = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, n) for n in TOUCH_SENSORS]
        if min(self.foot_geom) < 0 or min(sens) < 0:
            raise SimulationError(f"the MJCF of robot '{robot.name}' lacks a foot geom or its touch sensor")
        self.leg_body = tuple(int(m.geom_bodyid[g]) for g in self.foot_geom)
        self.touch_adr = tuple(int(m.sensor_adr[i]) for i in sens)
        self.floor_geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "floor")
        self._contype = int(m.geom_contype[self.foot_geom[0]])

    def set_resting_state(self, q, dq) -> None:
        """The analytic state (q, dq) on leg 0, its foot sphere resting on the floor at x = 0 and rolling."""
        self.data.qpos[:], self.data.qvel[:] = self.layout.resting_state(q, dq)
        mujoco.mj_forward(self.model, self.data)

    def seed_state(self, stance: int):
        """The analytic (q, dq) for the given stance leg (the layout's :meth:`~walker_mj.walk.layout.PlanarLayout.state`)."""
        return self.layout.state(self.data.qpos, self.data.qvel, stance)

    def set_foot_collision(self, leg: int, enabled: bool) -> None:
        """Enable or disable the floor collision of one foot at run time: the geom's and its leg body's ``contype``
        (MuJoCo filters pairs by the body masks too, so switching only the geom fails once a body mask is 0)."""
        v = self._contype if enabled else 0
        self.model.geom_contype[self.foot_geom[leg]] = v
        self.model.body_contype[self.leg_body[leg]] = v

    def foot_collision(self, leg: int) -> bool:
        """Whether the foot of ``leg`` can collide with the floor now."""
        return bool(self.model.geom_contype[self.foot_geom[leg]])

    def foot_bottom(self, leg: int) -> float:
        """Height of the lowest point of the foot sphere above the floor [m]."""
        return float(self.data.geom_xpos[self.foot_geom[leg], 2] - self.foot_radius)
