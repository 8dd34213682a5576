"""Independent cross-checks of the general planar model: MuJoCo and Pinocchio on the generated models, the impact map."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from conftest import chain_robot
from walker_mj.model.planar import PlanarModel
from walker_mj.robot import load_robot
from walker_mj.robot.floating import floating_bias, floating_jacobian, floating_qpos, floating_qvel
from walker_mj.robot.mjcf import robot_xml, scene_xml
from walker_mj.robot.urdf import robot_urdf

ROOT = Path(__file__).resolve().parents[1]
TOL = 1e-10
ROBOTS = {"rabbit": lambda: load_robot("rabbit"), "chain3_arc": lambda: chain_robot(3, 0.05),
          "chain2": lambda: chain_robot(2)}


@pytest.fixture(params=sorted(ROBOTS))
def robot(request):
    """RABBIT and two made-up bipeds of the family (legs of 3 links with arc feet, of 2 links)."""
    return ROBOTS[request.param]()


def _states(model: PlanarModel, rng, count: int = 8):
    """Random states (q, dq, stance-frame position and velocity), the torso near upright."""
    for _ in range(count):
        q = rng.uniform(-1.0, 1.0, model.n)
        q[-1] += np.pi
        yield q, rng.uniform(-2.0, 2.0, model.n), rng.uniform(-1.0, 1.0, 2), rng.uniform(-1.0, 1.0, 2)


def _agree(a, b):
    """|a - b| <= 1e-10 times the quantity's scale (at least 1)."""
    return np.abs(np.asarray(a) - np.asarray(b)).max() <= TOL * max(1.0, np.abs(np.asarray(b)).max())


def test_committed_rabbit_models_are_generated():
    """models/rabbit/ holds exactly what the generators write from walker_mj/data/robots/rabbit.json."""
    rabbit = load_robot("rabbit")
    folder = ROOT / "models" / "rabbit"
    assert (folder / "rabbit.xml").read_text() == robot_xml(rabbit)
    assert (folder / "scene.xml").read_text() == scene_xml(rabbit)
    assert (folder / "rabbit.urdf").read_text() == robot_urdf(rabbit)


def test_rabbit_scene_loads_with_knee_limits_and_armature():
    """The committed RABBIT scene compiles: 7 dofs, 4 motors, knee range [-2, 0], armature 0.83 on every motor joint."""
    m = mujoco.MjModel.from_xml_path(str(ROOT / "models" / "rabbit" / "scene.xml"))
    assert (m.nq, m.nv, m.nu) == (7, 7, 4)
    for leg in (0, 1):
        knee = m.joint(f"knee_{leg}")
        assert knee.limited[0] and np.allclose(m.jnt_range[knee.id], [-2.0, 0.0], atol=0)
        assert not m.joint(f"hip_{leg}").limited[0]
        for j in ("hip", "knee"):
            assert m.dof_armature[m.joint(f"{j}_{leg}").dofadr[0]] == pytest.approx(0.83, rel=1e-12)


def test_mujoco_mass_matrix_and_bias_match(robot, rng):
    """MuJoCo's mj_fullM and qfrc_bias, mapped to (q, x_st, y_st), equal De and He to 1e-10 (both stance legs)."""
    pm = PlanarModel(robot)
    m = mujoco.MjModel.from_xml_string(robot_xml(robot))
    d = mujoco.MjData(m)
    M = np.zeros((m.nv, m.nv))
    for q, dq, base, vb in _states(pm, rng):
        for stance in (0, 1):
            d.qpos[:] = floating_qpos(pm, q, base, stance)
            d.qvel[:] = floating_qvel(pm, q, dq, vb, stance)
            mujoco.mj_forward(m, d)
            mujoco.mj_fullM(m, d, M)
            J = floating_jacobian(pm, q, stance)
            assert _agree(J.T @ M @ J, pm.De(q))
            assert _agree(J.T @ (M @ floating_bias(pm, q, dq) + d.qfrc_bias), pm.He(q, dq))


