"""Gait design's exact (complex-step) Jacobians against central finite differences, and the design they drive."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from walker_mj.gait.planar_gaitfile import GAIT_DIR, load_planar_gait
from walker_mj.gait.planar_optimize import GaitProblem, evaluate, jacobians, optimize_gait
from walker_mj.model.planar import PlanarModel
from walker_mj.robot import load_robot

PROBLEM = GaitProblem()


@pytest.fixture(scope="module")
def design():
    hzd, _, doc = load_planar_gait(GAIT_DIR / "rabbit_frost.json")
    return hzd.model, np.array(doc["x"])


def _central(model, x, key, eps=1e-6):
    """Central differences of evaluate()[key], (k, size)."""
    cols = []
    for e in np.eye(x.size) * eps:
        hi, lo = evaluate(model, PROBLEM, x + e)[key], evaluate(model, PROBLEM, x - e)[key]
        cols.append((np.asarray(hi) - np.asarray(lo)) / (2 * eps))
    return np.column_stack(cols)


@pytest.mark.parametrize("where", ["optimum", "perturbed"])
def test_jacobians_match_central_differences(design, where):
    """Cost, equality and inequality Jacobians agree with central differences (step 1e-6) to 1e-5 (1 + |fd|)."""
    model, x = design
    if where == "perturbed":
        x = x + 0.02 * np.random.default_rng(3).standard_normal(x.size) * np.r_[np.ones(x.size - 1), 100.0]
    J = jacobians(model, PROBLEM, x)
    for key in ("cost", "eq", "ineq"):
        fd = _central(model, x, key)
        d = J["d_" + key].reshape(fd.shape)
        assert np.all(np.abs(d - fd) <= 1e-5 * (1.0 + np.abs(fd))), key
        assert np.allclose(J[key], evaluate(model, PROBLEM, x)[key], rtol=1e-12, atol=1e-10)


def test_batch_evaluation_equals_one_by_one(design):
    """evaluate() on a batch of decision vectors returns each one's cost and constraints (1e-10)."""
    model, x = design
    X = x + 1e-3 * np.random.default_rng(0).standard_normal((3, x.size))
    batch = evaluate(model, PROBLEM, X)
    for i in range(3):
        one = evaluate(model, PROBLEM, X[i])
        assert abs(batch["cost"][i] - one["cost"]) <= 1e-10 * abs(one["cost"])
        assert np.allclose(batch["ineq"][i], one["ineq"], rtol=1e-10, atol=1e-10)
        assert np.allclose(batch["eq"][i], one["eq"], rtol=1e-10, atol=1e-10)


def test_unknown_gradient_method_is_refused():
    """optimize_gait names the argument when the gradient method is unknown."""
    with pytest.raises(ValueError, match="gradients"):
        optimize_gait(PlanarModel(load_robot("rabbit")), gradients="magic")


@pytest.mark.slow
def test_exact_gradient_design_reaches_the_committed_optimum(design):
    """From the symmetric guess, SLSQP on the exact Jacobians meets every constraint (1e-8) at the committed
    gait's cost (1e-5 relative)."""
    model, x = design
    committed = evaluate(model, PROBLEM, x)["cost"]
    r0 = optimize_gait(model, dataclasses.replace(PROBLEM, margin=0.0))
    r = optimize_gait(model, PROBLEM, x0=r0["x"])
    assert r["result"].success and r["max_eq"] < 1e-8 and r["min_ineq"] > -1e-8
    assert abs(r["metrics"]["cost_per_step"] / committed - 1.0) < 1e-5
