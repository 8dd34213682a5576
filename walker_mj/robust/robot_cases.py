"""A sweep case (:mod:`walker_mj.robust.sweeps`) walked by a described robot, through the engine registry.

The sweeps' cases are plain dicts of inputs (push, slope, noise, torque limit, controller, MuJoCo settings, scuff
check); :func:`walk_robot_case` turns one into the keywords of the registered ``mujoco`` engine
(:func:`walker_mj.engines.get`), which walks the described robot's generated MJCF in the one walking loop
(:func:`walker_mj.sim.robot_engines.run_mujoco`).  The perturbations are the three-link sweep's, for a robot of any
layout: :class:`TorsoPush` (a horizontal impulse on the torso body, its id looked up by the robot's torso name in the
model the engine compiles) and :class:`StateNoise` (white Gaussian noise on the 2n coordinates the controller sees).
A plant mismatch (``plant``) is the three-link walker's parameter scaling: a described robot's mismatch is a
description of its own, refused here in one line.
"""

from __future__ import annotations

import numpy as np

from walker_mj import engines
from walker_mj.control import build_controller
from walker_mj.exceptions import WalkerError
from walker_mj.sim.mujoco_settings import resolve
from walker_mj.sim.records import RunResult
from walker_mj.walk.rules import WalkOptions


class TorsoPush:
    """Per-control-period hook applying one horizontal impulse [N s] on the body ``body`` (by name).

    The impulse is the constant force ``impulse / control_dt`` through ``data.xfrc_applied`` during the one control
    period of step ``step`` in which the gait phase first reaches ``phase`` (the three-link sweep's push)."""

    def __init__(self, body: str, step: int, phase: float, impulse: float) -> None:
        self.body, self.step, self.phase, self.impulse = str(body), int(step), float(phase), float(impulse)
        self.state = 0  # 0 waiting, 1 force on during this period, 2 done
        self.t_applied: float | None = None
        self._id: int | None = None

    def __call__(self, walker, n_done: int, s: float) -> None:
        d = walker.data
        if self.state == 1:
            d.xfrc_applied[self._id, 0] = 0.0
            self.state = 2
        elif self.state == 0 and n_done == self.step and s >= self.phase:
            import mujoco  # on use: the sweeps' module is imported by the CLI before render chooses MUJOCO_GL

            self._id = mujoco.mj_name2id(walker.model, mujoco.mjtObj.mjOBJ_BODY, self.body)
            if self._id < 0:
                raise WalkerError(f"push: the robot's MJCF has no body '{self.body}'")
            d.xfrc_applied[self._id, 0] = self.impulse / float(walker.control_dt)
            self.t_applied = float(d.time)
            self.state = 1


class StateNoise:
    """Measurement model: the true (q, dq) plus seeded white Gaussian noise, ``sigma_q`` [rad] on the n angles and
    ``sigma_dq`` [rad/s] on the n rates (one draw of 2n normals per control period, as the three-link sweep's)."""

    def __init__(self, sigma_q: float, sigma_dq: float, seed: int) -> None:
        self.sq, self.sdq = float(sigma_q), float(sigma_dq)
        self.rng = np.random.default_rng(int(seed))

    def __call__(self, *state):
        n = len(state) // 2
        e = self.rng.standard_normal(2 * n)
        scale = np.r_[np.full(n, self.sq), np.full(n, self.sdq)]
        return tuple((np.asarray(state, float) + scale * e).tolist())


def case_keywords(gait, case: dict) -> dict:
    """The ``mujoco`` engine's keywords for one case of a described robot (see the module docstring)."""
    if case.get("plant"):
        raise WalkerError(
            f"robot '{gait.plant.name}': a plant mismatch scales the three-link walker's parameters; a described "
            "robot's mismatch is a description file of its own (walk it with --other-robot)"
        )
    options = WalkOptions(record_traj=False)
    if case.get("scuff_check", True) is False:
        options.scuff_depth = None
    kw = {
        "settings": resolve(case.get("mujoco") or {}),
        "options": options,
        "changes": {"slope_deg": float(case["slope_deg"])} if case.get("slope_deg") else None,
    }
    push = case.get("push")
    if push:
        kw["hook"] = TorsoPush(gait.plant.torso.name, push["step"], push["phase"], push["impulse"])
    noise = case.get("noise")
    if noise and (noise.get("sigma_q", 0.0) > 0 or noise.get("sigma_dq", 0.0) > 0):
        kw["measure"] = StateNoise(noise.get("sigma_q", 0.0), noise.get("sigma_dq", 0.0), noise["seed"])
    return kw


def walk_robot_case(gait, case: dict, q0=None, dq0=None) -> RunResult:
    """Walk one sweep case of a described robot in MuJoCo through the registry; the run's ``info`` gets what the
    sweep records (``push_time``, ``saturated_ticks``, ``demand_peak_motor_torque``, ``controller_stats``).
    ``q0, dq0``: a start off the designed orbit (default: the gait's post-impact state, the walk judged against the
    designed orbit)."""
    kw = case_keywords(gait, case)
    ctrl = build_controller(
        gait,
        gait.default_gains,
        case.get("controller", "fl"),
        case.get("torque_limit"),
        **(case.get("controller_options") or {}),
    )
    run = engines.get("mujoco").run(
        gait,
        int(case["n_steps"]),
        gains=gait.default_gains,
        controller=ctrl,
        torque_limit=case.get("torque_limit"),
        start=None if q0 is None or dq0 is None else (q0, dq0),
        **kw,
    )
    if "hook" in kw:
        run.info["push_time"] = kw["hook"].t_applied
    run.info["saturated_ticks"] = ctrl.n_saturated
    run.info["demand_peak_motor_torque"] = ctrl.demand_peak
    if hasattr(ctrl, "stats"):
        run.info["controller_stats"] = ctrl.stats()
    return run
