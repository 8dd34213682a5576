"""Impact invariance of the generic design's virtual constraints (with relabelling) on the seed's walker, checked
through the closed-form ThreeLinkModel's impact map (the oracle), and the seed's shorthand that breaks it."""

import numpy as np
import pytest

from walker_mj.gait.planar_optimize import GaitProblem, unpack
from walker_mj.gait.library import seed_model
from oracle.closed_form import impact_invariant_alpha, lam, q_of_s
from walker_mj.gait.virtual_constraints import VirtualConstraints


def _random_vc(rng, degree: int) -> VirtualConstraints:
    """A random impact-invariant design of the generic stack (its decision vector: q- with the swing foot on the
    ground, the interior Bezier coefficients) as the seed's virtual constraints."""
    q1 = rng.uniform(-0.4, -0.15)
    q_minus = np.array([q1, -2.0 * q1, rng.uniform(2.7, 3.5)])
    interior = np.concatenate([rng.uniform(-0.5, 0.8, degree - 2), rng.uniform(2.7, 3.5, degree - 2)])
    hzd, _ = unpack(seed_model(), GaitProblem(degree=degree), np.concatenate([q_minus, interior, [1.0]]))
    return VirtualConstraints(np.array(hzd.alpha), hzd.theta_plus, hzd.theta_minus)


def _outputs_after_impact(model, vc, dq1_minus):
    """h = q[1:] - b(q1) and dh/dt right after the impact of a state on the manifold just before it."""
    q_p, dq_p, _ = model.impact(q_of_s(vc, 1.0), lam(vc, np.array(1.0)) * dq1_minus)
    b, db, _ = vc.eval_q1(q_p[0])
    return (q_p[1:] - b, dq_p[1:] - db * dq_p[0]), q_p


@pytest.mark.parametrize("degree", [4, 6, 8])
def test_manifold_is_impact_invariant(model, rng, degree):
    """A state on the generic design's zero-dynamics manifold just before impact lands on it right after, through the
    closed form's impact map (|h|, |dh| < 1e-10)."""
    for _ in range(5):
        vc = _random_vc(rng, degree)
        for dq1 in (-0.7, -1.9):
            (h, dh), q_p = _outputs_after_impact(model, vc, dq1)
            assert np.max(np.abs(h)) < 1e-10
            assert np.max(np.abs(dh)) < 1e-10 * abs(dq1) + 1e-12
            assert vc.phase(q_p[0]) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("degree", [4, 8])
def test_generic_invariance_equals_impact_invariant_alpha(model, rng, degree):
    """The generic design's alpha_0, alpha_1 and theta+ equal the closed form's impact_invariant_alpha (1e-12)."""
    for _ in range(3):
        vc = _random_vc(rng, degree)
        ref, q1p_ref = impact_invariant_alpha(model, vc.q1_minus, vc.alpha[:, 2:])
        assert vc.q1_plus == pytest.approx(q1p_ref, abs=1e-12)
        np.testing.assert_allclose(vc.alpha[:, :2], ref[:, :2], atol=1e-12)


def test_seed_shorthand_alpha0_equals_alphaM_is_not_invariant(model):
    """The seed's alpha_0 = alpha_M ignores relabelling: after impact the outputs are off the manifold by > 0.1 rad."""
    f = np.deg2rad([-20, -210, 25, 40, 45, 180, 195, 200])
    tail = np.array([f[2:5], f[5:8]])
    alpha_ok, q1p = impact_invariant_alpha(model, f[0], tail)
    alpha_bad = alpha_ok.copy()
    alpha_bad[:, 0] = alpha_bad[:, -1]  # the seed's shorthand
    alpha_bad[:, 1] = alpha_bad[:, -2]
    vc = VirtualConstraints(alpha_bad, q1p, f[0])
    (h, _), _ = _outputs_after_impact(model, vc, -1.0)
    assert np.max(np.abs(h)) > 0.1


def test_swing_height_closed_form(model, rng):
    """Swing-foot height equals 2 r sin(q2/2) sin(q1 + q2/2) (equal rigid legs), to 1e-12."""
    q = rng.uniform(-1, 1, (50, 3))
    h = model.swing_foot(q)[:, 1]
    r = model.params.r
    np.testing.assert_allclose(h, 2 * r * np.sin(q[:, 1] / 2) * np.sin(q[:, 0] + q[:, 1] / 2), atol=1e-12)
