"""Hostile starts of the ideal engine: every one ends with a status inside its time limit, never a hang,
and a pinned-foot walk the ground could not carry is never ``ok``."""

import contextlib
import signal
import time

import numpy as np
import pytest

from walker_mj.control.hzd import HZDController
from walker_mj.gait.gaitfile import default_gait
from walker_mj.model.three_link import ThreeLinkModel
from walker_mj.sim.ideal import simulate_ideal
from walker_mj.sim.outcome import STATUSES
from walker_mj.sim.scalar_plant import ScalarPlant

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


def _walk(setup, q, dq, n=3, **kw):
    g, model = setup
    with time_limit(LIMIT_S):
        return simulate_ideal(model, HZDController(model, g.vc), q, dq, n, **kw)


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
    assert run.status == "lost_contact" and "lifts off" in run.message


def test_gait_with_fifty_times_its_rates_is_not_ok(setup):
    """A gait whose stored dq- is scaled by 50 ends lost_contact, not ok."""
    g, _ = setup
    run = _walk(setup, *_post(setup, g.q_minus, 50.0 * np.asarray(g.dq_minus)))
    assert run.status == "lost_contact"


def test_lost_contact_really_needs_a_negative_normal_force(setup):
    """At the reported lift-off the stance normal force is negative (checked on the model, not the engine)."""
    g, model = setup
    q0, dq0 = g.post_impact_state()
    q, dq = q0, 10.0 * dq0
    u = HZDController(model, g.vc).torque(q, dq)
    F = model.stance_force(q, dq, model.accel(q, dq, u))
    assert F[1] < 0.0
    assert _walk(setup, q, dq).status == "lost_contact"


def test_ok_walk_never_needed_a_pull_from_the_ground(setup):
    """Every ok step of the default gait has a positive least normal force."""
    g, _ = setup
    run = _walk(setup, *g.post_impact_state(), n=2)
    assert run.status == "ok"
    assert min(run.info["stance_contact"]["min_normal_force"]) > 0.0


def test_friction_coefficient_is_acted_on(setup):
    """Below the friction ratio the gait needs the run slips (lost_contact); above it, it walks."""
    g, _ = setup
    q0, dq0 = g.post_impact_state()
    free = _walk(setup, q0, dq0, n=2)
    need = max(free.info["stance_contact"]["max_friction_ratio"])
    tight = _walk(setup, q0, dq0, n=2, mu=0.9 * need)
    assert tight.status == "lost_contact" and "slips" in tight.message
    assert _walk(setup, q0, dq0, n=2, mu=1.1 * need).status == "ok"


@pytest.mark.parametrize("method", ["compiled", "dop853"])
def test_work_budget_ends_the_step_diverged(setup, method):
    """A step that needs more accepted integrator steps than its budget ends diverged, naming the budget."""
    g, _ = setup
    run = _walk(setup, *g.post_impact_state(), n=1, max_points=20, method=method)
    assert run.status == "diverged" and "work budget" in run.message


def test_wall_clock_budget_ends_the_step_diverged(setup):
    """A step of the Fortran path past its wall-clock budget ends diverged, not hung (the limit is a hang guard, not a
    measurement: a loaded machine may take a second or two)."""
    g, _ = setup
    t0 = time.perf_counter()
    # the compiled kernel reads no clock (its work budget bounds it); a 1-step walk there takes ~3 ms
    run = _walk(setup, *g.post_impact_state(), n=1, wall_budget=0.02, method="dop853")
    assert run.status == "diverged" and "wall-clock" in run.message
    assert time.perf_counter() - t0 < 20.0


def test_non_finite_start_is_diverged(setup):
    """A NaN start ends diverged with a message, never ok."""
    g, _ = setup
    q0, dq0 = g.post_impact_state()
    run = _walk(setup, q0, dq0 * np.nan)
    assert run.status == "diverged" and run.message


def test_impact_impulse_must_push(setup):
    """The impact feasibility check flags an impulse that would pull the foot into the ground."""
    g, model = setup
    plant = ScalarPlant(model)
    assert plant.weight == pytest.approx(model.m_total * g.params.g)
    from walker_mj.sim.ideal import _impact_feasible

    assert _impact_feasible(np.array([0.0, -1.0]), None)
    assert _impact_feasible(np.array([2.0, 1.0]), 1.0)
    assert not _impact_feasible(np.array([0.5, 1.0]), 1.0)
    assert "lift off" in _impact_feasible(np.array([0.5, 1.0]), 1.0, liftoff_vy=-0.1)


def test_impact_without_lift_off_is_lost_contact(setup):
    """A pre-impact state whose impact drives the trailing foot down is flagged infeasible (the engine stops)."""
    g, model = setup
    plant = ScalarPlant(model)
    # slow, torso-heavy touchdown: search a pre-impact rate along the gait's tangent whose lift-off is downward
    q_m = np.asarray(g.q_minus, dtype=float)
    found = None
    for dq_m in (np.array([a, b, c]) for a in (-0.3, -1.0) for b in (-4.0, 4.0) for c in (-4.0, 4.0)):
        q_p, dq_p, F2 = model.impact(q_m, dq_m)
        if plant.foot_height_rate(q_p[0], q_p[1], dq_p[0], dq_p[1]) < 0.0 < F2[1]:
            found = dq_m
            break
    assert found is not None
    from walker_mj.sim.ideal import _impact_feasible

    q_p, dq_p, F2 = model.impact(q_m, found)
    assert "lift off" in _impact_feasible(F2, None, plant.foot_height_rate(q_p[0], q_p[1], dq_p[0], dq_p[1]))
