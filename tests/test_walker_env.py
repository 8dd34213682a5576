"""The Gymnasium environment: API conformance, agreement with run_mujoco, termination, rendering."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from walker_mj.control import controller_for  # noqa: E402
import walker_mj  # noqa: E402
from walker_mj.gait.robot_gait import as_robot_gait  # noqa: E402
from walker_mj.sim.mujoco_sim import simulate_mujoco  # noqa: E402

N_STEPS = 4


@pytest.fixture(scope="module")
def gait():
    """The shipped default gait."""
    return walker_mj.load_gait("default")


def hzd_episode(env, gait, n_steps: int, seed: int = 0):
    """Drive the env with the gait's HZD law (passive while a touchdown is pending); returns the touchdown events."""
    ctrl = controller_for(as_robot_gait(gait))
    law = ctrl.scalar()
    obs, info = env.reset(seed=seed)
    # an episode starts from a post-impact state, as in run_mujoco, which arms the controller with it as given
    ctrl.on_impact(np.array(info["start"]["q"]), np.array(info["start"]["dq"]))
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
    """With no reset noise the env walks the gait on the generic stack (its description's generated MJCF): the gait's
    generic HZD law as motor torques, armed with info["start"], reproduces the registered MuJoCo engine's walk bit for
    bit (periods, dq-, step lengths); the seed's closed-form law through the env walks the closed form's run on the
    shipped MJCF to 1e-5 (the same periods; dq- and step lengths to 1e-5 relative: the two MJCFs differ by
    round-off, grown by the impacts to 1.8e-6 in dq- by the fourth step, measured)."""
    env = walker_mj.WalkerEnv(gait, reset_noise=0.0)
    ref = walker_mj.simulate(env.gait, engine="mujoco", steps=N_STEPS)
    events, info = generic_episode(env, N_STEPS)
    assert info["status"] == "ok" and len(events) == N_STEPS
    assert [e["period"] for e in events] == ref.column("period").tolist()
    assert [e["dq_minus"] for e in events] == [list(s.dq_minus) for s in ref.steps]
    assert [e["step_length"] for e in events] == ref.column("step_length").tolist()
    shipped = simulate_mujoco(gait, N_STEPS)
    events, info = hzd_episode(env, gait, N_STEPS)
    assert info["status"] == "ok" and [e["period"] for e in events] == shipped.column("period").tolist()
    for e, s in zip(events, shipped.steps, strict=True):
        assert np.allclose(e["dq_minus"], s.dq_minus, rtol=1e-5, atol=0.0)
        assert e["step_length"] == pytest.approx(s.step_length, rel=1e-5)


def generic_episode(env, n_steps: int):
    """Drive the env with its gait's generic HZD law as motor torques (zero while a touchdown is pending)."""
    ctrl = controller_for(env.gait, env.gait.default_gains)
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


def test_start_state_is_the_one_given():
    """info["start"] is the reset state as given (the gait's q+, dq+ plus the seeded noise); the observation is the
    same state read back from MuJoCo, to 1e-12."""
    g = walker_mj.load_gait("default")
    env = walker_mj.WalkerEnv(g, reset_noise=0.05)
    obs, info = env.reset(seed=1)
    q0, dq0 = g.post_impact_state()
    assert info["start"]["q"] == q0.tolist()
    assert np.all(np.abs(np.array(info["start"]["dq"]) - dq0) <= 0.05)
    np.testing.assert_allclose(obs[:6], info["start"]["q"] + info["start"]["dq"], atol=1e-12)


