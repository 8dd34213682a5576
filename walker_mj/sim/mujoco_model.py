"""The MJCF walker: loading from a :class:`WalkerParams` and the coordinate maps.

The structure lives in ``models/three_link_walker.xml`` (robot) and
``models/scene.xml`` (floor, light, camera); the numbers come from a
:class:`~walker_mj.params.WalkerParams`, written into the model through
:class:`mujoco.MjSpec` by :func:`load_spec` / :func:`load_model`.

MuJoCo coordinates (``nq = nv = 5``)::

    qpos = (x_hip, z_hip - r, theta, psi_0, psi_1)

``x_hip, z_hip``: hip position in the world [m] (the root body sits at height r,
so ``qpos = 0`` is the upright pose with both feet on the floor); ``theta``:
torso angle, counter-clockwise seen from -y, 0 = upright [rad]; ``psi_i``: leg
``i`` relative to the torso, 0 = straight down [rad].  For stance leg ``s``
(swing leg ``w = 1 - s``) and seed coordinates ``q = (q1, q2, q3)`` with the
stance foot point at ``(x_st, z_st)``::

    theta = q1 + q3 - pi      psi_s = pi - q3      psi_w = q2 - q3 + pi
    x_hip = x_st - r sin q1   z_hip = z_st + r cos q1

and back ``q1 = theta + psi_s``, ``q2 = psi_w - psi_s``, ``q3 = pi - psi_s``.
Virtual work with the motor torques ``tau_i`` on ``psi_i`` gives
``u2 = tau_w`` and ``u3 = -tau_s - tau_w``, i.e. ``tau_w = u2`` and
``tau_s = -u2 - u3``.
"""

from __future__ import annotations

import copy
import math

import mujoco
import numpy as np

from walker_mj.exceptions import SimulationError
from walker_mj.params import WalkerParams
from walker_mj.sim.model_files import ROBOT_XML, SCENE_XML, model_path, models_dir  # noqa: F401  (re-exported)
from walker_mj.sim.mujoco_settings import FOOT_GEOMS, MOTORS, MujocoSettings, cone_enum, integrator_enum
from walker_mj.util.mjlog import route_mujoco_warnings

route_mujoco_warnings()  # no MUJOCO_LOG.TXT in the working folder, nothing on stdout

ROT_INERTIA = 1e-9
"""Rotational inertia given to every point-mass body [kg m^2] (MuJoCo needs > 0)."""

LEG_BODIES = ("leg_0", "leg_1")
FOOT_SITES = ("foot_0_site", "foot_1_site")
TOUCH_SENSORS = ("foot_0_touch", "foot_1_touch")


def load_spec(
    params: WalkerParams | None = None,
    scene: bool = True,
    settings: MujocoSettings | None = None,
    timestep: float | None = None,
    foot_radius: float | None = None,
) -> mujoco.MjSpec:
    """Load the MJCF as an :class:`mujoco.MjSpec` with the numbers of ``params`` and ``settings`` written in.

    This is the one place where settings enter the model.  With ``settings=None`` the
    MJCF's own values are kept (:meth:`MujocoSettings.from_mjcf`), so an edited MJCF
    (timestep, foot radius, solref, ...) is read, never replaced.

    Args:
        params: Physical parameters (default :class:`WalkerParams`): masses, lengths, gravity.
        scene: Load ``scene.xml`` (floor, light, camera) rather than the bare robot.
        settings: MuJoCo options, foot contact, foot radius and motor torque limit
            (:class:`~walker_mj.sim.mujoco_settings.MujocoSettings`; default: the MJCF's).
        timestep, foot_radius: Shortcuts for ``settings.replace(timestep=..)`` [s] /
            ``foot_radius`` [m] (the radius must be below r/10).

    Returns:
        The edited spec (call ``.compile()`` or use :func:`load_model`).

    Raises:
        SimulationError: if the files are missing or the arguments are invalid.
    """
    p = params if params is not None else WalkerParams()
    path = model_path(scene)
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except Exception as exc:  # mujoco raises ValueError with the XML error
        raise SimulationError(f"cannot load '{path}': {exc}") from None
    st = settings if settings is not None else MujocoSettings.from_spec(spec)
    st = st.replace(**{k: v for k, v in (("timestep", timestep), ("foot_radius", foot_radius)) if v is not None})
    if not st.foot_radius < 0.1 * p.r:
        raise SimulationError(f"foot_radius must be in (0, r/10), got {st.foot_radius!r}")
    _write_params(spec, p, st.foot_radius)
    _write_settings(spec, st)
    return spec


