"""Tangent (forward-mode) Jacobians of the gait design against finite differences of the problem itself."""

import numpy as np
import pytest

from walker_mj.gait.constraints import DesignSettings
from walker_mj.gait.gradients import tangent_jacobians, zero_dynamics_tangent
from walker_mj.gait.optimize import GaitProblem, optimize_gait, seed_start


def _fd5(prob, x, h=1e-5):
    """Five-point central differences of problem.vector (error ~h^4)."""
    f0, g0, e0 = prob.vector(x)
    n = x.size
    gf, Jg, Je = np.empty(n), np.empty((g0.size, n)), np.empty((e0.size, n))
    for k in range(n):
        e = np.zeros(n)
        e[k] = h
        vals = [prob.vector(x + c * e) for c in (2, 1, -1, -2)]
        w = np.array([-1.0, 8.0, -8.0, 1.0]) / (12 * h)
        gf[k] = sum(wi * v[0] for wi, v in zip(w, vals))
        Jg[:, k] = sum(wi * v[1] for wi, v in zip(w, vals))
        Je[:, k] = sum(wi * v[2] for wi, v in zip(w, vals))
    return gf, Jg, Je


@pytest.mark.parametrize(
    "settings",
    [DesignSettings(), DesignSettings(degree=4, torque_limit=40.0, speed=0.6)],
    ids=["default-M8", "M4-torque-speed"],
)
def test_tangent_jacobians_match_finite_differences(settings):
    """Cost gradient and constraint Jacobians equal 5-point differences of problem.vector (2e-6 of their size)."""
    prob = GaitProblem(settings=settings)
    x = seed_start(prob.model, settings.degree) + 1e-3
    out = tangent_jacobians(prob, x)
    assert out is not None
    ref = _fd5(prob, x)
    for a, b in zip(out, ref):
        if b.size:
            assert np.max(np.abs(a - b)) <= 2e-6 * max(1.0, np.max(np.abs(b)))


def test_orbit_field_tangents_match_finite_differences():
    """The period, step length, dq1- and delta^2 tangents equal central differences of the orbit (1e-6 relative)."""
    prob = GaitProblem()
    x = seed_start(prob.model, prob.settings.degree) + 1e-3
    zd, tan = zero_dynamics_tangent(prob, x)
    for k in (0, 3, x.size - 1):
        e = np.zeros(x.size)
        e[k] = 1e-6
        zp, zm = prob.zero_dynamics(x + e), prob.zero_dynamics(x - e)
        for name in ("step_period", "step_length", "dq1_minus", "delta2", "cost"):
            fd = (getattr(zp, name) - getattr(zm, name)) / 2e-6
            assert tan[name][k] == pytest.approx(fd, rel=1e-6, abs=1e-7)


@pytest.mark.slow
def test_optimisation_with_tangents_needs_far_fewer_evaluations():
    """From f0 (CLI default problem) the tangent Jacobians reach the finite-difference optimum's cost to 1e-6
    (relative) with at least 5x fewer evaluations."""
    counts, costs = {}, {}
    old = GaitProblem.gradients
    try:
        for mode in ("fd", "tangent"):
            GaitProblem.gradients = mode
            res = optimize_gait()
            assert res.success
            counts[mode], costs[mode] = res.n_eval, res.gait.metrics["cost"]
    finally:
        GaitProblem.gradients = old
    assert costs["tangent"] == pytest.approx(costs["fd"], rel=1e-6)
    assert counts["fd"] >= 5 * counts["tangent"]
