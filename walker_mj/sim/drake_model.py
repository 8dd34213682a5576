"""The walker in Drake: the same MJCF through Drake's MuJoCo parser, and its contact settings.

The robot's generated MJCF (:func:`walker_mj.sim.mujoco_robot.robot_spec`) goes as XML (``spec.to_xml()``) through
``pydrake.multibody.parsing.Parser``, which reads the joints (Drake's q and v are MuJoCo's qpos and qvel, reordered
where Drake numbers the tree otherwise), the links' inertias, the foot spheres and the floor.  What the parser skips
is added here: the motors (``to_xml`` writes ``<general>``, which it ignores: a ``JointActuator`` per motor with the
joint's reflected rotor inertia); the numbers at full precision (``to_xml`` rounds them:
:meth:`DrakeWalker._exact_inertias`); collision filtering (no ``contype``: the feet never collide with each other and
the swing foot's floor contact is switched at run time, :meth:`DrakeWalker.set_foot_collision`); the contact
parameters (no solref/solimp: the proximity properties of a :class:`DrakeContact`).

Contact mapping (:meth:`DrakeContact.from_mujoco`).  MuJoCo's ``solref`` defines the penetration's *acceleration*
``a = -b v - k r`` in constraint space (impedance d ~ 1): ``k = 1 / (timeconst dampratio)^2`` [1/s^2],
``b = 2 / timeconst`` [1/s] (direct form: ``k = stiffness``, ``b = damping``).  Drake's SAP point contact is a
Kelvin-Voigt force ``f = K (-phi - tau v)+`` [N]; the two agree when ``K = m_eff k`` and ``tau = b / k``, ``m_eff``
the contact's effective mass (:func:`foot_effective_mass`: the impacting foot sticking, as MuJoCo's reference
acceleration holds for the normal and friction rows alike).  MuJoCo recomputes that scaling every step; Drake's K is
fixed, so it is taken at the impacting foot at the gait's pre-impact state (old stance foot released).  No mapping
exists for solimp's impedance (d from 0.9 at the surface to 0.999 over the foot's 0.2 mm width: Drake's mapped
impact ends 1.0 point of dq+ error above MuJoCo's, reports/engines), MuJoCo's residual softness ``(1 - d) a0`` (a
micrometre at rest), the pyramidal cone, impratio, noslip (Drake's cone is the exact Coulomb one, regularised by its
solver) and the integrator (Drake's discrete step is its own implicit scheme).  Mapped exactly: the foot sphere, the
friction (set on foot and floor: Drake combines a pair's coefficients by the harmonic mean where MuJoCo takes the
foot's) and the time step.
"""

from __future__ import annotations

import dataclasses
import logging
import math

import numpy as np

from walker_mj.exceptions import SimulationError
from walker_mj.model.planar import PlanarModel
from walker_mj.robot.description import three_link_description
from walker_mj.sim.mujoco_robot import RobotWalker, robot_spec
from walker_mj.sim.mujoco_settings import FOOT_GEOMS, default_settings
from walker_mj.walk.layout import PlanarLayout

APPROXIMATIONS = ("sap", "lagged", "similar")
"""Drake discrete contact approximations used here (``tamsi`` is deprecated in Drake)."""

DRAKE_DEFAULT_TIME_STEP = 1e-3
"""``MultibodyPlantConfig().time_step`` [s]."""


def require_drake():
    """Import pydrake, or raise :class:`SimulationError` with the install line."""
    try:
        import pydrake.all as pd  # noqa: F401
    except ImportError:
        raise SimulationError(
            "the drake engine needs Drake: pip install 'walker_mj[drake]' (PyPI package 'drake')"
        ) from None
    logging.getLogger("drake").setLevel(logging.ERROR)  # the parser's notes on skipped MJCF tags
    return pd


def _robot(robot, params=None):
    """``robot``, else the three-link walker's description of ``params`` (a :class:`~walker_mj.params.WalkerParams`,
    default the seed's: :func:`~walker_mj.robot.description.three_link_description`, the one conversion)."""
    return robot if robot is not None else three_link_description(params)