def _leg_ends(pm: PlanarModel, q, base):
    """World positions of the stance and swing legs' ends (foot points; for arc feet rho beyond the arc's centre)."""
    phi = pm.phi(q)
    out = []
    for centre, body in ((pm.contact_point(q), pm._tree.stance[-1]), (pm.swing_foot(q), pm._tree.swing[-1])):
        axis = np.array([-np.sin(phi[body]), np.cos(phi[body])])  # e(phi): from the end towards the joint
        out.append(base + centre + np.r_[0.0, pm.rho] - pm.rho * axis)
    return out


def test_mujoco_feet_and_centre_of_mass_match(robot, rng):
    """MuJoCo's foot sites and whole-body centre of mass are the model's, to 1e-10 [m]."""
    pm = PlanarModel(robot)
    m = mujoco.MjModel.from_xml_string(robot_xml(robot))
    d = mujoco.MjData(m)
    for q, _dq, base, _vb in _states(pm, rng):
        for stance in (0, 1):
            d.qpos[:] = floating_qpos(pm, q, base, stance)
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            st, sw = _leg_ends(pm, q, base)
            assert _agree(d.site(f"foot_{stance}_site").xpos[[0, 2]], st)
            assert _agree(d.site(f"foot_{1 - stance}_site").xpos[[0, 2]], sw)
            assert _agree(d.subtree_com[m.body(robot.torso.name).id][[0, 2]], base + pm.com(q))


class _Pinocchio:
    """Pinocchio's model of the project's URDF, indexed in the floating coordinates' order."""

    def __init__(self, robot):
        pin = pytest.importorskip("pinocchio")
        self.pin = pin
        self.model = pin.buildModelFromXML(robot_urdf(robot))
        self.data = self.model.createData()
        names = ["root_x", "root_z", "root_pitch"] + [f"{j.name}_{leg}" for leg in (0, 1) for j in robot.joints]
        self.joints = [self.model.joints[self.model.getJointId(name)] for name in names]
        self.idx = [j.idx_v for j in self.joints]
        armature = np.zeros(self.model.nv)  # URDF has no rotor inertia: set it from the description
        armature[self.idx[3:]] = [j.armature for _leg in (0, 1) for j in robot.joints]
        self.model.armature = armature

    def q(self, x):
        """Pinocchio's configuration of floating coordinates x (unbounded hinges as (cos, sin))."""
        out = np.zeros(self.model.nq)
        for joint, xi in zip(self.joints, x):
            out[joint.idx_q: joint.idx_q + joint.nq] = (np.cos(xi), np.sin(xi)) if joint.nq == 2 else xi
        return out

    def v(self, x):
        out = np.zeros(self.model.nv)
        out[self.idx] = x
        return out


def test_pinocchio_mass_matrix_and_bias_match(robot, rng):
    """Pinocchio's crba and rnea (zero acceleration) on the URDF equal De and He to 1e-10 (both stance legs)."""
    pm, P = PlanarModel(robot), _Pinocchio(robot)
    for q, dq, base, vb in _states(pm, rng):
        for stance in (0, 1):
            qp = P.q(floating_qpos(pm, q, base, stance))
            M = P.pin.crba(P.model, P.data, qp)
            M = (np.triu(M) + np.triu(M, 1).T)[np.ix_(P.idx, P.idx)]
            bias = P.pin.rnea(P.model, P.data, qp, P.v(floating_qvel(pm, q, dq, vb, stance)),
                              np.zeros(P.model.nv))[P.idx]
            J = floating_jacobian(pm, q, stance)
            assert _agree(J.T @ M @ J, pm.De(q))
            assert _agree(J.T @ (M @ floating_bias(pm, q, dq) + bias), pm.He(q, dq))


