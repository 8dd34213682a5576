"""The feedback-linearising HZD controller."""

import numpy as np
import pytest

from walker_mj.control.hzd import HZDController
from walker_mj.gait.bezier import bezier, bezier_derivs
from walker_mj.gait.virtual_constraints import SEED_F_PUBLISHED, from_seed_f


@pytest.fixture
def setup(model):
    vc, _ = from_seed_f(model, SEED_F_PUBLISHED)
    return model, vc, HZDController(model, vc)


def test_bezier_derivatives_match_finite_differences(rng):
    """db/ds and d2b/ds2 equal central finite differences of b(s)."""
    alpha = rng.normal(size=(2, 6))
    s = np.linspace(0.05, 0.95, 19)
    eps = 1e-5
    b, db, ddb = bezier_derivs(alpha, s)
    np.testing.assert_allclose(db, (bezier(alpha, s + eps) - bezier(alpha, s - eps)) / (2 * eps), atol=1e-7)
    np.testing.assert_allclose(ddb, (bezier(alpha, s + eps) - 2 * b + bezier(alpha, s - eps)) / eps**2, atol=1e-3)
    # end points interpolate the first and last coefficients
    np.testing.assert_allclose(bezier(alpha, np.array([0.0, 1.0])), alpha[:, [0, -1]].T, atol=1e-14)


def test_scalar_and_vector_constraint_evaluation_agree(setup, rng):
    """The fast scalar path of the virtual constraints equals the vectorised Bernstein path."""
    _, vc, _ = setup
    for s in rng.uniform(0, 1, 10):
        for a, b in zip(vc.eval_s(float(s)), vc.eval_s(np.array([s]))):
            np.testing.assert_allclose(a, b[0], atol=1e-12)


def test_output_dynamics_are_linearised(setup, rng):
    """Off the manifold, the closed loop obeys d2h/dt2 = -Kp h - Kd dh/dt (correct sign of eq. 37)."""
    model, vc, ctrl = setup
    for _ in range(20):
        s = rng.uniform(0, 1)
        q = vc.q_of_s(np.array(s)) + rng.normal(scale=0.05, size=3) * np.array([0, 1, 1])
        dq = rng.normal(scale=1.0, size=3)
        u = ctrl.torque(q, dq)
        ddq = model.accel(q, dq, u)
        h, dh = ctrl.outputs(q, dq)
        _, db, ddb = vc.eval_q1(q[0])
        ddh = ddq[1:] - db * ddq[0] - ddb * dq[0] ** 2
        np.testing.assert_allclose(ddh, -ctrl.kp * h - ctrl.kd * dh, rtol=1e-8, atol=1e-6)


def test_seed_sign_slip_does_not_linearise(setup):
    """The seed's printed law u = -(LgLfh)^-1 (nu - Lf2h) fails to give the linear output dynamics."""
    model, vc, ctrl = setup
    q = vc.q_of_s(np.array(0.3)) + np.array([0, 0.02, -0.03])
    dq = np.array([-1.5, 1.0, 0.5])
    h, lfh, lf2h, lglfh = ctrl.lie_derivatives(q, dq)
    nu = ctrl.kd * lfh + ctrl.kp * h
    u_seed = -np.linalg.solve(lglfh, nu - lf2h)
    ddq = model.accel(q, dq, u_seed)
    _, db, ddb = vc.eval_q1(q[0])
    ddh = ddq[1:] - db * ddq[0] - ddb * dq[0] ** 2
    # it leaves 2 Lf^2 h uncancelled
    np.testing.assert_allclose(ddh, 2 * lf2h - ctrl.kp * h - ctrl.kd * lfh, rtol=1e-8, atol=1e-6)
    assert np.linalg.norm(ddh - (-ctrl.kp * h - ctrl.kd * lfh)) > 1.0


def test_on_manifold_torques_reproduce_seed_zero_dynamics(setup, rng):
    """On the zero-dynamics manifold the controller's torques give ddq1 of the seed's eq. 33 and keep h'' = 0."""
    model, vc, ctrl = setup
    for _ in range(20):
        s = rng.uniform(0, 1)
        dq1 = rng.uniform(-2.5, -0.5)
        q = vc.q_of_s(np.array(s))
        dq = vc.lam(np.array(s)) * dq1
        h, dh = ctrl.outputs(q, dq)
        np.testing.assert_allclose(h, 0, atol=1e-12)
        np.testing.assert_allclose(dh, 0, atol=1e-12)
        u = ctrl.torque(q, dq)
        ddq = model.accel(q, dq, u)
        # eq. 33: first row of the dynamics has no input
        D, Hv = model.D(q), model.H(q, dq)
        assert abs(D[0] @ ddq + Hv[0]) < 1e-9
        # the accelerations are tangent to the manifold: ddq_b = b' ddq1 + b'' dq1^2
        _, db, ddb = vc.eval_q1(q[0])
        np.testing.assert_allclose(ddq[1:], db * ddq[0] + ddb * dq1**2, atol=1e-8)
        # and ddq1 from the reduced equation alone
        lam = vc.lam(np.array(s))
        ddq1 = -(D[0, 1:] @ (ddb * dq1**2) + Hv[0]) / (D[0] @ lam)
        assert ddq[0] == pytest.approx(ddq1, rel=1e-9, abs=1e-9)


def test_torque_limit_saturates(setup):
    """With a torque limit the controller never commands more than the limit."""
    model, vc, _ = setup
    ctrl = HZDController(model, vc, torque_limit=5.0)
    q = vc.q_of_s(np.array(0.2)) + np.array([0, 0.2, -0.2])
    u = ctrl.torque(q, np.array([-1.0, 3.0, -2.0]))
    assert np.all(np.abs(u) <= 5.0 + 1e-12)
    assert np.max(np.abs(u)) == pytest.approx(5.0)
