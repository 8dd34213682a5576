"""The MJCF walker against the analytic extended model, and the coordinate maps."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from walker_mj.exceptions import SimulationError
from walker_mj.model.three_link import ThreeLinkModel
from walker_mj.compare import dynamics as dyn
from walker_mj.compare.free_dynamics import free_residuals
from walker_mj.model.planar import PlanarModel
from walker_mj.robot.description import three_link_description
from walker_mj.params import WalkerParams
from walker_mj.sim import mujoco_model as mm

RNG = np.random.default_rng(20261213)


def _random_params(rng) -> WalkerParams:
    return WalkerParams(
        r=rng.uniform(0.6, 1.4),
        l=rng.uniform(0.2, 0.9),
        m=rng.uniform(2.0, 10.0),
        m_hip=rng.uniform(5.0, 25.0),
        m_torso=rng.uniform(3.0, 20.0),
        g=rng.uniform(9.0, 10.5),
    )


PARAMS = [WalkerParams()] + [_random_params(RNG) for _ in range(3)]


def _random_state(rng):
    q = np.array([rng.uniform(-0.5, 0.5), rng.uniform(-1.0, 1.0), math.pi + rng.uniform(-0.6, 0.6)])
    dq = rng.uniform(-3.0, 3.0, 3)
    foot = rng.uniform(-1.0, 1.0, 2)
    foot_vel = rng.uniform(-1.0, 1.0, 2)
    return q, dq, foot, foot_vel


@pytest.mark.parametrize("params", PARAMS, ids=["default", "random1", "random2", "random3"])
def test_mass_matrix_equals_analytic_extended_inertia(params):
    """J^T M J of MuJoCo's mass matrix (the description's generated MJCF) equals De of the analytic model (rel. error
    <= 1e-6; <= 1e-12 with the MJCF's 1e-9 kg m^2 floor inertias in the model)."""
    robot = three_link_description(params)
    model = PlanarModel(robot)
    states = dyn.model_states(model, 10, seed=1)
    assert dyn.mujoco_residuals(robot, states, model)["mass_matrix"] < 1e-6
    assert dyn.mujoco_residuals(robot, states, PlanarModel(dyn.mjcf_inertias(robot)))["mass_matrix"] < 1e-12


@pytest.mark.parametrize("params", PARAMS, ids=["default", "random1", "random2", "random3"])
def test_free_accelerations_equal_analytic_extended_model(params):
    """With contacts off, MuJoCo's accelerations satisfy De qe'' + He = Be u (rel. error <= 1e-6)."""
    robot = three_link_description(params)
    model = PlanarModel(robot)
    assert free_residuals(robot, dyn.model_states(model, 10, seed=2), model)["free_acceleration"] < 1e-6


def test_motor_torques_do_the_virtual_work_of_u():
    """The hip motors' generalized force equals J^T Be u for either stance leg."""
    w = mm.MujocoWalker(scene=False)
    rng = np.random.default_rng(3)
    for stance in (0, 1):
        q, dq, foot, fv = _random_state(rng)
        u = rng.uniform(-50.0, 50.0, 2)
        w.data.ctrl[:] = mm.ctrl_from_u(u, stance)
        w.set_state(stance, q, dq, foot, fv)
        J = mm.extended_jacobian(w.data.qpos, stance, w.r)
        Be_u = np.concatenate([ThreeLinkModel.B @ u, np.zeros(2)])
        np.testing.assert_allclose(w.data.qfrc_actuator, J.T @ Be_u, atol=1e-12)


def test_mapping_round_trips_both_ways():
    """seed -> qpos/qvel -> seed and qpos/qvel -> seed -> qpos/qvel are identities, for both stance legs."""
    rng = np.random.default_rng(4)
    r = 0.9
    for stance in (0, 1):
        for _ in range(20):
            q, dq, foot, fv = _random_state(rng)
            qpos = mm.qpos_from_seed(q, stance, r, foot)
            qvel = mm.qvel_from_seed(q, dq, stance, r, fv)
            q2, dq2, foot2, fv2 = mm.seed_from_state(qpos, qvel, stance, r)
            np.testing.assert_allclose(
                np.concatenate([q2, dq2, foot2, fv2]), np.concatenate([q, dq, foot, fv]), atol=1e-12
            )
            qpos0, qvel0 = rng.uniform(-1, 1, 5), rng.uniform(-2, 2, 5)
            qs, dqs, f, fvel = mm.seed_from_state(qpos0, qvel0, stance, r)
            np.testing.assert_allclose(mm.qpos_from_seed(qs, stance, r, f), qpos0, atol=1e-12)
            np.testing.assert_allclose(mm.qvel_from_seed(qs, dqs, stance, r, fvel), qvel0, atol=1e-12)
            u = rng.uniform(-10, 10, 2)
            np.testing.assert_allclose(mm.u_from_ctrl(mm.ctrl_from_u(u, stance), stance), u, atol=1e-12)
            ctrl = rng.uniform(-10, 10, 2)
            np.testing.assert_allclose(mm.ctrl_from_u(mm.u_from_ctrl(ctrl, stance), stance), ctrl, atol=1e-12)


def test_seed_points_match_mujoco_positions():
    """Hip, torso mass, leg masses and both foot points sit where the seed's kinematics put them."""
    p = PARAMS[1]
    w = mm.MujocoWalker(p)
    model = ThreeLinkModel(p)
    rng = np.random.default_rng(5)
    bid = lambda n: mujoco.mj_name2id(w.model, mujoco.mjtObj.mjOBJ_BODY, n)  # noqa: E731
    for stance in (0, 1):
        q, dq, foot, fv = _random_state(rng)
        w.set_state(stance, q, dq, foot, fv)
        xz = lambda v: np.array([v[0], v[2]])  # noqa: E731
        np.testing.assert_allclose(xz(w.data.xpos[bid("torso")]), foot + model.point("hip", q), atol=1e-12)
        np.testing.assert_allclose(xz(w.data.xpos[bid("torso_mass")]), foot + model.point("torso", q), atol=1e-12)
        np.testing.assert_allclose(
            xz(w.data.xipos[w.leg_body[stance]]), foot + model.point("stance_mass", q), atol=1e-12
        )
        np.testing.assert_allclose(
            xz(w.data.xipos[w.leg_body[1 - stance]]), foot + model.point("swing_mass", q), atol=1e-12
        )
        np.testing.assert_allclose(w.foot_point(stance), foot, atol=1e-12)
        np.testing.assert_allclose(w.foot_point(1 - stance), foot + model.swing_foot(q), atol=1e-12)


def test_feet_lowest_point_is_r_below_hip_and_only_feet_collide():
    """At home both foot spheres touch z=0 with a vertical leg, and only the feet and the floor can collide."""
    p = PARAMS[2]
    w = mm.MujocoWalker(p)
    mujoco.mj_resetDataKeyframe(w.model, w.data, mujoco.mj_name2id(w.model, mujoco.mjtObj.mjOBJ_KEY, "home"))
    mujoco.mj_forward(w.model, w.data)
    hip = mujoco.mj_name2id(w.model, mujoco.mjtObj.mjOBJ_BODY, "torso")
    assert abs(w.data.xpos[hip, 2] - p.r) < 1e-12
    for leg in (0, 1):
        assert abs(w.foot_bottom(leg)) < 1e-12
    colliding = {
        mujoco.mj_id2name(w.model, mujoco.mjtObj.mjOBJ_GEOM, g)
        for g in range(w.model.ngeom)
        if w.model.geom_contype[g] or w.model.geom_conaffinity[g]
    }
    assert colliding == {"foot_0", "foot_1", "floor"}
    # the feet never collide with each other
    c0, a0 = w.model.geom_contype[w.foot_geom[0]], w.model.geom_conaffinity[w.foot_geom[0]]
    c1, a1 = w.model.geom_contype[w.foot_geom[1]], w.model.geom_conaffinity[w.foot_geom[1]]
    assert not (c0 & a1) and not (c1 & a0)


def test_total_mass_and_gravity_follow_params():
    """The compiled model's total mass and gravity are those of the WalkerParams."""
    for p in PARAMS:
        m = mm.load_model(p)
        assert abs(sum(m.body_mass) - p.m_total) < 1e-12
        assert abs(m.opt.gravity[2] + p.g) < 1e-15


def test_every_element_is_named():
    """Every body, joint, geom, site, actuator, sensor, camera, light, material, texture and key has a name."""
    m = mm.load_model(scene=True)
    kinds = {
        mujoco.mjtObj.mjOBJ_BODY: m.nbody,
        mujoco.mjtObj.mjOBJ_JOINT: m.njnt,
        mujoco.mjtObj.mjOBJ_GEOM: m.ngeom,
        mujoco.mjtObj.mjOBJ_SITE: m.nsite,
        mujoco.mjtObj.mjOBJ_ACTUATOR: m.nu,
        mujoco.mjtObj.mjOBJ_CAMERA: m.ncam,
        mujoco.mjtObj.mjOBJ_LIGHT: m.nlight,
        mujoco.mjtObj.mjOBJ_MATERIAL: m.nmat,
        mujoco.mjtObj.mjOBJ_TEXTURE: m.ntex,
        mujoco.mjtObj.mjOBJ_KEY: m.nkey,
    }
    for kind, n in kinds.items():
        start = 1 if kind == mujoco.mjtObj.mjOBJ_BODY else 0  # body 0 is the world
        for i in range(start, n):
            assert mujoco.mj_id2name(m, kind, i), f"unnamed {kind.name} {i}"
    for i in range(m.nsensor):
        assert mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_SENSOR, i), f"unnamed sensor {i}"
    assert m.ncam >= 1 and m.nkey >= 1
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "home") >= 0
    assert m.vis.global_.offwidth >= 1280 and m.vis.global_.offheight >= 960