def mujoco_contact(params=None, settings=None, robot=None) -> dict:
    """The foot contact of ``robot``'s generated MJCF (default: the three-link description of ``params``) under MuJoCo
    ``settings`` (default the shipped MJCF's) as compiled (an arc foot's sphere is the arc): ``solref`` (2,),
    ``solimp`` (5,), ``friction`` (sliding), ``timestep`` [s], ``foot_radius`` [m]."""
    w = RobotWalker(_robot(robot, params), settings)
    g = w.foot_geom[0]
    return {
        "solref": w.model.geom_solref[g].tolist(),
        "solimp": w.model.geom_solimp[g].tolist(),
        "friction": float(w.model.geom_friction[g, 0]),
        "timestep": float(w.model.opt.timestep),
        "foot_radius": float(w.foot_radius),
    }


def foot_effective_mass(params, q_minus, sticking: bool = True, robot=None) -> float:
    """Effective mass [kg] of the impacting foot's normal contact at the pre-impact configuration.

    With ``W = E2 De^-1 E2^T`` the foot's 2x2 inverse inertia in the extended model (old stance foot free, as after
    its release): ``(W^-1)_zz`` when the foot sticks (the ideal impact's assumption, and what MuJoCo's reference
    acceleration imposes on the normal and tangential rows alike), ``1 / W_zz`` when it slides freely (default gait:
    28.0 kg sticking, 10.8 kg free).  ``robot``: the description (default: the three-link description of
    ``params``), ``q_minus`` in its :class:`~walker_mj.model.planar.PlanarModel`'s coordinates.
    """
    model = PlanarModel(_robot(robot, params))
    q = np.asarray(q_minus, float)
    E2 = model.E2(q)
    W = E2 @ np.linalg.solve(model.De(q), E2.T)
    return float(np.linalg.inv(W)[1, 1] if sticking else 1.0 / W[1, 1])


