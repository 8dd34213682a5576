"""The contact-aware MuJoCo loop: true slip, impact on the contact itself, statuses that do not say ok for another orbit.

The walks are the seed's walker on the generic stack (its description's generated MJCF, the generic HZD law); the
closed-form :class:`~oracle.three_link.ThreeLinkModel` is the oracle of the impact map."""

from __future__ import annotations

import numpy as np
import pytest

from walker_mj.control import controller_for
from walker_mj.compare.robot_impact import transient
import dataclasses

from walker_mj import engines

from walker_mj.control.planar import PlanarHZDController
from walker_mj.exceptions import SimulationError
from walker_mj.gait.gaitfile import default_gait
from walker_mj.gait.robot_gait import as_robot_gait
from oracle.three_link import ThreeLinkModel
from walker_mj.sim.mujoco_robot import RobotWalker
from walker_mj.sim.mujoco_settings import MujocoSettings
from walker_mj.sim.mujoco_sim import MujocoOptions, run_mujoco, simulate_mujoco
from walker_mj.walk.outcome import OrbitReference, classify_orbit
from walker_mj.walk.records import StepRecord

GAIT = default_gait()
ROBOT_GAIT = as_robot_gait(GAIT)
MJCF = MujocoSettings.from_mjcf()


def _walker(settings=None, robot=None):
    return RobotWalker(robot or ROBOT_GAIT.plant, settings or MJCF)


def _walk(n, hook=None, controller=None, settings=None, robot=None):
    g = ROBOT_GAIT
    w = _walker(settings, robot)
    ctrl = controller or controller_for(g, g.default_gains)
    run = run_mujoco(
        w, ctrl, *g.post_impact_state(), n, MujocoOptions(record_traj=False), hook=hook, reference=g.reference()
    )
    return w, run


def test_recorded_slip_is_the_contact_points_real_travel():
    """Per step, the recorded stance slip equals the travel of MuJoCo's own contact point (rolling removed) within 0.05 mm."""
    log = []

    def hook(walker, n_done, s):
        d = walker.data
        for i in range(d.ncon):  # MuJoCo's contact point, not the loop's kinematics
            c = d.contact[i]
            leg = 0 if walker.foot_geom[0] in c.geom else 1
            log.append((n_done, leg, c.pos[0] + walker.foot_radius * (d.qpos[2] + d.qpos[3 + leg])))

    _, run = _walk(5, hook=hook)
    assert run.status == "ok", run.message
    log = np.array(log)
    for k, rec in enumerate(run.steps):
        x = log[(log[:, 0] == k) & (log[:, 1] == k % 2), 2]
        assert len(x) > 500
        assert abs(rec.slip - (x[-1] - x[0])) < 5e-5, (k, rec.slip, x[-1] - x[0])
        assert abs(rec.slip) < 2e-4 and abs(rec.impact_slip) < 2e-4  # the matched contact creeps < 0.2 mm


def test_on_impact_is_called_at_every_switch_with_the_new_stance_state():
    """controller.on_impact runs at the start and once per step with the new stance leg's post-impact state (a wrong
    labelling is O(1) off)."""
    seen = []

    class Spy(PlanarHZDController):
        def on_impact(self, q_plus, dq_plus):
            seen.append((np.array(q_plus), np.array(dq_plus)))
            super().on_impact(q_plus, dq_plus)

    g = ROBOT_GAIT
    _, run = _walk(3, controller=Spy(g.hzd, g.default_gains.kp, g.default_gains.kd))
    assert len(seen) == 1 + run.n_steps == 4  # the run's start is a post-impact state too
    q_plus_ideal, dq_plus_ideal, _ = ThreeLinkModel(GAIT.params).impact(GAIT.q_minus, GAIT.dq_minus)
    for q, dq in seen:
        assert np.max(np.abs(q - q_plus_ideal)) < 0.01
        assert np.max(np.abs(dq - dq_plus_ideal)) < 0.1 * np.max(np.abs(dq_plus_ideal))


