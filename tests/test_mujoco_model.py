"""The seed's walker in MuJoCo, its description's generated MJCF, against the closed-form oracle ThreeLinkModel.

The engines' coordinates are the generated MJCF's (:mod:`walker_mj.model.floating`, qvel = J dqe with the
extended coordinates qe = (q1, q2, q3, x_st, z_st)); the oracle is :class:`~oracle.three_link.ThreeLinkModel`
(the seed's closed form, written independently of the description and of MuJoCo).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from walker_mj.exceptions import SimulationError
from walker_mj.model.planar import PlanarModel
from oracle.three_link import ThreeLinkModel
from walker_mj.params import WalkerParams
from walker_mj.robot.description import three_link_description
from walker_mj.model.floating import floating_bias, floating_jacobian, floating_qpos, floating_qvel
from walker_mj.sim.mujoco_robot import RobotWalker
from walker_mj.sim.mujoco_settings import default_settings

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
IDS = ["default", "random1", "random2", "random3"]
ROT = 1e-8
"""Relative tolerance of the dynamics: the MJCF gives each point-mass leg a 1e-9 kg m^2 inertia (MuJoCo needs > 0)."""


def _walker(p: WalkerParams, rho: float | None = None) -> RobotWalker:
    st = default_settings() if rho is None else default_settings().replace(foot_radius=rho)
    return RobotWalker(three_link_description(p), st)


def _random_state(rng):
    q = np.array([rng.uniform(-0.5, 0.5), rng.uniform(-1.0, 1.0), math.pi + rng.uniform(-0.6, 0.6)])
    return q, rng.uniform(-3.0, 3.0, 3), rng.uniform(-1.0, 1.0, 2), rng.uniform(-1.0, 1.0, 2)


def _set(w: RobotWalker, q, dq, foot, foot_vel, stance: int) -> None:
    model = w.layout.model
    w.data.qpos[:] = floating_qpos(model, q, foot, stance)
    w.data.qvel[:] = floating_qvel(model, q, dq, foot_vel, stance)
    mujoco.mj_forward(w.model, w.data)


def _rel(a, b) -> float:
    return float(np.abs(np.asarray(a) - b).max() / max(1.0, np.abs(b).max()))


@pytest.mark.parametrize("params", PARAMS, ids=IDS)
def test_mass_matrix_equals_the_closed_form_extended_inertia(params):
    """MuJoCo's mass matrix seen in the extended coordinates, J^T M J, is ThreeLinkModel.De (rel. 1e-8)."""
    w, oracle, rng = _walker(params), ThreeLinkModel(params), np.random.default_rng(1)
    M = np.zeros((w.model.nv, w.model.nv))
    for stance in (0, 1):
        for _ in range(5):
            q, dq, foot, fv = _random_state(rng)
            _set(w, q, dq, foot, fv, stance)
            mujoco.mj_fullM(w.model, w.data, M)
            J = floating_jacobian(w.layout.model, q, stance)
            assert _rel(J.T @ M @ J, oracle.De(q)) < ROT


@pytest.mark.parametrize("params", PARAMS, ids=IDS)
def test_free_accelerations_and_motors_equal_the_closed_form(params):
    """Contacts off: MuJoCo's qacc is J ddqe + dJ/dt dqe with De ddqe + He = Be u of ThreeLinkModel, the motors
    driven by the layout's map of u (rel. 1e-8), and the motors' generalised force is Be u (1e-12 N m)."""
    w, oracle, rng = _walker(params), ThreeLinkModel(params), np.random.default_rng(2)
    w.model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    for stance in (0, 1):
        for _ in range(5):
            q, dq, foot, fv = _random_state(rng)
            u = rng.uniform(-50.0, 50.0, 2)
            w.data.ctrl[:] = w.layout.motors(u, stance)
            _set(w, q, dq, foot, fv, stance)
            J = floating_jacobian(w.layout.model, q, stance)
            Be_u = np.r_[oracle.B @ u, 0.0, 0.0]
            np.testing.assert_allclose(J.T @ w.data.qfrc_actuator, Be_u, atol=1e-12)
            ddqe = np.linalg.solve(oracle.De(q), Be_u - oracle.He(q, dq))  # He: any stance-foot velocity
            assert _rel(w.data.qacc, J @ ddqe + floating_bias(w.layout.model, q, dq)) < ROT


