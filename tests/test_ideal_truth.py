"""The generic ideal engine tells the truth about a walk: its step records carry the impact's impulse and the stance
foot's peak normal force, the stance foot's force is checked against the friction cone over single support, and a
fall inside a step reads ``fell`` (compiled phase and solve_ivp alike)."""

import numpy as np
import pytest
from scipy.integrate import trapezoid

from walker_mj import api, engines
from walker_mj.gait.robot_gait import RobotGait

METHODS = ("auto", "reference")


def walk(gait, steps=1, start=None, **settings):
    """The ideal engine on ``gait`` at its default gains."""
    return engines.get("ideal").run(gait, steps, gains=gait.default_gains, start=start, settings=settings or None)


@pytest.mark.parametrize("robot", [None, "rabbit"])
def test_impulse_and_stance_force_balance_the_step(robot):
    """On the designed (periodic) orbit the ground's impulse over one step -- the stance force integrated over the
    sampled single support plus the recorded impact impulse -- equals gravity's m g T vertically and zero
    horizontally (the centre of mass's velocity repeats); the recorded impulse is the impact map's, the recorded
    peak normal force the sampled one's peak and the orbit's.  (The peak is not always above the weight: RABBIT's
    294.5 N is below its 313.9 N, the impulse carrying the rest.)"""
    gait = api.load_gait("default", robot)
    model = gait.model()
    run = walk(gait, sample_dt=2e-4)
    assert run.status == "ok", run.message
    rec, tr = run.steps[0], run.traj
    assert np.allclose(rec.impulse, model.impact(np.array(rec.q_minus), np.array(rec.dq_minus))[2], rtol=1e-12)
    F = model.stance_force(tr["q"], tr["dq"], model.accel(tr["q"], tr["dq"], tr["u"]))
    total = trapezoid(F, tr["t"], axis=0) + np.array(rec.impulse)
    weight = model.m_total * model.g * rec.period
    assert abs(total[0]) < 1e-4 * weight and abs(total[1] - weight) < 1e-4 * weight, (total, weight)
    assert rec.peak_normal_force == pytest.approx(F[:, 1].max(), rel=2e-3)
    assert rec.peak_normal_force == pytest.approx(np.asarray(gait.orbit["force"])[:, 1].max(), rel=2e-3)
    assert F[:, 1].min() > 0.0


@pytest.mark.parametrize("method", METHODS)
def test_friction_below_the_stance_demand_reads_slipping(method, monkeypatch):
    """The three-link default gait needs |F_t| / F_n = 0.383 of its stance foot over single support (its orbit's
    force), more than its impact's 0.233: with mu 5 % below the stance demand the ideal walk reads ``slipping`` (the
    message names the friction it needs), 5 % above it ``ok``."""
    gait = api.load_gait("default")
    force = np.asarray(gait.orbit["force"])
    need = float(np.max(np.abs(force[:, 0]) / force[:, 1]))
    for mu, status in ((0.95 * need, "slipping"), (1.05 * need, "ok")):
        monkeypatch.setattr(RobotGait, "mu", property(lambda self, mu=mu: mu))
        run = walk(gait, 2, method=method)
        assert run.status == status, run.message
    monkeypatch.undo()
    run = walk(gait, 2, method=method)
    assert run.status == "ok" and run.n_steps == 2
    # the floor's friction as a setting of the engine (the basin's floor): the same verdicts, the gait's mu unchanged
    for mu, status in ((0.95 * need, "slipping"), (1.05 * need, "ok")):
        assert walk(gait, 2, method=method, mu=mu).status == status


@pytest.mark.parametrize("method", METHODS)
def test_a_push_that_drops_the_robot_reads_fell(method):
    """Started at 0.3 of its post-impact rates the three-link walker does not get over mid-stance: the phase runs
    backwards and no touchdown comes (``fell``, not ``diverged`` or ``no_impact``); RABBIT pitched 1.4 rad back from
    its post-impact state tips onto its torso (its centre of mass reaches the floor within a step, at the same time
    in the compiled phase and solve_ivp)."""
    three = api.load_gait("default")
    q, dq = three.post_impact_state()
    run = walk(three, 2, start=(q, 0.3 * dq), method=method)
    assert run.status == "fell" and "ran backwards" in run.message and not run.steps, run.message
    rabbit = api.load_gait("default", "rabbit")
    q, dq = rabbit.post_impact_state()
    run = walk(rabbit, 2, start=(q + np.eye(q.size)[0] * -1.4, dq), method=method)
    assert run.status == "fell" and "torso centre of mass reached the floor at t=0.1" in run.message, run.message
