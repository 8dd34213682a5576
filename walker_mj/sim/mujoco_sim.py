"""The controller in the loop in MuJoCo: :func:`run_mujoco` (the one walking loop of
:mod:`walker_mj.walk.loop` on the MuJoCo plant) and the ``simulate --engine mujoco`` entry
:func:`simulate_mujoco`, with the split of keyword overrides into MuJoCo settings and loop rules.
"""

from __future__ import annotations

import dataclasses

from walker_mj.control.gains import DEFAULT_GAINS
from walker_mj.control.hzd_fast import FastHZD  # noqa: F401  (re-export: it lives in control/)
from walker_mj.params import WalkerParams
from walker_mj.sim.mujoco_model import MujocoWalker
from walker_mj.sim.mujoco_plant import MujocoPlant, mujoco_warnings
from walker_mj.sim.mujoco_settings import FIELDS, MujocoSettings
from walker_mj.sim.records import RunResult
from walker_mj.util.limits import check_mujoco_work
from walker_mj.walk.loop import rolling_x as _rolling_x  # noqa: F401  (re-export for the studies)
from walker_mj.walk.loop import check_steps, walk
from walker_mj.walk.rules import (IMPACT_TORQUES, OrbitReference, WalkOptions,  # noqa: F401  (re-exports)
                                  check_options, classify_orbit)

MujocoOptions = WalkOptions
"""The loop's rules under their former name (one set for every engine: :class:`~walker_mj.walk.rules.WalkOptions`)."""

_warnings = mujoco_warnings


def check_work(settings: MujocoSettings, n_steps: int, options: WalkOptions | None = None) -> dict:
    """Refuse a walk of ``n_steps`` under ``settings`` whose worst case (every step lasting
    ``t_max_step``) cannot finish in a sane time; returns that worst case's work
    (:func:`walker_mj.util.limits.check_mujoco_work`, which raises the ArgumentError)."""
    opt = options or WalkOptions()
    return check_mujoco_work(n_steps, opt.t_max_step, settings.timestep, settings.integrator)


def run_mujoco(walker: MujocoWalker, controller, q0, dq0, n_steps: int, options: WalkOptions | None = None,
               progress=None, hook=None, measure=None, reference: OrbitReference | None = None) -> RunResult:
    """Walk ``n_steps`` steps of the MJCF walker under ``controller``, from seed state (q0, dq0).

    The one walking loop (:func:`walker_mj.walk.loop.walk`) on :class:`~walker_mj.sim.mujoco_plant.MujocoPlant`;
    the arguments are :func:`~walker_mj.walk.loop.walk`'s, with ``walker`` the MuJoCo model and data (its
    data is reset and overwritten; its ``settings`` give the timestep and the control period).
    """
    check_work(walker.settings, check_steps(n_steps), options)
    return walk(MujocoPlant(walker), controller, q0, dq0, n_steps, options, progress=progress, hook=hook,
                measure=measure, reference=reference)


def split_overrides(overrides: dict) -> tuple[dict, dict]:
    """Split keyword overrides into (MujocoSettings fields, MujocoOptions fields)."""
    return ({k: v for k, v in overrides.items() if k in FIELDS},
            {k: v for k, v in overrides.items() if k not in FIELDS})


def simulate_mujoco(gait, n_steps: int, kp: float = DEFAULT_GAINS.kp, kd: float = DEFAULT_GAINS.kd,
                    params: WalkerParams | None = None, options: MujocoOptions | None = None,
                    progress=None, settings: MujocoSettings | None = None, **overrides) -> RunResult:
    """Walk a gait in MuJoCo from its post-impact state (the ``simulate --engine mujoco`` entry).

    Args:
        gait: A :class:`~walker_mj.gait.gaitfile.Gait`.
        n_steps: Number of steps.
        kp, kd: HZD gains [1/s^2, 1/s].
        params: Plant parameters (default: the gait's); the controller always uses
            the gait's parameters.  With arc feet (``params.foot_radius > 0``) and no
            ``foot_radius`` override, the foot sphere gets that radius (one number drives
            both engines).
        options: Loop settings.
        progress: Optional callable(str), called once per step.
        settings: MuJoCo settings (default: the MJCF's own).
        **overrides: Fields of :class:`MujocoSettings` (e.g. ``timestep=1e-3``,
            ``torque_limit=40``) or of :class:`MujocoOptions` (e.g. ``debounce=0``),
            applied on top.

    Returns:
        A :class:`RunResult` with the same per-step fields as the ideal engine.
    """
    from walker_mj import engines
    from walker_mj.control.gains import Gains

    set_kw, opt_kw = split_overrides(overrides)
    opt = dataclasses.replace(options or MujocoOptions(), **opt_kw)
    opt.validate()
    return engines.get("mujoco").run(gait, n_steps, settings=settings, changes=set_kw, gains=Gains(kp, kd),
                                     params=params, options=opt, progress=progress)
