"""The feedback-linearising HZD law on the seed's walker: the generic :class:`PlanarHZDController` on
three_link.json, checked on the independent closed-form model (ThreeLinkModel, the gait file's virtual
constraints, tests/oracle's numpy law)."""

import numpy as np
import pytest

from oracle.closed_form import HZDLaw, lam, q_of_s, seed_gait
from oracle.three_link import ThreeLinkModel
from walker_mj.control.planar import PlanarHZDController
from walker_mj.exceptions import WalkerError
from walker_mj.gait.bezier import bezier, bezier_derivs
from walker_mj.gait.robot_gait import as_robot_gait
from walker_mj.model.actuation import to_motor

KP, KD = 3200.0, 320.0


@pytest.fixture(scope="module")
def setup():
    """(ThreeLinkModel, the seed gait's closed-form virtual constraints, the generic plain law at the seed's gains)."""
    g = seed_gait()
    return ThreeLinkModel(g.params), g.vc, PlanarHZDController(as_robot_gait(g).hzd, KP, KD)


def _outputs(vc, q, dq):
    """h and dh/dt of the closed-form constraints (q2, q3) - b(s(q1))."""
    b, db, _ = vc.eval_q1(q[0])
    return q[1:] - b, dq[1:] - db * dq[0]


def _ddh(vc, q, dq, ddq):
    _, db, ddb = vc.eval_q1(q[0])
    return ddq[1:] - db * ddq[0] - ddb * dq[0] ** 2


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
    """Off the manifold, the closed loop obeys d2h/dt2 = -Kp h - Kd dh/dt (correct sign of eq. 37): the generic law's
    torques on the closed-form model's dynamics and outputs."""
    model, vc, ctrl = setup
    for _ in range(20):
        s = rng.uniform(0, 1)
        q = q_of_s(vc, np.array(s)) + rng.normal(scale=0.05, size=3) * np.array([0, 1, 1])
        dq = rng.normal(scale=1.0, size=3)
        ddq = model.accel(q, dq, ctrl.torque(q, dq))
        h, dh = _outputs(vc, q, dq)
        np.testing.assert_allclose(_ddh(vc, q, dq, ddq), -KP * h - KD * dh, rtol=1e-8, atol=1e-6)


def test_seed_sign_slip_does_not_linearise(setup):
    """The seed's printed law u = -(LgLfh)^-1 (nu - Lf2h) fails to give the linear output dynamics (the Lie
    derivatives of the closed-form oracle)."""
    model, vc, _ = setup
    law = HZDLaw(model, vc.alpha, vc.q1_plus, vc.q1_minus, KP, KD)
    q = q_of_s(vc, np.array(0.3)) + np.array([0, 0.02, -0.03])
    dq = np.array([-1.5, 1.0, 0.5])
    h, lfh, lf2h, lglfh, _, _ = law.lie(q, dq)
    u_seed = -np.linalg.solve(lglfh, KD * lfh + KP * h - lf2h)
    ddh = _ddh(vc, q, dq, model.accel(q, dq, u_seed))
    # it leaves 2 Lf^2 h uncancelled
    np.testing.assert_allclose(ddh, 2 * lf2h - KP * h - KD * lfh, rtol=1e-8, atol=1e-6)
    assert np.linalg.norm(ddh - (-KP * h - KD * lfh)) > 1.0


def test_on_manifold_torques_reproduce_seed_zero_dynamics(setup, rng):
    """On the zero-dynamics manifold the generic law's torques give ddq1 of the seed's eq. 33 and keep h'' = 0."""
    model, vc, ctrl = setup
    for _ in range(20):
        s = rng.uniform(0, 1)
        dq1 = rng.uniform(-2.5, -0.5)
        q = q_of_s(vc, np.array(s))
        dq = lam(vc, np.array(s)) * dq1
        h, dh = _outputs(vc, q, dq)
        np.testing.assert_allclose(h, 0, atol=1e-12)
        np.testing.assert_allclose(dh, 0, atol=1e-12)
        ddq = model.accel(q, dq, ctrl.torque(q, dq))
        # eq. 33: first row of the dynamics has no input
        D, Hv = model.D(q), model.H(q, dq)
        assert abs(D[0] @ ddq + Hv[0]) < 1e-9
        # the accelerations are tangent to the manifold: ddq_b = b' ddq1 + b'' dq1^2
        _, db, ddb = vc.eval_q1(q[0])
        np.testing.assert_allclose(ddq[1:], db * ddq[0] + ddb * dq1**2, atol=1e-8)
        # and ddq1 from the reduced equation alone
        tangent = lam(vc, np.array(s))
        ddq1 = -(D[0, 1:] @ (ddb * dq1**2) + Hv[0]) / (D[0] @ tangent)
        assert ddq[0] == pytest.approx(ddq1, rel=1e-9, abs=1e-9)


