"""``WalkerEnv``: the MJCF three-link walker as a Gymnasium environment.

One ``step`` is one control period (default 1 ms): the two hip motor torques are
held over the physics substeps (zero-order hold, on the motors of the period's
start even if the stance leg switches inside it), as in ``run_mujoco``, with the
same settings (:class:`~walker_mj.sim.mujoco_sim.MujocoOptions`).  The environment
owns the contact bookkeeping the hybrid model assumes, with the same rules as the
controller-in-the-loop engine: the swing foot can touch the floor only once it is
:data:`~walker_mj.sim.records.ARM_DISTANCE` ahead of the stance foot (the
mid-stance pass), the old stance foot's floor contact is switched off at the swing
foot's first contact (the ideal impact's assumption), and the stance leg switches
once that contact has lasted ``debounce``.  Near touchdown the substeps are taken
one by one (``fine_zone``), elsewhere in one ``mj_step`` call.

Leg order (fixed): everything is relative to the *current stance leg*, so a policy
needs no leg index.

* action ``(tau_stance, tau_swing)`` [N m]: the hip motor of the stance leg, then
  of the swing leg (each on its leg relative to the torso).  From an HZD-style
  ``u = (u2, u3)``: ``tau_stance = -(u2 + u3)``, ``tau_swing = u2``.
* observation (8,): seed coordinates of the stance leg's frame
  ``(q1, q2, q3)`` [rad] (bounds: q1 and q2 in [-pi, pi], q3 in [0, 2 pi]),
  ``(dq1, dq2, dq3)`` [rad/s] (|dq| <= :data:`MAX_RATE`), then the stance and swing
  foot contact flags (1.0 when the foot's touch sensor reads a force).
* ``info``: ``stance`` (the physical leg, 0 or 1), ``t`` [s], ``steps``
  (touchdowns so far), ``touchdown`` (True on the step that switched the stance
  leg) and ``touchdown_event`` (index, time, period, step length, pre- and
  post-switch seed states), ``contact_pending`` (first contact seen, switch not yet),
  ``status`` (``ok``, ``fell``, ``scuffed``, ``diverged``; as in ``RunResult``) and
  ``message``.
* reward: forward hip speed [m/s] minus ``ctrl_cost`` |tau|^2 [1/(N m)^2].
* terminated: a fall (hip below ``fall_height`` r, torso past ``torso_limit``
  from upright; ``MujocoOptions`` fields), a scuff (unarmed swing foot deeper than ``scuff_depth`` in the
  floor), divergence or a state outside the observation bounds (status ``diverged``);
  truncated after ``max_time`` seconds.
"""

from __future__ import annotations

import dataclasses
import math

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from walker_mj.exceptions import SimulationError
from walker_mj.gait.gaitfile import Gait, default_gait
from walker_mj.sim.mujoco_model import MujocoWalker, seed_from_state
from walker_mj.sim.mujoco_sim import MujocoOptions
from walker_mj.sim.records import ARM_DISTANCE

MAX_RATE = 100.0
"""Bound on the observed joint rates [rad/s]; a state outside the observation box ends the episode."""


