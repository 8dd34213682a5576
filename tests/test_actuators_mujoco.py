"""Actuators in MuJoCo: motor-torque saturation and the impact-aware outputs, controller in the loop."""

import numpy as np
import pytest

from walker_mj.control import controller_for
from walker_mj import engines
from walker_mj.gait.gaitfile import default_gait
from walker_mj.gait.robot_gait import as_robot_gait
from walker_mj.model.actuation import to_motor


@pytest.fixture(scope="module")
def gait():
    """The default gait."""
    return default_gait()


def _walk(gait, steps, torque_limit=None, correction_phase=0.2):
    """The seed's walker's MuJoCo walk (matched contact) under its HZD law with these motor and output settings."""
    rg = as_robot_gait(gait)
    ctrl = controller_for(rg, rg.default_gains, torque_limit=torque_limit, correction_phase=correction_phase)
    return ctrl, engines.get("mujoco").run(
        rg, steps, gains=rg.default_gains, controller=ctrl, torque_limit=torque_limit
    )


def test_saturated_run_never_exceeds_the_motor_limit(gait):
    """With a motor limit below the design peak, no commanded motor torque exceeds it (1e-9 N m) and it is hit."""
    limit = 0.9 * float(gait.metrics["max_torque_motor"])
    ctrl, run = _walk(gait, 3, torque_limit=limit)
    tau = to_motor(run.traj["u"])
    assert np.max(np.abs(tau)) <= limit + 1e-9
    assert np.max(np.abs(tau)) >= limit - 1e-9  # the limit is active, so the check can fail
    assert ctrl.n_saturated > 0 and ctrl.demand_peak > limit
    assert all(s.peak_torque <= limit + 1e-9 for s in run.steps)


def test_impact_correction_removes_the_post_touchdown_spike(gait):
    """At the matched contact the corrected outputs keep the motor peak within 10 % of the design peak; plain ones exceed it by 25 %
    and the corrected peak by 15 % (measured: 1.28x and 1.22x; at the former 1 mm solimp width's softer impact, 1.31x)."""
    design = float(gait.metrics["max_torque_motor"])
    _, plain = _walk(gait, 5, correction_phase=None)
    _, corr = _walk(gait, 5, correction_phase=0.2)
    assert plain.status == "ok" and corr.status == "ok"
    peak_plain = max(s.peak_torque for s in plain.steps[1:])
    peak_corr = max(s.peak_torque for s in corr.steps[1:])
    assert peak_plain > 1.25 * design
    assert peak_corr < 1.1 * design
    assert peak_plain > 1.15 * peak_corr
    # the walk itself is the same one: periods within 1 % of each other
    np.testing.assert_allclose(corr.column("period"), plain.column("period"), rtol=0.01)
