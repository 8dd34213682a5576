"""The Gymnasium environment: API conformance, agreement with run_mujoco, termination, rendering."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import walker_mj  # noqa: E402
from walker_mj.sim.mujoco_sim import simulate_mujoco  # noqa: E402

N_STEPS = 4


@pytest.fixture(scope="module")
def gait():
    """The shipped default gait."""
    return walker_mj.load_gait("default")


def hzd_episode(env, gait, n_steps: int, seed: int = 0):
    """Drive the env with the gait's HZD law (passive while a touchdown is pending); returns the touchdown events."""
    ctrl = gait.controller()
    law = ctrl.scalar()
    obs, info = env.reset(seed=seed)
    ctrl.on_impact(obs[:3], obs[3:6])  # an episode starts from a post-impact state, as in run_mujoco
    events = []
    while info["steps"] < n_steps:
        if info["contact_pending"]:
            action = np.zeros(2)
        else:
            u2, u3 = law(*obs[:6])
            action = np.array([-(u2 + u3), u2])
        obs, _, terminated, truncated, info = env.step(action)
        if info["touchdown"]:
            ev = info["touchdown_event"]
            ctrl.on_impact(np.array(ev["q_plus"]), np.array(ev["dq_plus"]))
            events.append(ev)
        if terminated or truncated:
            break
    return events, info


def test_check_env_passes(gait):
    """gymnasium.utils.env_checker.check_env accepts the registered environment, rendering included, with no warning."""
    from gymnasium.utils.env_checker import check_env

    from walker_mj.env import ENV_ID

    env = gym.make(ENV_ID, gait=gait, render_mode="rgb_array", width=64, height=48).unwrapped
    assert isinstance(env, walker_mj.WalkerEnv)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a checker warning is a failure here, except:
        # actions are physical torques [N m], not [-1, 1] (RL users can wrap with RescaleAction)
        warnings.filterwarnings("ignore", message=".*symmetric and normalized space.*")
        check_env(env, skip_render_check=False)
    env.close()


def test_exported_from_package():
    """walker_mj.WalkerEnv is the environment class."""
    from walker_mj.env.walker_env import WalkerEnv

    assert walker_mj.WalkerEnv is WalkerEnv


def test_agrees_with_run_mujoco(gait):
    """With no reset noise, the HZD law through the env reproduces run_mujoco's steps (periods to 1 ms, dq- to 1e-3 rad/s)."""
    ref = simulate_mujoco(gait, N_STEPS)
    env = walker_mj.WalkerEnv(gait, reset_noise=0.0)
    events, info = hzd_episode(env, gait, N_STEPS)
    assert info["status"] == "ok" and len(events) == N_STEPS
    assert np.allclose([e["period"] for e in events], ref.column("period"), atol=1e-3)
    assert np.allclose([e["dq_minus"] for e in events], [s.dq_minus for s in ref.steps], atol=1e-3)
    assert np.allclose([e["step_length"] for e in events], ref.column("step_length"), atol=1e-4)


def test_touchdown_switches_stance_and_relabels(gait):
    """At each touchdown the stance leg flips and the post-switch state is the analytic impact map's relabelled q+ (5e-3 rad)."""
    env = walker_mj.WalkerEnv(gait, reset_noise=0.0)
    events, info = hzd_episode(env, gait, 2)
    assert [e["index"] for e in events] == [0, 1] and info["stance"] == 0
    model = gait.model()
    for e in events:
        q_plus_ideal = model.impact(np.array(e["q_minus"]), np.array(e["dq_minus"]))[0]
        # the configuration moves only during the few-ms impact transient before the switch
        assert np.max(np.abs(np.array(e["q_plus"]) - q_plus_ideal)) < 5e-3


def test_seeded_reset_is_reproducible(gait):
    """Equal seeds give equal initial observations; different seeds differ (the noise is seeded)."""
    env = walker_mj.WalkerEnv(gait, reset_noise=0.05)
    a, _ = env.reset(seed=3)
    b, _ = env.reset(seed=3)
    c, _ = env.reset(seed=4)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert np.max(np.abs(a[3:6] - gait.post_impact_state()[1])) <= 0.05


def _unpowered(env, seconds: float = 3.0):
    env.reset(seed=0)
    for _ in range(int(seconds / env.control_dt)):
        _, _, terminated, truncated, info = env.step(np.zeros(2))
        if terminated or truncated:
            break
    return terminated, truncated, info


def test_unpowered_robot_falls_and_terminates(gait):
    """With zero torque (scuff check off: scuff_depth=None) the walker collapses: the episode terminates with status 'fell' within 3 s."""
    terminated, truncated, info = _unpowered(walker_mj.WalkerEnv(gait, reset_noise=0.0, scuff_depth=None))
    assert terminated and not truncated and info["status"] == "fell", info


