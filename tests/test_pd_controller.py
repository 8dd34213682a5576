"""The controller seam holds: a plain PD controller runs in both engines without engine changes."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid

from oracle.closed_form import lam, q_of_s
from walker_mj import engines
from walker_mj.control.base import Controller
from walker_mj.control.pd import PDController
from walker_mj.gait.gaitfile import default_gait
from walker_mj.gait.robot_gait import as_robot_gait

KP, KD = 400.0, 40.0


@pytest.fixture(scope="module")
def gait():
    """The shipped default gait (its virtual constraints are the PD references)."""
    return default_gait()


@pytest.fixture(scope="module")
def ideal_run(gait):
    """Two ideal-model steps under the PD controller (the generic engine, its trajectory sampled every ms)."""
    rg = as_robot_gait(gait)
    pd = PDController(gait.vc, KP, KD)
    return engines.get("ideal").run(rg, 2, gains=rg.default_gains, controller=pd, settings={"sample_dt": 1e-3})


def test_scalar_law_equals_torque(gait, rng):
    """The PD controller's own scalar fast path gives its torque() to rounding (1e-12 relative), saturation included."""
    for limit in (None, 5.0):
        pd = PDController(gait.vc, KP, KD, torque_limit=limit)
        assert isinstance(pd, Controller)
        law = pd.scalar()
        for _ in range(50):
            q = rng.uniform(-0.5, 0.5, 3) + np.array([0.0, np.pi, np.pi])
            dq = rng.uniform(-3.0, 3.0, 3)
            assert np.allclose(law(*q, *dq), pd.torque(q, dq), rtol=1e-12, atol=1e-10)


def test_pd_tracks_reference_at_rest_on_it(gait):
    """On the reference with matching rates the PD torque is zero (it only corrects errors)."""
    pd = PDController(gait.vc, KP, KD)
    q = q_of_s(gait.vc, np.array(0.3))
    dq = lam(gait.vc, np.array(0.3)) * -1.2
    assert np.allclose(pd.torque(q, dq), 0.0, atol=1e-9)


def test_ideal_engine_energy_balance(gait, ideal_run):
    """Ideal engine, PD controller: over the first step the energy change equals the work of the PD torques (1e-3 J).
    The PD law only approximately zeroes the outputs: it walks every step, off the designed orbit."""
    assert ideal_run.status == "other_orbit" and ideal_run.n_steps == 2
    tr, model = ideal_run.traj, gait.model()
    sel = np.arange(tr["t"].size) <= np.flatnonzero(np.diff(tr["stance"]))[0]  # the first step, to its touchdown
    q, dq, u, t = tr["q"][sel], tr["dq"][sel], tr["u"][sel], tr["t"][sel]
    energy = model.energy(q, dq)
    work = cumulative_trapezoid(np.sum(u * dq[:, 1:], axis=1), t, initial=0.0)
    assert abs(energy[-1] - energy[0]) > 1.0  # the motors do real work: the check is not vacuous
    assert np.max(np.abs(energy - energy[0] - work)) < 1e-3


def test_ideal_engine_records_the_pd_torques(gait, ideal_run):
    """The torques the ideal engine records are the PD law at the recorded states (1e-9 N m)."""
    pd = PDController(gait.vc, KP, KD)
    tr = ideal_run.traj
    expect = np.array([pd.torque(q, dq) for q, dq in zip(tr["q"][::50], tr["dq"][::50])])
    assert np.allclose(tr["u"][::50], expect, atol=1e-9)


def test_mujoco_engine_runs_pd(gait, ideal_run):
    """MuJoCo engine, PD controller: walks 2 steps, records the PD torques, step periods within 2 % of the ideal run."""
    from walker_mj.robot.description import three_link_description
    from walker_mj.sim.mujoco_robot import RobotWalker
    from walker_mj.sim.mujoco_sim import run_mujoco

    pd = PDController(gait.vc, KP, KD)
    q0, dq0 = gait.post_impact_state()
    res = run_mujoco(RobotWalker(three_link_description(gait.params)), pd, q0, dq0, 2)
    assert res.status == "ok" and res.n_steps == 2, res.message
    tr = res.traj
    live = np.flatnonzero(np.any(tr["u"] != 0.0, axis=1))[::50]  # skip the passive impact windows
    expect = np.array([pd.torque(tr["q"][i], tr["dq"][i]) for i in live])
    assert np.allclose(tr["u"][live], expect, atol=1e-9)
    assert np.allclose(res.column("period"), ideal_run.column("period"), rtol=0.02)
