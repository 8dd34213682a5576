"""The generic ideal engine on the seed's walker (the seed's own gait on three_link.json): guards, impacts, energy,
status, checked on the independent closed-form model (ThreeLinkModel)."""

import numpy as np
import pytest

from walker_mj import engines
from walker_mj.gait.robot_gait import as_robot_gait
from oracle.three_link import ThreeLinkModel
from oracle.closed_form import seed_gait
from walker_mj.walk.records import ARM_DISTANCE

SETTINGS = {"rtol": 1e-9, "atol": 1e-9, "sample_dt": 1e-3}


@pytest.fixture(scope="module")
def seed_run():
    gait = as_robot_gait(seed_gait())
    run = engines.get("ideal").run(gait, 4, gains=gait.default_gains, settings=SETTINGS)
    return ThreeLinkModel(seed_gait().params), run


def test_impacts_happen_on_the_armed_guard(seed_run):
    """Every recorded impact has the swing foot on the ground, armed ahead and moving down (the seed's gait walks
    every step, its periods still converging to its orbit: ``other_orbit``)."""
    model, run = seed_run
    assert run.status == "other_orbit" and run.n_steps == 4, run.message
    for s in run.steps:
        q, dq = np.array(s.q_minus), np.array(s.dq_minus)
        foot = model.swing_foot(q)
        assert abs(foot[1]) < 1e-8
        assert foot[0] >= ARM_DISTANCE
        assert model.point_velocity("swing_foot", q, dq)[1] < 0
        assert s.step_length == pytest.approx(foot[0])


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
    """A robot too slow to reach the next step ends with a status and a message, not an exception (the generic
    engine does not watch the hip during a step: the fall ends its integration, ``diverged``)."""
    gait = as_robot_gait(seed_gait())
    q0, dq0 = gait.post_impact_state()
    run = engines.get("ideal").run(gait, 3, gains=gait.default_gains, start=(q0, 0.2 * dq0), settings=SETTINGS)
    assert run.status in ("fell", "no_impact", "diverged")
    assert run.n_steps == 0
    assert run.message
