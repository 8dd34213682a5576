"""MuJoCo (and, for a described robot, Pinocchio) against the analytic model, without contact: mass matrix,
accelerations, energy; a described robot's impact map's physics.

The seed's walker is checked against the closed-form :class:`~walker_mj.model.three_link.ThreeLinkModel`, kept as
an independent oracle of the generic model (issue 30); any described robot's :class:`~walker_mj.model.planar.PlanarModel`
against MuJoCo and Pinocchio in the last section (:func:`mujoco_residuals`, :func:`pinocchio_residuals`,
:func:`impact_residuals`).

Everything is compared in MuJoCo's coordinates through the exact coordinate change of
:mod:`walker_mj.sim.mujoco_model`: the five extended seed coordinates
``qe = (q1, q2, q3, x_st, z_st)`` (the stance-foot point free) satisfy ``qe_dot = J qvel``
with ``J = extended_jacobian(qpos)``, so

* MuJoCo's mass matrix must equal ``J^T De(q) J`` (plus the 1e-9 kg m^2 rotational
  inertias MuJoCo needs, reported separately);
* MuJoCo's free accelerations (contacts disabled) must satisfy
  ``J qacc + dJ/dt qvel = De^-1 (Be u - He)``;
* MuJoCo's energy (``mjENBL_ENERGY``, ``data.energy = (potential, kinetic)``) must equal
  the analytic ``0.5 qe_dot^T De qe_dot + V(q) + m_tot g z_st`` -- for a pinned foot this
  is ``ThreeLinkModel.energy(q, dq)`` shifted by the foot height -- and a passive free
  swing (no contact, no torque) must conserve it up to the integrator's error.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
from scipy.integrate import solve_ivp

from walker_mj.model.planar import PlanarModel
from walker_mj.model.three_link import ThreeLinkModel
from walker_mj.params import WalkerParams
from walker_mj.robot.description import RobotDescription
from walker_mj.robot.floating import floating_bias, floating_jacobian, floating_qpos, floating_qvel
from walker_mj.robot.mjcf import robot_xml
from walker_mj.robot.urdf import robot_urdf
from walker_mj.sim import mujoco_model as mm

INTEGRATORS = {
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
}
"""MuJoCo integrators by lower-case name."""


def random_states(n: int, seed: int = 0) -> list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """``n`` reproducible random states (q [rad], dq [rad/s], foot [m], foot_vel [m/s], u [N m]).

    Configurations cover a walking range (|q1| <= 0.5, |q2| <= 1, torso within 0.6 rad of
    upright), rates up to 3 rad/s, foot velocities up to 1 m/s, torques up to 100 N m.
    """
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        q = np.array([rng.uniform(-0.5, 0.5), rng.uniform(-1.0, 1.0), math.pi + rng.uniform(-0.6, 0.6)])
        out.append(
            (
                q,
                rng.uniform(-3.0, 3.0, 3),
                rng.uniform(-1.0, 1.0, 2),
                rng.uniform(-1.0, 1.0, 2),
                rng.uniform(-100.0, 100.0, 2),
            )
        )
    return out


def rot_inertia_matrix() -> np.ndarray:
    """Mass-matrix contribution (5, 5) of the tiny rotational inertias in qpos coordinates [kg m^2]."""
    # angular rates of the four bodies: torso and torso mass (theta), legs (theta + psi_i)
    rows = [np.array([0, 0, 1, 0, 0.0])] * 2 + [np.array([0, 0, 1, 1, 0.0]), np.array([0, 0, 1, 0, 1.0])]
    return mm.ROT_INERTIA * sum(np.outer(a, a) for a in rows)


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    """max|a - b| / max|b| (max-norm relative error)."""
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def mass_matrix_error(params: WalkerParams | None = None, n: int = 20, seed: int = 0) -> dict:
    """Relative error of MuJoCo's mass matrix against ``J^T De J`` over random states, both stance legs.

    Returns:
        dict with ``max_rel_error`` (analytic point-mass model, the target quantity),
        ``max_rel_error_with_rot_inertia`` (after adding the known 1e-9 kg m^2 inertias),
        ``n_states``.
    """
    p = params or WalkerParams()
    w = mm.MujocoWalker(p, scene=False)
    model = ThreeLinkModel(p)
    M = np.zeros((5, 5))
    worst = worst_rot = 0.0
    states = random_states(n, seed)
    for k, (q, dq, foot, fv, _) in enumerate(states):
        stance = k % 2
        w.set_state(stance, q, dq, foot, fv)
        mujoco.mj_fullM(w.model, w.data, M)
        J = mm.extended_jacobian(w.data.qpos, stance, p.r)
        expected = J.T @ model.De(q) @ J
        worst = max(worst, _rel(M, expected))
        worst_rot = max(worst_rot, _rel(M, expected + rot_inertia_matrix()))
    return {"max_rel_error": worst, "max_rel_error_with_rot_inertia": worst_rot, "n_states": len(states)}


def free_acceleration_error(params: WalkerParams | None = None, n: int = 20, seed: int = 1) -> dict:
    """Relative error of MuJoCo's accelerations (contacts off, random torques) against the extended model.

    MuJoCo's ``qacc`` is mapped to ``qe'' = J qacc + dJ/dt qvel`` and compared with
    ``De^-1 (Be u - He)``; ``pinned_rel_error`` also compares the joint accelerations
    of the pinned model (``ThreeLinkModel.accel``) with MuJoCo's when the stance foot's
    acceleration is constrained to zero by construction (an equality-free check: the
    pinned accelerations follow from the extended ones by eliminating the foot rows).

    Returns:
        dict with ``max_rel_error``, ``pinned_rel_error``, ``n_states``.
    """
    p = params or WalkerParams()
    w = mm.MujocoWalker(p, scene=True)
    w.model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    model = ThreeLinkModel(p)
    worst = worst_pin = 0.0
    states = random_states(n, seed)
    for k, (q, dq, foot, fv, u) in enumerate(states):
        stance = k % 2
        w.data.ctrl[:] = mm.ctrl_from_u(u, stance)
        w.set_state(stance, q, dq, foot, fv)
        J = mm.extended_jacobian(w.data.qpos, stance, p.r)
        qe_dd = J @ w.data.qacc + mm.jdot_qvel(w.data.qpos, w.data.qvel, stance, p.r)
        Be_u = np.concatenate([model.B @ u, np.zeros(2)])
        De, He = model.De(q), model.He(q, dq)
        analytic = np.linalg.solve(De, Be_u - He)
        worst = max(worst, _rel(qe_dd, analytic))
        # pinned foot: eliminate the foot rows with the foot acceleration MuJoCo produced;
        # De_qq q'' + De_qf a_f + H_q = B u  ->  q'' = D^-1 (B u - H - A a_f)
        pinned = np.linalg.solve(De[:3, :3], model.B @ u - He[:3] - De[:3, 3:] @ qe_dd[3:])
        worst_pin = max(worst_pin, _rel(qe_dd[:3], pinned))
    return {"max_rel_error": worst, "pinned_rel_error": worst_pin, "n_states": len(states)}


def energy_error(params: WalkerParams | None = None, n: int = 20, seed: int = 2) -> dict:
    """MuJoCo's ``data.energy`` against ``ThreeLinkModel.energy`` at random states with the stance foot at rest.

    With the foot point at rest at height z_st the coordinate change gives
    ``E_mujoco = ThreeLinkModel.energy(q, dq) + m_tot g z_st`` (plus the kinetic energy of
    the 1e-9 kg m^2 inertias).

    Returns:
        dict with ``max_rel_error`` (relative to |E|) and ``max_abs_error`` [J].
    """
    p = params or WalkerParams()
    w = mm.MujocoWalker(p, scene=False)
    w.model.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    model = ThreeLinkModel(p)
    worst = worst_abs = 0.0
    for k, (q, dq, foot, _, _) in enumerate(random_states(n, seed)):
        w.set_state(k % 2, q, dq, foot, (0.0, 0.0))
        e_mj = float(w.data.energy[0] + w.data.energy[1])
        e_an = float(model.energy(q, dq)) + model.m_total * p.g * foot[1]
        worst_abs = max(worst_abs, abs(e_mj - e_an))
        worst = max(worst, abs(e_mj - e_an) / max(abs(e_an), 1e-12))
    return {"max_rel_error": worst, "max_abs_error": worst_abs, "n_states": n}


def analytic_energy(model: ThreeLinkModel, q, dq, foot, foot_vel) -> float:
    """Energy of the free (flying) robot in seed coordinates [J].

    ``0.5 qe_dot^T De qe_dot + V(q) + m_tot g z_st``; with ``foot_vel = 0`` it is
    ``ThreeLinkModel.energy(q, dq) + m_tot g z_st``.
    """
    qe_dot = np.concatenate([np.asarray(dq, float), np.asarray(foot_vel, float)])
    kin = 0.5 * qe_dot @ model.De(q) @ qe_dot
    return float(kin + model.potential(q) + model.m_total * model.params.g * foot[1])


@dataclasses.dataclass
class SwingResult:
    """A passive free swing in MuJoCo against the analytic extended model.

    Attributes:
        t: Sample times [s].
        energy_mujoco: MuJoCo's potential + kinetic energy at each sample [J].
        energy_analytic: Analytic energy of MuJoCo's state at each sample [J].
        energy_ideal: Analytic energy along the analytic model's own trajectory [J].
        state_error: max |qe - qe_analytic| over the swing (positions [m, rad]).
        rate_error: max |qe_dot - qe_dot_analytic| over the swing [rad/s, m/s].
    """

    t: np.ndarray
    energy_mujoco: np.ndarray
    energy_analytic: np.ndarray
    energy_ideal: np.ndarray
    state_error: float
    rate_error: float

    def metrics(self) -> dict:
        """JSON-ready figures: coordinate-change agreement, drift and trajectory errors."""
        e0 = self.energy_mujoco[0]
        return {
            "energy_initial": float(e0),
            "energy_map_max_abs_error": float(np.max(np.abs(self.energy_mujoco - self.energy_analytic))),
            "energy_map_max_rel_error": float(np.max(np.abs(self.energy_mujoco - self.energy_analytic)) / abs(e0)),
            "mujoco_energy_drift": float(np.max(np.abs(self.energy_mujoco - e0))),
            "mujoco_energy_drift_rel": float(np.max(np.abs(self.energy_mujoco - e0)) / abs(e0)),
            "analytic_energy_drift": float(np.max(np.abs(self.energy_ideal - self.energy_ideal[0]))),
            "state_error": self.state_error,
            "rate_error": self.rate_error,
            "duration": float(self.t[-1] - self.t[0]),
        }


def _extended_rhs(model: ThreeLinkModel):
    def rhs(t, x):
        q, dq = x[:3], x[5:8]
        qe_dot = x[5:]
        acc = np.linalg.solve(model.De(q), -model.He(q, dq))
        return np.concatenate([qe_dot, acc])

    return rhs


def free_swing(
    params: WalkerParams | None = None,
    duration: float = 0.5,
    timestep: float = 1e-4,
    integrator: str = "rk4",
    q0=None,
    dq0=None,
    foot_vel0=(0.3, 1.5),
) -> SwingResult:
    """Passive free swing (no contact, no torque) in MuJoCo and in the analytic extended model.

    The robot is thrown (foot velocity ``foot_vel0``) with its joints swinging; MuJoCo's
    energy flag reports ``data.energy`` at each step, compared with the analytic energy of
    the same state (exact coordinate change) and with the energy at the start (drift).  The
    analytic extended model is integrated with DOP853 (rtol 1e-12) for the trajectory error.

    Args:
        params: Physical parameters.
        duration: Length of the swing [s].
        timestep: MuJoCo timestep [s].
        integrator: "euler", "implicitfast", "implicit" or "rk4".
        q0, dq0: Initial seed state (default: a mid-stance-like pose with large rates).
        foot_vel0: Initial velocity of the stance-foot point [m/s].
    """
    p = params or WalkerParams()
    model = ThreeLinkModel(p)
    w = mm.MujocoWalker(p, scene=True, timestep=timestep)
    w.model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    w.model.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    w.model.opt.integrator = INTEGRATORS[integrator]
    q0 = np.array([0.2, -0.4, math.pi + 0.1]) if q0 is None else np.asarray(q0, float)
    dq0 = np.array([-1.5, 2.0, 1.0]) if dq0 is None else np.asarray(dq0, float)
    foot0 = np.array([0.0, 0.5])
    w.data.ctrl[:] = 0.0
    w.set_state(0, q0, dq0, foot0, foot_vel0)
    n = int(round(duration / timestep))
    t = np.empty(n + 1)
    e_mj = np.empty(n + 1)
    e_an = np.empty(n + 1)
    states = np.empty((n + 1, 10))
    for k in range(n + 1):
        if k:
            mujoco.mj_step(w.model, w.data)
            mujoco.mj_forward(w.model, w.data)  # energy of the new state (mj_step reports the old one)
        q, dq, foot, fv = w.seed_state(0)
        t[k] = w.data.time
        e_mj[k] = float(w.data.energy[0] + w.data.energy[1])
        e_an[k] = analytic_energy(model, q, dq, foot, fv)
        states[k] = np.concatenate([q, foot, dq, fv])
    x0 = np.concatenate([q0, foot0, dq0, foot_vel0])
    sol = solve_ivp(_extended_rhs(model), (0.0, t[-1]), x0, method="DOP853", rtol=1e-12, atol=1e-12, t_eval=t)
    ref = sol.y.T
    e_id = np.array([analytic_energy(model, x[:3], x[5:8], x[3:5], x[8:]) for x in ref])
    return SwingResult(
        t=t,
        energy_mujoco=e_mj,
        energy_analytic=e_an,
        energy_ideal=e_id,
        state_error=float(np.max(np.abs(states[:, :5] - ref[:, :5]))),
        rate_error=float(np.max(np.abs(states[:, 5:] - ref[:, 5:]))),
    )


# ---------------------------------------------------------------------- any described robot's model
# The engines load the project's generated MJCF (walker_mj.robot.mjcf) and URDF (walker_mj.robot.urdf); their
# generalised coordinates are mapped to the model's extended ones qe = (q, x_st, y_st) by walker_mj.robot.floating
# (J = dqpos/dqe), so the engine's mass matrix M must give De = J^T M J; its bias forces (Coriolis and gravity;
# Pinocchio's rnea at zero acceleration) must give He = J^T (M dJ/dt dqe + bias); its foot points and whole-body
# centre of mass must be the model's.  Each function returns the largest residual of each check over the states,
# relative to the quantity's scale (max |a - b| / max(1, max |b|)), both legs taking the stance role.


def model_states(model: PlanarModel, count: int, seed: int = 0) -> list[tuple[np.ndarray, ...]]:
    """Reproducible states (q, dq [rad/s], stance-frame position [m] and velocity [m/s]); torso within 1 rad of upright."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        q = rng.uniform(-1.0, 1.0, model.n)
        q[-1] += np.pi
        out.append((q, rng.uniform(-2.0, 2.0, model.n), rng.uniform(-1.0, 1.0, 2), rng.uniform(-1.0, 1.0, 2)))
    return out


