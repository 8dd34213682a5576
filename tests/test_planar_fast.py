"""The compiled (numba) robot-generic closed loop against the numpy reference, and the ideal engine on it."""

from __future__ import annotations

import numpy as np
import pytest

from walker_mj.gait.planar_gaitfile import GAIT_DIR, load_planar_gait
from walker_mj.gait.planar_hzd import PlanarHZD, PlanarZeroDynamics
from walker_mj.model.planar import PlanarModel
from walker_mj.robot import load_robot
from walker_mj.control import flat_law
from walker_mj.sim.planar_ideal import simulate_planar

pytestmark = pytest.mark.skipif(not flat_law.available(), reason="numba not installed")


@pytest.fixture(scope="module")
def rabbit():
    hzd, _, _ = load_planar_gait(GAIT_DIR / "rabbit_frost.json")
    zd = PlanarZeroDynamics.build(hzd, 401)
    q0, dq0, _ = hzd.model.impact(zd.q[-1], zd.orbit()["dq"][-1])
    return hzd, q0, dq0


def _three_link_hzd() -> PlanarHZD:
    """A three-link HZD on the general model with arbitrary Bezier outputs (degree 4) and phase q[0]."""
    model = PlanarModel(load_robot("three-link"))
    alpha = np.random.default_rng(1).uniform(-0.5, 0.5, (2, 5)) + np.array([[0.4], [2.9]])
    return PlanarHZD(model, alpha, -0.3, 0.3, np.array([1.0, 0.0, 0.0]))


def test_compiled_law_equals_reference(rabbit):
    """At random states, RABBIT's and the three-link's compiled u, ddq and io_map equal the reference's to 1e-12 relative."""
    rng = np.random.default_rng(0)
    for hzd in (rabbit[0], _three_link_hzd()):
        fast = flat_law.CompiledHZD(hzd)
        for _ in range(20):
            q = hzd.surface(np.array(hzd.theta_plus + rng.uniform() * hzd.dtheta))[0] + 0.05 * rng.normal(
                size=hzd.model.n
            )
            dq = rng.normal(size=hzd.model.n)
            u, ddq = fast.closed_loop(q, dq, 400.0, 40.0)
            u_ref, ddq_ref = hzd.closed_loop(q, dq, 400.0, 40.0)
            assert np.abs(u - u_ref).max() <= 1e-12 * max(1.0, np.abs(u_ref).max())
            assert np.abs(ddq - ddq_ref).max() <= 1e-12 * max(1.0, np.abs(ddq_ref).max())
            io, io_ref = fast.io_map(q, dq), hzd.io_map(q, dq)
            for key, ref in io_ref.items():
                assert np.abs(io[key] - ref).max() <= 1e-12 * max(1.0, np.abs(ref).max()), key


def test_compiled_walk_equals_reference_walk(rabbit):
    """Three steps from the fixed point, compiled phase against solve_ivp on the numpy law: periods (1e-10 s), pre-impact states (1e-8) and peak torque (1e-6 N m) agree."""
    hzd, q0, dq0 = rabbit
    fast = simulate_planar(hzd, q0, dq0, steps=3, method="compiled")
    ref = simulate_planar(hzd, q0, dq0, steps=3, method="reference")
    assert fast.status == ref.status == "ok"
    assert np.abs(np.array(fast.periods) - ref.periods).max() < 1e-10
    assert np.abs(np.array(fast.q_minus) - ref.q_minus).max() < 1e-8
    assert np.abs(np.array(fast.dq_minus) - ref.dq_minus).max() < 1e-8
    assert abs(fast.peak_torque - ref.peak_torque) < 1e-6


def test_unknown_method_is_refused(rabbit):
    """simulate_planar names the argument for an unknown method."""
    hzd, q0, dq0 = rabbit
    with pytest.raises(ValueError, match="method"):
        simulate_planar(hzd, q0, dq0, steps=1, method="fast")


def test_compiled_phase_reports_no_touchdown_like_the_reference(rabbit):
    """A step cut at 0.1 s (the swing foot still up) ends 'no touchdown' with no step recorded, in both paths."""
    hzd, q0, dq0 = rabbit
    for method in ("compiled", "reference"):
        walk = simulate_planar(hzd, q0, dq0, steps=2, max_step_time=0.1, method=method)
        assert walk.status == "no touchdown" and walk.periods == []


def test_flat_law_equals_the_reference(rabbit):
    """The one flat law (pack_law's arrays; the copies compiled for n = 3 and n = 5 and the copy for any n, each on the
    three-link robot and RABBIT, with the hip line's phase too: its nonlinear part) called as the ideal phase calls it
    gives the numpy reference's u and ddq to 1e-12 relative at random states at high gains, dq unchanged in f[:n]; its
    io_map (the map it leaves in its work buffer) equals the reference's too."""
    hzd5 = rabbit[0]
    leg = PlanarHZD(hzd5.model, hzd5.alpha, hzd5.theta_plus, hzd5.theta_minus, np.eye(5)[0], leg=(0.4, 0.4))
    rng = np.random.default_rng(3)
    for hzd in (hzd5, leg, _three_link_hzd()):
        fast, n = flat_law.CompiledHZD(hzd), hzd.model.n
        lp, li, ws = fast.flat  # pack_law's arrays, unarmed
        for _ in range(10):
            q = hzd.surface(np.array(hzd.theta_plus + rng.uniform() * hzd.dtheta))[0] + 0.05 * rng.normal(size=n)
            y = np.concatenate([q, rng.normal(size=n)])
            u_ref, ddq_ref = hzd.closed_loop(y[:n], y[n:], 3200.0, 320.0)
            for dims in (None, lp[:n]):  # the sized copy (_flat_law), the copy for any n (dims an array)
                f, u = np.empty(2 * n), np.empty(n - 1)
                if dims is None:
                    flat_law._flat_law(y, f, u, lp, li, ws, 3200.0, 320.0)
                else:
                    flat_law._law_sized(y, f, u, lp, li, ws, 3200.0, 320.0, dims)
                assert np.array_equal(f[:n], y[n:])
                assert np.abs(u - u_ref).max() <= 1e-12 * max(1.0, np.abs(u_ref).max())
                assert np.abs(f[n:] - ddq_ref).max() <= 1e-12 * max(1.0, np.abs(ddq_ref).max())
            io, io_ref = fast.io_map(y[:n], y[n:]), hzd.io_map(y[:n], y[n:])
            for key, ref in io_ref.items():
                assert np.abs(io[key] - ref).max() <= 1e-12 * max(1.0, np.abs(ref).max()), key
