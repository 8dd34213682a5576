"""Independent cross-checks of the general planar model: MuJoCo and Pinocchio on the generated models, the impact map."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from conftest import chain_robot
from walker_mj.compare import dynamics as rm
from walker_mj.model.planar import PlanarModel
from walker_mj.robot import load_robot
from walker_mj.robot.mjcf import robot_xml, scene_xml
from walker_mj.robot.urdf import robot_urdf
from walker_mj.sim.mujoco_settings import MujocoSettings

ROOT = Path(__file__).resolve().parents[1]
TOL = 1e-10
ROBOTS = {
    "rabbit": lambda: load_robot("rabbit"),
    "chain3_arc": lambda: chain_robot(3, 0.05),
    "chain2": lambda: chain_robot(2),
}


@pytest.fixture(params=sorted(ROBOTS))
def robot(request):
    """RABBIT and two made-up bipeds of the family (legs of 3 links with arc feet, of 2 links)."""
    return ROBOTS[request.param]()


def test_committed_rabbit_models_are_generated():
    """models/rabbit/ holds exactly what the generators write from walker_mj/data/robots/rabbit.json."""
    rabbit = load_robot("rabbit")
    folder = ROOT / "models" / "rabbit"
    assert (folder / "rabbit.xml").read_text() == robot_xml(rabbit, MujocoSettings.from_mjcf())
    assert (folder / "scene.xml").read_text() == scene_xml(rabbit)
    assert (folder / "rabbit.urdf").read_text() == robot_urdf(rabbit)


def test_rabbit_scene_loads_with_knee_limits_and_armature():
    """The committed RABBIT scene compiles: 7 dofs, 4 motors, knee range [-2, 0], armature 0.83 on every motor joint."""
    m = mujoco.MjModel.from_xml_path(str(ROOT / "models" / "rabbit" / "scene.xml"))
    assert (m.nq, m.nv, m.nu) == (7, 7, 4)
    for leg in (0, 1):
        knee = m.joint(f"knee_{leg}")
        assert knee.limited[0] and np.array_equal(m.jnt_range[knee.id], [-2.0, 0.0])
        assert not m.joint(f"hip_{leg}").limited[0]
        for j in ("hip", "knee"):
            assert m.dof_armature[m.joint(f"{j}_{leg}").dofadr[0]] == pytest.approx(0.83, rel=1e-12)


def test_mujoco_agrees_with_the_model(robot):
    """MuJoCo's mj_fullM, qfrc_bias (mapped to (q, x_st, y_st)), foot sites and centre of mass equal the model's to 1e-10."""
    res = rm.mujoco_residuals(robot, rm.model_states(PlanarModel(robot), 12, seed=1))
    assert max(res.values()) < TOL, res


def test_pinocchio_agrees_with_the_model(robot):
    """Pinocchio's crba, rnea at zero acceleration, foot frames and centre of mass on the URDF equal the model's to 1e-10."""
    pytest.importorskip("pinocchio")
    res = rm.pinocchio_residuals(robot, rm.model_states(PlanarModel(robot), 12, seed=2))
    assert max(res.values()) < TOL, res


def test_a_wrong_model_is_caught(robot):
    """The checks are sharp: engines without the rotor inertia miss the geared model by about the 0.83 kg m^2 armature."""
    import dataclasses

    bare = dataclasses.replace(robot, joints=tuple(dataclasses.replace(j, rotor_inertia=0.0) for j in robot.joints))
    model = PlanarModel(robot)
    states = rm.model_states(model, 2)
    assert rm.mujoco_residuals(bare, states, model)["mass_matrix"] > 1e-3
    if _has_pinocchio():
        assert rm.pinocchio_residuals(bare, states, model)["mass_matrix"] > 1e-3


def _has_pinocchio() -> bool:
    try:
        import pinocchio  # noqa: F401
    except ImportError:
        return False
    return True


def test_urdf_limits_are_the_description_limits():
    """The URDF's knee limits are RABBIT's [-2, 0] in Pinocchio; the hips are unbounded hinges."""
    pytest.importorskip("pinocchio")
    P = rm.PinocchioModel(load_robot("rabbit"))
    for leg in (0, 1):
        knee = P.model.joints[P.model.getJointId(f"knee_{leg}")]
        assert knee.nq == 1
        assert (P.model.lowerPositionLimit[knee.idx_q], P.model.upperPositionLimit[knee.idx_q]) == (-2.0, 0.0)
        assert P.model.joints[P.model.getJointId(f"hip_{leg}")].nq == 2


def test_impact_stops_the_foot_and_keeps_angular_momentum(robot):
    """After the impact the foot is at rest, the angular momentum about it is unchanged and the energy does not rise."""
    model = PlanarModel(robot)
    res = rm.impact_residuals(model, rm.touchdown_states(model, 8))
    assert res["foot_velocity"] < 1e-12 and res["angular_momentum"] < 1e-10 and res["energy_gain"] <= 1e-12, res


def test_relabelled_state_is_the_same_motion():
    """RABBIT: after relabelling, the pinned model on the new stance foot gives every body its position and velocity."""
    model = PlanarModel(load_robot("rabbit"))
    n, t = model.n, model.tree
    swap = np.arange(n)
    swap[t.stance], swap[t.swing] = t.swing, t.stance
    for q, dq in rm.touchdown_states(model, 6):
        dqe, _ = model.impact_extended(q, dq)
        q_plus, dq_plus, _ = model.impact(q, dq)
        v_old = np.einsum("bij,j->bi", model.body_jacobians(q), dqe[:n]) + dqe[n:]
        v_new = np.einsum("bij,j->bi", model.body_jacobians(q_plus), dq_plus)
        assert np.abs(v_new - v_old[swap]).max() < 1e-10
        assert np.abs(model.body_points(q_plus) + model.swing_foot(q) - model.body_points(q)[swap]).max() < 1e-12


def test_floating_map_rejects_a_third_leg():
    """stance must be leg 0 or 1: anything else is a ValueError naming stance."""
    from walker_mj.model.floating import floating_qpos

    model = PlanarModel(load_robot("rabbit"))
    with pytest.raises(ValueError, match="stance must be leg 0 or 1"):
        floating_qpos(model, np.zeros(model.n), stance=2)


def test_top_level_api_loads_a_robot():
    """walker_mj.load_robot and walker_mj.PlanarModel give RABBIT's five-coordinate model of 32 kg."""
    import walker_mj

    model = walker_mj.PlanarModel(walker_mj.load_robot("rabbit"))
    assert model.n == 5 and model.m_total == pytest.approx(32.0, rel=1e-15)
