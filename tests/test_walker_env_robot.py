"""The Gymnasium environment for a described robot (RABBIT): spaces from its layout, agreement with the MuJoCo
engine through the one loop, and clear errors for bad robots, actions and starts."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from walker_mj.control import controller_for  # noqa: E402
import walker_mj  # noqa: E402
from walker_mj.exceptions import GaitError, RobotError  # noqa: E402

N_STEPS = 3


@pytest.fixture(scope="module")
def env():
    e = walker_mj.WalkerEnv(robot="rabbit", reset_noise=0.0)
    yield e
    e.close()


def hzd_episode(env, n_steps: int):
    """Drive the env with the gait's HZD law as motor torques (tau = B_motor^-1 u; zero while a touchdown is
    pending); returns the touchdown events and the last info."""
    ctrl = controller_for(env.gait)
    law, n = ctrl.scalar(), env.layout.n
    obs, info = env.reset(seed=0)
    ctrl.on_impact(np.array(info["start"]["q"]), np.array(info["start"]["dq"]))
    events = []
    while info["steps"] < n_steps:
        action = np.zeros(env.layout.n_u) if info["contact_pending"] else env.layout.to_tau @ law(*obs[: 2 * n])
        obs, _, terminated, truncated, info = env.step(action)
        if info["touchdown"]:
            ev = info["touchdown_event"]
            ctrl.on_impact(np.array(ev["q_plus"]), np.array(ev["dq_plus"]))
            events.append(ev)
        if terminated or truncated:
            break
    return events, info


def test_spaces_are_sized_from_the_robots_layout(env):
    """RABBIT: 5 coordinates and 4 motors: observation (q, dq, 2 contact flags) of 12, action of 4 motor torques
    named stance hip, stance knee, swing hip, swing knee; the three-link walker keeps its 8 and 2."""
    assert env.observation_space.shape == (12,) and env.action_space.shape == (4,)
    assert env.motor_names == ["tau_stance_hip", "tau_stance_knee", "tau_swing_hip", "tau_swing_knee"]
    assert np.all(env.action_space.high == 100.0)  # no limit in the settings: the env's default 100 N m
    three = walker_mj.WalkerEnv(robot="three-link")
    assert three.observation_space.shape == (8,) and three.action_space.shape == (2,)


def test_check_env_passes(env):
    """gymnasium's env_checker accepts the RABBIT environment (actions are physical torques, not [-1, 1])."""
    from gymnasium.utils.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=".*symmetric and normalized space.*")
        check_env(env, skip_render_check=True)


def test_reset_observation_is_the_gaits_post_impact_state(env):
    """With no noise an episode starts at the gait's (q+, dq+), read back from MuJoCo to 1e-12, stance foot on the
    floor (flags [1, 0])."""
    obs, info = env.reset(seed=0)
    q0, dq0 = env.gait.post_impact_state()
    assert info["start"] == {"q": q0.tolist(), "dq": dq0.tolist()}
    np.testing.assert_allclose(obs[:10], np.r_[q0, dq0], rtol=0, atol=1e-12)
    assert obs[10:].tolist() == [1.0, 0.0]


def test_hzd_actions_walk_the_mujoco_engines_records(env):
    """The gait's HZD torques fed as actions walk the same 3 steps as simulate(robot="rabbit", engine="mujoco"),
    bit for bit (period, step length, q- and dq- of every step; measured: identical)."""
    ref = walker_mj.simulate(robot="rabbit", engine="mujoco", steps=N_STEPS)
    events, info = hzd_episode(env, N_STEPS)
    assert ref.status == "ok" and info["status"] == "ok" and len(events) == N_STEPS
    assert [e["period"] for e in events] == ref.column("period").tolist()
    assert [e["step_length"] for e in events] == ref.column("step_length").tolist()
    assert [e["q_minus"] for e in events] == [list(s.q_minus) for s in ref.steps]
    assert [e["dq_minus"] for e in events] == [list(s.dq_minus) for s in ref.steps]
    assert [e["index"] for e in events] == [0, 1, 2] and info["stance"] == 1


def test_unpowered_rabbit_falls_and_terminates(env):
    """Zero torques: RABBIT collapses; the episode terminates with status fell (or scuffed), never ok."""
    env.reset(seed=0)
    for _ in range(3000):
        *_, terminated, truncated, info = env.step(np.zeros(4))
        if terminated or truncated:
            break
    assert terminated and info["status"] in ("fell", "scuffed")


@pytest.mark.parametrize(
    "robot,words", [("no-such-robot", "unknown robot 'no-such-robot'"), (42, "robot must be a name")]
)
def test_bad_robot_is_a_value_error_naming_it(robot, words):
    """An unknown robot name or a non-name: RobotError (a ValueError) naming the robot and the known ones."""
    with pytest.raises(RobotError, match=words) as exc:
        walker_mj.WalkerEnv(robot=robot)
    assert isinstance(exc.value, ValueError) and "rabbit" in str(exc.value)


def test_three_link_gait_on_rabbit_is_refused():
    """A three-link Gait given with robot='rabbit' is a GaitError naming the gait (it cannot walk RABBIT)."""
    with pytest.raises(GaitError, match="gait"):
        walker_mj.WalkerEnv(gait=walker_mj.load_gait("default"), robot="rabbit")


@pytest.mark.parametrize("action", [[1.0, 2.0], [0.0, 0.0, 0.0, float("nan")]])
def test_bad_action_is_a_value_error_naming_it(env, action):
    """An action of 2 numbers or with a NaN for RABBIT's 4 motors: ValueError naming the action; the episode walks on."""
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action must be 4"):
        env.step(action)
    obs, reward, terminated, truncated, info = env.step(np.zeros(4))
    assert np.all(np.isfinite(obs)) and info["status"] == "ok"


def test_reset_option_of_the_wrong_size_is_refused(env):
    """A start q of 3 numbers for RABBIT's 5 coordinates is a ValueError naming the option and the size."""
    with pytest.raises(ValueError, match="'q' must be 5"):
        env.reset(seed=0, options={"q": [0.1, 0.2, 3.0]})
