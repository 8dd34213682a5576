"""Impact invariance of the virtual constraints (with relabelling) and the exact geometric eliminations."""

import numpy as np
import pytest

from walker_mj.gait.optimize import alpha_from_x, n_free, seed_start, x_from_alpha
from walker_mj.gait.virtual_constraints import VirtualConstraints, impact_invariant_alpha


def _random_x(rng, degree):
    x = np.empty(n_free(degree))
    x[0] = rng.uniform(-0.4, -0.15)
    x[1 : degree - 2] = rng.uniform(-0.5, 0.8, degree - 3)
    x[degree - 2 :] = rng.uniform(2.7, 3.5, degree - 1)
    return x


def _outputs_after_impact(model, vc, dq1_minus):
    """h and dh/dt right after the impact of a state on the manifold just before it."""
    q_m = vc.q_minus
    dq_m = vc.lam(np.array(1.0)) * dq1_minus
    q_p, dq_p, _ = model.impact(q_m, dq_m)
    b, db, _ = vc.eval_q1(q_p[0])
    return (q_p[1:] - b, dq_p[1:] - db * dq_p[0]), q_p, dq_p


@pytest.mark.parametrize("degree", [4, 6, 8])
def test_manifold_is_impact_invariant(model, rng, degree):
    """A state on the zero-dynamics manifold just before impact lands on it right after (|h|, |dh| < 1e-10)."""
    for _ in range(5):
        alpha, q1p, q1m = alpha_from_x(model, _random_x(rng, degree), degree)
        vc = VirtualConstraints(alpha, q1p, q1m)
        for dq1 in (-0.7, -1.9):
            (h, dh), q_p, _ = _outputs_after_impact(model, vc, dq1)
            assert np.max(np.abs(h)) < 1e-10
            assert np.max(np.abs(dh)) < 1e-10 * abs(dq1) + 1e-12
            assert vc.phase(q_p[0]) == pytest.approx(0.0, abs=1e-12)


def test_seed_shorthand_alpha0_equals_alphaM_is_not_invariant(model):
    """The seed's alpha_0 = alpha_M ignores relabelling: after impact the outputs are off the manifold by > 0.1 rad."""
    f = np.deg2rad([-20, -210, 25, 40, 45, 180, 195, 200])
    tail = np.array([f[2:5], f[5:8]])
    alpha_ok, q1p = impact_invariant_alpha(model, f[0], tail)
    alpha_bad = alpha_ok.copy()
    alpha_bad[:, 0] = alpha_bad[:, -1]  # the seed's shorthand
    alpha_bad[:, 1] = alpha_bad[:, -2]
    vc = VirtualConstraints(alpha_bad, q1p, f[0])
    (h, _), _, _ = _outputs_after_impact(model, vc, -1.0)
    assert np.max(np.abs(h)) > 0.1


@pytest.mark.parametrize("degree", [4, 5, 8])
def test_geometric_eliminations_hold_exactly(model, rng, degree):
    """alpha_from_x puts the swing foot on the ground at s=0 and s=1 and both legs vertical at s=1/2 (1e-12)."""
    for _ in range(5):
        alpha, q1p, q1m = alpha_from_x(model, _random_x(rng, degree), degree)
        vc = VirtualConstraints(alpha, q1p, q1m)
        assert q1p == pytest.approx(-q1m, abs=1e-14)
        for s in (0.0, 0.5, 1.0):
            q = vc.q_of_s(np.array(s))
            assert model.swing_foot(q)[1] == pytest.approx(0.0, abs=1e-12)
        q_mid = vc.q_of_s(np.array(0.5))
        assert abs(q_mid[0]) < 1e-12 and abs(q_mid[1]) < 1e-12
        assert model.swing_foot(vc.q_minus)[0] == pytest.approx(-2 * model.params.r * np.sin(q1m), rel=1e-12)


def test_decision_vector_round_trip(model, rng):
    """x_from_alpha inverts alpha_from_x (the free coefficients are carried unchanged)."""
    for degree in (4, 7):
        x = _random_x(rng, degree)
        alpha, _, q1m = alpha_from_x(model, x, degree)
        np.testing.assert_allclose(x_from_alpha(alpha, q1m), x, atol=1e-14)


def test_seed_start_keeps_f0_free_coefficients(model):
    """The default start carries the seed's f0 (q1- and the q3 coefficients) through unchanged, in radians."""
    x = seed_start(model, 4)
    np.testing.assert_allclose(x, np.deg2rad([-20, 40, 180, 195, 200]), atol=1e-12)


def test_swing_height_closed_form(model, rng):
    """Swing-foot height equals 2 r sin(q2/2) sin(q1 + q2/2) (equal rigid legs), to 1e-12."""
    q = rng.uniform(-1, 1, (50, 3))
    h = model.swing_foot(q)[:, 1]
    r = model.params.r
    np.testing.assert_allclose(h, 2 * r * np.sin(q[:, 1] / 2) * np.sin(q[:, 0] + q[:, 1] / 2), atol=1e-12)


@pytest.mark.parametrize("degree", [4, 8])
def test_decision_vector_completion_equals_impact_invariant_alpha(model, rng, degree):
    """alpha_from_x's own impact solve gives the same alpha_0, alpha_1 as impact_invariant_alpha (1e-13)."""
    for _ in range(3):
        alpha, q1p, q1m = alpha_from_x(model, _random_x(rng, degree), degree)
        ref, q1p_ref = impact_invariant_alpha(model, q1m, alpha[:, 2:])
        assert q1p == pytest.approx(q1p_ref, abs=1e-14)
        np.testing.assert_allclose(alpha[:, :2], ref[:, :2], atol=1e-13)
