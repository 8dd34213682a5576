"""The impact-aware outputs (Morris and Grizzle, TAC 2009) in the robot-generic HZD controller: the closed form's
correction for any n, the same torques as the closed-form oracle on three_link.json, invariance after the impact,
and the compiled MuJoCo ticks' records equal to the Python loop's with the correction armed."""

from __future__ import annotations

import dataclasses
import os

import numpy as np
import pytest

from oracle.closed_form import HZDLaw
from walker_mj import engines
from walker_mj.control.correction import hermite_basis
from walker_mj.control.planar import PlanarHZDController
from walker_mj.gait.gaitfile import seed_hzd
from walker_mj.gait.library import resolve_gait, three_link_file
from walker_mj.robot import load_robot
from walker_mj.robot.description import RobotDescription, robots_dir

SC = 0.3


@pytest.fixture(scope="module")
def three_link():
    """The 0.8 m/s library gait on three_link.json: the closed-form oracle's law (tests/oracle) and the generic
    controller at the seed's gains, and a
    post-impact state off the surface (q+ and dq+ perturbed)."""
    gait = three_link_file(None, "speed-0.80")
    robot = RobotDescription.from_json(robots_dir() / "three_link.json")
    closed = HZDLaw.of_gait(gait, correction_phase=SC)
    generic = PlanarHZDController(seed_hzd(gait, robot), closed.kp, closed.kd, correction_phase=SC)
    rng = np.random.default_rng(3)
    q0, dq0 = gait.post_impact_state()
    return gait, closed, generic, q0 + rng.normal(0.0, 0.02, 3), dq0 + rng.normal(0.0, 0.2, 3), rng


def test_generic_correction_equals_the_closed_form_on_three_link(three_link):
    """Armed at the same post-impact state, the generic controller's correction and torques equal the closed-form
    oracle's (tests/oracle, numpy on ThreeLinkModel): e, v to 1e-12, torques to 1e-9 of their size at 40 states over s in [-0.05, 0.6] (both before
    and past s_c), compiled and numpy forms alike."""
    gait, closed, generic, qp, dqp, rng = three_link
    closed.on_impact(qp, dqp)
    generic.on_impact(qp, dqp)
    s0, e, v = closed.corr
    np.testing.assert_allclose(generic.correction.e, e, rtol=0, atol=1e-12)
    np.testing.assert_allclose(generic.correction.v, v, rtol=0, atol=1e-12)
    assert generic.correction.s0 == pytest.approx(s0, abs=1e-14)
    worst, n_past = 0.0, 0
    for s in rng.uniform(-0.05, 0.6, 40):
        q = qp + (gait.q_minus - qp) * s + rng.normal(0.0, 0.01, 3)
        dq = dqp + rng.normal(0.0, 0.1, 3)
        n_past += generic.phase(q) > SC
        u_ref = closed(q, dq)
        scale = max(1.0, float(np.abs(u_ref).max()))
        for u in (generic.torque(q, dq), generic.corrected(q, dq)):
            worst = max(worst, float(np.abs(u - u_ref).max()) / scale)
    assert worst < 1e-9
    assert 0 < n_past < 40  # both sides of s_c are sampled


def test_correction_keeps_impact_invariance_and_vanishes_at_its_phase():
    """RABBIT (four outputs), a post-impact state off the surface: the corrected outputs and their rate are zero at
    the impact (1e-12, 1e-10) where the designed ones are not (> 1e-2); before s_c the compiled map (the flat law's)
    equals the numpy one to 1e-10 of its size; the Hermite weights vanish at s_c with zero slope; past s_c the torques
    are the plain law's bit for bit; unarmed (no correction phase) likewise."""
    g = resolve_gait(load_robot("rabbit"))
    q0, dq0 = g.post_impact_state()
    dq = dq0 + np.array([0.0, 0.4, -0.4, 0.3, -0.3])
    q = q0 + np.array([0.0, 0.0, 0.0, 0.0, 0.03])
    ctrl = PlanarHZDController(g.hzd, correction_phase=0.25)
    plain = PlanarHZDController(g.hzd)
    ctrl.on_impact(q, dq)
    plain.on_impact(q, dq)
    assert plain.correction is None
    y, dy = g.hzd.outputs(q, dq)
    assert max(np.abs(y).max(), np.abs(dy).max()) > 1e-2
    for io in (ctrl.io_map(q, dq), ctrl.corrected_io(q, dq)):
        np.testing.assert_allclose(io["y"], 0.0, atol=1e-12)
        np.testing.assert_allclose(io["dy"], 0.0, atol=1e-10)
    q_mid = q + 0.3 * (g.hzd.surface_at_phase(np.array(0.5))[0] - q)  # armed, before s_c: the corrected map
    assert corr_phase_between(ctrl, q_mid)
    io, ref = ctrl.io_map(q_mid, 1.1 * dq), ctrl.corrected_io(q_mid, 1.1 * dq)  # compiled (flat law) and numpy
    for key in ref:
        np.testing.assert_allclose(
            io[key], ref[key], rtol=0, atol=1e-10 * max(1.0, np.abs(ref[key]).max()), err_msg=key
        )
    corr = ctrl.correction
    invL = 1.0 / (corr.sc - corr.s0)
    assert hermite_basis(corr.sc, corr.s0, invL) == (0.0,) * 6
    eps = 1e-6
    w = hermite_basis(corr.sc - eps, corr.s0, invL)
    assert max(abs(w[0]), abs(w[1])) < 1e-9 and max(abs(w[2]), abs(w[3])) < 1e-4  # quadratic approach: no kink
    q_late, dq_late, _ = g.hzd.surface_at_phase(np.array(0.5))
    assert ctrl.phase(q_late) > corr.sc
    np.testing.assert_array_equal(ctrl.torque(q_late, 1.3 * dq_late), plain.torque(q_late, 1.3 * dq_late))