def test_pinocchio_centre_of_mass_and_feet_match(robot, rng):
    """Pinocchio's centre of mass and foot frames (the arcs' centres) are the model's, to 1e-10 [m]."""
    pm, P = PlanarModel(robot), _Pinocchio(robot)
    lift = np.r_[0.0, pm.rho]
    for q, _dq, base, _vb in _states(pm, rng):
        for stance in (0, 1):
            qp = P.q(floating_qpos(pm, q, base, stance))
            assert _agree(P.pin.centerOfMass(P.model, P.data, qp)[[0, 2]], base + pm.com(q))
            P.pin.framesForwardKinematics(P.model, P.data, qp)
            foot = {leg: P.data.oMf[P.model.getFrameId(f"foot_{leg}")].translation[[0, 2]] for leg in (0, 1)}
            assert _agree(foot[1 - stance], base + pm.swing_foot(q) + lift)
            assert _agree(foot[stance], base + pm.contact_point(q) + lift)


def test_urdf_limits_are_the_description_limits():
    """The URDF's knee limits are RABBIT's [-2, 0] in Pinocchio; the hips are unbounded hinges."""
    rabbit = load_robot("rabbit")
    P = _Pinocchio(rabbit)
    for leg in (0, 1):
        knee = P.model.joints[P.model.getJointId(f"knee_{leg}")]
        assert knee.nq == 1
        assert (P.model.lowerPositionLimit[knee.idx_q], P.model.upperPositionLimit[knee.idx_q]) == (-2.0, 0.0)
        assert P.model.joints[P.model.getJointId(f"hip_{leg}")].nq == 2


def _pre_impact(pm: PlanarModel, rng):
    """Random configurations with both feet on the ground (swing foot found by Newton) and random rates."""
    for _ in range(8):
        q = rng.uniform(-0.4, 0.4, pm.n)
        q[-1] += np.pi
        q[0] = 0.3
        for _ in range(50):  # move the swing hip coordinate q[N] until the swing foot touches the ground
            y = pm.swing_foot(q)[1]
            q[pm.robot.n_links] -= y / pm.point_jacobian("swing_foot", q)[1, pm.robot.n_links]
        if abs(pm.swing_foot(q)[1]) < 1e-12:
            yield q, rng.uniform(-2.0, 2.0, pm.n)


def test_impact_stops_the_foot_and_keeps_angular_momentum(robot, rng):
    """After the impact the impacting foot is at rest, the angular momentum about it is unchanged and energy does not rise."""
    pm = PlanarModel(robot)
    n, checked = pm.n, 0
    for q, dq in _pre_impact(pm, rng):
        dqe, F2 = pm.impact_extended(q, dq)
        assert np.abs(pm.E2(q) @ dqe).max() < 1e-12 * max(1.0, np.abs(dq).max())
        about = pm.swing_foot(q)
        before = pm.angular_momentum(q, dq, about=about)
        after = pm.angular_momentum(q, dqe[:n], about=about, base_velocity=dqe[n:])
        assert abs(after - before) <= 1e-10 * max(1.0, abs(before))
        De = pm.De(q)
        ke_before = 0.5 * dq @ De[:n, :n] @ dq
        assert 0.5 * dqe @ De @ dqe <= ke_before * (1 + 1e-12)
        checked += 1
    assert checked >= 6


def test_relabelled_state_is_the_same_motion(rng):
    """RABBIT: after relabelling, the pinned model on the new stance foot gives every body the velocity it had."""
    pm = PlanarModel(load_robot("rabbit"))
    n, t = pm.n, pm._tree
    swap = np.arange(n)
    swap[t.stance], swap[t.swing] = t.swing, t.stance
    for q, dq in _pre_impact(pm, rng):
        dqe, _ = pm.impact_extended(q, dq)
        q_plus, dq_plus, _ = pm.impact(q, dq)
        v_old = np.einsum("bij,j->bi", pm.body_jacobians(q), dqe[:n]) + dqe[n:]
        v_new = np.einsum("bij,j->bi", pm.body_jacobians(q_plus), dq_plus)
        assert np.abs(v_new - v_old[swap]).max() < 1e-10
        origin = pm.swing_foot(q)
        assert np.abs(pm.body_points(q_plus) + origin - pm.body_points(q)[swap]).max() < 1e-12
