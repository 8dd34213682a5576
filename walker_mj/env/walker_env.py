"""``WalkerEnv``: any planar walker of the family on its generated MJCF, as a Gymnasium environment.

``robot`` picks the walker (None or ``"three-link"``: the seed's, ``"rabbit"``, a description file, a
:class:`~walker_mj.robot.RobotDescription`), ``gait`` one of its gaits (:func:`walker_mj.api.load_gait`; None: its
shipped one); it walks on its description's generated MJCF (:class:`~walker_mj.sim.mujoco_robot.RobotWalker`)
through the one walking loop (:mod:`walker_mj.walk.loop`, its contact rules and
:class:`~walker_mj.walk.rules.WalkOptions`), arc feet included.  The spaces are sized from the robot's layout (n
analytic coordinates, n - 1 motors): the action is the stance leg's joint torques (hip down), then the swing leg's
[N m] (the seed's walker: ``(tau_stance, tau_swing)``, ``tau_stance = -(u2 + u3)``, ``tau_swing = u2`` of an
HZD-style ``u``; RABBIT: ``tau = B_motor^-1 u``); the observation is the robot's own (q, dq) in the stance leg's
frame (bounds: q[0 .. 2N-1] in [-pi, pi], the torso's q[2N] in [0, 2 pi], |dq| <= :data:`MAX_RATE`) and the
stance and swing feet's contact flags.  One ``step`` is one control period, the torques held over its physics
steps (between first contact and the stance switch the motors get ``impact_torque``).  Everything is relative to
the current stance leg, so a policy needs no leg index.  The reward, termination, ``info`` and reset options:
docs/environment.md.
"""

from __future__ import annotations

import dataclasses
import math
import os

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from walker_mj.exceptions import GaitError, SimulationError
from walker_mj.params import positive_number, real_number
from walker_mj.sim.mujoco_plant import MujocoPlant
from walker_mj.sim.mujoco_settings import MujocoSettings, resolve
from walker_mj.sim.mujoco_sim import MujocoOptions, split_overrides
from walker_mj.walk.loop import ContactWalk
from walker_mj.api import load_gait
from walker_mj.sim.mujoco_robot import RobotWalker
from walker_mj.render.video import SceneRenderer

ENDLESS = 2**62
"""Steps of an episode's walk: it ends by termination or truncation, never by a step count."""

MAX_RATE = 100.0
"""Bound on the observed joint rates [rad/s]; a state outside the observation box ends the episode."""
DEFAULT_TORQUE_LIMIT = 100.0
"""Action bound [N m] when neither ``torque_limit`` nor the settings give one."""
RESET_OPTIONS = ("q", "dq")
"""What ``reset(options=...)`` may give."""


def _gait(gait, robot=None):
    """The environment's gait on the generic stack (:func:`walker_mj.api.load_gait`): a gait, a gait name or
    file of ``robot`` (None: the three-link walker), None: its default; an unknown robot is a RobotError naming it."""
    if gait is None or isinstance(gait, os.PathLike):
        gait = "default" if gait is None else os.fspath(gait)
    try:
        return load_gait(gait, robot)
    except GaitError as exc:
        raise GaitError(str(exc) if str(exc).startswith("gait") else f"gait: {exc}") from None


def _nonneg(value, what: str, high: float = math.inf) -> float:
    """``value`` as a finite float in [0, high] (ValueError naming ``what``)."""
    v = real_number(value, what, ValueError)
    if not 0.0 <= v <= high:
        raise ValueError(f"{what} must be in [0, {high:g}], got {value!r}")
    return v


def _vector(options: dict, key: str, default: np.ndarray) -> np.ndarray:
    """Reset option ``key`` as finite numbers, as many as ``default`` has (``default`` when not given)."""
    if key not in options:
        return default
    n = default.size
    try:
        v = np.asarray(options[key], dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"reset option {key!r} must be {n} numbers, got {options[key]!r}") from None
    if v.shape != (n,) or not np.all(np.isfinite(v)):
        raise ValueError(f"reset option {key!r} must be {n} finite numbers, got {options[key]!r}")
    return v


