"""Arc feet: the rolling-foot model (rho = WalkerParams.foot_radius > 0) against physics."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from walker_mj.model.three_link import RELABEL, ThreeLinkModel
from walker_mj.params import WalkerParams

from conftest import random_params

sp = pytest.importorskip("sympy")

RHOS = (0.02, 0.05, 0.2)


def _arc_params(rng, rho_frac):
    """Random parameters with a foot radius rho = rho_frac * r."""
    p = random_params(rng)
    return p.replace(foot_radius=rho_frac * p.r)


def _symbolic_rolling_model():
    """D, C (Christoffel symbols), G of the rolling-foot biped, derived from its geometry alone."""
    q1, q2, q3 = q = sp.symbols("q1 q2 q3")
    dq = sp.symbols("dq1 dq2 dq3")
    r, l, m, mh, mt, g, rho = sp.symbols("r l m m_h m_t g rho", positive=True)
    # rolling without slip: the contact point advances by rho per radian of the leg, the
    # stance arc's centre sits rho above it, the hip r - rho further along the leg
    centre = sp.Matrix([-rho * q1, rho])
    leg1 = sp.Matrix([-sp.sin(q1), sp.cos(q1)])          # contact -> hip direction, stance leg
    leg2 = sp.Matrix([-sp.sin(q1 + q2), sp.cos(q1 + q2)])  # swing leg, foot -> hip
    torso = sp.Matrix([sp.sin(q1 + q3), -sp.cos(q1 + q3)])  # hip -> torso mass (q3 = pi: up)
    hip = centre + (r - rho) * leg1
    pts = [(m, hip - r / 2 * leg1), (m, hip - r / 2 * leg2), (mh, hip), (mt, hip + l * torso)]
    qv, dqv = sp.Matrix(q), sp.Matrix(dq)
    K = V = 0
    for mass, pos in pts:
        vel = pos.jacobian(qv) * dqv
        K += sp.Rational(1, 2) * mass * (vel.T * vel)[0]
        V += mass * g * pos[1]
    D = sp.hessian(K, dq)
    C = sp.zeros(3, 3)
    for k in range(3):
        for j in range(3):
            C[k, j] = sum(sp.Rational(1, 2) * (sp.diff(D[k, j], q[i]) + sp.diff(D[k, i], q[j]) - sp.diff(D[i, j], q[k]))
                          * dq[i] for i in range(3))
    G = sp.Matrix([sp.diff(V, qi) for qi in q])
    args = (q, dq, (r, l, m, mh, mt, g, rho))
    return [sp.lambdify(args, X, "numpy") for X in (D, C, G, sp.diff(D, q1))]


def test_D_C_G_equal_symbolic_rolling_derivation(rng):
    """D, C, G and dD/dq1 equal an independent sympy Euler-Lagrange derivation of the rolling foot (1e-10)."""
    fD, fC, fG, fD1 = _symbolic_rolling_model()
    for frac in (0.02, 0.05, 0.3):
        params = _arc_params(rng, frac)
        model = ThreeLinkModel(params)
        p = (params.r, params.l, params.m, params.m_hip, params.m_torso, params.g, params.foot_radius)
        for _ in range(8):
            q = rng.uniform(-np.pi, np.pi, 3)
            dq = rng.normal(scale=3.0, size=3)
            for got, f in ((model.D(q), fD), (model.C(q, dq), fC), (model.G(q), fG), (model.dD_dq1(q), fD1)):
                want = np.array(f(q, dq, p), dtype=float).reshape(np.shape(got))
                np.testing.assert_allclose(got, want, atol=1e-10 * max(1.0, np.abs(want).max()))


def test_D_depends_on_q1_and_batches(rng):
    """With rho > 0, D varies with q1; batched calls equal per-state calls (1e-14)."""
    model = ThreeLinkModel(WalkerParams(foot_radius=0.05))
    q = rng.uniform(-1, 1, (6, 3))
    dq = rng.normal(size=(6, 3))
    q_shift = q.copy()
    q_shift[:, 0] += 0.3
    assert np.max(np.abs(model.D(q) - model.D(q_shift))) > 1e-3
    for name, f in (("D", lambda a, b: model.D(a)), ("H", model.H), ("C", model.C)):
        np.testing.assert_allclose(f(q, dq), np.stack([f(a, b) for a, b in zip(q, dq)]), atol=1e-14, err_msg=name)


def test_H_equals_C_dq_plus_G_and_skew(rng):
    """H = C dq + G, and dD/dt - 2C is skew-symmetric, with rolling feet (1e-12)."""
    model = ThreeLinkModel(WalkerParams(foot_radius=0.05))
    for _ in range(10):
        q = rng.uniform(-1, 1, 3)
        dq = rng.normal(scale=2.0, size=3)
        np.testing.assert_allclose(model.H(q, dq), model.C(q, dq) @ dq + model.G(q), atol=1e-12)
        h = 1e-6
        Ddot = (model.D(q + h * dq) - model.D(q - h * dq)) / (2 * h)
        S = Ddot - 2 * model.C(q, dq)
        np.testing.assert_allclose(S, -S.T, atol=1e-7)


def test_stance_contact_point_does_not_slip(rng):
    """The stance arc's material contact point has zero velocity: the foot rolls (1e-14)."""
    model = ThreeLinkModel(WalkerParams(foot_radius=0.05))
    rho = model.rho
    for _ in range(5):
        q = rng.uniform(-0.6, 0.6, 3)
        dq = rng.normal(size=3)
        # arc centre: rho above the contact point, straight below the hip along the stance leg
        centre = model.hip(q) - (model.params.r - rho) * np.array([-np.sin(q[0]), np.cos(q[0])])
        np.testing.assert_allclose(centre, model.contact_point(q) + [0.0, rho], atol=1e-14)
        v_centre = model.point_velocity("hip", q, dq) - (model.params.r - rho) * np.array(
            [-np.cos(q[0]), -np.sin(q[0])]) * dq[0]
        v_material = v_centre + rho * dq[0] * np.array([1.0, 0.0])  # + omega x (contact - centre)
        np.testing.assert_allclose(v_material, 0.0, atol=1e-14)


