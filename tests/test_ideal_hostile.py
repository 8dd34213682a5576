"""Hostile starts of the (generic) ideal engine on the seed's walker: every one ends with a status inside its time
limit, never a hang, and a pinned-foot walk the ground could not carry is never ``ok``."""

import contextlib
import signal

import numpy as np
import pytest

from walker_mj.control import controller_for
from walker_mj import engines
from walker_mj.gait.gaitfile import default_gait
from walker_mj.gait.robot_gait import as_robot_gait
from oracle.three_link import ThreeLinkModel
from walker_mj.walk.outcome import STATUSES

LIMIT_S = 20.0
"""Per-case wall-clock limit [s] (a normal step takes well under 1 s on the 2-core test machine)."""


@contextlib.contextmanager
def time_limit(seconds: float):
    """Fail the case (TimeoutError) instead of hanging the suite."""

    def handler(signum, frame):
        raise TimeoutError(f"case ran past its {seconds:.0f} s limit")

    old = signal.signal(signal.SIGALRM, handler)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


@pytest.fixture(scope="module")
def setup():
    g = default_gait()
    model = ThreeLinkModel(g.params)
    return g, model


def _walk(setup, q, dq, n=3):
    rg = as_robot_gait(setup[0])
    with time_limit(LIMIT_S):
        return engines.get("ideal").run(rg, n, gains=rg.default_gains, start=(np.asarray(q), np.asarray(dq)))


def _post(setup, q_minus, dq_minus):
    _, model = setup
    q, dq, _ = model.impact(np.asarray(q_minus, dtype=float), np.asarray(dq_minus, dtype=float))
    return q, dq


def test_absurd_fixed_point_ends_with_a_status(setup):
    """A gait whose fixed point q- is [3, -6, 10] ends non-ok with a message, within the limit."""
    g, _ = setup
    run = _walk(setup, *_post(setup, [3.0, -6.0, 10.0], g.dq_minus))
    assert run.status in STATUSES and run.status != "ok" and run.message


@pytest.mark.parametrize("q", [[100.0, 100.0, 100.0], "q1-1.8"])
def test_far_off_configurations_end_with_a_status(setup, q):
    """Starts at q = [100, 100, 100] or q1 - 1.8 rad end non-ok with a message, within the limit."""
    g, _ = setup
    q0, dq0 = g.post_impact_state()
    q = q0 - np.array([1.8, 0.0, 0.0]) if q == "q1-1.8" else np.array(q)
    run = _walk(setup, q, dq0)
    assert run.status != "ok" and run.message


@pytest.mark.parametrize("scale", [10.0, 100.0, 1000.0])
def test_scaled_post_impact_rate_is_not_ok(setup, scale):
    """A post-impact rate scaled by 10/100/1000 is lost_contact: the pinned foot would need a pull from the ground."""
    g, _ = setup
    q0, dq0 = g.post_impact_state()
    run = _walk(setup, q0, scale * dq0)
    assert run.status == "lost_contact" and "lift off" in run.message


def test_gait_with_fifty_times_its_rates_is_not_ok(setup):
    """A gait whose stored dq- is scaled by 50 ends lost_contact, not ok."""
    g, _ = setup
    run = _walk(setup, *_post(setup, g.q_minus, 50.0 * np.asarray(g.dq_minus)))
    assert run.status == "lost_contact"


def test_lost_contact_really_needs_a_negative_normal_force(setup):
    """At the reported lift-off the stance normal force is negative (checked on the closed-form model at the law's
    torque, not in the engine)."""
    g, model = setup
    q0, dq0 = g.post_impact_state()
    q, dq = q0, 10.0 * dq0
    rg = as_robot_gait(g)
    u = controller_for(rg, rg.default_gains).torque(q, dq)
    F = model.stance_force(q, dq, model.accel(q, dq, u))
    assert F[1] < 0.0
    assert _walk(setup, q, dq).status == "lost_contact"


def test_non_finite_start_is_diverged(setup):
    """A NaN start ends diverged with a message, never ok."""
    g, _ = setup
    q0, dq0 = g.post_impact_state()
    run = _walk(setup, q0, dq0 * np.nan)
    assert run.status == "diverged" and run.message
