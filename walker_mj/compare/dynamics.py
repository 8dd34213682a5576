"""Any described robot's analytic model against the engines' own models, without contact: MuJoCo (the generated
MJCF), Pinocchio (the generated URDF) and Drake (the MJCF as Drake parses it); and the impact map's physics.

The engines load the project's generated MJCF (walker_mj.robot.mjcf) and URDF (walker_mj.robot.urdf); their
generalised coordinates are mapped to the model's extended ones qe = (q, x_st, y_st) by walker_mj.model.floating
(J = dqpos/dqe), so the engine's mass matrix M must give De = J^T M J; its bias forces (Coriolis and gravity;
Pinocchio's rnea at zero acceleration) must give He = J^T (M dJ/dt dqe + bias); its foot points and whole-body
centre of mass must be the model's.  Each function returns the largest residual of each check over the states,
relative to the quantity's scale (max |a - b| / max(1, max |b|)), both legs taking the stance role.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from walker_mj.model.planar import PlanarModel
from walker_mj.robot.description import RobotDescription
from walker_mj.model.floating import floating_bias, floating_jacobian, floating_qpos, floating_qvel
from walker_mj.robot.mjcf import ROT_INERTIA_FLOOR, robot_xml
from walker_mj.robot.urdf import robot_urdf
from walker_mj.sim.mujoco_settings import MujocoSettings


def mjcf_inertias(robot: RobotDescription) -> RobotDescription:
    """``robot`` with the rotational inertias its generated MJCF writes: a link whose description says 0 gets
    :data:`~walker_mj.robot.mjcf.ROT_INERTIA_FLOOR` (MuJoCo needs > 0), so that the model and the MJCF are the same
    mechanics to round-off."""
    floor = lambda link: dataclasses.replace(link, inertia=max(link.inertia, ROT_INERTIA_FLOOR))  # noqa: E731
    return dataclasses.replace(robot, torso=floor(robot.torso), leg=tuple(floor(link) for link in robot.leg))


def model_states(model: PlanarModel, count: int, seed: int = 0) -> list[tuple[np.ndarray, ...]]:
    """Reproducible states (q, dq [rad/s], stance-frame position [m] and velocity [m/s]); torso within 1 rad of upright."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        q = rng.uniform(-1.0, 1.0, model.n)
        q[-1] += np.pi
        out.append((q, rng.uniform(-2.0, 2.0, model.n), rng.uniform(-1.0, 1.0, 2), rng.uniform(-1.0, 1.0, 2)))
    return out


def scaled_rel(a, b) -> float:
    """max |a - b| / max(1, max |b|) (the described robots' checks: relative to the quantity's scale)."""
    b = np.asarray(b, float)
    return float(np.abs(np.asarray(a, float) - b).max() / max(1.0, np.abs(b).max()))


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
    return scaled_rel(J.T @ M @ J, model.De(q)), scaled_rel(
        J.T @ (M @ floating_bias(model, q, dq) + bias), model.He(q, dq)
    )


def mujoco_residuals(robot: RobotDescription, states, model: PlanarModel | None = None) -> dict[str, float]:
    """Largest residuals of MuJoCo's mj_fullM, qfrc_bias, foot sites and centre of mass (MJCF of ``robot``)
    against ``model`` (default: the model of the same robot)."""
    model = PlanarModel(robot) if model is None else model
    m = mujoco.MjModel.from_xml_string(robot_xml(robot, MujocoSettings.from_mjcf()))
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
                scaled_rel(d.site(f"foot_{stance}_site").xpos[[0, 2]], st),
                scaled_rel(d.site(f"foot_{1 - stance}_site").xpos[[0, 2]], sw),
            )
            com = scaled_rel(d.subtree_com[m.body(robot.torso.name).id][[0, 2]], np.asarray(base) + model.com(q))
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
            com = scaled_rel(P.pin.centerOfMass(P.model, P.data, qp)[[0, 2]], np.asarray(base) + model.com(q))
            P.pin.framesForwardKinematics(P.model, P.data, qp)
            feet = max(
                scaled_rel(P.frame(f"foot_{1 - stance}"), np.asarray(base) + model.swing_foot(q) + lift),
                scaled_rel(P.frame(f"foot_{stance}"), np.asarray(base) + model.contact_point(q) + lift),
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
            worst = max(worst, scaled_rel(J.T @ w.mass_matrix() @ J, model.De(q)))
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