def corr_phase_between(ctrl, q) -> bool:
    """Whether q's phase lies between the armed correction's s0 and s_c."""
    return ctrl.correction.s0 < ctrl.phase(q) < ctrl.correction.sc


def _post_impact_peak(run, T) -> float:
    """The largest motor |tau| [N m] from the start (a post-impact state) to s = 0.2 of the first step."""
    tau = np.abs(run.traj["u"] @ T.T).max(axis=1)
    first = (run.traj["stance"] == run.traj["stance"][0]) & (run.traj["s"] < 0.2)
    return float(tau[first].max())


def test_rabbit_mujoco_walk_with_the_correction(monkeypatch):
    """RABBIT in MuJoCo (default settings) from its post-impact state with the joint rates perturbed by
    (0.5, -0.5, 0.375, -0.375) rad/s: with the correction (s_c = 0.2) the first step's post-impact peak motor torque
    (start to s = 0.2) is smaller than without (measured: 32.86 N m plain, 30.59 N m corrected), both walk 3 steps,
    and the compiled ticks give the Python loop's records bit for bit with the correction armed."""
    from walker_mj.sim import mujoco_ticks

    g = resolve_gait(load_robot("rabbit"))
    q0, dq0 = g.post_impact_state()
    dq = dq0 + 0.5 * np.array([0.0, 1.0, -1.0, 0.75, -0.75])
    T = np.linalg.inv(g.hzd.model.B_motor[1:])
    calls = []
    real = mujoco_ticks.QuietTicks.advance

    def counted(self):
        t0 = self.walk.ticks
        code = real(self)
        calls.append(self.walk.ticks - t0)
        return code

    monkeypatch.setattr(mujoco_ticks.QuietTicks, "advance", counted)
    run = engines.get("mujoco").run
    plain = run(g, 3, gains=None, controller=PlanarHZDController(g.hzd), start=(q0, dq))
    fast = run(g, 3, gains=None, controller=PlanarHZDController(g.hzd, correction_phase=0.2), start=(q0, dq))
    assert plain.status == fast.status == "ok"
    assert _post_impact_peak(fast, T) < 0.97 * _post_impact_peak(plain, T)
    if mujoco_ticks._module() is None or os.environ.get("WALKER_MJ_NO_JIT"):  # no compiled ticks to compare
        return
    assert sum(calls) > 0  # the compiled ticks ran
    monkeypatch.setenv("WALKER_MJ_NO_JIT", "1")
    py = run(g, 3, gains=None, controller=PlanarHZDController(g.hzd, correction_phase=0.2), start=(q0, dq))
    assert (fast.status, fast.message) == (py.status, py.message)
    assert [dataclasses.asdict(s) for s in fast.steps] == [dataclasses.asdict(s) for s in py.steps]
    for k in py.traj:
        np.testing.assert_array_equal(fast.traj[k], py.traj[k], err_msg=k)


def test_rabbit_ideal_walk_with_the_correction():
    """The ideal engine arms the correction at each step (the controller's law, on solve_ivp): from the designed
    post-impact state (invariant orbit: the correction armed after the second impact is below 1e-9 rad) the periods
    equal the plain compiled walk's to 1e-9 s; from the perturbed start of the MuJoCo test the first step's peak
    motor torque is lower (measured: 32.86 N m plain, 30.59 corrected)."""
    g = resolve_gait(load_robot("rabbit"))
    run = engines.get("ideal").run
    on = PlanarHZDController(g.hzd, correction_phase=0.2)
    a = run(g, 2, gains=None, controller=PlanarHZDController(g.hzd))
    b = run(g, 2, gains=None, controller=on)
    assert a.status == b.status == "ok"
    np.testing.assert_allclose([s.period for s in b.steps], [s.period for s in a.steps], rtol=0, atol=1e-9)
    assert np.abs(on.correction.e).max() < 1e-9 and np.abs(on.correction.v).max() < 1e-8
    q0, dq0 = g.post_impact_state()
    start = (q0, dq0 + 0.5 * np.array([0.0, 1.0, -1.0, 0.75, -0.75]))
    a = run(g, 1, gains=None, controller=PlanarHZDController(g.hzd), start=start)
    b = run(g, 1, gains=None, controller=PlanarHZDController(g.hzd, correction_phase=0.2), start=start)
    assert a.status == b.status == "ok" and b.steps[0].peak_torque < 0.97 * a.steps[0].peak_torque


def test_bad_correction_phase_is_refused():
    g = resolve_gait(load_robot("rabbit"))
    for bad in (0.0, -0.1, 1.5, float("nan"), True):
        with pytest.raises(ValueError, match="correction_phase"):
            PlanarHZDController(g.hzd, correction_phase=bad)