def _scaled_rel(a, b) -> float:
    """max |a - b| / max(1, max |b|) (the described robots' checks: relative to the quantity's scale)."""
    b = np.asarray(b)
    return float(np.abs(np.asarray(a) - b).max() / max(1.0, np.abs(b).max()))


def leg_ends(model: PlanarModel, q: np.ndarray, base: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World positions of the stance and swing legs' ends (the foot points; for arc feet rho past the arc's centre)."""
    phi = model.phi(q)
    ends = []
    for centre, body in ((model.contact_point(q), model.tree.stance[-1]), (model.swing_foot(q), model.tree.swing[-1])):
        axis = np.array([-np.sin(phi[body]), np.cos(phi[body])])  # e(phi): from the leg's end towards its joint
        ends.append(np.asarray(base) + centre + np.r_[0.0, model.rho] - model.rho * axis)
    return ends[0], ends[1]


def _dynamics_residuals(model, q, dq, stance, M, bias) -> tuple[float, float]:
    J = floating_jacobian(model, q, stance)
    return _scaled_rel(J.T @ M @ J, model.De(q)), _scaled_rel(
        J.T @ (M @ floating_bias(model, q, dq) + bias), model.He(q, dq)
    )


def mujoco_residuals(robot: RobotDescription, states, model: PlanarModel | None = None) -> dict[str, float]:
    """Largest residuals of MuJoCo's mj_fullM, qfrc_bias, foot sites and centre of mass (MJCF of ``robot``)
    against ``model`` (default: the model of the same robot)."""
    model = PlanarModel(robot) if model is None else model
    m = mujoco.MjModel.from_xml_string(robot_xml(robot))
    d = mujoco.MjData(m)
    M = np.zeros((m.nv, m.nv))
    out = dict.fromkeys(("mass_matrix", "bias", "feet", "com"), 0.0)
    for q, dq, base, vb in states:
        for stance in (0, 1):
            d.qpos[:] = floating_qpos(model, q, base, stance)
            d.qvel[:] = floating_qvel(model, q, dq, vb, stance)
            mujoco.mj_forward(m, d)
            mujoco.mj_fullM(m, d, M)
            res = _dynamics_residuals(model, q, dq, stance, M, d.qfrc_bias)
            st, sw = leg_ends(model, q, base)
            feet = max(
                _scaled_rel(d.site(f"foot_{stance}_site").xpos[[0, 2]], st),
                _scaled_rel(d.site(f"foot_{1 - stance}_site").xpos[[0, 2]], sw),
            )
            com = _scaled_rel(d.subtree_com[m.body(robot.torso.name).id][[0, 2]], np.asarray(base) + model.com(q))
            for key, value in zip(out, (*res, feet, com)):
                out[key] = max(out[key], value)
    return out


class PinocchioModel:
    """Pinocchio's model of the project's URDF, read in the floating coordinates' order.

    URDF has no rotor inertia: the armature is set from the description.  Unbounded hinges
    (URDF ``continuous``) are (cos, sin) pairs in Pinocchio's configuration.
    """

    def __init__(self, robot: RobotDescription) -> None:
        import pinocchio  # the optional [test] dependency: only this check needs it

        self.pin = pinocchio
        self.model = pinocchio.buildModelFromXML(robot_urdf(robot))
        self.data = self.model.createData()
        names = ["root_x", "root_z", "root_pitch"] + [f"{j.name}_{leg}" for leg in (0, 1) for j in robot.joints]
        self.joints = [self.model.joints[self.model.getJointId(name)] for name in names]
        self.idx = [j.idx_v for j in self.joints]
        armature = np.zeros(self.model.nv)
        armature[self.idx[3:]] = [j.armature for _leg in (0, 1) for j in robot.joints]
        self.model.armature = armature

    def configuration(self, x: np.ndarray) -> np.ndarray:
        """Pinocchio's configuration of the floating coordinates x."""
        out = np.zeros(self.model.nq)
        for joint, xi in zip(self.joints, x):
            out[joint.idx_q : joint.idx_q + joint.nq] = (np.cos(xi), np.sin(xi)) if joint.nq == 2 else xi
        return out

    def velocity(self, x: np.ndarray) -> np.ndarray:
        """Pinocchio's velocity of the floating rates x."""
        out = np.zeros(self.model.nv)
        out[self.idx] = x
        return out

    def mass_matrix(self, qp: np.ndarray) -> np.ndarray:
        """crba's mass matrix (it fills the upper triangle), in the floating order."""
        M = self.pin.crba(self.model, self.data, qp)
        return (np.triu(M) + np.triu(M, 1).T)[np.ix_(self.idx, self.idx)]

    def frame(self, name: str) -> np.ndarray:
        """(x, z) of a frame after framesForwardKinematics."""
        return self.data.oMf[self.model.getFrameId(name)].translation[[0, 2]]


