"""The ideal hybrid simulator: guards, impacts, status."""

import numpy as np
import pytest

from walker_mj.control.hzd import HZDController
from walker_mj.gait.gaitfile import seed_gait
from walker_mj.model.three_link import ThreeLinkModel
from walker_mj.sim.ideal import simulate_ideal
from walker_mj.sim.records import ARM_DISTANCE


@pytest.fixture(scope="module")
def seed_run():
    gait = seed_gait()
    model = ThreeLinkModel(gait.params)
    ctrl = HZDController(model, gait.vc)
    q0, dq0 = gait.post_impact_state()
    return model, simulate_ideal(model, ctrl, q0, dq0, 4, rtol=1e-9, atol=1e-9)


def test_impacts_happen_on_the_armed_guard(seed_run):
    """Every recorded impact has the swing foot on the ground, armed ahead and moving down."""
    model, run = seed_run
    assert run.status == "ok" and run.n_steps == 4
    for s in run.steps:
        q, dq = np.array(s.q_minus), np.array(s.dq_minus)
        foot = model.swing_foot(q)
        assert abs(foot[1]) < 1e-8
        assert foot[0] >= ARM_DISTANCE
        assert model.point_velocity("swing_foot", q, dq)[1] < 0
        assert s.step_length == pytest.approx(foot[0])
        assert s.impulse[1] > 0  # the ground pushes up


def test_energy_balance_over_a_step(seed_run):
    """Within a step the energy change equals the work of the hip torques (rtol 1e-3)."""
    model, run = seed_run
    tr = run.traj
    first_change = np.flatnonzero(np.diff(tr["stance"]) != 0)[0] + 1
    mask = np.arange(len(tr["t"])) < first_change
    t, q, dq, u = tr["t"][mask], tr["q"][mask], tr["dq"][mask], tr["u"][mask]
    power = u[:, 0] * dq[:, 1] + u[:, 1] * dq[:, 2]
    work = np.trapezoid(power, t)
    dE = model.energy(q[-1], dq[-1]) - model.energy(q[0], dq[0])
    assert dE == pytest.approx(work, rel=1e-3, abs=1e-2)


def test_foot_positions_accumulate(seed_run):
    """The stance foot advances by the step length at every impact."""
    _, run = seed_run
    fx = np.unique(run.traj["foot_x"])
    np.testing.assert_allclose(np.diff(fx), run.column("step_length")[: len(fx) - 1], rtol=1e-12)


def test_falling_robot_reports_status():
    """A robot too slow to reach the next step ends with a status, not an exception."""
    gait = seed_gait()
    model = ThreeLinkModel(gait.params)
    ctrl = HZDController(model, gait.vc)
    q0, dq0 = gait.post_impact_state()
    run = simulate_ideal(model, ctrl, q0, 0.2 * dq0, 3, rtol=1e-8, atol=1e-8)
    assert run.status in ("fell", "no_impact")
    assert run.n_steps == 0
    assert run.message


def test_stance_contact_needs_are_recorded(seed_run):
    """The run records, per step, the least normal force and the largest friction ratio the pinned foot needed."""
    model, run = seed_run
    c = run.info["stance_contact"]
    assert len(c["min_normal_force"]) == run.n_steps
    # the weight is carried: the least normal force is positive and below the peak
    assert all(0 < f < s.peak_normal_force for f, s in zip(c["min_normal_force"], run.steps))
    # the seed gait needs more friction than a rubber foot offers (reported, not enforced)
    assert max(c["max_friction_ratio"]) > 1.0