def test_reset_observation_flags_the_stance_foot_on_the_floor(gait):
    """At reset the stance foot rests on the floor (lowest point within 1e-9 m): flags [1, 0], as after a step."""
    env = walker_mj.WalkerEnv(gait, reset_noise=0.0)
    obs, info = env.reset(seed=0)
    assert abs(env.feet.bottom(0)) < 1e-9
    assert obs[6:].tolist() == [1.0, 0.0]
    law = controller_for(as_robot_gait(gait)).scalar()
    u2, u3 = law(*obs[:6])
    obs, *_ = env.step(np.array([-(u2 + u3), u2]))
    assert obs[6:].tolist() == [1.0, 0.0]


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
    law = controller_for(as_robot_gait(gait)).scalar()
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
    """At the 'mujoco-default' preset (2 ms steps) the env's control period is run_mujoco's, and the seed's law
    through the env (the generated MJCF) walks the closed form's run on the shipped MJCF: the same periods, dq- to
    1e-5 relative (measured 1.4e-6 by the fourth step)."""
    from walker_mj.sim.mujoco_settings import preset

    n = N_STEPS
    ref = simulate_mujoco(gait, n, settings=preset("mujoco-default"))
    env = walker_mj.WalkerEnv(gait, settings="mujoco-default", reset_noise=0.0)
    assert env.control_dt == pytest.approx(ref.info["control_dt"]) and env.nsub == ref.info["substeps"]
    events, info = hzd_episode(env, gait, n)
    assert info["status"] == "ok" and len(events) == n == len(ref.steps)
    assert [e["period"] for e in events] == ref.column("period").tolist()
    for e, s in zip(events, ref.steps, strict=True):
        assert np.allclose(e["dq_minus"], s.dq_minus, rtol=1e-5, atol=0.0)


def test_pending_impact_is_passive_without_the_old_stance_foot(gait):
    """Between first contact and the switch the motors are off whatever the action (impact_torque='zero') and the old stance foot's collision is off; each impact ends within impact_max."""
    env = walker_mj.WalkerEnv(gait, reset_noise=0.0)
    law = controller_for(as_robot_gait(gait)).scalar()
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
    """torque_limit is the action box and the motors' bound (a command past it gives the limit's force); without it
    the settings' limit, else 100 N m."""
    import mujoco

    from walker_mj.sim.mujoco_settings import default_settings

    env = walker_mj.WalkerEnv(gait, torque_limit=30.0)
    assert np.all(env.action_space.high == 30.0) and env.settings.torque_limit == 30.0
    w = env.walker
    w.data.ctrl[:] = (1000.0, -1000.0)
    mujoco.mj_forward(w.model, w.data)
    assert np.allclose(w.data.actuator_force, [30.0, -30.0], rtol=0, atol=1e-12)
    env = walker_mj.WalkerEnv(gait, settings=default_settings().replace(torque_limit=50.0))
    assert np.all(env.action_space.high == 50.0)
    assert np.all(walker_mj.WalkerEnv(gait).action_space.high == 100.0)


@pytest.mark.parametrize(
    "kw",
    [
        {"debounce": 0.002},
        {"settings": 42},
        {"settings": "no-such-preset"},
        {"torque_limit": -1.0},
        {"impact_end": 0.0},
    ],
)
def test_bad_construction_is_one_clear_error(gait, kw):
    """An unknown field, a bad settings value, preset or limit raises SimulationError (a WalkerError) naming it."""
    with pytest.raises(walker_mj.WalkerError, match=r"debounce|settings|preset|torque_limit|impact_end"):
        walker_mj.WalkerEnv(gait, **kw)


NAN = float("nan")


@pytest.mark.parametrize(
    "kw,name",
    [
        ({"reset_noise": NAN}, "reset_noise"),
        ({"reset_noise": -1.0}, "reset_noise"),
        ({"reset_noise": 1e9}, "reset_noise"),
        ({"max_time": NAN}, "max_time"),
        ({"max_time": -1.0}, "max_time"),
        ({"max_time": "30"}, "max_time"),
        ({"ctrl_cost": NAN}, "ctrl_cost"),
        ({"gait": "speed_0.80"}, "gait"),
        ({"gait": 42}, "gait"),
    ],
)
def test_bad_argument_is_a_value_or_type_error_naming_it(kw, name):
    """NaN, negative, huge or string episode settings, an unknown gait: ValueError / TypeError naming the argument."""
    with pytest.raises((ValueError, TypeError), match=name):
        walker_mj.WalkerEnv(**kw)


