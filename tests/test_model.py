"""Physics properties of the closed-form three-link model."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from oracle.three_link import RELABEL, ThreeLinkModel

from conftest import random_params


def _random_states(rng, n=20):
    q = np.column_stack([rng.uniform(-0.6, 0.6, n), rng.uniform(-1.2, 1.2, n), rng.uniform(2.0, 4.2, n)])
    dq = rng.normal(scale=2.0, size=(n, 3))
    return q, dq


def test_forward_kinematics_matches_seed(model, rng):
    """Point positions equal the seed's printed forward kinematics (section II.A)."""
    r, l = model.params.r, model.params.l
    for q1, q2, q3 in _random_states(rng)[0]:
        q = np.array([q1, q2, q3])
        seed = {
            "stance_mass": (-r * np.sin(q1) / 2, r * np.cos(q1) / 2),
            "swing_mass": (r * (np.sin(q1 + q2) - 2 * np.sin(q1)) / 2, -r * (np.cos(q1 + q2) - 2 * np.cos(q1)) / 2),
            "hip": (-r * np.sin(q1), r * np.cos(q1)),
            "torso": (l * np.sin(q1 + q3) - r * np.sin(q1), r * np.cos(q1) - l * np.cos(q1 + q3)),
            "swing_foot": (-r * np.sin(q1) + r * np.sin(q1 + q2), r * np.cos(q1) - r * np.cos(q1 + q2)),
        }
        for name, expected in seed.items():
            np.testing.assert_allclose(model.point(name, q), expected, atol=1e-14)


def test_inertia_symmetric_positive_definite(rng):
    """D(q) is symmetric positive definite for random states and parameters."""
    for _ in range(5):
        m = ThreeLinkModel(random_params(rng))
        D = m.D(_random_states(rng)[0])
        np.testing.assert_allclose(D, np.swapaxes(D, -1, -2), atol=1e-12)
        assert np.all(np.linalg.eigvalsh(D) > 1e-6)


def test_inertia_independent_of_q1(model, rng):
    """q1 is cyclic: D does not depend on q1 (needed by the closed-form zero dynamics)."""
    q, _ = _random_states(rng)
    q2 = q.copy()
    q2[:, 0] += rng.uniform(-1, 1, len(q))
    np.testing.assert_allclose(model.D(q), model.D(q2), atol=1e-12)


def test_dD_minus_2C_skew_symmetric(model, rng):
    """dD/dt - 2 C is skew-symmetric (passivity of the Lagrangian model)."""
    q, dq = _random_states(rng)
    eps = 1e-6
    Ddot = (model.D(q + eps * dq) - model.D(q - eps * dq)) / (2 * eps)
    N = Ddot - 2 * model.C(q, dq)
    np.testing.assert_allclose(N, -np.swapaxes(N, -1, -2), atol=1e-7)


def test_gravity_is_gradient_of_potential(model, rng):
    """G(q) equals the finite-difference gradient of V(q)."""
    q, _ = _random_states(rng)
    eps = 1e-6
    fd = np.stack([(model.potential(q + eps * e) - model.potential(q - eps * e)) / (2 * eps) for e in np.eye(3)], -1)
    np.testing.assert_allclose(model.G(q), fd, atol=1e-6)