@dataclasses.dataclass(frozen=True)
class DrakeContact:
    """Drake plant and foot-floor contact settings.

    Attributes:
        label: Name in reports ("mapped", "defaults", ...).
        time_step: Discrete plant step [s].
        approximation: Discrete contact approximation, one of :data:`APPROXIMATIONS`.
        stiffness: Point contact stiffness K of the foot-floor pair [N/m]; None: Drake's default (from
            ``penetration_allowance`` and the robot's mass).
        relaxation_time: SAP dissipation time scale tau [s]; None: Drake's default (0.1 s per geometry).
        hunt_crossley: Hunt-Crossley dissipation [s/m] (lagged, similar); None: Drake's default.
        friction: Coulomb friction coefficient of the pair (static = dynamic).
        foot_radius: Foot sphere radius [m].
        penetration_allowance: Drake's default-stiffness setting [m].
        stiction_tolerance: Friction regularisation of lagged / similar [m/s].
    """

    label: str = "defaults"
    time_step: float = DRAKE_DEFAULT_TIME_STEP
    approximation: str = "lagged"
    stiffness: float | None = None
    relaxation_time: float | None = None
    hunt_crossley: float | None = None
    friction: float = 2.0
    foot_radius: float = 0.001  # the shipped MJCF's foot (defaults and from_mujoco read the real one)
    penetration_allowance: float = 1e-3
    stiction_tolerance: float = 1e-4

    def validate(self) -> None:
        """Raise :class:`SimulationError` naming the first bad field."""
        if self.approximation not in APPROXIMATIONS:
            raise SimulationError(
                f"Drake approximation must be one of {', '.join(APPROXIMATIONS)}, got {self.approximation!r}"
            )
        for name in ("time_step", "friction", "foot_radius", "penetration_allowance", "stiction_tolerance"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise SimulationError(f"Drake contact '{name}' must be positive, got {v!r}")
        for name in ("stiffness", "relaxation_time", "hunt_crossley"):
            v = getattr(self, name)
            if v is not None and not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise SimulationError(f"Drake contact '{name}' must be >= 0 or None, got {v!r}")

    def to_dict(self) -> dict:
        """JSON-ready dict."""
        return dataclasses.asdict(self)

    @classmethod
    def defaults(cls, params=None, settings=None, robot=None) -> "DrakeContact":
        """Drake's own defaults (``MultibodyPlantConfig()``: 1 ms, lagged, stiffness from a 1 mm penetration
        allowance), with the foot sphere and friction of ``robot``'s generated MJCF (:func:`mujoco_contact`)."""
        mj = mujoco_contact(params, settings, robot)
        return cls(label="defaults", friction=mj["friction"], foot_radius=mj["foot_radius"])

    @classmethod
    def from_mujoco(cls, params, q_minus, label: str = "mapped", settings=None, robot=None) -> "DrakeContact":
        """SAP contact mapped from the solref of ``robot``'s generated MJCF (:func:`mujoco_contact`) at the gait's
        pre-impact configuration ``q_minus`` (see the module text), at MuJoCo's time step."""
        mj = mujoco_contact(params, settings, robot)
        a, b = mj["solref"]
        if a > 0 and b > 0:  # (timeconst, dampratio)
            k_acc, b_acc = 1.0 / (a * b) ** 2, 2.0 / a
        elif a < 0 and b <= 0:  # direct (-stiffness, -damping), per unit effective mass
            k_acc, b_acc = -a, -b
        else:
            raise SimulationError(f"cannot map the MJCF's solref {mj['solref']} to Drake")
        m_eff = foot_effective_mass(params, q_minus, robot=robot)
        return cls(
            label=label,
            time_step=mj["timestep"],
            approximation="sap",
            stiffness=m_eff * k_acc,
            relaxation_time=b_acc / k_acc,
            friction=mj["friction"],
            foot_radius=mj["foot_radius"],
        )


class DrakeWalker:
    """The walker as a Drake ``MultibodyPlant`` in a diagram with its ``SceneGraph``.

    Generalised coordinates are MuJoCo's (``qpos``, ``qvel`` of the generated MJCF), so the robot's
    :class:`~walker_mj.walk.layout.PlanarLayout` applies.  The plant is stepped by hand (:meth:`step`), one discrete
    update at a time, and the contact forces of that update are read from the same cached solve (:meth:`foot_forces`).

    ``robot``: the description (default the three-link walker's of ``params``, a
    :class:`~walker_mj.params.WalkerParams`): its generated MJCF, joint limits and reflected rotor inertias, one
    actuator per motor; ``contact``: the contact settings (default :meth:`DrakeContact.defaults`).  Attributes: robot,
    layout, contact, r, plant, scene_graph, diagram, context, plant_context, dt (time step [s]).
    """

    def __init__(self, params=None, contact: DrakeContact | None = None, robot=None) -> None:
        pd = require_drake()
        self.robot = robot = _robot(robot, params)
        self.contact = contact if contact is not None else DrakeContact.defaults(robot=robot)
        self.contact.validate()
        arc = robot.foot.kind == "arc"  # the generated MJCF's sphere is the arc (robot.mjcf)
        self.foot_radius = float(robot.foot.radius if arc else self.contact.foot_radius)
        self.r = robot.leg_length
        self.layout = PlanarLayout(PlanarModel(robot), self.foot_radius)
        spec = robot_spec(robot, default_settings().replace(foot_radius=self.foot_radius))
        c = self.contact
        cfg = pd.MultibodyPlantConfig(
            time_step=c.time_step,
            discrete_contact_approximation=c.approximation,
            penetration_allowance=c.penetration_allowance,
            stiction_tolerance=c.stiction_tolerance,
            use_sampled_output_ports=False,
        )
        builder = pd.DiagramBuilder()
        plant, sg = pd.AddMultibodyPlant(cfg, builder)
        self.mj_model = spec.compile()
        try:
            pd.Parser(plant).AddModelsFromString(spec.to_xml(), "xml")
        except Exception as exc:  # the parser raises RuntimeError with its message
            raise SimulationError(f"Drake cannot parse the MJCF walker: {exc}") from None
        motors = [(a.name, a.target) for a in spec.actuators]
        rotors = {f"{j.name}_{leg}": j for leg in (0, 1) for j in robot.joints}
        for name, joint in motors:
            act = plant.AddJointActuator(name, plant.GetJointByName(joint))
            # the parser skips MJCF's armature: the same reflected inertia gear^2 * rotor
            act.set_default_rotor_inertia(rotors[joint].rotor_inertia)
            act.set_default_gear_ratio(rotors[joint].gear)
        plant.mutable_gravity_field().set_gravity_vector(np.array(self.mj_model.opt.gravity, float))
        self._set_contact_properties(pd, plant, sg)
        plant.Finalize()
        self.plant, self.scene_graph = plant, sg
        self.diagram = builder.Build()
        self.context = self.diagram.CreateDefaultContext()
        self.plant_context = plant.GetMyMutableContextFromRoot(self.context)
        self.sg_context = sg.GetMyMutableContextFromRoot(self.context)
        self.dt = float(plant.time_step())
        # the actuation port's fixed value, written in place (cheaper than FixValue per tick)
        self._u_value = plant.get_actuation_input_port().FixValue(self.plant_context, np.zeros(len(motors)))
        self._cr_port = plant.get_contact_results_output_port()
        self._perm = self._mujoco_order(spec)
        self._exact_inertias(pd)
        self._filters: dict[int, object] = {}
        self._pd = pd

    def _mujoco_order(self, spec) -> np.ndarray:
        """Drake's position index of each MuJoCo coordinate (Drake numbers a tree breadth first, MuJoCo depth first:
        the same for the three-link walker, not for two legs of two links)."""
        return np.array([self.plant.GetJointByName(j.name).position_start() for j in spec.joints])

    def _exact_inertias(self, pd) -> None:
        """Every link's mass, mass centre and inertia and every hinge's offset at full precision from the compiled
        MJCF (``MjSpec.to_xml`` writes 6 significant digits: a mass of 5.123456789 kg would be off by 5e-7).  The
        generated MJCF's inertias are diagonal in the body frame, its hinges at their body's origin."""
        m, plant, ctx = self.mj_model, self.plant, self.plant_context
        for i in range(1, m.nbody):
            rot = pd.RotationalInertia(*(float(x) for x in m.body_inertia[i]))
            inertia = pd.SpatialInertia.MakeFromCentralInertia(float(m.body_mass[i]), m.body_ipos[i].copy(), rot)
            plant.GetBodyByName(m.body(i).name).SetSpatialInertiaInBodyFrame(ctx, inertia)
        for j in range(m.njnt):
            offset = m.body_pos[m.jnt_bodyid[j]].copy()
            if m.jnt_type[j] == 3 and np.any(offset):  # a hinge (mjJNT_HINGE) off its parent's origin
                frame = plant.GetJointByName(m.joint(j).name).frame_on_parent()
                frame.SetPoseInParentFrame(ctx, pd.RigidTransform(offset))

    def _set_contact_properties(self, pd, plant, sg) -> None:
        """Foot and floor proximity properties from :attr:`contact`; feet never collide with each other."""
        insp = sg.model_inspector()
        src = plant.get_source_id()
        names = {
            insp.GetName(g).split("::")[-1]: g
            for g in insp.GetAllGeometryIds()
            if insp.GetProximityProperties(g) is not None
        }
        missing = [n for n in (*FOOT_GEOMS, "floor") if n not in names]
        if missing:
            raise SimulationError(f"Drake's model of the walker lacks the collision geometry {', '.join(missing)}")
        c = self.contact
        for name in (*FOOT_GEOMS, "floor"):
            props = pd.ProximityProperties()
            props.AddProperty("material", "coulomb_friction", pd.CoulombFriction(c.friction, c.friction))
            # Drake combines the pair's stiffnesses in series and its time scales by the sum:
            # foot and floor get 2 K and tau / 2 each so that the pair has K and tau (an infinite
            # floor stiffness would put NaN into Drake's stiffness-weighted contact point)
            if c.stiffness is not None:
                props.AddProperty("material", "point_contact_stiffness", 2.0 * c.stiffness)
            if c.relaxation_time is not None:
                props.AddProperty("material", "relaxation_time", 0.5 * c.relaxation_time)
            if c.hunt_crossley is not None:  # the pair's value is a stiffness-weighted mean: set both
                props.AddProperty("material", "hunt_crossley_dissipation", c.hunt_crossley)
            sg.AssignRole(src, names[name], props, pd.RoleAssign.kReplace)
            if name != "floor":  # the sphere's radius and pose at full precision (see _exact_inertias)
                mj, g = self.mj_model, self.mj_model.geom(name).id
                shape, pose = pd.Sphere(float(mj.geom_size[g, 0])), pd.RigidTransform(mj.geom_pos[g].copy())
                sg.ChangeShape(src, names[name], shape, pose)
        self.foot_geom = tuple(names[n] for n in FOOT_GEOMS)
        self.floor_geom = names["floor"]
        sg.collision_filter_manager().Apply(
            pd.CollisionFilterDeclaration().ExcludeWithin(pd.GeometrySet(list(self.foot_geom)))
        )

    # state ------------------------------------------------------------------
    def set_qpos_qvel(self, qpos, qvel) -> None:
        """Write MuJoCo-convention (qpos, qvel) into the plant."""
        drake = np.empty((2, self._perm.size))
        drake[:, self._perm] = np.asarray(qpos, float), np.asarray(qvel, float)
        self.plant.SetPositions(self.plant_context, drake[0])
        self.plant.SetVelocities(self.plant_context, drake[1])

    def set_resting_state(self, q, dq) -> None:
        """The analytic state (q, dq) on leg 0, its foot sphere resting on the floor and rolling
        (:meth:`~walker_mj.walk.layout.PlanarLayout.resting_state`)."""
        self.set_qpos_qvel(*self.layout.resting_state(q, dq))

    def qpos(self) -> np.ndarray:
        """Generalised positions (MuJoCo's qpos) (nq,)."""
        return self.plant.GetPositions(self.plant_context)[self._perm]

    def qvel(self) -> np.ndarray:
        """Generalised velocities (MuJoCo's qvel) (nq,)."""
        return self.plant.GetVelocities(self.plant_context)[self._perm]

    def mass_matrix(self) -> np.ndarray:
        """Drake's mass matrix ``CalcMassMatrix`` (nq, nq) at the current state, in Drake's coordinate order
        [kg, kg m, kg m^2]."""
        return self.plant.CalcMassMatrix(self.plant_context)

    def foot_bottom(self, leg: int) -> float:
        """Height of the lowest point of the foot sphere of ``leg`` above the floor [m]."""
        return self.layout.foot_bottom(self.qpos(), leg)

    # actuation, contact, stepping ----------------------------------------------
    def set_torques(self, *tau: float) -> None:
        """Motor torques [N m] (leg 0's joints, then leg 1's), held until changed."""
        self._u_value.GetMutableData().get_mutable_value().SetFromVector(np.array(tau))

    def set_foot_collision(self, leg: int, enabled: bool) -> None:
        """Enable or disable the floor contact of one foot (a transient collision filter)."""
        cfm = self.scene_graph.collision_filter_manager(self.sg_context)
        if enabled and leg in self._filters:
            cfm.RemoveDeclaration(self._filters.pop(leg))
        elif not enabled and leg not in self._filters:
            pd = self._pd
            foot, floor = pd.GeometrySet(self.foot_geom[leg]), pd.GeometrySet(self.floor_geom)
            self._filters[leg] = cfm.ApplyTransient(pd.CollisionFilterDeclaration().ExcludeBetween(foot, floor))

    def foot_forces(self) -> np.ndarray:
        """Floor force on each foot (2, 2): rows leg 0, leg 1, columns world (x, z) [N], those of the next discrete
        update from the current state (the solve is cached and reused by :meth:`step`)."""
        out = np.zeros((2, 2))
        cr = self._cr_port.Eval(self.plant_context)
        for i in range(cr.num_point_pair_contacts()):
            info = cr.point_pair_contact_info(i)
            pair = info.point_pair()
            f = info.contact_force()  # on body B, world frame
            for leg, g in enumerate(self.foot_geom):
                if pair.id_B == g:
                    out[leg] += f[[0, 2]]
                elif pair.id_A == g:
                    out[leg] -= f[[0, 2]]
        return out

    def step(self) -> None:
        """Advance the plant by one discrete time step (torques held)."""
        nxt = self.plant.EvalUniquePeriodicDiscreteUpdate(self.plant_context)
        self.plant_context.SetDiscreteState(nxt.get_vector(0).value())
        self.context.SetTime(self.context.get_time() + self.dt)

    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return self.context.get_time()