def test_foot_collision_switch_takes_effect_at_run_time():
    """Disabling a foot's collision removes its floor contact, re-enabling brings it back."""
    w = mm.MujocoWalker()
    w.data.qpos[:] = [0.0, -0.002, 0.0, 0.0, 0.0]  # both feet 2 mm in the floor
    feet = lambda: sorted(int(w.data.contact[i].geom[1]) for i in range(w.data.ncon))  # noqa: E731
    mujoco.mj_forward(w.model, w.data)
    assert feet() == sorted(w.foot_geom)
    w.set_foot_collision(1, False)
    mujoco.mj_forward(w.model, w.data)
    assert feet() == [w.foot_geom[0]] and not w.foot_collision(1)
    w.set_foot_collision(0, False)
    mujoco.mj_forward(w.model, w.data)
    assert w.data.ncon == 0
    w.set_foot_collision(1, True)
    mujoco.mj_forward(w.model, w.data)
    assert feet() == [w.foot_geom[1]] and w.foot_collision(1)


def test_bad_arguments_raise_simulation_error(monkeypatch, tmp_path):
    """A missing models folder or invalid options give a SimulationError, not a traceback."""
    with pytest.raises(SimulationError):
        mm.qpos_from_seed([0, 0, 0], 2, 1.0)
    with pytest.raises(SimulationError):
        mm.load_model(foot_radius=0.5)
    monkeypatch.setenv("WALKER_MJ_MODELS", str(tmp_path))
    with pytest.raises(SimulationError, match="not found"):
        mm.load_model()


