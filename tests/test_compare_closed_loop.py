"""Closed loop, step by step: MuJoCo against the ideal hybrid model on the default gait (the generic stack: the
registry's engines, the description's generated MJCF)."""

import numpy as np
import pytest

from walker_mj import engines
from walker_mj.compare import closed_loop as cl
from walker_mj.compare import ground_force
from walker_mj.gait.gaitfile import default_gait
from walker_mj.gait.robot_gait import as_robot_gait
from walker_mj.sim.mujoco_settings import MujocoSettings
from walker_mj.walk.records import RunResult

GAIT = as_robot_gait(default_gait())
REF = GAIT.reference()


@pytest.fixture(scope="module")
def runs():
    """Ideal (2 steps: it starts on its periodic orbit) and MuJoCo (30 steps) runs of the default gait."""
    return tuple(engines.get(e).run(GAIT, n, gains=GAIT.default_gains) for e, n in (("ideal", 2), ("mujoco", 30)))


def test_ideal_run_stays_on_the_gait_orbit(runs):
    """The ideal closed loop started at the gait's post-impact state repeats the designed period and step length
    (1e-6)."""
    ideal, _ = runs
    assert ideal.status == "ok"
    np.testing.assert_allclose(ideal.column("period"), REF.period, rtol=1e-6)
    np.testing.assert_allclose(ideal.column("step_length"), REF.step_length, rtol=1e-6)


def test_mujoco_steady_state_matches_ideal(runs):
    """MuJoCo's steady state (last 10 of 30 steps): period and step length within 1 %, dq1- within 2 % (targets).

    Measured -0.22 % (period), -0.01 % (step length), -0.04 % (dq1-) at the shipped contact (solimp width 0.2 mm);
    the steps scatter by +-0.2 % in period (contact phase within a timestep), so the
    period target has a margin of about 2x that scatter.
    """
    ideal, mj = runs
    assert mj.status == "ok" and mj.n_steps == 30
    ss_i, ss_m = cl.steady_state(ideal, 1), cl.steady_state(mj, 10)
    assert abs(ss_m["step_length"] / ss_i["step_length"] - 1) <= 0.01
    assert abs(ss_m["dq1_minus"] / ss_i["dq1_minus"] - 1) <= 0.02
    assert abs(ss_m["period"] / ss_i["period"] - 1) <= 0.01


def test_joint_trajectories_over_phase_agree(runs):
    """Per step, the joints as functions of the recorded phase s differ by at most 0.02 rad RMS (target) between
    each MuJoCo step and the periodic ideal step 1 (the actuated q2, q3); measured 6.7e-5 to 8.0e-5 rad."""
    ideal, mj = runs
    for k in range(1, mj.n_steps):
        one = RunResult(engine="mujoco", status="ok", steps=[mj.steps[k]], traj=cl.block(mj, k))
        ref = RunResult(engine="ideal", status="ok", steps=[ideal.steps[1]], traj=cl.block(ideal, 1))
        rms = cl.phase_rms(ref, one)
        assert 0.0 < rms["q_rms"][0] <= 0.02
    assert 0.0 < cl.last_step_rms(ideal, mj) <= 0.02


def test_stance_foot_barely_slips(runs):
    """The stance foot slips under 3 mm per step (ideal: pinned); measured up to 0.03 mm."""
    _, mj = runs
    assert np.max(np.abs(mj.column("slip"))) <= 3e-3


def test_stance_force_matches_analytic():
    """MuJoCo's stance ground force follows PlanarModel.stance_force: RMS difference after 30 ms <= 0.2 %, mid-stance
    within 1 % of the weight.

    Measured at the shipped contact (solimp width 0.2 mm): 0.07 % RMS after the first 30 ms (2.4 % over the
    whole phase: the first sample, where the stance foot starts unloaded), 0.19 N at
    most in mid-stance, mean normal force within 0.1 %, contact lost in 0.1 % of the phase.
    """
    r = ground_force.stance_force(GAIT, GAIT.default_gains)
    assert abs(r["mean_normal_mujoco"] / r["mean_normal_analytic"] - 1) <= 0.02
    assert r["rel_rms_settled"] <= 0.002
    assert r["rel_rms"] <= 0.05
    assert r["lost_contact_fraction"] <= 0.01
    d = ground_force.samples(GAIT, GAIT.default_gains)
    mid = (d["s"] > 0.2) & (d["s"] < 0.8)
    weight = float(GAIT.model().m_total * GAIT.model().g)
    assert np.max(np.abs(d["f_mujoco"][mid] - d["f_analytic"][mid])) <= 0.01 * weight


def test_pyramidal_unit_friction_makes_the_stance_contact_chatter():
    """With friction 1 (pyramidal cone) and solimp dmin 0.99 the loaded stance foot loses contact in > 1 % of the
    phase; the shipped dmin 0.9 removes that (< 0.5 %, ground force within 1 % RMS)."""
    hard = MujocoSettings.from_mjcf().replace(friction=1.0, solimp=(0.99, 0.999, 0.001, 0.5, 2.0))
    r = ground_force.stance_force(GAIT, GAIT.default_gains, hard)
    assert r["lost_contact_fraction"] > 0.01
    assert r["rel_rms_settled"] > 0.05
    shipped = ground_force.stance_force(GAIT, GAIT.default_gains, MujocoSettings.from_mjcf().replace(friction=1.0))
    assert shipped["lost_contact_fraction"] < 0.005 and shipped["rel_rms_settled"] < 0.01


def test_compare_cli_rejects_bad_input(tmp_path, capsys):
    """`walker-mj compare` with too few steps or a missing gait file exits 2 with one error line."""
    from walker_mj.cli.main import main

    assert main(["compare", "--steps", "3", "--out", str(tmp_path / "r")]) == 2
    assert main(["compare", "--gait", str(tmp_path / "nope.json"), "--out", str(tmp_path / "r")]) == 2
    assert main(["compare", "--study-json", str(tmp_path / "nope.json"), "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and all(line.startswith("walker-mj: error:") for line in err)