def pinocchio_residuals(robot: RobotDescription, states, model: PlanarModel | None = None) -> dict[str, float]:
    """Largest residuals of Pinocchio's crba, rnea (zero acceleration), foot frames and centre of mass (URDF of
    ``robot``) against ``model`` (default: the model of the same robot)."""
    model = PlanarModel(robot) if model is None else model
    P = PinocchioModel(robot)
    lift = np.r_[0.0, model.rho]
    out = dict.fromkeys(("mass_matrix", "bias", "feet", "com"), 0.0)
    for q, dq, base, vb in states:
        for stance in (0, 1):
            qp = P.configuration(floating_qpos(model, q, base, stance))
            v = P.velocity(floating_qvel(model, q, dq, vb, stance))
            bias = P.pin.rnea(P.model, P.data, qp, v, np.zeros(P.model.nv))[P.idx]
            res = _dynamics_residuals(model, q, dq, stance, P.mass_matrix(qp), bias)
            com = _scaled_rel(P.pin.centerOfMass(P.model, P.data, qp)[[0, 2]], np.asarray(base) + model.com(q))
            P.pin.framesForwardKinematics(P.model, P.data, qp)
            feet = max(
                _scaled_rel(P.frame(f"foot_{1 - stance}"), np.asarray(base) + model.swing_foot(q) + lift),
                _scaled_rel(P.frame(f"foot_{stance}"), np.asarray(base) + model.contact_point(q) + lift),
            )
            for key, value in zip(out, (*res, feet, com)):
                out[key] = max(out[key], value)
    return out