def test_impact_ends_on_the_contact():
    """The switch comes when the new foot has stopped: impact 0.2-3 ms at the matched contact, no bounce, foot on the floor."""
    _, run = _walk(4)
    for rec in run.steps:
        assert 2e-4 <= rec.impact_duration <= 3e-3
        assert rec.bounces == 0 and rec.stance_off_time == 0.0


def test_critically_damped_contact_bounces_are_counted():
    """A critically damped stiff contact (1 ms, ratio 1) rebounds: every step records a bounce and time off the floor."""
    run = simulate_mujoco(GAIT, 6, settings=MJCF.replace(solref=(0.001, 1.0)), record_traj=False)
    assert run.info["robot"] == "three_link"  # the generic stack
    later = run.steps[1:]
    assert len(later) == 5
    assert all(s.bounces >= 1 for s in later)
    assert all(s.stance_off_time > 1e-3 for s in later)


def test_changed_orbit_is_not_ok():
    """A plant with a 30 % heavier torso (its description's) walks all steps on another orbit under the design's law:
    status other_orbit, never ok."""
    robot = ROBOT_GAIT.plant
    heavier = dataclasses.replace(robot, torso=dataclasses.replace(robot.torso, mass=1.3 * robot.torso.mass))
    _, run = _walk(12, robot=heavier)
    assert run.n_steps == 12
    assert run.status == "other_orbit", (run.status, run.message)
    assert run.info["orbit"]["on_orbit"] is False and abs(run.info["orbit"]["period_rel_error"]) > 0.01


def test_classify_orbit_thresholds():
    """On the reference with a small spread: on orbit; a 1 % spread or 2 % period offset: not."""

    def steps(periods):
        return [
            StepRecord(
                index=i,
                t_touchdown=0.0,
                period=T,
                step_length=0.5,
                dq1_minus=-1.3,
                q_minus=[0, 0, 0],
                dq_minus=[0, 0, 0],
                peak_torque=0.0,
                peak_normal_force=0.0,
            )
            for i, T in enumerate(periods)
        ]

    ref, opt = OrbitReference(period=1.0, dq1_minus=-1.3), MujocoOptions()
    assert classify_orbit(steps([1.001, 0.999] * 10), ref, opt)["on_orbit"] is True
    assert classify_orbit(steps([1.005, 0.995] * 10), ref, opt)["on_orbit"] is False
    assert classify_orbit(steps([1.02] * 20), ref, opt)["on_orbit"] is False
    assert classify_orbit(steps([1.02] * 20), None, opt)["on_orbit"] is None


def test_soft_floor_sinking_is_not_a_scuff():
    """MuJoCo's default solref and solimp let the stance foot sink several mm: the walk goes on (no scuff, no fall)."""
    soft = MJCF.replace(solref=(0.02, 1.0), solimp=(0.9, 0.95, 0.001, 0.5, 2.0))
    sink = []
    _, run = _walk(
        4, hook=lambda walker, n, s: sink.append(-min(walker.foot_bottom(0), walker.foot_bottom(1))), settings=soft
    )
    assert max(sink) > 5e-3  # the stance foot sinks beyond the scuff depth ...
    # ... and it is not a scuff (the soft floor lets the foot slide past the loop's 0.5 mm: slipping since issue 29)
    assert run.status in ("ok", "other_orbit", "slipping") and run.n_steps == 4, run.message


@pytest.mark.parametrize("scale", [0.0, 1e6])
def test_degenerate_fixed_point_is_a_simulation_error(scale):
    """An impact study from a zero or 1e6-scaled pre-impact state ends in one SimulationError, not a RuntimeError."""
    with pytest.raises(SimulationError, match="impact transient"):
        g = as_robot_gait(GAIT)
        transient(g, MJCF, g.q_minus * scale, g.dq_minus * scale)


def test_walk_figures_of_an_empty_run():
    """A run with no steps has no steady state and no joints over the phase (was numpy AxisError in 'compare --gait
    seed')."""
    from walker_mj.compare.closed_loop import last_step_rms, steady_state
    from walker_mj.walk.records import RunResult

    g = as_robot_gait(GAIT)
    empty = RunResult(engine="mujoco", status="scuffed")
    assert steady_state(empty) == {}
    assert last_step_rms(engines.get("ideal").run(g, 2, gains=g.default_gains), empty) is None