def env_settings(settings: MujocoSettings | str | None, torque_limit: float | None, changes: dict) -> MujocoSettings:
    """The environment's MuJoCo settings: ``settings`` (a preset name, None: the MJCF's) with
    ``changes``, and the action bound as the motors' limit."""
    if settings is not None and not isinstance(settings, (str, MujocoSettings)):
        raise SimulationError(
            f"settings must be a MujocoSettings, a preset name or None, got {type(settings).__name__}"
        )
    st = resolve(settings, **changes)
    limit = torque_limit if torque_limit is not None else st.torque_limit
    limit = DEFAULT_TORQUE_LIMIT if limit is None else limit
    if isinstance(limit, bool) or not isinstance(limit, (int, float)) or not math.isfinite(limit) or limit <= 0:
        raise SimulationError(f"torque_limit must be a positive number [N m], got {limit!r}")
    return st if st.torque_limit == limit else st.replace(torque_limit=float(limit))


class WalkerEnv(gym.Env):
    """A planar walker in MuJoCo with motor-torque actions (see the module docstring).

    Args:
        gait: Gait whose post-impact state starts every episode and whose parameters
            build the robot (default: the shipped default gait of ``robot``).
        render_mode: None or ``"rgb_array"`` (the package's off-screen renderer).
        settings: The MuJoCo side (:class:`~walker_mj.sim.mujoco_settings.MujocoSettings`,
            a preset name such as ``"mujoco-default"``, or None: the MJCF's own).
        options: The contact rules and termination checks shared with ``run_mujoco``
            (:class:`~walker_mj.walk.rules.WalkOptions`; its orbit rule and ``record_traj`` are not used).
        torque_limit: Action bound |tau| <= torque_limit [N m] (actions are clipped), also
            the motors' limit in the settings; None: the settings' limit, else 100 N m.
        reset_noise: Half-width of the uniform noise added to the initial joint rates [rad/s].
        max_time: Episode length before truncation [s].
        ctrl_cost: Weight of |tau|^2 in the reward [1/(N m)^2].
        width, height: Rendered frame size [px].
        robot: The walker (see the module docstring); a RobotError (a ValueError) names an unknown one.
        **overrides: Fields of ``MujocoSettings`` (e.g. ``timestep=1e-3``) or of
            ``MujocoOptions`` (e.g. ``scuff_depth=None``), applied on top.

    Attributes:
        settings (the MujocoSettings built into the model), options, walker
        (:class:`~walker_mj.sim.mujoco_robot.RobotWalker`; ``walker.effective`` says what
        MuJoCo uses, with warnings), gait (on the generic stack: a
        :class:`~walker_mj.gait.robot_gait.RobotGait`), layout (the loop's view of the robot: ``n`` coordinates,
        ``n_u`` motors), control_dt (the control period used [s]).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(
        self,
        gait=None,
        render_mode: str | None = None,
        settings: MujocoSettings | str | None = None,
        options: MujocoOptions | None = None,
        torque_limit: float | None = None,
        reset_noise: float = 0.02,
        max_time: float = 30.0,
        ctrl_cost: float = 1e-4,
        width: int = 480,
        height: int = 360,
        robot=None,
        **overrides,
    ) -> None:
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.reset_noise = _nonneg(reset_noise, "reset_noise [rad/s]", MAX_RATE)
        self.max_time = positive_number(max_time, "max_time [s]", ValueError)
        self.ctrl_cost = _nonneg(ctrl_cost, "ctrl_cost [1/(N m)^2]")
        self.gait = _gait(gait, robot)
        set_kw, opt_kw = split_overrides(overrides)
        bad = sorted(set(opt_kw) - {f.name for f in dataclasses.fields(MujocoOptions)})
        if bad:
            raise SimulationError(f"unknown WalkerEnv setting or option '{bad[0]}'")
        self.options = dataclasses.replace(options or MujocoOptions(), **opt_kw)
        self.options.validate()
        self.settings = env_settings(settings, torque_limit, set_kw)
        self.walker = RobotWalker(self.gait.plant, self.settings)
        self.plant = MujocoPlant(self.walker)
        self.feet, self.layout = self.plant.feet, self.plant.layout
        # the walk's rules; an episode ends at max_time (truncation), not with the walk's no_impact
        self._rules = dataclasses.replace(
            self.options, record_traj=False, t_max_step=max(self.options.t_max_step, self.max_time + 1.0)
        )
        self.dt = float(self.walker.model.opt.timestep)
        self.nsub, self.control_dt = self.walker.substeps, self.walker.control_dt
        self.fall_z = self.options.fall_height * self.walker.r
        self.render_mode, self.width, self.height = render_mode, int(width), int(height)
        self.torque_limit = float(self.settings.torque_limit)
        n, nu = self.layout.n, self.layout.n_u
        lim = np.full(nu, self.torque_limit)
        self.action_space = spaces.Box(-lim, lim, dtype=np.float64)
        low = np.r_[np.full(n - 1, -math.pi), 0.0, np.full(n, -MAX_RATE), 0.0, 0.0]
        high = np.r_[np.full(n - 1, math.pi), 2 * math.pi, np.full(n, MAX_RATE), 1.0, 1.0]
        self.observation_space = spaces.Box(low, high, dtype=np.float64)
        self._renderer = None
        self.walk = ContactWalk(self.plant, None, self._rules, ENDLESS)

    # ------------------------------------------------------------------ Gymnasium API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start at the gait's post-impact state (leg 0 in stance), joint rates perturbed by the seeded noise.

        ``options`` may give ``q`` and ``dq`` (the robot's n coordinates, leg 0 in stance) to start elsewhere.
        ``info["start"]`` is the state the episode starts from, ``{"q": ..., "dq": ...}`` (the noise
        included), as given: a controller's ``on_impact`` that gets it arms as in ``run_mujoco``
        (the observation is read back from MuJoCo's coordinates, which round it by about 1e-16).

        Raises:
            TypeError, ValueError: ``options`` not a dict, an unknown option, a ``q`` or ``dq``
                not of n finite numbers, or a start (with its noise) outside the observation bounds.
        """
        super().reset(seed=seed)
        q0, dq0 = self._start(options)
        dq0 = dq0 + self.np_random.uniform(-self.reset_noise, self.reset_noise, size=self.layout.n)
        self._check_start(q0, dq0)
        self.walk = ContactWalk(self.plant, None, self._rules, ENDLESS)
        self.walk.start(q0, dq0)
        info = self._info(None)
        info["start"] = {"q": q0.tolist(), "dq": dq0.tolist()}
        return self._obs(), info

    def _start(self, options) -> tuple[np.ndarray, np.ndarray]:
        """(q, dq) of ``reset``'s options, the gait's post-impact state by default."""
        q0, dq0 = self.gait.post_impact_state()
        if options is None:
            return q0, dq0
        if not isinstance(options, dict):
            raise TypeError(
                f"reset options must be a dict with keys {' and '.join(RESET_OPTIONS)}, got {type(options).__name__}"
            )
        bad = sorted(set(options) - set(RESET_OPTIONS), key=str)
        if bad:
            raise ValueError(f"unknown reset option {bad[0]!r} (known: {', '.join(RESET_OPTIONS)})")
        return _vector(options, "q", q0), _vector(options, "dq", dq0)

    def _check_start(self, q0: np.ndarray, dq0: np.ndarray) -> None:
        """A start outside the observation bounds cannot be observed: refused."""
        x, n = np.concatenate([q0, dq0]), self.layout.n
        low, high = self.observation_space.low[: 2 * n], self.observation_space.high[: 2 * n]
        out = np.flatnonzero((x < low) | (x > high))
        if out.size:
            i = int(out[0])
            name = ("q", "dq")[i // n]
            raise ValueError(
                f"reset: the start's {name}[{i % n}] = {x[i]:.6g} is outside the observation bounds "
                f"[{low[i]:.6g}, {high[i]:.6g}] (reset option {name!r}, reset_noise {self.reset_noise:g})"
            )

    def step(self, action):
        """Hold ``action = (tau_stance, tau_swing)`` [N m] (a described robot: the stance leg's joint torques, then the
        swing leg's) on the current stance and swing motors for one control period.

        Raises:
            ValueError: an action that is not ``action_space.shape[0]`` finite numbers.
        """
        tau = self._action(action)
        d = self.walker.data
        x0, t0 = float(d.qpos[0]), float(d.time)
        if self.walk.status == "ok":
            self.walk.tick(motors=tuple(tau.tolist()))
        switched = self.walk.switched
        event = None if switched is None else self._event(*switched)
        obs = self._obs()
        self._check_state(t0, obs)
        reward = (float(d.qpos[0]) - x0) / self.control_dt - self.ctrl_cost * float(tau @ tau)
        terminated = self.status != "ok"
        truncated = not terminated and d.time >= self.max_time
        return obs, reward, terminated, truncated, self._info(event)

    def _action(self, action) -> np.ndarray:
        """The action as finite motor torques, clipped to the action box [N m]."""
        k = self.layout.n_u
        try:
            tau = np.asarray(action, dtype=float).reshape(k)
        except (TypeError, ValueError):
            raise ValueError(
                f"action must be {k} numbers ({', '.join(self.motor_names)}) [N m], got {action!r}"
            ) from None
        if not np.all(np.isfinite(tau)):
            raise ValueError(f"action must be {k} finite torques [N m], got {tau.tolist()}")
        return np.clip(tau, -self.torque_limit, self.torque_limit)

    def render(self):
        """The scene seen by its tracking side camera, (height, width, 3) uint8 (``render_mode="rgb_array"``)."""
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            self._renderer = SceneRenderer(self.walker.model, self.width, self.height)
        return self._renderer.frame(self.walker.data)

    def close(self) -> None:
        """Free the renderer's GL resources."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # ------------------------------------------------------------------ observation and info
    @property
    def motor_names(self) -> list[str]:
        """The action's entries: ``tau_stance, tau_swing`` for legs of one joint (a motor per leg, named by its
        role), else each motor by its joint, the stance leg's first."""
        if self.layout.n_u == 2:
            return ["tau_stance", "tau_swing"]
        return [f"tau_{name}" for name in self.layout.model.motor_names]

    def seed_state(self) -> tuple[np.ndarray, np.ndarray]:
        """(q [rad], dq [rad/s]) in the current stance leg's seed coordinates (a described robot: its own)."""
        return self.walker.seed_state(self.stance)

    def _on_floor(self, leg: int) -> float:
        """1.0 when the foot's floor collision is on and the foot is on the floor (see the observation)."""
        return float(self.walker.foot_collision(leg) and not self.feet.off_floor(leg))

    def _obs(self) -> np.ndarray:
        q, dq = self.seed_state()
        return np.concatenate([q, dq, (self._on_floor(self.stance), self._on_floor(1 - self.stance))])

    def _info(self, event: dict | None) -> dict:
        return {
            "stance": self.stance,
            "t": float(self.walker.data.time),
            "steps": len(self.walk.steps),
            "touchdown": event is not None,
            "touchdown_event": event,
            "contact_pending": self.walk.touch is not None,
            "status": self.status,
            "message": self.message,
        }

    # ------------------------------------------------------------------ contact bookkeeping
    @property
    def stance(self) -> int:
        """The current stance leg (0 or 1)."""
        return self.walk.stance

    @property
    def status(self) -> str:
        """The episode's status (``ok`` while it runs; the walk's statuses, see ``run_mujoco``)."""
        return self.walk.status

    @property
    def message(self) -> str:
        return self.walk.message

    def _event(self, rec, q_plus, dq_plus) -> dict:
        """The touchdown event of a stance switch (the walk's step record and the post-impact state)."""
        return {
            "index": rec.index,
            "t_touchdown": float(rec.t_touchdown),
            "period": float(rec.period),
            "step_length": rec.step_length,
            "q_minus": list(rec.q_minus),
            "dq_minus": list(rec.dq_minus),
            "q_plus": q_plus.tolist(),
            "dq_plus": dq_plus.tolist(),
            "impact_duration": float(rec.impact_duration),
            "bounces": int(rec.bounces),
        }

    def _check_state(self, t0: float, obs: np.ndarray) -> None:
        """Falls and divergence at the end of a control period that started at ``t0`` [s] (the walk
        checks at the start of the next period; an episode ends at once)."""
        d, stop = self.walker.data, self.walk.stop
        if self.status != "ok":
            return
        if d.time < t0:  # MuJoCo resets the data on bad accelerations
            stop("diverged", f"MuJoCo reset the simulation after t={t0:.4f} s")
        elif not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))):
            stop("diverged", f"non-finite state at t={d.time:.4f} s")
        elif d.qpos[1] + self.walker.r < self.fall_z:
            stop("fell", f"hip below {self.fall_z:.2f} m at t={d.time:.3f} s")
        elif abs(d.qpos[2]) > self.options.torso_limit:
            stop("fell", f"torso past {self.options.torso_limit:.2f} rad at t={d.time:.3f} s")
        elif not (np.all(obs >= self.observation_space.low) and np.all(obs <= self.observation_space.high)):
            stop("diverged", f"state left the observation bounds at t={d.time:.3f} s")