def _write_params(spec: mujoco.MjSpec, p: WalkerParams, foot_radius: float) -> None:
    """Masses, lengths, foot and site positions and gravity from ``p`` (foot radius ``foot_radius`` [m])."""
    r, l = p.r, p.l
    eps = [ROT_INERTIA] * 3
    torso = spec.body("torso")
    torso.pos = [0.0, 0.0, r]
    torso.mass, torso.ipos, torso.inertia = p.m_hip, [0.0, 0.0, 0.0], eps
    tm = spec.body("torso_mass")
    tm.pos = [0.0, 0.0, l]
    tm.mass, tm.ipos, tm.inertia = p.m_torso, [0.0, 0.0, 0.0], eps
    spec.geom("torso_geom").fromto = [0.0, 0.0, 0.0, 0.0, 0.0, l]
    for i in range(2):
        leg = spec.body(LEG_BODIES[i])
        leg.mass, leg.ipos, leg.inertia = p.m, [0.0, 0.0, -r / 2], eps
        spec.geom(f"leg_{i}_geom").fromto = [0.0, 0.0, 0.0, 0.0, 0.0, -r]
        spec.geom(f"leg_{i}_mass_geom").pos = [0.0, 0.0, -r / 2]
        foot = spec.geom(FOOT_GEOMS[i])
        foot.size = [foot_radius, 0.0, 0.0]
        # the sphere's lowest point is r below the hip when the leg is vertical
        foot.pos = [0.0, 0.0, -(r - foot_radius)]
        site = spec.site(FOOT_SITES[i])
        site.pos = [0.0, 0.0, -r]
        # the touch sensor counts contacts inside the site: make it contain the sphere's contact point
        site.size = [2.0 * foot_radius, 0.0, 0.0]
    spec.option.gravity = [0.0, 0.0, -p.g]


def _write_settings(spec: mujoco.MjSpec, st: MujocoSettings) -> None:
    """Options, both feet's contact parameters, the motors' limits and the ground slope from ``st``
    (after :func:`_write_params`, which sets gravity upright)."""
    o = spec.option
    o.timestep = st.timestep
    o.integrator = integrator_enum(st.integrator)
    o.cone = cone_enum(st.cone)
    o.impratio = st.impratio
    o.noslip_iterations = st.noslip_iterations
    for name in FOOT_GEOMS:
        foot = spec.geom(name)
        foot.solref = list(st.solref)
        foot.solimp = list(st.solimp)
        fr = list(foot.friction)
        foot.friction = [st.friction, fr[1], fr[2]]
    for name in MOTORS:
        a = spec.actuator(name)
        if st.torque_limit is None:
            a.forcelimited = mujoco.mjtLimited.mjLIMITED_FALSE
        else:  # the motor's torque (forcerange) and its command (ctrlrange, the same for a gear-1 motor)
            a.forcelimited = a.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
            a.forcerange = a.ctrlrange = [-st.torque_limit, st.torque_limit]
    if st.slope_deg:  # a ground slope is gravity tilted about y (its magnitude is the parameters' g)
        g, slope = -float(o.gravity[2]), math.radians(st.slope_deg)
        o.gravity = [-g * math.sin(slope), 0.0, -g * math.cos(slope)]


def load_model(
    params: WalkerParams | None = None,
    scene: bool = True,
    settings: MujocoSettings | None = None,
    timestep: float | None = None,
    foot_radius: float | None = None,
) -> mujoco.MjModel:
    """Compiled :class:`mujoco.MjModel` for ``params`` and ``settings`` (see :func:`load_spec`): a fresh copy of
    the one compiled for the same arguments before in this process (a copy takes ~1 ms, a compile ~25 ms: studies
    build several walkers per point), so the caller may edit it (foot collisions, sweeps).  The key holds the MJCF
    files' paths, sizes and modification times, so an edited or moved MJCF is compiled anew."""
    files = [models_dir() / name for name in (SCENE_XML, ROBOT_XML)]
    stats = [(f, f.stat()) if f.is_file() else (f, None) for f in files]
    stamp = [(str(f), st.st_mtime_ns, st.st_size) if st else (str(f),) for f, st in stats]
    key = repr((params, scene, settings, timestep, foot_radius, stamp))
    model = _COMPILED.get(key)
    if model is None:
        spec = load_spec(params, scene=scene, settings=settings, timestep=timestep, foot_radius=foot_radius)
        try:
            model = spec.compile()
        except Exception as exc:
            raise SimulationError(f"cannot compile the MJCF walker: {exc}") from None
        if len(_COMPILED) >= 16:
            _COMPILED.pop(next(iter(_COMPILED)))
        _COMPILED[key] = model
    return copy.copy(model)