def test_maps_round_trip_for_both_stance_legs():
    """(q, dq) -> (qpos, qvel) -> the layout's (q, dq) is the identity, and so are u -> motors -> u (1e-12)."""
    w, rng = _walker(PARAMS[1]), np.random.default_rng(4)
    for stance in (0, 1):
        for _ in range(10):
            q, dq, foot, fv = _random_state(rng)
            _set(w, q, dq, foot, fv, stance)
            q2, dq2 = w.layout.state(w.data.qpos, w.data.qvel, stance)
            np.testing.assert_allclose(np.r_[q2, dq2], np.r_[q, dq], atol=1e-12)
            np.testing.assert_allclose(w.layout.stance_foot(w.layout.read(w.data.qpos, w.data.qvel, stance)), foot)
            u = rng.uniform(-10, 10, 2)
            tau = np.array(w.layout.motors(u, stance))
            order = [stance, 1 - stance]  # stance leg's motor first
            np.testing.assert_allclose(w.layout.u_from_stance_motors(tau[order]), u, atol=1e-12)


def test_points_sit_where_the_closed_form_puts_them():
    """Hip, torso centre of mass (hip and torso point masses), leg masses and both foot points in MuJoCo are the
    closed form's (1e-12 m)."""
    p = PARAMS[1]
    w, oracle, rng = _walker(p), ThreeLinkModel(p), np.random.default_rng(5)
    torso = mujoco.mj_name2id(w.model, mujoco.mjtObj.mjOBJ_BODY, "torso")
    site = [mujoco.mj_name2id(w.model, mujoco.mjtObj.mjOBJ_SITE, f"foot_{leg}_site") for leg in (0, 1)]
    xz = lambda v: np.array([v[0], v[2]])  # noqa: E731
    for stance in (0, 1):
        q, dq, foot, fv = _random_state(rng)
        _set(w, q, dq, foot, fv, stance)
        hip, top = oracle.point("hip", q), oracle.point("torso", q)
        np.testing.assert_allclose(xz(w.data.xpos[torso]), foot + hip, atol=1e-12)
        com = (p.m_hip * hip + p.m_torso * top) / (p.m_hip + p.m_torso)
        np.testing.assert_allclose(xz(w.data.xipos[torso]), foot + com, atol=1e-12)
        for leg, name in ((stance, "stance_mass"), (1 - stance, "swing_mass")):
            np.testing.assert_allclose(xz(w.data.xipos[w.leg_body[leg]]), foot + oracle.point(name, q), atol=1e-12)
        np.testing.assert_allclose(xz(w.data.site_xpos[site[stance]]), foot, atol=1e-12)
        np.testing.assert_allclose(xz(w.data.site_xpos[site[1 - stance]]), foot + oracle.swing_foot(q), atol=1e-12)


def test_home_pose_rests_on_both_feet_and_only_feet_collide():
    """At home the hip is r up and both foot spheres touch z = 0; only the feet and the floor collide, never the
    feet with each other."""
    p = PARAMS[2]
    w = _walker(p)
    mujoco.mj_resetDataKeyframe(w.model, w.data, mujoco.mj_name2id(w.model, mujoco.mjtObj.mjOBJ_KEY, "home"))
    mujoco.mj_forward(w.model, w.data)
    assert abs(w.data.xpos[mujoco.mj_name2id(w.model, mujoco.mjtObj.mjOBJ_BODY, "torso"), 2] - p.r) < 1e-12
    assert max(abs(w.foot_bottom(leg)) for leg in (0, 1)) < 1e-12
    m = w.model
    colliding = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) for g in range(m.ngeom) if m.geom_contype[g]}
    colliding |= {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) for g in range(m.ngeom) if m.geom_conaffinity[g]}
    assert colliding == {"foot_0", "foot_1", "floor"}
    f0, f1 = w.foot_geom
    assert not (m.geom_contype[f0] & m.geom_conaffinity[f1]) and not (m.geom_contype[f1] & m.geom_conaffinity[f0])