def test_energy_conserved_in_passive_swing(model):
    """With u = 0 the single-support energy K + V is conserved (rtol 1e-6)."""
    x0 = np.array([0.15, -0.3, np.pi - 0.1, -1.2, 1.5, 0.4])

    def rhs(t, x):
        return np.concatenate([x[3:], model.accel(x[:3], x[3:])])

    sol = solve_ivp(rhs, (0, 0.4), x0, method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
    E = model.energy(sol.y[:3].T, sol.y[3:].T)
    assert np.max(np.abs(E - E[0])) <= 1e-6 * abs(E[0])
    # the motion is not trivial: the kinetic energy changes by far more than the tolerance
    K = model.kinetic(sol.y[:3].T, sol.y[3:].T)
    assert np.ptp(K) > 1.0


def test_extended_model_reduces_to_pinned_model(model, rng):
    """With the stance foot held still, the extended model De, He gives the pinned model's ddq."""
    q, dq = _random_states(rng, 10)
    u = rng.normal(scale=20, size=(10, 2))
    De, He = model.De(q), model.He(q, dq)
    np.testing.assert_allclose(De[:, :3, :3], model.D(q), atol=1e-12)
    for i in range(10):
        # unknowns: ddq (3), stance-foot force F (2); foot acceleration zero
        A = np.zeros((5, 5))
        A[:, :3] = De[i][:, :3]
        A[3:, 3:] = -np.eye(2)
        rhs = -He[i] + np.concatenate([model.B @ u[i], np.zeros(2)])
        sol = np.linalg.solve(A, rhs)
        np.testing.assert_allclose(sol[:3], model.accel(q[i], dq[i], u[i]), rtol=1e-10, atol=1e-9)
        # the constraint force equals the analytic stance ground reaction force
        np.testing.assert_allclose(sol[3:], model.stance_force(q[i], dq[i], sol[:3]), rtol=1e-9, atol=1e-8)


def test_block_diagonal_De_of_seed_is_wrong(model):
    """The seed's block-diagonal eq. 13 misses the coupling A: the exact De has large off-diagonal blocks."""
    q = np.array([-0.3, 0.6, np.pi])
    De = model.De(q)
    assert np.max(np.abs(De[:3, 3:])) > 10.0  # kg m, same order as the masses times lengths


def test_relabelling_twice_is_identity(model, rng):
    """Applying the impact relabelling twice returns the original labelling."""
    np.testing.assert_allclose(RELABEL @ RELABEL, np.eye(3), atol=0)
    q, _ = _random_states(rng)
    np.testing.assert_allclose(q @ RELABEL.T @ RELABEL.T, q, atol=1e-14)


def test_relabelling_describes_the_same_configuration(model, rng):
    """After relabelling, every point is where it was, seen from the new stance foot."""
    q, _ = _random_states(rng)
    qn = q @ RELABEL.T
    foot = model.swing_foot(q)
    np.testing.assert_allclose(model.hip(qn) + foot, model.hip(q), atol=1e-13)
    np.testing.assert_allclose(model.point("torso", qn) + foot, model.point("torso", q), atol=1e-13)
    np.testing.assert_allclose(model.swing_foot(qn) + foot, 0.0, atol=1e-13)


def _pre_impact_states(rng, n=10):
    q1 = rng.uniform(-0.4, -0.15, n)
    q = np.column_stack([q1, -2 * q1, rng.uniform(2.6, 3.5, n)])  # swing foot on the ground
    dq = np.column_stack([rng.uniform(-2.5, -0.8, n), rng.uniform(0.5, 3.0, n), rng.normal(scale=1.0, size=n)])
    return q, dq


def test_impact_stops_the_impacting_foot(model, rng):
    """After impact the foot that touched down is at rest (no slip, no bounce)."""
    q, dq = _pre_impact_states(rng)
    np.testing.assert_allclose(model.swing_foot(q)[:, 1], 0.0, atol=1e-14)
    dqe, _ = model.impact_extended(q, dq)
    v_foot = np.einsum("...ij,...j->...i", model.E2(q), dqe)
    np.testing.assert_allclose(v_foot, 0.0, atol=1e-12)
    # the same in the relabelled coordinates: the new stance foot is the pinned one
    qp, dqp, _ = model.impact(q, dq)
    hip_v_new = model.point_velocity("hip", qp, dqp)
    hip_v_ext = model.point_velocity("hip", q, dqe[:, :3]) + dqe[:, 3:]
    np.testing.assert_allclose(hip_v_new, hip_v_ext, atol=1e-12)


def test_impact_conserves_angular_momentum_about_impact_point(model, rng):
    """The impulse acts at the impacting foot, so angular momentum about that point is conserved."""
    q, dq = _pre_impact_states(rng)
    dqe, F2 = model.impact_extended(q, dq)
    foot = model.swing_foot(q)
    L_minus = model.angular_momentum(q, dq, about=foot)
    L_plus = model.angular_momentum(q, dqe[:, :3], about=foot, base_velocity=dqe[:, 3:])
    np.testing.assert_allclose(L_plus, L_minus, rtol=1e-10)

    # and linear momentum changes by exactly the impulse
    def momentum(dq_, vb):
        J = model._jacobians(q)
        v = np.einsum("...nij,...j->...ni", J, dq_) + vb[:, None, :]
        return np.einsum("n,...ni->...i", model._mass_vec, v)

    dP = momentum(dqe[:, :3], dqe[:, 3:]) - momentum(dq, np.zeros_like(foot))
    np.testing.assert_allclose(dP, F2, rtol=1e-10, atol=1e-10)


def test_impact_loses_energy(model, rng):
    """A perfectly inelastic impact never increases the kinetic energy."""
    q, dq = _pre_impact_states(rng)
    dqe, _ = model.impact_extended(q, dq)
    K_minus = model.kinetic(q, dq)
    K_plus = 0.5 * np.einsum("...a,...ab,...b->...", dqe, model.De(q), dqe)
    assert np.all(K_plus <= K_minus + 1e-12)
    assert np.all(K_plus > 0)


@pytest.mark.parametrize("seed", [0, 1])
def test_impact_linear_in_velocity(model, seed):
    """The impact map is linear in dq-: impact_matrix reproduces impact()."""
    rng = np.random.default_rng(seed)
    q, dq = _pre_impact_states(rng, 3)
    Delta = model.impact_matrix(q)
    np.testing.assert_allclose(np.einsum("...ij,...j->...i", Delta, dq), model.impact(q, dq)[1], atol=1e-12)
