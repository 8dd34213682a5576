"""``WalkerEnv``: the MJCF three-link walker as a Gymnasium environment.

One ``step`` is one control period (``MujocoSettings.control_dt``, 1 ms in the MJCF):
the two hip motor torques are held over the period's physics steps (zero-order hold,
on the motors of the period's start even if the stance leg switches inside it), as in
``run_mujoco``.  The MuJoCo side is one :class:`~walker_mj.sim.mujoco_settings.MujocoSettings`
(timestep, solver, contact, foot radius, control period, motor torque limit); the contact
rules are ``run_mujoco``'s, from the same pieces of :mod:`walker_mj.sim.contact` with the
same :class:`~walker_mj.sim.mujoco_sim.MujocoOptions`:

* the swing foot's floor collision is armed once it is
  :data:`~walker_mj.sim.records.ARM_DISTANCE` ahead of the stance foot (the mid-stance
  pass) and above the floor or descending; before that, a swing foot more than
  ``scuff_depth`` below the stance foot's floor level is a scuff;
* at the armed foot's first contact the old stance foot is released (the contact step
  redone without its collision, ``release_at_contact``) and a
  :class:`~walker_mj.sim.contact.Touchdown` follows the impact;
* the stance leg switches when the impact ends on the contact itself (the new foot's
  normal velocity has vanished while it is on the floor, ``impact_end``; at the latest
  after ``impact_max``);
* between first contact and the switch (``info["contact_pending"]``) the motors get
  ``impact_torque``: ``"zero"`` (default: passive, as the ideal impact, from the first
  contact's physics step on, whatever the action), ``"hold"`` (the torques held at first
  contact) or ``"old"`` (the actions as given, in the old stance leg's frame).

Near touchdown (armed swing foot within ``fine_zone`` of the floor, and through the
impact) the physics steps are taken one by one, elsewhere in one ``mj_step`` call.

Leg order (fixed): everything is relative to the *current stance leg*, so a policy
needs no leg index.

* action ``(tau_stance, tau_swing)`` [N m]: the hip motor of the stance leg, then
  of the swing leg (each on its leg relative to the torso).  From an HZD-style
  ``u = (u2, u3)``: ``tau_stance = -(u2 + u3)``, ``tau_swing = u2``.
* observation (8,): seed coordinates of the stance leg's frame
  ``(q1, q2, q3)`` [rad] (bounds: q1 and q2 in [-pi, pi], q3 in [0, 2 pi]),
  ``(dq1, dq2, dq3)`` [rad/s] (|dq| <= :data:`MAX_RATE`), then the stance and swing
  foot contact flags (1.0 when the foot's floor collision is on and it is on the floor: its
  touch sensor reads a force, or its lowest point is within ``walker_mj.sim.contact.LIFT``
  of the floor, as the stance foot resting on it at reset).
* ``info``: ``stance`` (the physical leg, 0 or 1), ``t`` [s], ``steps``
  (touchdowns so far), ``touchdown`` (True on the step that switched the stance
  leg) and ``touchdown_event`` (index, time of the state before first contact, period,
  step length, pre-impact and post-switch seed states, impact duration [s] and
  bounces), ``contact_pending`` (first contact seen, switch not yet), ``status``
  (``ok``, ``fell``, ``scuffed``, ``diverged``; as in ``RunResult``) and ``message``.
* reward: forward hip speed [m/s] minus ``ctrl_cost`` |tau|^2 [1/(N m)^2] (tau: the
  clipped action).
* terminated: a fall (hip below ``fall_height`` r, torso past ``torso_limit``
  from upright), a scuff, divergence or a state outside the observation bounds (status
  ``diverged``); truncated after ``max_time`` seconds.
"""

from __future__ import annotations

import dataclasses
import math
import os

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from walker_mj.exceptions import GaitError, SimulationError
from walker_mj.gait.gaitfile import Gait, default_gait
from walker_mj.params import positive_number, real_number
from walker_mj.sim.contact import (
    Feet,
    Rewinder,
    Touchdown,
    foot_normal_velocity,
    guard_passed,
    may_arm,
    scuff_depth,
    step_releasing,
)
from walker_mj.sim.mujoco_model import MujocoWalker, seed_from_state, step_length
from walker_mj.sim.mujoco_settings import MujocoSettings, preset
from walker_mj.sim.mujoco_sim import MujocoOptions, plant_settings, split_overrides

