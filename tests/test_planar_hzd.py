"""RABBIT's HZD gait: the committed design meets FROST's problem, and the ideal hybrid model walks it."""

from __future__ import annotations


import numpy as np
import pytest

from walker_mj.gait.planar_gaitfile import GAIT_DIR, load_planar_gait, without_rotors
from walker_mj.gait.planar_hzd import PlanarZeroDynamics, impact_invariant
from walker_mj.gait.planar_optimize import GaitProblem, evaluate, pack
from walker_mj.model.planar import PlanarModel
from walker_mj.robot import load_robot
from walker_mj.sim.planar_ideal import simulate_planar

GAIT = GAIT_DIR / "rabbit_frost.json"
FINE = GaitProblem(n_grid=201, margin=0.0)
"""The design's problem checked on a finer grid than its 41 nodes, without the design's margins."""


def _assert_feasible(out: dict) -> None:
    """Foot on the ground at q- (1e-9 m); fixed point and speed to 1e-6 relative (the 41-node design's
    quadrature error, measured 2e-7); every inequality on the fine grid."""
    foot, fixed, speed = out["eq"]
    assert abs(foot) < 1e-9
    assert abs(fixed) < 1e-6 * out["metrics"]["zeta_minus"] and abs(speed) < 1e-6
    assert out["ineq"].min() >= -1e-9


@pytest.fixture(scope="module")
def gait():
    hzd, zeta_minus, doc = load_planar_gait(GAIT)
    zd = PlanarZeroDynamics.build(hzd, 401)
    return hzd, zd, zd.orbit(), doc


@pytest.fixture(scope="module")
def walk(gait):
    """Ten steps of the ideal hybrid model from the designed post-impact state."""
    hzd, zd, orbit, _ = gait
    q0, dq0, _ = hzd.model.impact(zd.q[-1], orbit["dq"][-1])
    return simulate_planar(hzd, q0, dq0, steps=10)


def test_design_meets_frost_constraints(gait):
    """On a 201-point grid: speed 0.75 m/s, clearance >= 0.1 m, |tau| <= 100 N m, 0.25-0.75 s, knees not hyperextended."""
    hzd, zd, _, doc = gait
    out = evaluate(hzd.model, FINE, np.array(doc["x"]))
    _assert_feasible(out)
    m = out["metrics"]
    assert abs(m["speed"] - 0.75) < 1e-6 and m["clearance_mid"] >= 0.1 - 1e-6
    assert m["peak_torque"] <= 100.0 and 0.25 <= m["period"] <= 0.75 and m["max_knee"] <= 0.0


def test_zero_dynamics_fixed_point_is_periodic(gait):
    """zeta- at the fixed point reproduces itself through the impact: delta^2 zeta* - V(theta-) = zeta* (1e-9 relative)."""
    _, zd, _, _ = gait
    assert 0.0 < zd.delta2 < 1.0
    assert abs(zd.delta2 * zd.zeta_star - zd.V[-1] - zd.zeta_star) <= 1e-9 * zd.zeta_star


def test_impact_invariance_outputs_zero_after_impact(gait):
    """From the designed pre-impact state on the surface, y and dy are zero after the impact to 1e-9."""
    hzd, zd, orbit, _ = gait
    q_plus, dq_plus, _ = hzd.model.impact(zd.q[-1], orbit["dq"][-1])
    y, dy = hzd.outputs(q_plus, dq_plus)
    assert np.abs(y).max() < 1e-9 and np.abs(dy).max() < 1e-9


def test_impact_invariance_for_other_interiors():
    """Any q- and interior coefficients give an HZD whose outputs vanish after the impact (1e-9)."""
    model = PlanarModel(load_robot("rabbit"))
    rng = np.random.default_rng(3)
    hzd0, _, _ = load_planar_gait(GAIT)
    for _ in range(5):
        x = pack(hzd0, 1.0)
        q_minus = x[:5] + 0.02 * rng.standard_normal(5)
        interior = hzd0.alpha[:, 2:-1] + 0.1 * rng.standard_normal((4, 3))
        hzd = impact_invariant(model, q_minus, interior)
        q_s, dq_s, _ = hzd.surface(np.array(hzd.theta_minus))
        q_plus, dq_plus, _ = model.impact(q_s, -0.8 * dq_s)
        y, dy = hzd.outputs(q_plus, dq_plus)
        assert np.abs(y).max() < 1e-9 and np.abs(dy).max() < 1e-9