def drake_residuals(robot: RobotDescription, states, model: PlanarModel | None = None) -> dict[str, float]:
    """Largest residual of Drake's mass matrix (``CalcMassMatrix`` of the generated MJCF as Drake parses it,
    :class:`~walker_mj.sim.drake_model.DrakeWalker`) against ``model``'s: De = J^T M J."""
    from walker_mj.sim.drake_model import DrakeContact, DrakeWalker  # Drake is the optional [drake] extra

    model = PlanarModel(robot) if model is None else model
    w = DrakeWalker(robot=robot, contact=DrakeContact.defaults(robot=robot))
    worst = 0.0
    for q, dq, base, vb in states:
        for stance in (0, 1):
            w.set_qpos_qvel(floating_qpos(model, q, base, stance), floating_qvel(model, q, dq, vb, stance))
            J = floating_jacobian(model, q, stance)
            worst = max(worst, _scaled_rel(J.T @ w.mass_matrix() @ J, model.De(q)))
    return {"mass_matrix": worst}


def touchdown_states(model: PlanarModel, count: int, seed: int = 0) -> list[tuple[np.ndarray, np.ndarray]]:
    """Configurations with both feet on the ground (Newton on the swing hip coordinate) and random rates."""
    rng = np.random.default_rng(seed)
    out = []
    hip = model.robot.n_links  # q[N]: the swing leg's first link relative to the stance thigh
    while len(out) < count:
        q = rng.uniform(-0.4, 0.4, model.n)
        q[0], q[-1] = 0.3, q[-1] + np.pi
        for _ in range(50):
            q[hip] -= model.swing_foot(q)[1] / model.point_jacobian("swing_foot", q)[1, hip]
        if abs(model.swing_foot(q)[1]) < 1e-12:
            out.append((q, rng.uniform(-2.0, 2.0, model.n)))
    return out


def impact_residuals(model: PlanarModel, states) -> dict[str, float]:
    """The impact map's physics: foot velocity after, angular momentum change about it, energy gain (relative)."""
    n = model.n
    out = {"foot_velocity": 0.0, "angular_momentum": 0.0, "energy_gain": -np.inf}
    for q, dq in states:
        dqe, _ = model.impact_extended(q, dq)
        about = model.swing_foot(q)
        before = model.angular_momentum(q, dq, about=about)
        after = model.angular_momentum(q, dqe[:n], about=about, base_velocity=dqe[n:])
        De = model.De(q)
        ke = 0.5 * dq @ De[:n, :n] @ dq
        out["foot_velocity"] = max(out["foot_velocity"], float(np.abs(model.E2(q) @ dqe).max() / np.abs(dq).max()))
        out["angular_momentum"] = max(out["angular_momentum"], abs(after - before) / max(1.0, abs(before)))
        out["energy_gain"] = max(out["energy_gain"], (0.5 * dqe @ De @ dqe - ke) / ke)
    return out
