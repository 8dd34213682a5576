"""The analytic HZD controller walking the MJCF walker in MuJoCo (controller in the loop)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from walker_mj.control import controller_for
from walker_mj import engines
from walker_mj.exceptions import SimulationError
from walker_mj.gait.gaitfile import default_gait
from walker_mj.gait.robot_gait import as_robot_gait
from oracle.three_link import ThreeLinkModel
from oracle.closed_form import seed_gait
from walker_mj.robot.description import three_link_description
from walker_mj.sim.mujoco_robot import RobotWalker
from walker_mj.sim.mujoco_sim import MujocoOptions, run_mujoco, simulate_mujoco
from walker_mj.walk.records import ARM_DISTANCE, StepRecord

N_STEPS = 12


def _controller(gait, **options):
    """The gait's HZD law on the generic stack, at the seed's gains and impact-aware correction."""
    g = as_robot_gait(gait)
    return controller_for(g, g.default_gains, **options)


@pytest.fixture(scope="module")
def gait():
    """The package's default gait."""
    return default_gait()


@pytest.fixture(scope="module")
def walk(gait):
    """A 12-step MuJoCo walk of the default gait (shared by several tests)."""
    return simulate_mujoco(gait, N_STEPS)


def _ideal(gait, steps, **settings):
    """The generic ideal engine on the gait (as every engine walks it), at the seed's gains and correction."""
    rg = as_robot_gait(gait)
    return engines.get("ideal").run(rg, steps, gains=rg.default_gains, settings=settings or None)


@pytest.fixture(scope="module")
def ideal(gait):
    """The ideal engine on the same gait, same number of steps."""
    return _ideal(gait, N_STEPS)


def test_walks_with_the_ideal_engines_period(walk, ideal):
    """MuJoCo walks 12 steps (status ok) and every step's period is within 2.5 % of the ideal engine's."""
    assert walk.status == "ok", walk.message
    assert walk.n_steps == N_STEPS and ideal.n_steps == N_STEPS
    rel = walk.column("period") / ideal.column("period") - 1.0
    assert np.max(np.abs(rel)) < 0.025, rel
    # step length and pre-impact rate follow the same orbit
    assert np.max(np.abs(walk.column("step_length") / ideal.column("step_length") - 1.0)) < 0.005
    assert np.max(np.abs(walk.column("dq1_minus") / ideal.column("dq1_minus") - 1.0)) < 0.02


def test_records_have_the_ideal_engines_fields(gait, walk, ideal):
    """Both engines' per-step records carry the same fields, finite, with a touchdown impulse."""
    for a, b in zip(walk.steps, ideal.steps):
        assert set(a.to_dict()) == set(b.to_dict())
        assert isinstance(a, StepRecord)
        assert all(math.isfinite(v) for v in (a.t_touchdown, a.period, a.peak_torque, a.peak_normal_force, a.slip))
        # the impulse integrated over 10 ms from first contact is upward and of the ideal impact's size (the
        # closed-form model's impact map at the ideal walk's pre-impact state)
        ideal_impulse = ThreeLinkModel(gait.params).impact(np.array(b.q_minus), np.array(b.dq_minus))[2]
        assert a.impulse is not None and 0.8 * ideal_impulse[1] < a.impulse[1] < 1.5 * ideal_impulse[1]
        assert abs(a.slip) < 5e-3  # the stance foot stays put to a few mm per step


def test_stance_switches_at_each_touchdown(walk):
    """The stance leg alternates at each touchdown and the new stance foot is one step ahead of the old."""
    tr = walk.traj
    t, stance, foot_x = tr["t"], tr["stance"], tr["foot_x"]
    switches = np.flatnonzero(np.diff(stance) != 0) + 1
    assert len(switches) == N_STEPS
    assert np.all(stance[switches] == 1 - stance[switches - 1])
    for k, j in enumerate(switches):
        rec = walk.steps[k]
        # the switch follows the touchdown at the end of its impact, within one control period
        assert 0.0 < rec.impact_duration < MujocoOptions().impact_max
        assert rec.t_touchdown + rec.impact_duration <= t[j] <= rec.t_touchdown + rec.impact_duration + 1e-3 + 1e-9
        # the foot point moves by one step length (to within the foot's rolling and slip)
        assert abs((foot_x[j] - foot_x[j - 1]) - rec.step_length) < 5e-3
        # a touchdown needs an armed swing foot
        assert rec.step_length >= ARM_DISTANCE


def test_swing_foot_collision_follows_arming(gait):
    """Before the touchdown the swing foot collides with the floor only once armed; the stance foot always."""
    w = RobotWalker(three_link_description(gait.params))
    model = ThreeLinkModel(gait.params)
    seen = []

    def hook(walker, n_done, s):
        if n_done == 0:  # first step, stance leg 0
            q = walker.seed_state(0)[0]
            armed = model.swing_foot(q)[0] >= ARM_DISTANCE
            seen.append((walker.data.time, armed, walker.foot_collision(1), walker.foot_collision(0)))

    q0, dq0 = gait.post_impact_state()
    ctrl = _controller(gait)
    run = run_mujoco(w, ctrl, q0, dq0, 1, MujocoOptions(record_traj=False), hook=hook)
    assert run.status == "ok"
    seen = np.array([row for row in seen if row[0] < run.steps[0].t_touchdown - 1e-9])
    armed = seen[:, 1].astype(bool)
    assert np.any(~armed) and np.any(armed)
    assert not np.any(seen[~armed, 2])  # unarmed: swing foot collision off
    assert np.all(seen[:, 3])  # stance foot collision on until the touchdown
    # armed: the loop enables the swing foot in the period it sees the arming
    assert np.all(seen[np.flatnonzero(armed)[1:], 2])