def test_ideal_model_walks_ten_steps_on_the_orbit(gait, walk):
    """Ten steps: status ok, each period within 1e-6 relative of the zero dynamics' and dq- within 1e-7 rad/s."""
    _, zd, orbit, _ = gait
    assert walk.status == "ok" and len(walk.periods) == 10
    assert np.abs(np.array(walk.periods) / orbit["period"] - 1.0).max() < 1e-6
    assert max(np.abs(d - orbit["dq"][-1]).max() for d in walk.dq_minus) < 1e-7
    assert max(np.abs(q - zd.q[-1]).max() for q in walk.q_minus) < 1e-9


def test_walk_outputs_zero_after_every_impact(walk):
    """The full-order walk's outputs (y, dy) right after each impact stay below 1e-9."""
    assert max(walk.post_impact_outputs) < 1e-9


def test_full_order_follows_the_restricted_poincare_map(gait):
    """Started on the surface off the fixed point (zeta- 18 % high), the walk's zeta- obey zeta_{k+1} = delta^2 zeta_k - V(theta-) (1e-8 relative)."""
    hzd, zd, _, _ = gait
    model = hzd.model
    orbit = zd.orbit(1.3 * zd.zeta_star)  # the step after a pre-impact zeta of 1.3 zeta*
    zeta0 = float(zd.zeta(1.3 * zd.zeta_star)[-1])  # this step's own pre-impact zeta, where the walk starts
    q0, dq0, _ = model.impact(zd.q[-1], orbit["dq"][-1])
    walk = simulate_planar(hzd, q0, dq0, steps=3)
    assert walk.status == "ok"
    sigma = [float(model.D(q)[0] @ dq) for q, dq in zip(walk.q_minus, walk.dq_minus)]
    zetas = 0.5 * np.array(sigma) ** 2
    predicted = zd.delta2 * zeta0 - zd.V[-1]
    for z in zetas:
        assert abs(z - predicted) <= 1e-8 * predicted
        predicted = zd.delta2 * predicted - zd.V[-1]
    assert abs(zetas[-1] - zd.zeta_star) < abs(zeta0 - zd.zeta_star)  # converging: delta^2 < 1


def test_no_rotor_design_is_a_different_robot():
    """The no-rotor gait file is designed on D without the armature (0.83 kg m^2 per joint) and meets the same constraints."""
    hzd, _, doc = load_planar_gait(GAIT_DIR / "rabbit_frost_no_rotor.json")
    assert not doc["rotor_inertia_modelled"]
    bare = PlanarModel(without_rotors(load_robot("rabbit")))
    q = np.array([0.1, -0.3, 0.4, -0.3, 3.0])
    assert np.allclose(hzd.model.D(q), bare.D(q), atol=1e-14)
    _assert_feasible(evaluate(hzd.model, FINE, np.array(doc["x"])))


def test_bad_arguments_raise_value_errors():
    """Wrong shapes and counts raise ValueError naming the argument."""
    model = PlanarModel(load_robot("rabbit"))
    with pytest.raises(ValueError, match="q_minus"):
        impact_invariant(model, np.zeros(4), np.zeros((4, 3)))
    with pytest.raises(ValueError, match="interior"):
        impact_invariant(model, np.zeros(5), np.zeros((3, 3)))
    hzd, _, _ = load_planar_gait(GAIT)
    with pytest.raises(ValueError, match="n_grid"):
        PlanarZeroDynamics.build(hzd, 40)
    with pytest.raises(ValueError, match="steps"):
        simulate_planar(hzd, np.zeros(5), np.zeros(5), steps=0)


@pytest.mark.slow
def test_mujoco_walks_near_the_ideal_orbit(gait):
    """MuJoCo (the generated MJCF) through the one walking loop: 10 steps, period within 1 % and dq- within 1 % of
    the ideal."""
    import walker_mj

    _, _, orbit, _ = gait
    run = walker_mj.simulate(GAIT, engine="mujoco", steps=10, robot="rabbit")
    assert run.status == "ok" and run.n_steps == 10, run.message
    assert np.abs(run.column("period") / orbit["period"] - 1.0).max() < 0.01
    scale = np.abs(orbit["dq"][-1]).max()
    assert max(np.abs(np.array(s.dq_minus) - orbit["dq"][-1]).max() for s in run.steps) < 0.01 * scale


def test_full_order_eigenvalues_match_the_zero_dynamics(gait):
    """The full-order Poincare map's largest eigenvalue is delta^2 (1e-5); the transverse ones are below 1e-3."""
    from walker_mj.sim.planar_poincare import poincare_jacobian

    hzd, zd, orbit, _ = gait
    q0, dq0, _ = hzd.model.impact(zd.q[-1], orbit["dq"][-1])
    ev = np.linalg.eigvals(poincare_jacobian(hzd, np.r_[q0, dq0]))
    ev = ev[np.argsort(-np.abs(ev))]
    assert abs(ev[0] - zd.delta2) < 1e-5
    assert np.abs(ev[1:]).max() < 1e-3
