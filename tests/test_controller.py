"""The feedback-linearising HZD controller."""

import numpy as np
import pytest

from walker_mj.control.hzd import HZDController
from walker_mj.model.actuation import to_motor, to_seed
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
    """With a torque limit neither hip motor is commanded more than the limit."""
    model, vc, _ = setup
    ctrl = HZDController(model, vc, torque_limit=5.0)
    q = vc.q_of_s(np.array(0.2)) + np.array([0, 0.2, -0.2])
    u = ctrl.torque(q, np.array([-1.0, 3.0, -2.0]))
    tau = to_motor(u)
    assert np.all(np.abs(tau) <= 5.0 + 1e-12)
    assert np.max(np.abs(tau)) == pytest.approx(5.0)
    assert ctrl.n_saturated == 1 and ctrl.demand_peak > 5.0


def _off_surface(vc, rng, s):
    q = vc.q_of_s(np.array(s)) + rng.normal(scale=0.05, size=3) * np.array([0, 1, 1])
    return q, rng.normal(scale=1.0, size=3) + np.array([-1.5, 0.0, 0.0])


def test_packed_law_equals_numpy_lie_derivatives_with_limit_and_correction(setup, rng):
    """The packed law (torque, scalar(), the kernels' source) is the numpy Lie-derivative solve
    u = (LgLf h)^-1 (-kp h - kd Lf h - Lf^2 h), motors clipped to the limit, to 1e-9 N m, impact correction on;
    torque and scalar() agree to the bit."""
    model, vc, _ = setup
    for limit in (None, 30.0):
        ctrl = HZDController(model, vc, torque_limit=limit, correction_phase=0.4)
        fast = ctrl.scalar()
        qp, dqp = _off_surface(vc, rng, 0.02)
        ctrl.on_impact(qp, dqp)
        assert ctrl.correction is not None
        clipped = 0
        for s in (0.0, 0.05, 0.2, 0.39, 0.6):
            q, dq = _off_surface(vc, rng, s)
            h, lfh, lf2h, lglfh = ctrl.lie_derivatives(q, dq)
            u_ref = np.linalg.solve(lglfh, -ctrl.kp * h - ctrl.kd * lfh - lf2h)
            tau = to_motor(u_ref)
            if limit is not None and np.max(np.abs(tau)) > limit:
                clipped += 1
                u_ref = to_seed(np.clip(tau, -limit, limit))
            u = ctrl.torque(q, dq)
            np.testing.assert_allclose(u, u_ref, rtol=1e-9, atol=1e-9)
            assert tuple(u.tolist()) == fast(*q, *dq)
        assert (clipped > 0) == (limit is not None)  # the motor clip is exercised with the limit
        assert ctrl.n_saturated == 2 * clipped  # torque and scalar() each count their clipped evaluations


def test_correction_starts_at_post_impact_error_and_vanishes_at_its_phase(setup, rng):
    """The corrected outputs are zero with zero rate right after impact; the correction and its slope vanish at s_c."""
    model, vc, _ = setup
    sc = 0.35
    ctrl = HZDController(model, vc, correction_phase=sc)
    qp, dqp = _off_surface(vc, rng, 0.01)
    ctrl.on_impact(qp, dqp)
    h, lfh, _, _ = ctrl.lie_derivatives(qp, dqp)
    np.testing.assert_allclose(h, 0.0, atol=1e-12)
    np.testing.assert_allclose(lfh, 0.0, atol=1e-10)
    h_plain, dh_plain = ctrl.outputs(qp, dqp)
    assert np.max(np.abs(h_plain)) > 1e-3  # the designed outputs do have an error there
    p, dp, _ = ctrl.correction.eval_s(sc)
    np.testing.assert_allclose(p, 0.0, atol=1e-15)
    np.testing.assert_allclose(dp, 0.0, atol=1e-15)
    eps = 1e-6
    p_in, _, _ = ctrl.correction.eval_s(sc - eps)
    assert np.max(np.abs(p_in)) < 1e-9  # quadratic approach: no kink at s_c
    q = vc.q_of_s(np.array(0.7))
    b_corr = ctrl.constraint(float(q[0]))
    np.testing.assert_allclose(b_corr[0], vc.eval_q1(q[0])[0], atol=0)  # untouched after s_c


def test_correction_is_zero_on_an_invariant_orbit(setup):
    """On the designed surface (invariant gait) the correction is zero: the law is unchanged."""
    model, vc, _ = setup
    ctrl = HZDController(model, vc, correction_phase=0.3)
    q = vc.q_of_s(np.array(0.0))
    dq = vc.lam(np.array(0.0)) * -1.2
    ctrl.on_impact(q, dq)
    np.testing.assert_allclose(ctrl.correction.e, 0.0, atol=1e-12)
    np.testing.assert_allclose(ctrl.correction.v, 0.0, atol=1e-10)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"kp": float("nan")},
        {"kd": -1.0},
        {"torque_limit": -5.0},
        {"torque_limit": float("inf")},
        {"correction_phase": 1.5},
    ],
)
def test_bad_controller_settings_are_rejected(setup, kwargs):
    """kp = nan, a negative gain, a negative or infinite torque limit and s_c > 1 raise SimulationError."""
    from walker_mj.exceptions import SimulationError

    model, vc, _ = setup
    with pytest.raises(SimulationError):
        HZDController(model, vc, **kwargs)


def test_non_finite_state_raises_instead_of_returning_nan(setup):
    """A NaN state makes both paths raise FloatingPointError (engines report 'diverged'), never return NaN."""
    _, vc, ctrl = setup
    q = vc.q_of_s(np.array(0.3))
    dq = np.array([np.nan, 0.0, 0.0])
    with pytest.raises(FloatingPointError):
        ctrl.torque(q, dq)
    with pytest.raises(FloatingPointError):
        ctrl.scalar()(*q, *dq)