MAX_RATE = 100.0
"""Bound on the observed joint rates [rad/s]; a state outside the observation box ends the episode."""
DEFAULT_TORQUE_LIMIT = 100.0
"""Action bound [N m] when neither ``torque_limit`` nor the settings give one."""
RESET_OPTIONS = ("q", "dq")
"""What ``reset(options=...)`` may give."""


def _gait(gait) -> Gait:
    """The environment's gait: a :class:`Gait`, a gait name or file (``walker_mj.load_gait``), None: the default."""
    if gait is None:
        return default_gait()
    if isinstance(gait, Gait):
        return gait
    if not isinstance(gait, (str, os.PathLike)):
        raise TypeError(f"gait must be a Gait, a gait name or a gait file, got {type(gait).__name__}")
    from walker_mj.api import load_gait

    try:
        return load_gait(gait)
    except GaitError as exc:
        raise GaitError(f"gait: {exc}") from None


def _nonneg(value, what: str, high: float = math.inf) -> float:
    """``value`` as a finite float in [0, high] (ValueError naming ``what``)."""
    v = real_number(value, what, ValueError)
    if not 0.0 <= v <= high:
        raise ValueError(f"{what} must be in [0, {high:g}], got {value!r}")
    return v


def env_settings(params, settings: MujocoSettings | str | None, torque_limit: float | None,
                 changes: dict) -> MujocoSettings:
    """The environment's MuJoCo settings: ``settings`` (a preset name, None: the MJCF's) with
    ``changes``, arc feet as in ``simulate_mujoco``, and the action bound as the motors' limit."""
    if isinstance(settings, str):
        settings = preset(settings)
    elif settings is not None and not isinstance(settings, MujocoSettings):
        raise SimulationError(f"settings must be a MujocoSettings, a preset name or None, got {type(settings).__name__}")
    st = plant_settings(params, settings, **changes)
    limit = torque_limit if torque_limit is not None else st.torque_limit
    limit = DEFAULT_TORQUE_LIMIT if limit is None else limit
    if isinstance(limit, bool) or not isinstance(limit, (int, float)) or not math.isfinite(limit) or limit <= 0:
        raise SimulationError(f"torque_limit must be a positive number [N m], got {limit!r}")
    return st if st.torque_limit == limit else st.replace(torque_limit=float(limit))


def _vector(options: dict, key: str, default: np.ndarray) -> np.ndarray:
    """Reset option ``key`` as 3 finite numbers (``default`` when not given)."""
    if key not in options:
        return default
    try:
        v = np.asarray(options[key], dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"reset option {key!r} must be 3 numbers, got {options[key]!r}") from None
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise ValueError(f"reset option {key!r} must be 3 finite numbers, got {options[key]!r}")
    return v