def test_runs_are_bit_identical(gait):
    """Two runs with the same inputs give bit-identical records and trajectories."""
    a = simulate_mujoco(gait, 3)
    b = simulate_mujoco(gait, 3)
    assert a.to_dict() == b.to_dict()
    for key in a.traj:
        assert np.array_equal(a.traj[key], b.traj[key]), key


def test_seed_gait_scuffs():
    """The seed gait's trailing swing foot dips >1 cm below the floor before arming: MuJoCo reports a scuff."""
    g = seed_gait()
    model = ThreeLinkModel(g.params)
    ideal = _ideal(g, 1, sample_dt=1e-3)
    foot = model.swing_foot(ideal.traj["q"])
    unarmed = foot[:, 0] < ARM_DISTANCE
    assert np.min(foot[unarmed, 1]) < -0.01  # the property of the gait
    run = simulate_mujoco(g, 2)
    assert run.status == "scuffed" and run.n_steps == 0, run.message


def test_saturated_torques_fall_without_exception(gait):
    """With the hip torques saturated at 2 N m the robot collapses: 'scuffed' first, 'fell' without the scuff check."""
    run = simulate_mujoco(gait, 3, torque_limit=2.0, record_traj=False)
    assert run.status == "scuffed" and run.n_steps == 0, (run.status, run.message)
    run = simulate_mujoco(gait, 3, torque_limit=2.0, record_traj=False, scuff_depth=None)
    assert run.status == "fell" and run.n_steps == 0, (run.status, run.message)


def test_non_finite_start_is_diverged(gait):
    """A non-finite initial state gives status 'diverged'."""
    w = RobotWalker(three_link_description(gait.params))
    ctrl = _controller(gait)
    q0, dq0 = gait.post_impact_state()
    run = run_mujoco(w, ctrl, q0, np.array([np.nan, 0.0, 0.0]), 1)
    assert run.status == "diverged"


def test_bad_options_raise_simulation_error(gait):
    """Invalid loop options are refused with a SimulationError."""
    with pytest.raises(SimulationError):
        simulate_mujoco(gait, 1, control_dt=-1e-3)
    with pytest.raises(SimulationError):
        simulate_mujoco(gait, 1, impact_torque="magic")
    with pytest.raises(SimulationError):
        simulate_mujoco(gait, 0)


@pytest.mark.slow
def test_hundred_steps_within_two_percent_of_ideal(gait):
    """100 MuJoCo steps without falling or scuffing; steady-state period, length, dq1- within 2 % of ideal."""
    run = simulate_mujoco(gait, 100, record_traj=False)
    assert run.status == "ok" and run.n_steps == 100, run.message
    ideal = _ideal(gait, 5)
    for key in ("period", "step_length", "dq1_minus"):
        mj = run.column(key)[-20:].mean()
        ref = ideal.column(key)[-1]
        assert abs(mj / ref - 1.0) < 0.02, (key, mj, ref)


def test_view_without_display_is_a_one_line_error(monkeypatch, capsys):
    """walker-mj view without a display exits 2 with one error line, no traceback."""
    from walker_mj.cli.main import main

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr("sys.platform", "linux")
    assert main(["view", "--steps", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "display" in err[0]


class StubViewer:
    """The passive viewer's surface the hook uses: it closes after five syncs."""

    def __init__(self):
        self.syncs, self.closed, self.opened_on = 0, False, None

    def launch(self, model, data):
        self.opened_on = model
        return self

    def is_running(self):
        return self.syncs < 5

    def sync(self):
        self.syncs += 1

    def close(self):
        self.closed = True


def test_viewer_hook_syncs_and_stops_when_closed(gait):
    """The viewer hook opens on the walk's own model, syncs once per control period and ends the run when the
    window is closed."""
    from walker_mj.cli.cmd_view import ViewerHook

    stub = StubViewer()
    w = RobotWalker(three_link_description(gait.params))
    ctrl = _controller(gait)
    q0, dq0 = gait.post_impact_state()
    with pytest.raises(KeyboardInterrupt):
        run_mujoco(w, ctrl, q0, dq0, 1, MujocoOptions(record_traj=False), hook=ViewerHook(1000.0, stub.launch))
    assert stub.syncs == 5 and stub.opened_on is w.model


def test_view_walks_a_described_robot_through_the_registry():
    """``view --robot rabbit``'s walk: the registered MuJoCo engine on RABBIT's MJCF (five coordinates), the viewer
    opened on that model, closed when the window closes."""
    import walker_mj
    from walker_mj.cli.cmd_view import ViewerHook, watch
    from walker_mj.gait.library import resolve_gait

    g = resolve_gait(walker_mj.load_robot("rabbit"))
    stub = StubViewer()
    assert watch(g, 1, g.default_gains, ViewerHook(1000.0, stub.launch)) is None
    assert stub.syncs == 5 and stub.closed and stub.opened_on.nq == 7