def test_total_mass_and_gravity_follow_params():
    """The compiled model's total mass and gravity are those of the WalkerParams (to the 15 significant digits the
    generated MJCF writes)."""
    for p in PARAMS:
        m = _walker(p).model
        assert abs(sum(m.body_mass) - p.m_total) < 1e-12
        assert abs(m.opt.gravity[2] + p.g) < 1e-14 * p.g


def test_every_element_is_named():
    """Every body, joint, geom, site, actuator, sensor, camera, light, material, texture and key has a name."""
    m = _walker(WalkerParams()).model
    kinds = {
        mujoco.mjtObj.mjOBJ_BODY: m.nbody,
        mujoco.mjtObj.mjOBJ_JOINT: m.njnt,
        mujoco.mjtObj.mjOBJ_GEOM: m.ngeom,
        mujoco.mjtObj.mjOBJ_SITE: m.nsite,
        mujoco.mjtObj.mjOBJ_ACTUATOR: m.nu,
        mujoco.mjtObj.mjOBJ_SENSOR: m.nsensor,
        mujoco.mjtObj.mjOBJ_CAMERA: m.ncam,
        mujoco.mjtObj.mjOBJ_LIGHT: m.nlight,
        mujoco.mjtObj.mjOBJ_MATERIAL: m.nmat,
        mujoco.mjtObj.mjOBJ_TEXTURE: m.ntex,
        mujoco.mjtObj.mjOBJ_KEY: m.nkey,
    }
    for kind, n in kinds.items():
        for i in range(1 if kind == mujoco.mjtObj.mjOBJ_BODY else 0, n):  # body 0 is the world
            assert mujoco.mj_id2name(m, kind, i), f"unnamed {kind.name} {i}"
    assert m.ncam >= 1 and mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "home") >= 0
    assert m.vis.global_.offwidth >= 1280 and m.vis.global_.offheight >= 960


def test_foot_collision_switch_takes_effect_at_run_time():
    """Disabling a foot's collision removes its floor contact, re-enabling brings it back."""
    w = _walker(WalkerParams())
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
    """A point foot's sphere of a tenth of the leg or more, or a missing models folder: a SimulationError."""
    with pytest.raises(SimulationError, match="foot_radius"):
        _walker(WalkerParams(), rho=0.5)
    monkeypatch.setenv("WALKER_MJ_MODELS", str(tmp_path))
    with pytest.raises(SimulationError, match="not found"):
        _walker(WalkerParams())


@pytest.mark.parametrize("rho", [0.001, 0.02, 0.05])
def test_resting_state_rolls_the_stance_sphere_without_slip(rho):
    """set_resting_state puts the stance sphere on the floor (1e-12 m) with its contact point at rest (1e-12 m/s)."""
    from walker_mj.gait.gaitfile import default_gait

    g = default_gait()
    w = _walker(g.params, rho)
    w.set_resting_state(*g.post_impact_state())
    geom = w.foot_geom[0]
    centre = w.data.geom_xpos[geom]
    vel = np.zeros(6)  # (angular, linear) at the geom centre, world frame
    mujoco.mj_objectVelocity(w.model, w.data, mujoco.mjtObj.mjOBJ_GEOM, geom, vel, 0)
    v_contact = vel[3:] + np.cross(vel[:3], np.array([0.0, 0.0, -rho]))
    assert centre[2] - rho == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(v_contact, 0.0, atol=1e-12)
    assert np.linalg.norm(vel[:3]) > 0.5  # the leg turns, so the check can fail


def test_step_length_is_the_arc_models_step_advance(rng):
    """The engines' step length (the layout's rolling contact points) at random q- and foot sphere radii equals the
    closed-form arc-foot model's step advance (1e-14 m)."""
    model = PlanarModel(three_link_description())
    for _ in range(20):
        rho = float(rng.uniform(0.001, 0.05))
        w = _walker(WalkerParams(), rho)
        q, stance = rng.normal(scale=0.4, size=3), int(rng.integers(2))
        qpos = floating_qpos(model, q, (0.0, 0.0), stance)
        expected = float(ThreeLinkModel(WalkerParams(foot_radius=rho)).step_advance(q))
        assert w.layout.step_length(q, qpos, stance) == pytest.approx(expected, abs=1e-14)