class WalkerEnv(gym.Env):
    """The planar three-link walker in MuJoCo with motor-torque actions (see the module docstring).

    Args:
        gait: Gait whose post-impact state starts every episode and whose parameters
            build the robot (default: the shipped default gait).
        render_mode: None or ``"rgb_array"`` (the package's off-screen renderer).
        settings: The MuJoCo side (:class:`~walker_mj.sim.mujoco_settings.MujocoSettings`,
            a preset name such as ``"mujoco-default"``, or None: the MJCF's own).
        options: The contact rules and termination checks shared with ``run_mujoco``
            (:class:`~walker_mj.sim.mujoco_sim.MujocoOptions`): ``impact_end``,
            ``impact_max``, ``impact_torque``, ``release_at_contact``, ``impulse_window``,
            ``fall_height``, ``torso_limit``, ``scuff_depth`` (None: no scuff check) and
            ``fine_zone``; the others are ``run_mujoco``'s walk records.
        torque_limit: Action bound |tau| <= torque_limit [N m] (actions are clipped), also
            the motors' limit in the settings; None: the settings' limit, else 100 N m.
        reset_noise: Half-width of the uniform noise added to the initial joint rates [rad/s].
        max_time: Episode length before truncation [s].
        ctrl_cost: Weight of |tau|^2 in the reward [1/(N m)^2].
        width, height: Rendered frame size [px].
        **overrides: Fields of ``MujocoSettings`` (e.g. ``timestep=1e-3``) or of
            ``MujocoOptions`` (e.g. ``scuff_depth=None``), applied on top.

    Attributes:
        settings (the MujocoSettings built into the model), options, walker
        (:class:`~walker_mj.sim.mujoco_model.MujocoWalker`; ``walker.effective`` says what
        MuJoCo uses, with warnings), control_dt (the control period used [s]).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(self, gait: Gait | None = None, render_mode: str | None = None,
                 settings: MujocoSettings | str | None = None, options: MujocoOptions | None = None,
                 torque_limit: float | None = None, reset_noise: float = 0.02, max_time: float = 30.0,
                 ctrl_cost: float = 1e-4, width: int = 480, height: int = 360, **overrides) -> None:
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.reset_noise = _nonneg(reset_noise, "reset_noise [rad/s]", MAX_RATE)
        self.max_time = positive_number(max_time, "max_time [s]", ValueError)
        self.ctrl_cost = _nonneg(ctrl_cost, "ctrl_cost [1/(N m)^2]")
        self.gait = _gait(gait)
        set_kw, opt_kw = split_overrides(overrides)
        bad = sorted(set(opt_kw) - {f.name for f in dataclasses.fields(MujocoOptions)})
        if bad:
            raise SimulationError(f"unknown WalkerEnv setting or option '{bad[0]}'")
        self.options = dataclasses.replace(options or MujocoOptions(), **opt_kw)
        self.options.validate()
        self.settings = env_settings(self.gait.params, settings, torque_limit, set_kw)
        self.walker = MujocoWalker(self.gait.params, scene=True, settings=self.settings)
        self.feet, self._rew = Feet(self.walker), Rewinder(self.walker.model, self.walker.data)
        self.dt = float(self.walker.model.opt.timestep)
        self.nsub, self.control_dt = self.walker.substeps, self.walker.control_dt
        self.fall_z = self.options.fall_height * self.walker.r
        self.render_mode, self.width, self.height = render_mode, int(width), int(height)
        self.torque_limit = float(self.settings.torque_limit)
        lim = np.full(2, self.torque_limit)
        self.action_space = spaces.Box(-lim, lim, dtype=np.float64)
        low = np.array([-math.pi, -math.pi, 0.0, -MAX_RATE, -MAX_RATE, -MAX_RATE, 0.0, 0.0])
        high = np.array([math.pi, math.pi, 2 * math.pi, MAX_RATE, MAX_RATE, MAX_RATE, 1.0, 1.0])
        self.observation_space = spaces.Box(low, high, dtype=np.float64)
        self._renderer = None
        self._reset_bookkeeping()

    # ------------------------------------------------------------------ Gymnasium API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start at the gait's post-impact state (leg 0 in stance), joint rates perturbed by the seeded noise.

        ``options`` may give ``q`` and ``dq`` (seed coordinates, leg 0 in stance) to start elsewhere.
        ``info["start"]`` is the state the episode starts from, ``{"q": ..., "dq": ...}`` (the noise
        included), as given: a controller's ``on_impact`` that gets it arms as in ``run_mujoco``
        (the observation is read back from MuJoCo's coordinates, which round it by about 1e-16).

        Raises:
            TypeError, ValueError: ``options`` not a dict, an unknown option, a ``q`` or ``dq``
                not of 3 finite numbers, or a start (with its noise) outside the observation bounds.
        """
        super().reset(seed=seed)
        q0, dq0 = self._start(options)
        dq0 = dq0 + self.np_random.uniform(-self.reset_noise, self.reset_noise, size=3)
        self._check_start(q0, dq0)
        w = self.walker
        mujoco.mj_resetData(w.model, w.data)
        self.feet.enable(0, True)
        self.feet.enable(1, False)
        # the stance foot sphere rests on the floor (its lowest point at z = 0)
        w.set_resting_state(q0, dq0)
        mujoco.mj_kinematics(w.model, w.data)  # the feet's positions, for the reset observation's contact flags
        self._reset_bookkeeping()
        info = self._info(None)
        info["start"] = {"q": q0.tolist(), "dq": dq0.tolist()}
        return self._obs(), info

    def _start(self, options) -> tuple[np.ndarray, np.ndarray]:
        """(q, dq) of ``reset``'s options, the gait's post-impact state by default."""
        q0, dq0 = self.gait.post_impact_state()
        if options is None:
            return q0, dq0
        if not isinstance(options, dict):
            raise TypeError(f"reset options must be a dict with keys {' and '.join(RESET_OPTIONS)}, "
                            f"got {type(options).__name__}")
        bad = sorted(set(options) - set(RESET_OPTIONS), key=str)
        if bad:
            raise ValueError(f"unknown reset option {bad[0]!r} (known: {', '.join(RESET_OPTIONS)})")
        return _vector(options, "q", q0), _vector(options, "dq", dq0)

    def _check_start(self, q0: np.ndarray, dq0: np.ndarray) -> None:
        """A start outside the observation bounds cannot be observed: refused."""
        x = np.concatenate([q0, dq0])
        low, high = self.observation_space.low[:6], self.observation_space.high[:6]
        out = np.flatnonzero((x < low) | (x > high))
        if out.size:
            i = int(out[0])
            name = ("q", "dq")[i // 3]
            raise ValueError(f"reset: the start's {name}[{i % 3}] = {x[i]:.6g} is outside the observation bounds "
                             f"[{low[i]:.6g}, {high[i]:.6g}] (reset option {name!r}, reset_noise {self.reset_noise:g})")

    def step(self, action):
        """Hold ``action = (tau_stance, tau_swing)`` [N m] on the current stance and swing motors for one control period.

        Raises:
            ValueError: an action that is not 2 finite numbers.
        """
        tau = self._action(action)
        d = self.walker.data
        if self.touch is None or self.options.impact_torque == "old":
            d.ctrl[self.stance], d.ctrl[1 - self.stance] = tau[0], tau[1]
        elif self.options.impact_torque == "zero":
            d.ctrl[:] = 0.0
        x0, t0 = float(d.qpos[0]), float(d.time)
        event = None
        if not self.armed:
            self._guard()
        if self.status == "ok":
            if self.touch is not None or (self.armed and self.feet.bottom(1 - self.stance) < self.options.fine_zone):
                for _ in range(self.nsub):  # near touchdown and through the impact: step by step
                    event = self._substep() or event
            else:
                mujoco.mj_step(self.walker.model, d, self.nsub)
        obs = self._obs()
        self._check_state(t0, obs)
        reward = (float(d.qpos[0]) - x0) / self.control_dt - self.ctrl_cost * float(tau @ tau)
        terminated = self.status != "ok"
        truncated = not terminated and d.time >= self.max_time
        return obs, reward, terminated, truncated, self._info(event)

    def _action(self, action) -> np.ndarray:
        """The action as 2 finite torques, clipped to the action box [N m]."""
        try:
            tau = np.asarray(action, dtype=float).reshape(2)
        except (TypeError, ValueError):
            raise ValueError(f"action must be 2 numbers (tau_stance, tau_swing) [N m], got {action!r}") from None
        if not np.all(np.isfinite(tau)):
            raise ValueError(f"action must be 2 finite torques [N m], got {tau.tolist()}")
        return np.clip(tau, -self.torque_limit, self.torque_limit)

    def render(self):
        """The scene seen by its tracking side camera, (height, width, 3) uint8 (``render_mode="rgb_array"``)."""
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            from walker_mj.render.video import SceneRenderer

            self._renderer = SceneRenderer(self.walker.model, self.width, self.height)
        return self._renderer.frame(self.walker.data)

    def close(self) -> None:
        """Free the renderer's GL resources."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # ------------------------------------------------------------------ observation and info
    def seed_state(self) -> tuple[np.ndarray, np.ndarray]:
        """(q [rad], dq [rad/s]) in the current stance leg's seed coordinates."""
        q, dq, _, _ = self.walker.seed_state(self.stance)
        return q, dq

    def _on_floor(self, leg: int) -> float:
        """1.0 when the foot's floor collision is on and the foot is on the floor (see the observation)."""
        return float(self.walker.foot_collision(leg) and not self.feet.off_floor(leg))

    def _contacts(self) -> tuple[float, float]:
        return self._on_floor(self.stance), self._on_floor(1 - self.stance)

    def _obs(self) -> np.ndarray:
        q, dq = self.seed_state()
        return np.concatenate([q, dq, self._contacts()])

    def _info(self, event: dict | None) -> dict:
        return {"stance": self.stance, "t": float(self.walker.data.time), "steps": self.n_touchdowns,
                "touchdown": event is not None, "touchdown_event": event, "contact_pending": self.touch is not None,
                "status": self.status, "message": self.message}

    # ------------------------------------------------------------------ contact bookkeeping
    def _reset_bookkeeping(self) -> None:
        self.stance, self.armed, self.past_arm = 0, False, False
        self.touch: Touchdown | None = None  # the impact in progress
        self.n_touchdowns, self.t_step_start = 0, 0.0
        self.status, self.message = "ok", ""
        self._minus = None

    def _guard(self) -> None:
        """Once per control period, as in run_mujoco: arm the swing foot past the guard, else check for a scuff."""
        swing, opt = 1 - self.stance, self.options
        q, _ = self.seed_state()
        self.past_arm = self.past_arm or guard_passed(self.walker.r, q[0], q[1])
        if self.past_arm:
            if may_arm(self.feet, swing):
                self.armed = True
                self.feet.enable(swing, True)
        elif opt.scuff_depth is not None:
            depth = scuff_depth(self.feet, self.stance)
            if depth > opt.scuff_depth:
                self.status = "scuffed"
                self.message = (f"step {self.n_touchdowns}: swing foot {1e3 * depth:.1f} mm below the stance foot's "
                                f"floor level before the guard is armed at t={self.walker.data.time:.3f} s")

    def _substep(self) -> dict | None:
        """One physics step near a touchdown: first contact (old stance foot released), the impact, the switch."""
        if self.armed and self.touch is None:
            pre = step_releasing(self.feet, self._rew, 1 - self.stance, self.stance, self.options.release_at_contact)
            if pre is not None:
                self._first_contact(*pre)
        else:
            mujoco.mj_step(self.walker.model, self.walker.data)
        if self.touch is not None and self.touch.update(self.feet, self.dt):
            return self._switch()
        return None

    def _first_contact(self, t: float, qpos: np.ndarray, qvel: np.ndarray) -> None:
        """The armed swing foot touched the floor; (t, qpos, qvel) is the state before the contact step."""
        opt, swing, r = self.options, 1 - self.stance, self.walker.r
        q_m, dq_m, _, _ = seed_from_state(qpos, qvel, self.stance, r)
        self._minus = (t, q_m, dq_m)
        v_z = foot_normal_velocity(qpos, qvel, swing, r, self.walker.foot_radius)
        self.touch = Touchdown(leg=swing, t_first=t, v_approach=v_z, end_fraction=opt.impact_end,
                               t_max=opt.impact_max, impulse_window=opt.impulse_window)
        if opt.impact_torque == "zero":
            self.walker.data.ctrl[:] = 0.0  # passive impact from the next physics step on

    def _switch(self) -> dict:
        """The impact is over: the touching-down leg becomes the stance leg; returns the touchdown event."""
        td, r = self.touch, self.walker.r
        t_first, q_m, dq_m = self._minus
        self.feet.enable(self.stance, False)
        self.stance, self.armed, self.past_arm, self.touch = td.leg, False, False, None
        q_p, dq_p = self.seed_state()
        event = {"index": self.n_touchdowns, "t_touchdown": float(t_first), "period": float(t_first - self.t_step_start),
                 "step_length": step_length(q_m, r, self.walker.foot_radius),
                 "q_minus": q_m.tolist(), "dq_minus": dq_m.tolist(), "q_plus": q_p.tolist(), "dq_plus": dq_p.tolist(),
                 "impact_duration": float(td.duration), "bounces": int(td.bounces)}
        self.n_touchdowns += 1
        self.t_step_start = float(t_first)
        return event

    def _check_state(self, t0: float, obs: np.ndarray) -> None:
        """Falls and divergence at the end of a control period that started at ``t0`` [s]."""
        d = self.walker.data
        if self.status != "ok":
            return
        if d.time < t0:  # MuJoCo resets the data on bad accelerations
            self.status, self.message = "diverged", f"MuJoCo reset the simulation after t={t0:.4f} s"
        elif not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))):
            self.status, self.message = "diverged", f"non-finite state at t={d.time:.4f} s"
        elif d.qpos[1] + self.walker.r < self.fall_z:
            self.status, self.message = "fell", f"hip below {self.fall_z:.2f} m at t={d.time:.3f} s"
        elif abs(d.qpos[2]) > self.options.torso_limit:
            lim = self.options.torso_limit
            self.status, self.message = "fell", f"torso past {lim:.2f} rad at t={d.time:.3f} s"
        elif not (np.all(obs >= self.observation_space.low) and np.all(obs <= self.observation_space.high)):
            self.status, self.message = "diverged", f"state left the observation bounds at t={d.time:.3f} s"