def test_guard_is_the_arcs_lowest_point(rng):
    """The swing foot point is the swing arc's lowest point; its height is (r - rho)(cos q1 - cos(q1 + q2))."""
    model = ThreeLinkModel(WalkerParams(foot_radius=0.05))
    rc = model.params.r - model.rho
    for _ in range(5):
        q = rng.uniform(-0.6, 0.6, 3)
        e2 = np.array([-np.sin(q[0] + q[1]), np.cos(q[0] + q[1])])
        centre = model.hip(q) - rc * e2
        np.testing.assert_allclose(model.swing_foot(q), centre - [0.0, model.rho], atol=1e-14)
        assert model.swing_foot(q)[1] == pytest.approx(rc * (np.cos(q[0]) - np.cos(q[0] + q[1])), abs=1e-14)


@pytest.mark.parametrize("rho", RHOS)
def test_energy_conserved_in_passive_rolling_swing(rho):
    """Unactuated rolling motion conserves K + V to 1e-9 relative over 1.5 s."""
    model = ThreeLinkModel(WalkerParams(foot_radius=rho))

    def rhs(t, x):
        return np.concatenate([x[3:], model.accel(x[:3], x[3:])])

    x0 = np.array([0.25, -0.5, np.pi - 0.2, -1.2, 2.0, 0.5])
    sol = solve_ivp(rhs, (0, 1.5), x0, method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
    E = model.energy(sol.y[:3].T, sol.y[3:].T)
    assert np.ptp(sol.y[0]) > 0.2  # the stance foot really rolls
    assert np.max(np.abs(E - E[0])) / np.max(np.abs(E)) < 1e-9


@pytest.mark.parametrize("rho", RHOS)
def test_gravity_is_gradient_of_potential_with_rolling(rho, rng):
    """G = dV/dq by central differences (1e-7), the rolling offset included."""
    model = ThreeLinkModel(WalkerParams(foot_radius=rho))
    for _ in range(5):
        q = rng.uniform(-1, 1, 3)
        fd = np.array([(model.potential(q + h) - model.potential(q - h)) / 2e-6 for h in 1e-6 * np.eye(3)])
        np.testing.assert_allclose(model.G(q), fd, atol=1e-7 * max(1.0, np.abs(fd).max()))


def _pre_impact(rng, model):
    """A random pre-impact state: swing arc on the ground (q2 = -2 q1), foot moving down."""
    q1 = rng.uniform(-0.4, -0.15)
    q = np.array([q1, -2 * q1, np.pi + rng.uniform(-0.3, 0.3)])
    dq = np.array([rng.uniform(-2.0, -0.8), rng.uniform(0.5, 3.0), rng.uniform(-1, 1)])
    return q, dq


@pytest.mark.parametrize("rho", RHOS)
def test_impact_conserves_angular_momentum_about_contact_point(rho, rng):
    """The impact conserves angular momentum about the arc's contact point; it stops that material point (1e-10)."""
    model = ThreeLinkModel(WalkerParams(foot_radius=rho))
    for _ in range(5):
        q, dq = _pre_impact(rng, model)
        assert abs(model.swing_foot(q)[1]) < 1e-12
        c = model.swing_foot(q)
        L_minus = model.angular_momentum(q, dq, about=c)
        dqe, F = model.impact_extended(q, dq)
        L_plus = model.angular_momentum(q, dqe[:3], about=c, base_velocity=dqe[3:])
        assert L_plus == pytest.approx(L_minus, rel=1e-10, abs=1e-10)
        v_contact = model.swing_contact_jacobian(q) @ dqe[:3] + dqe[3:]
        np.testing.assert_allclose(v_contact, 0.0, atol=1e-10)
        # the impulse is the change of the total linear momentum
        def momentum(qd, vb):
            return sum(mi * (J @ qd + vb) for mi, J in zip(model._mass_vec, model._jacobians(q)))

        np.testing.assert_allclose(momentum(dqe[:3], dqe[3:]) - momentum(dq, np.zeros(2)), F,
                                   atol=1e-10 * max(1.0, np.abs(F).max()))


@pytest.mark.parametrize("rho", RHOS)
def test_relabelled_state_is_the_same_motion(rho, rng):
    """After relabelling, the new frame shifted by step_advance sees the same mass positions and velocities (1e-12)."""
    model = ThreeLinkModel(WalkerParams(foot_radius=rho))
    for _ in range(5):
        q, dq = _pre_impact(rng, model)
        dqe, _ = model.impact_extended(q, dq)
        q_p, dq_p, _ = model.impact(q, dq)
        shift = np.array([model.step_advance(q), 0.0])
        for old, new in (("stance_mass", "swing_mass"), ("swing_mass", "stance_mass"), ("hip", "hip"),
                         ("torso", "torso")):
            np.testing.assert_allclose(model.point(new, q_p) + shift, model.point(old, q), atol=1e-12)
            v_old = model.point_velocity(old, q, dqe[:3]) + dqe[3:]
            np.testing.assert_allclose(model.point_velocity(new, q_p, dq_p), v_old, atol=1e-10)
        # the new stance momentum sigma+ = D(q+)[0] dq+ is the angular momentum about the new contact point
        c = model.contact_point(q_p)
        assert model.D(q_p)[0] @ dq_p == pytest.approx(model.angular_momentum(q_p, dq_p, about=c), rel=1e-12)


def test_impact_loses_energy(rng):
    """The rolling-foot impact is dissipative: kinetic energy drops."""
    model = ThreeLinkModel(WalkerParams(foot_radius=0.05))
    for _ in range(5):
        q, dq = _pre_impact(rng, model)
        q_p, dq_p, _ = model.impact(q, dq)
        assert model.kinetic(q_p, dq_p) < model.kinetic(q, dq)


def test_rho_to_zero_reproduces_point_foot(rng):
    """rho = 1e-9 m differs from the point foot by O(rho) in D, H, G, the impact and the guard (5e-8)."""
    point, arc = ThreeLinkModel(WalkerParams()), ThreeLinkModel(WalkerParams(foot_radius=1e-9))
    for _ in range(5):
        q = rng.uniform(-0.5, 0.5, 3)
        dq = rng.normal(size=3)
        for name in ("D", "G"):
            np.testing.assert_allclose(getattr(arc, name)(q), getattr(point, name)(q), atol=5e-8)
        np.testing.assert_allclose(arc.H(q, dq), point.H(q, dq), atol=5e-8)
        np.testing.assert_allclose(arc.swing_foot(q), point.swing_foot(q), atol=5e-8)
        qm, dqm = _pre_impact(rng, point)
        np.testing.assert_allclose(arc.impact(qm, dqm)[1], point.impact(qm, dqm)[1], atol=5e-8)


def test_point_foot_takes_no_rolling_term(rng):
    """foot_radius = 0: contact Jacobian, step length and contact point are exactly the point foot's."""
    a = ThreeLinkModel(WalkerParams(foot_radius=0.0))
    assert a.rho == 0.0
    q = rng.uniform(-0.5, 0.5, (4, 3))
    assert np.array_equal(a.swing_contact_jacobian(q), a.point_jacobian("swing_foot", q))
    assert np.array_equal(a.step_advance(q), a.swing_foot(q)[..., 0])
    assert not np.any(a.dD_dq1(q))
    q_p = q @ RELABEL.T
    assert np.array_equal(a.contact_point(q_p), np.zeros((4, 2)))