def test_jdot_qvel_matches_finite_differences():
    """jdot_qvel equals (J(qpos + h qvel) - J(qpos - h qvel)) / 2h applied to qvel, for both stance legs."""
    rng = np.random.default_rng(3)
    r = WalkerParams().r
    for stance in (0, 1):
        for _ in range(5):
            q, dq, foot, fv = _random_state(rng)
            qpos = mm.qpos_from_seed(q, stance, r, foot)
            qvel = mm.qvel_from_seed(q, dq, stance, r, fv)
            h = 1e-6
            dJ = (
                mm.extended_jacobian(qpos + h * qvel, stance, r) - mm.extended_jacobian(qpos - h * qvel, stance, r)
            ) / (2 * h)
            np.testing.assert_allclose(mm.jdot_qvel(qpos, qvel, stance, r), dJ @ qvel, atol=1e-6)


@pytest.mark.parametrize("rho", [0.001, 0.02, 0.05])
def test_resting_state_rolls_the_stance_sphere_without_slip(rho):
    """set_resting_state puts the stance sphere on the floor (1e-12 m) with its contact point at rest (1e-12 m/s)."""
    from walker_mj.gait.gaitfile import default_gait

    g = default_gait()
    w = mm.MujocoWalker(g.params, foot_radius=rho)
    q, dq = g.post_impact_state()
    w.set_resting_state(q, dq)
    geom = w.foot_geom[0]
    centre = w.data.geom_xpos[geom]
    vel = np.zeros(6)  # (angular, linear) at the geom centre, world frame
    mujoco.mj_objectVelocity(w.model, w.data, mujoco.mjtObj.mjOBJ_GEOM, geom, vel, 0)
    contact = centre - np.array([0.0, 0.0, rho])
    v_contact = vel[3:] + np.cross(vel[:3], contact - centre)
    assert centre[2] - rho == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(v_contact, 0.0, atol=1e-12)
    assert np.linalg.norm(vel[:3]) > 0.5  # the leg turns, so the check can fail


def test_step_length_is_the_arc_models_step_advance(rng):
    """The engines' step length equals ThreeLinkModel.step_advance at random q- and foot radii (1e-14 m)."""
    for _ in range(20):
        rho = float(rng.uniform(0.0, 0.05))
        model = ThreeLinkModel(WalkerParams(foot_radius=rho))
        q = rng.normal(scale=0.4, size=3)
        assert mm.step_length(q, model.params.r, rho) == pytest.approx(float(model.step_advance(q)), abs=1e-14)