_COMPILED: dict[str, mujoco.MjModel] = {}
"""The models :func:`load_model` compiled, by the repr of its arguments (the 16 newest)."""


# ---------------------------------------------------------------------- coordinate maps
def _check_stance(stance: int) -> int:
    if stance not in (0, 1):
        raise SimulationError(f"stance leg must be 0 or 1, got {stance!r}")
    return int(stance)


def resting_foot(q1: float, dq1: float, rho: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """(foot point (x, z) [m], its velocity [m/s]) of a stance foot sphere of radius rho [m] that rests on the
    floor at x = 0 and rolls without slip, at stance angle q1 [rad] and rate dq1 [rad/s].

    The seed maps place the leg's end point (r along the leg); on a sphere centred at r - rho it sits
    rho (sin q1, 1 - cos q1) from the contact point, and rolling (the contact point's material point at
    rest) moves it at dq1 rho (-(1 - cos q1), sin q1), as the arc-foot model's offset does.  The x of
    the contact point is put at -rho sin q1, so the leg's end point is at x = 0.  rho = 0: the pinned
    point foot.
    """
    c, s = math.cos(q1), math.sin(q1)
    return (0.0, rho * (1.0 - c)), (-rho * (1.0 - c) * dq1, rho * s * dq1)


def step_length(q_minus, r: float, rho: float) -> float:
    """Step length [m] of a touchdown at seed q- [rad] with legs of length r and foot spheres of radius rho [m].

    The analytic model's measure (:meth:`~walker_mj.model.three_link.ThreeLinkModel.step_advance`):
    how far the stance frame's origin moves, (r - rho)(sin(q1 + q2) - sin q1) + rho q2; for a point
    foot, the swing foot's lead.
    """
    q1, q2 = float(q_minus[0]), float(q_minus[1])
    return (r - rho) * (math.sin(q1 + q2) - math.sin(q1)) + rho * q2


def qpos_from_seed(q, stance: int, r: float, foot=(0.0, 0.0)) -> np.ndarray:
    """MuJoCo qpos (5,) from seed q = (q1, q2, q3) [rad] and the stance-foot point (x, z) [m]."""
    s = _check_stance(stance)
    q1, q2, q3 = (float(v) for v in q)
    out = np.empty(5)
    out[0] = foot[0] - r * math.sin(q1)
    out[1] = foot[1] + r * math.cos(q1) - r
    out[2] = q1 + q3 - math.pi
    out[3 + s] = math.pi - q3
    out[4 - s] = q2 - q3 + math.pi
    return out


def qvel_from_seed(q, dq, stance: int, r: float, foot_vel=(0.0, 0.0)) -> np.ndarray:
    """MuJoCo qvel (5,) from seed (q, dq) [rad, rad/s] and the stance-foot velocity [m/s]."""
    s = _check_stance(stance)
    q1 = float(q[0])
    d1, d2, d3 = (float(v) for v in dq)
    out = np.empty(5)
    out[0] = foot_vel[0] - r * math.cos(q1) * d1
    out[1] = foot_vel[1] - r * math.sin(q1) * d1
    out[2] = d1 + d3
    out[3 + s] = -d3
    out[4 - s] = d2 - d3
    return out


def seed_from_qpos(qpos, stance: int, r: float) -> tuple[np.ndarray, np.ndarray]:
    """Seed q (3,) [rad] and the stance-foot point (x, z) (2,) [m] from MuJoCo qpos."""
    s = _check_stance(stance)
    theta, ps, pw = float(qpos[2]), float(qpos[3 + s]), float(qpos[4 - s])
    q1 = theta + ps
    q = np.array([q1, pw - ps, math.pi - ps])
    foot = np.array([qpos[0] + r * math.sin(q1), qpos[1] + r - r * math.cos(q1)])
    return q, foot


def seed_from_state(qpos, qvel, stance: int, r: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Seed (q, dq) and the stance-foot point's position and velocity from MuJoCo (qpos, qvel).

    Returns:
        (q [rad], dq [rad/s], foot (x, z) [m], foot_vel (vx, vz) [m/s]).
    """
    s = _check_stance(stance)
    q, foot = seed_from_qpos(qpos, s, r)
    dth, dps, dpw = float(qvel[2]), float(qvel[3 + s]), float(qvel[4 - s])
    d1 = dth + dps
    dq = np.array([d1, dpw - dps, -dps])
    c, sn = math.cos(q[0]), math.sin(q[0])
    foot_vel = np.array([qvel[0] + r * c * d1, qvel[1] + r * sn * d1])
    return q, dq, foot, foot_vel


def extended_jacobian(qpos, stance: int, r: float) -> np.ndarray:
    """J = d qe / d qpos (5, 5) with qe = (q1, q2, q3, x_st, z_st); qe_dot = J qvel.

    The kinetic energy is 0.5 qe_dot^T De qe_dot, so MuJoCo's mass matrix is
    J^T De J (plus the tiny rotational inertias :data:`ROT_INERTIA`).
    """
    s = _check_stance(stance)
    q, _ = seed_from_qpos(qpos, s, r)
    J = np.zeros((5, 5))
    J[0, 2] = 1.0
    J[0, 3 + s] = 1.0
    J[1, 4 - s] = 1.0
    J[1, 3 + s] = -1.0
    J[2, 3 + s] = -1.0
    J[3, 0] = 1.0
    J[3] += r * math.cos(q[0]) * J[0]
    J[4, 1] = 1.0
    J[4] += r * math.sin(q[0]) * J[0]
    return J


def jdot_qvel(qpos, qvel, stance: int, r: float) -> np.ndarray:
    """dJ/dt qvel (5,) of :func:`extended_jacobian`, so qe_ddot = J qacc + dJ/dt qvel.

    Only the stance-foot rows depend on the configuration (through q1).
    """
    q, dq, _, _ = seed_from_state(qpos, qvel, stance, r)
    out = np.zeros(5)
    out[3] = -r * math.sin(q[0]) * dq[0] ** 2
    out[4] = r * math.cos(q[0]) * dq[0] ** 2
    return out


def ctrl_from_u(u, stance: int) -> np.ndarray:
    """Hip motor torques (tau_0, tau_1) [N m] from the controller's u = (u2, u3) [N m]."""
    s = _check_stance(stance)
    u2, u3 = float(u[0]), float(u[1])
    out = np.empty(2)
    out[s] = -u2 - u3
    out[1 - s] = u2
    return out


def u_from_ctrl(ctrl, stance: int) -> np.ndarray:
    """Controller torques u = (u2, u3) [N m] from the hip motor torques (tau_0, tau_1) [N m]."""
    s = _check_stance(stance)
    tau_s, tau_w = float(ctrl[s]), float(ctrl[1 - s])
    return np.array([tau_w, -tau_s - tau_w])


# ---------------------------------------------------------------------- the walker handle
class MujocoWalker:
    """A compiled walker with its element ids, coordinate maps and contact switching.

    Args:
        params: Physical parameters (default :class:`WalkerParams`).
        scene: Load the scene (floor, camera) -- needed for walking.
        settings: MuJoCo settings (default: the MJCF's own, :meth:`MujocoSettings.from_mjcf`).
        timestep, foot_radius: Shortcuts overriding those two fields of ``settings`` [s], [m].

    Attributes:
        params, settings (the :class:`MujocoSettings` built into the model), model
        (:class:`mujoco.MjModel`), data (:class:`mujoco.MjData`), r (leg length [m]),
        foot_radius [m], substeps (physics steps per control period), control_dt (the
        control period used [s]), effective (:meth:`MujocoSettings.effective`: what
        MuJoCo uses, with warnings), foot_geom / leg_body / foot_site / motor: ids per
        leg, floor_geom: id of the floor (-1 without the scene).
    """

    def __init__(
        self,
        params: WalkerParams | None = None,
        scene: bool = True,
        timestep: float | None = None,
        foot_radius: float | None = None,
        settings: MujocoSettings | None = None,
    ) -> None:
        self.params = params if params is not None else WalkerParams()
        st = settings if settings is not None else MujocoSettings.from_mjcf(model_path(scene))
        self.settings = st.replace(
            **{k: v for k, v in (("timestep", timestep), ("foot_radius", foot_radius)) if v is not None}
        )
        self.model = load_model(self.params, scene=scene, settings=self.settings)
        self.data = mujoco.MjData(self.model)
        self.r = self.params.r
        self.foot_radius = self.settings.foot_radius
        self.substeps, self.control_dt, _ = self.settings.control_substeps()
        self.effective = self.settings.effective(self.model)
        m = self.model
        ids = lambda kind, names: tuple(mujoco.mj_name2id(m, kind, n) for n in names)  # noqa: E731
        self.foot_geom = ids(mujoco.mjtObj.mjOBJ_GEOM, FOOT_GEOMS)
        self.leg_body = ids(mujoco.mjtObj.mjOBJ_BODY, LEG_BODIES)
        self.foot_site = ids(mujoco.mjtObj.mjOBJ_SITE, FOOT_SITES)
        self.motor = ids(mujoco.mjtObj.mjOBJ_ACTUATOR, MOTORS)
        self.floor_geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "floor")
        sens = ids(mujoco.mjtObj.mjOBJ_SENSOR, TOUCH_SENSORS)
        if min(sens) < 0:
            raise SimulationError("the MJCF walker lacks its foot touch sensors")
        self.touch_adr = tuple(int(m.sensor_adr[i]) for i in sens)
        if min(self.foot_geom + self.leg_body + self.foot_site + self.motor) < 0:
            raise SimulationError("the MJCF walker lacks a named foot, leg, site or motor")
        self._contype = int(m.geom_contype[self.foot_geom[0]])

    # seed <-> MuJoCo --------------------------------------------------------
    def set_state(
        self, stance: int, q, dq, foot=(0.0, 0.0), foot_vel=(0.0, 0.0), data: mujoco.MjData | None = None
    ) -> None:
        """Write seed state (stance leg, q, dq) into ``data`` (default ``self.data``) and run mj_forward."""
        d = self.data if data is None else data
        d.qpos[:] = qpos_from_seed(q, stance, self.r, foot)
        d.qvel[:] = qvel_from_seed(q, dq, stance, self.r, foot_vel)
        mujoco.mj_forward(self.model, d)

    def set_resting_state(self, q, dq, data: mujoco.MjData | None = None) -> None:
        """Seed state (q, dq) on leg 0 with its foot sphere resting on the floor and rolling (:func:`resting_foot`)."""
        foot, foot_vel = resting_foot(float(q[0]), float(dq[0]), self.foot_radius)
        self.set_state(0, q, dq, foot, foot_vel, data)

    def seed_state(self, stance: int, data: mujoco.MjData | None = None):
        """Seed (q, dq, foot, foot_vel) of ``data`` for the given stance leg (see :func:`seed_from_state`)."""
        d = self.data if data is None else data
        return seed_from_state(d.qpos, d.qvel, stance, self.r)

    # contact filtering ----------------------------------------------------------
    def set_foot_collision(self, leg: int, enabled: bool) -> None:
        """Enable or disable the floor collision of one foot at run time.

        Sets both the geom's and its leg body's ``contype``: MuJoCo filters pairs
        by the body masks too (computed at compile time / ``mj_setConst``), so
        switching only the geom would fail once a body mask is 0.
        """
        v = self._contype if enabled else 0
        self.model.geom_contype[self.foot_geom[leg]] = v
        self.model.body_contype[self.leg_body[leg]] = v

    def foot_collision(self, leg: int) -> bool:
        """Whether the foot of ``leg`` can collide with the floor now."""
        return bool(self.model.geom_contype[self.foot_geom[leg]])

    def foot_point(self, leg: int, data: mujoco.MjData | None = None) -> np.ndarray:
        """World (x, z) of the analytic foot point of ``leg`` (r along the leg) [m]."""
        d = self.data if data is None else data
        p = d.site_xpos[self.foot_site[leg]]
        return np.array([p[0], p[2]])

    def foot_bottom(self, leg: int, data: mujoco.MjData | None = None) -> float:
        """Height of the lowest point of the foot sphere above the floor [m]."""
        d = self.data if data is None else data
        return float(d.geom_xpos[self.foot_geom[leg], 2] - self.foot_radius)