def test_gait_by_library_name_is_that_gait():
    """gait="speed-0.80" is the library gait of that name (as load_gait gives it): episodes start from its q+, dq+
    (the generic impact map's dq+ is the closed form's to round-off, 1e-12)."""
    env = walker_mj.WalkerEnv(gait="speed-0.80", reset_noise=0.0)
    obs, info = env.reset(seed=0)
    q0, dq0 = walker_mj.load_gait("speed-0.80").post_impact_state()
    assert env.gait.name == "speed-0.80" and info["start"]["q"] == q0.tolist()
    np.testing.assert_allclose(info["start"]["dq"], dq0, rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    "options,cls,words",
    [
        ({"q": [NAN] * 3}, ValueError, "'q'"),
        ({"q": [0.1, 0.2]}, ValueError, "'q'"),
        ({"dq": [1e6, 0.0, 0.0]}, ValueError, "observation bounds"),
        ({"q": [0.0, 0.0, 9.0]}, ValueError, "observation bounds"),
        ({"qq": [0.0, 0.0, 3.0]}, ValueError, "unknown reset option 'qq'"),
        ([1, 2], TypeError, "reset options"),
    ],
)
def test_bad_reset_options_are_refused_naming_them(gait, options, cls, words):
    """A NaN or short q, a start outside the observation box, an unknown option or a non-dict is an error naming it,
    never a NaN or out-of-bounds observation."""
    env = walker_mj.WalkerEnv(gait)
    with pytest.raises(cls, match=words):
        env.reset(seed=0, options=options)


@pytest.mark.parametrize("action", [[NAN, NAN], [0.0, float("inf")], [1.0, 2.0, 3.0], "ab"])
def test_bad_action_is_a_value_error_naming_it(gait, action):
    """A non-finite or malformed action raises ValueError naming the action (it never walks on with a NaN reward)."""
    env = walker_mj.WalkerEnv(gait)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(action)
    obs, reward, terminated, truncated, info = env.step(np.zeros(2))  # the episode is unharmed
    assert np.all(np.isfinite(obs)) and np.isfinite(reward) and info["status"] == "ok"


def test_without_gymnasium_the_error_names_the_extra(monkeypatch):
    """With gymnasium missing, walker_mj.WalkerEnv raises an ImportError naming `pip install walker_mj[gym]`."""
    import sys

    monkeypatch.setitem(sys.modules, "gymnasium", None)  # import gymnasium fails as if it were not installed
    for mod in [m for m in sys.modules if m == "walker_mj.env" or m.startswith("walker_mj.env.")]:
        monkeypatch.delitem(sys.modules, mod)
    with pytest.raises(ImportError, match=r"pip install walker_mj\[gym\]") as exc:
        walker_mj.WalkerEnv
    assert type(exc.value) is ImportError


@pytest.mark.skipif(
    not hasattr(__import__("walker_mj.render.backend").render.backend, "set_aside_invalid_gl"),
    reason="the package's MUJOCO_GL guard (walker_mj.render.backend.set_aside_invalid_gl, issue 20) "
    "is not in this checkout yet",
)
def test_unknown_mujoco_gl_does_not_stop_an_env_that_renders_nothing():
    """MUJOCO_GL=nonsense: WalkerEnv() builds, resets and steps (exit 0); only rendering would need a backend."""
    import os
    import subprocess
    import sys

    code = (
        "import walker_mj, numpy as np\nenv = walker_mj.WalkerEnv()\nenv.reset(seed=0)\n"
        "obs, *_ = env.step(np.zeros(2))\nprint('stepped', obs[6:])"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code],
        env={**os.environ, "MUJOCO_GL": "nonsense"},
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0 and "stepped" in proc.stdout, proc.stderr[-500:]