def test_unpowered_swing_foot_scuffs(gait):
    """With zero torque the limp swing leg drops through the disarmed floor: terminated with status 'scuffed'."""
    terminated, truncated, info = _unpowered(walker_mj.WalkerEnv(gait, reset_noise=0.0))
    assert terminated and not truncated and info["status"] == "scuffed", info


def test_truncates_at_max_time(gait):
    """A walking episode ends by truncation (not termination) at max_time."""
    env = walker_mj.WalkerEnv(gait, reset_noise=0.0, max_time=0.3)
    law = gait.controller().scalar()
    obs, _ = env.reset(seed=0)
    for k in range(1000):
        u2, u3 = law(*obs[:6])
        obs, _, terminated, truncated, info = env.step(np.array([-(u2 + u3), u2]))
        if terminated or truncated:
            break
    assert truncated and not terminated and abs(info["t"] - 0.3) < 1.5e-3


def test_rgb_array_frame_shows_the_robot(gait):
    """render() returns an (h, w, 3) uint8 frame from the scene camera that is not a flat colour."""
    env = walker_mj.WalkerEnv(gait, render_mode="rgb_array", width=96, height=72)
    env.reset(seed=0)
    frame = env.render()
    env.close()
    assert frame.shape == (72, 96, 3) and frame.dtype == np.uint8
    assert frame.std() > 5.0


def test_agrees_with_run_mujoco_at_a_preset(gait):
    """At the 'mujoco-default' preset (2 ms steps) the env's control period and first two steps are run_mujoco's (periods to 1 ms, dq- to 1e-3 rad/s)."""
    from walker_mj.sim.mujoco_settings import preset

    # two steps, not four: MuJoCo's defaults walk an irregular orbit (other_orbit) on which the
    # two loops' 1e-16 differences (their auxiliary MuJoCo calls between physics steps) grow about
    # 10x per step, to 7e-3 rad/s in dq- by the fourth
    n = 2
    ref = simulate_mujoco(gait, n, settings=preset("mujoco-default"))
    env = walker_mj.WalkerEnv(gait, settings="mujoco-default", reset_noise=0.0)
    assert env.control_dt == pytest.approx(ref.info["control_dt"]) and env.nsub == ref.info["substeps"]
    events, info = hzd_episode(env, gait, n)
    assert info["status"] == "ok" and len(events) == n == len(ref.steps)
    assert np.allclose([e["period"] for e in events], ref.column("period"), atol=1e-3)
    assert np.allclose([e["dq_minus"] for e in events], [s.dq_minus for s in ref.steps], atol=1e-3)


def test_pending_impact_is_passive_without_the_old_stance_foot(gait):
    """Between first contact and the switch the motors are off whatever the action (impact_torque='zero') and the old stance foot's collision is off; each impact ends within impact_max."""
    env = walker_mj.WalkerEnv(gait, reset_noise=0.0)
    law = gait.controller().scalar()
    obs, info = env.reset(seed=0)
    pending, events = 0, []
    while info["steps"] < 2:
        u2, u3 = law(*obs[:6])  # the HZD action even during the impact: the env must not apply it
        obs, _, terminated, truncated, info = env.step(np.array([-(u2 + u3), u2]))
        assert not (terminated or truncated), info
        if info["contact_pending"]:
            pending += 1
            assert np.all(env.walker.data.ctrl == 0.0)
            assert not env.walker.foot_collision(info["stance"]) and env.walker.foot_collision(1 - info["stance"])
        if info["touchdown"]:
            events.append(info["touchdown_event"])
    assert pending > 0
    assert all(0.0 < e["impact_duration"] <= env.options.impact_max for e in events)


def test_torque_limit_bounds_actions_and_motors(gait):
    """torque_limit is the action box and the motors' forcerange; without it the settings' limit, else 100 N m."""
    from walker_mj.sim.mujoco_settings import default_settings

    env = walker_mj.WalkerEnv(gait, torque_limit=30.0)
    assert np.all(env.action_space.high == 30.0) and env.settings.torque_limit == 30.0
    assert np.allclose(env.walker.model.actuator_forcerange, [[-30.0, 30.0], [-30.0, 30.0]])
    env = walker_mj.WalkerEnv(gait, settings=default_settings().replace(torque_limit=50.0))
    assert np.all(env.action_space.high == 50.0)
    assert np.all(walker_mj.WalkerEnv(gait).action_space.high == 100.0)


@pytest.mark.parametrize("kw", [{"debounce": 0.002}, {"settings": 42}, {"settings": "no-such-preset"},
                                {"torque_limit": -1.0}, {"impact_end": 0.0}])
def test_bad_construction_is_one_clear_error(gait, kw):
    """An unknown field, a bad settings value, preset or limit raises SimulationError (a WalkerError) naming it."""
    with pytest.raises(walker_mj.WalkerError, match=r"debounce|settings|preset|torque_limit|impact_end"):
        walker_mj.WalkerEnv(gait, **kw)