class WalkerEnv(gym.Env):
    """The planar three-link walker in MuJoCo with motor-torque actions (see the module docstring).

    Args:
        gait: Gait whose post-impact state starts every episode and whose parameters
            build the robot (default: the shipped default gait).
        render_mode: None or ``"rgb_array"`` (the package's off-screen renderer).
        settings: The MuJoCo loop settings shared with ``run_mujoco``
            (:class:`~walker_mj.sim.mujoco_sim.MujocoOptions`): ``control_dt``, ``timestep``,
            ``foot_radius``, ``debounce``, ``fall_height``, ``torso_limit``, ``scuff_depth``
            (None: no scuff check) and ``fine_zone``; the others are the policy's business.
        torque_limit: Action bound |tau| <= torque_limit [N m] (actions are clipped).
        reset_noise: Half-width of the uniform noise added to the initial joint rates [rad/s].
        max_time: Episode length before truncation [s].
        ctrl_cost: Weight of |tau|^2 in the reward [1/(N m)^2].
        width, height: Rendered frame size [px].
        **option_overrides: ``MujocoOptions`` fields applied on top of ``settings`` (e.g. ``debounce=0``).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(self, gait: Gait | None = None, render_mode: str | None = None, settings: MujocoOptions | None = None,
                 torque_limit: float = 100.0, reset_noise: float = 0.02, max_time: float = 30.0,
                 ctrl_cost: float = 1e-4, width: int = 480, height: int = 360, **option_overrides) -> None:
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        opt = dataclasses.replace(settings or MujocoOptions(), **option_overrides)
        opt.validate()
        self.settings = opt
        self.gait = gait if gait is not None else default_gait()
        self.walker = MujocoWalker(self.gait.params, scene=True, timestep=opt.timestep, foot_radius=opt.foot_radius)
        dt = float(self.walker.model.opt.timestep)
        self.nsub = int(round(opt.control_dt / dt))
        if self.nsub < 1 or abs(self.nsub * dt - opt.control_dt) > 1e-9 * opt.control_dt:
            raise SimulationError(f"control_dt {opt.control_dt} s is not a multiple of the timestep {dt} s")
        self.control_dt = self.nsub * dt
        self.n_debounce = int(round(opt.debounce / dt))
        self.fall_z = opt.fall_height * self.walker.r
        self.render_mode, self.width, self.height = render_mode, int(width), int(height)
        self.torque_limit, self.reset_noise, self.max_time = float(torque_limit), float(reset_noise), float(max_time)
        self.ctrl_cost = float(ctrl_cost)
        lim = np.full(2, self.torque_limit)
        self.action_space = spaces.Box(-lim, lim, dtype=np.float64)
        low = np.array([-math.pi, -math.pi, 0.0, -MAX_RATE, -MAX_RATE, -MAX_RATE, 0.0, 0.0])
        high = np.array([math.pi, math.pi, 2 * math.pi, MAX_RATE, MAX_RATE, MAX_RATE, 1.0, 1.0])
        self.observation_space = spaces.Box(low, high, dtype=np.float64)
        self._renderer = None
        self._state_buf = np.zeros(mujoco.mj_stateSize(self.walker.model, mujoco.mjtState.mjSTATE_INTEGRATION))
        self._reset_bookkeeping()

    # ------------------------------------------------------------------ Gymnasium API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start at the gait's post-impact state (leg 0 in stance), joint rates perturbed by the seeded noise.

        ``options`` may give ``q`` and ``dq`` (seed coordinates, leg 0 in stance) to start elsewhere.
        """
        super().reset(seed=seed)
        q0, dq0 = self.gait.post_impact_state()
        options = options or {}
        q0 = np.asarray(options.get("q", q0), dtype=float)
        dq0 = np.asarray(options.get("dq", dq0), dtype=float)
        dq0 = dq0 + self.np_random.uniform(-self.reset_noise, self.reset_noise, size=3)
        w, m, d = self.walker, self.walker.model, self.walker.data
        mujoco.mj_resetData(m, d)
        w.set_foot_collision(0, True)
        w.set_foot_collision(1, False)
        # the stance foot sphere rests on the floor (its lowest point at z = 0)
        w.set_state(0, q0, dq0, foot=(0.0, w.foot_radius * (1.0 - math.cos(q0[0]))))
        self._reset_bookkeeping()
        return self._obs(), self._info(None)

    def step(self, action):
        """Hold ``action = (tau_stance, tau_swing)`` [N m] on the current stance and swing motors for one control period."""
        tau = np.clip(np.asarray(action, dtype=float).reshape(2), -self.torque_limit, self.torque_limit)
        w, m, d = self.walker, self.walker.model, self.walker.data
        d.ctrl[self.stance], d.ctrl[1 - self.stance] = tau[0], tau[1]
        x0, t0 = float(d.qpos[0]), float(d.time)
        event = None
        self._arm_or_scuff()
        if self.status == "ok":
            swing = 1 - self.stance
            if self.armed and (self.pending or w.foot_bottom(swing) < self.settings.fine_zone):
                for _ in range(self.nsub):  # near touchdown: substep by substep
                    event = self._substep() or event
            else:
                mujoco.mj_step(m, d, self.nsub)
        obs = self._obs()
        self._check_state(t0, obs)
        reward = (float(d.qpos[0]) - x0) / self.control_dt - self.ctrl_cost * float(tau @ tau)
        terminated = self.status != "ok"
        truncated = not terminated and d.time >= self.max_time
        return obs, reward, terminated, truncated, self._info(event)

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

    def _contacts(self) -> tuple[float, float]:
        sd, adr = self.walker.data.sensordata, self.walker.touch_adr
        return float(sd[adr[self.stance]] > 0.0), float(sd[adr[1 - self.stance]] > 0.0)

    def _obs(self) -> np.ndarray:
        q, dq = self.seed_state()
        return np.concatenate([q, dq, self._contacts()])

    def _info(self, event: dict | None) -> dict:
        return {"stance": self.stance, "t": float(self.walker.data.time), "steps": self.n_touchdowns,
                "touchdown": event is not None, "touchdown_event": event, "contact_pending": self.pending > 0,
                "status": self.status, "message": self.message}

    # ------------------------------------------------------------------ contact bookkeeping
    def _reset_bookkeeping(self) -> None:
        self.stance, self.armed, self.pending = 0, False, 0
        self.n_touchdowns, self.t_step_start = 0, 0.0
        self.status, self.message = "ok", ""
        self._first = None

    def _arm_or_scuff(self) -> None:
        """Once per control period, as in run_mujoco: arm the swing foot past ARM_DISTANCE, else check for a scuff."""
        if self.armed:
            return
        w, swing = self.walker, 1 - self.stance
        q, _ = self.seed_state()
        if w.r * (math.sin(q[0] + q[1]) - math.sin(q[0])) >= ARM_DISTANCE:
            self.armed = True
            w.set_foot_collision(swing, True)
        elif self.settings.scuff_depth is not None and w.foot_bottom(swing) < -self.settings.scuff_depth:
            self.status = "scuffed"
            self.message = (f"step {self.n_touchdowns}: swing foot {-w.foot_bottom(swing) * 1000:.1f} mm "
                            f"below the floor before the guard is armed at t={w.data.time:.3f} s")

    def _substep(self) -> dict | None:
        """One physics substep of an armed step: first contact, debounce and the stance switch."""
        w, m, d = self.walker, self.walker.model, self.walker.data
        swing = 1 - self.stance
        watch = self.armed and not self.pending
        if watch:
            sig = mujoco.mjtState.mjSTATE_INTEGRATION
            mujoco.mj_getState(m, d, self._state_buf, sig)
            before = (float(d.time), d.qpos.copy(), d.qvel.copy())
        mujoco.mj_step(m, d)
        touching = self.armed and d.sensordata[w.touch_adr[swing]] > 0.0
        if watch and touching:
            # first contact: redo the substep without the old stance foot (it leaves without an impulse)
            mujoco.mj_setState(m, d, self._state_buf, sig)
            w.set_foot_collision(self.stance, False)
            mujoco.mj_step(m, d)
            self.pending, self._first = 1, before
            return self._switch() if self.n_debounce == 0 else None
        if self.pending and touching:
            self.pending += 1
            return self._switch() if self.pending > self.n_debounce else None
        if self.pending:  # contact lost before the debounce ended: a bounce, not a touchdown
            self.pending = 0
            w.set_foot_collision(self.stance, True)
        return None

    def _switch(self) -> dict:
        """The stance switch after a touchdown; returns the touchdown event."""
        w = self.walker
        t_first, qpos_m, qvel_m = self._first
        q_m, dq_m, _, _ = seed_from_state(qpos_m, qvel_m, self.stance, w.r)
        w.set_foot_collision(self.stance, False)
        self.stance, self.armed, self.pending = 1 - self.stance, False, 0
        q_p, dq_p = self.seed_state()
        event = {"index": self.n_touchdowns, "t_touchdown": float(t_first), "period": float(t_first - self.t_step_start),
                 "step_length": float(w.r * (math.sin(q_m[0] + q_m[1]) - math.sin(q_m[0]))),
                 "q_minus": q_m.tolist(), "dq_minus": dq_m.tolist(), "q_plus": q_p.tolist(), "dq_plus": dq_p.tolist()}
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
        elif abs(d.qpos[2]) > self.settings.torso_limit:
            lim = self.settings.torso_limit
            self.status, self.message = "fell", f"torso past {lim:.2f} rad at t={d.time:.3f} s"
        elif not (np.all(obs >= self.observation_space.low) and np.all(obs <= self.observation_space.high)):
            self.status, self.message = "diverged", f"state left the observation bounds at t={d.time:.3f} s"