def test_torque_limit_saturates(setup):
    """With a torque limit neither hip motor is commanded more than the limit."""
    _, vc, plain = setup
    ctrl = PlanarHZDController(plain.hzd, KP, KD, torque_limit=5.0)
    q = q_of_s(vc, np.array(0.2)) + np.array([0, 0.2, -0.2])
    tau = to_motor(ctrl.torque(q, np.array([-1.0, 3.0, -2.0])))
    assert np.all(np.abs(tau) <= 5.0 + 1e-12)
    assert np.max(np.abs(tau)) == pytest.approx(5.0)
    assert ctrl.n_saturated == 1 and ctrl.demand_peak > 5.0


def _off_surface(vc, rng, s):
    q = q_of_s(vc, np.array(s)) + rng.normal(scale=0.05, size=3) * np.array([0, 1, 1])
    return q, rng.normal(scale=1.0, size=3) + np.array([-1.5, 0.0, 0.0])


def test_law_with_limit_and_correction_equals_the_closed_form_oracle(setup, rng):
    """With the impact-aware correction armed (s_c = 0.4) and with or without a 30 N m motor limit, the generic
    law's torques are the closed-form oracle's numpy Lie-derivative solve u = (LgLf h)^-1 (-kp h - kd Lf h - Lf^2 h),
    motors clipped, to 1e-9 N m, before and past s_c; the clip is exercised with the limit."""
    model, vc, plain = setup
    for limit in (None, 30.0):
        ctrl = PlanarHZDController(plain.hzd, KP, KD, torque_limit=limit, correction_phase=0.4)
        law = HZDLaw(model, vc.alpha, vc.q1_plus, vc.q1_minus, KP, KD, torque_limit=limit, correction_phase=0.4)
        qp, dqp = _off_surface(vc, rng, 0.02)
        ctrl.on_impact(qp, dqp)
        law.on_impact(qp, dqp)
        assert ctrl.correction is not None and law.corr is not None
        for s in (0.0, 0.05, 0.2, 0.39, 0.6):
            q, dq = _off_surface(vc, rng, s)
            np.testing.assert_allclose(ctrl.torque(q, dq), law(q, dq), rtol=1e-9, atol=1e-9)
        assert (ctrl.n_saturated > 0) == (limit is not None)


def test_correction_starts_at_post_impact_error_and_vanishes_at_its_phase(setup, rng):
    """The corrected outputs are zero with zero rate right after impact; the correction and its slope vanish at s_c."""
    _, vc, plain = setup
    sc = 0.35
    ctrl = PlanarHZDController(plain.hzd, KP, KD, correction_phase=sc)
    qp, dqp = _off_surface(vc, rng, 0.01)
    ctrl.on_impact(qp, dqp)
    io = ctrl.corrected_io(qp, dqp)
    np.testing.assert_allclose(io["y"], 0.0, atol=1e-12)
    np.testing.assert_allclose(io["dy"], 0.0, atol=1e-10)
    assert np.max(np.abs(_outputs(vc, qp, dqp)[0])) > 1e-3  # the designed outputs do have an error there
    p, dp, _ = ctrl.correction.eval_s(sc)
    np.testing.assert_allclose(p, 0.0, atol=1e-15)
    np.testing.assert_allclose(dp, 0.0, atol=1e-15)
    p_in, _, _ = ctrl.correction.eval_s(sc - 1e-6)
    assert np.max(np.abs(p_in)) < 1e-9  # quadratic approach: no kink at s_c
    q = q_of_s(vc, np.array(0.7))
    np.testing.assert_allclose(ctrl.corrected_io(q, -dqp)["y"], _outputs(vc, q, -dqp)[0], atol=1e-14)  # after s_c


def test_correction_is_zero_on_an_invariant_orbit(setup):
    """On the designed surface (invariant gait) the correction is zero: the law is unchanged."""
    _, vc, plain = setup
    ctrl = PlanarHZDController(plain.hzd, KP, KD, correction_phase=0.3)
    ctrl.on_impact(q_of_s(vc, np.array(0.0)), lam(vc, np.array(0.0)) * -1.2)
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
    """kp = nan, a negative gain, a negative or infinite torque limit and s_c > 1 are refused."""
    hzd = setup[2].hzd
    args = {"kp": KP, "kd": KD} | kwargs
    with pytest.raises((WalkerError, ValueError)):
        PlanarHZDController(hzd, **args)
