"""The controller in the loop in MuJoCo: :func:`run_mujoco` (the one walking loop on the MuJoCo plant),
:func:`run_gait` (a gait's walk, the ``mujoco`` engine's), :func:`mujoco_settings` (what
``walker_mj.simulate(settings=...)`` accepts) and :func:`simulate_mujoco`, a walk with keyword overrides.
"""

from __future__ import annotations

import dataclasses

from walker_mj.control import build_controller
from walker_mj.gait.gains import Gains
from walker_mj.gait.robot_gait import as_robot_gait
from walker_mj.sim.mujoco_robot import RobotWalker
from walker_mj.sim.mujoco_plant import MujocoPlant
from walker_mj.sim.mujoco_settings import FIELDS, MujocoSettings, resolve
from walker_mj.walk.records import RunResult
from walker_mj.util.arguments import mapping, named
from walker_mj.util.limits import check_mujoco_work
from walker_mj.walk.loop import check_steps, walk
from walker_mj.walk.rules import OrbitReference, WalkOptions

MujocoOptions = WalkOptions
"""The loop's rules under their former name (one set for every engine: :class:`~walker_mj.walk.rules.WalkOptions`)."""


def check_work(settings: MujocoSettings, n_steps: int, options: WalkOptions | None = None) -> dict:
    """Refuse a walk of ``n_steps`` under ``settings`` whose worst case (every step lasting ``t_max_step``) cannot
    finish in a sane time; returns that worst case's work (:func:`walker_mj.util.limits.check_mujoco_work`)."""
    opt = options or WalkOptions()
    return check_mujoco_work(n_steps, opt.t_max_step, settings.timestep, settings.integrator)


def run_mujoco(
    walker: RobotWalker,
    controller,
    q0,
    dq0,
    n_steps: int,
    options: WalkOptions | None = None,
    progress=None,
    hook=None,
    measure=None,
    reference: OrbitReference | None = None,
) -> RunResult:
    """Walk ``n_steps`` steps of the MJCF walker under ``controller``, from seed state (q0, dq0): the one walking loop
    (:func:`walker_mj.walk.loop.walk`, whose arguments these are) on :class:`~walker_mj.sim.mujoco_plant.MujocoPlant`,
    ``walker`` the robot's MuJoCo model and data (reset and overwritten; its ``settings`` give the timestep and the
    control period)."""
    check_work(walker.settings, check_steps(n_steps), options)
    return walk(MujocoPlant(walker), controller, q0, dq0, n_steps, options, progress, hook, measure, reference)


def run_gait(
    gait, steps: int, ctrl, settings, options, progress=None, hook=None, start=None, measure=None
) -> RunResult:
    """Walk ``steps`` steps of the gait's robot (its generated MJCF under MuJoCo ``settings``; a ``slope_deg`` tilts
    gravity in :class:`~walker_mj.sim.mujoco_robot.RobotWalker`) under ``ctrl`` and ``options`` (the loop's);
    ``hook`` and ``measure``: the loop's per-period hook and measurement model (:func:`walker_mj.walk.loop.walk`, e.g.
    a push, sensor noise); ``start``: a state (q0, dq0) off the designed one (then no orbit is judged)."""
    (q0, dq0), reference = (gait.post_impact_state(), gait.reference()) if start is None else (start, None)
    walker = RobotWalker(gait.plant, settings)
    run = run_mujoco(walker, ctrl, q0, dq0, steps, options, progress, hook, measure, reference)
    run.info.update(**gait.identity(), gait=gait.name)
    return run


def split_overrides(overrides: dict) -> tuple[dict, dict]:
    """Split keyword overrides into (MujocoSettings fields, MujocoOptions fields)."""
    ours = {k: v for k, v in overrides.items() if k in FIELDS}
    return ours, {k: v for k, v in overrides.items() if k not in FIELDS}


def mujoco_settings(settings=None):
    """(MujocoSettings, MujocoOptions) from what :func:`walker_mj.simulate` accepts for the MuJoCo engine: None (the
    MJCF's own), a preset name (``"matched"``, ``"mujoco-default"``, ...), a MujocoSettings, a MujocoOptions, or a
    mapping of the fields of either."""
    if isinstance(settings, MujocoOptions):
        st, opt = named("settings", resolve), settings
    elif settings is None or isinstance(settings, (str, MujocoSettings)):
        st, opt = named("settings", lambda: resolve(settings)), MujocoOptions()
    else:
        known = [*FIELDS, *(f.name for f in dataclasses.fields(MujocoOptions))]
        set_kw, opt_kw = split_overrides(mapping("settings", settings, known))
        st = named("settings", lambda: resolve(**set_kw))
        opt = MujocoOptions(**opt_kw)
    named("settings", opt.validate)
    return st, opt


def simulate_mujoco(
    gait,
    n_steps: int,
    kp: float | None = None,
    kd: float | None = None,
    options: MujocoOptions | None = None,
    progress=None,
    settings=None,
    **overrides,
) -> RunResult:
    """Walk a gait in MuJoCo from its post-impact state: the registry's ``mujoco`` engine
    (``walker_mj.simulate(engine="mujoco")``) with keyword overrides, kept as a front door.

    Args:
        gait: A :class:`~walker_mj.gait.robot_gait.RobotGait` or a three-link gait file's Gait (walked as its RobotGait).
        n_steps, progress: Steps; an optional callable(str), called once per step.
        kp, kd: HZD gains [1/s^2, 1/s] (None: the gait's own).
        options, settings: Loop settings (default: those of ``settings``); anything :func:`mujoco_settings` takes.
        **overrides: Fields of :class:`MujocoSettings` (e.g. ``timestep=1e-3``, ``torque_limit=40``) or of
            :class:`MujocoOptions` (e.g. ``impact_max=0.04``), applied on top.
    """
    g = as_robot_gait(gait)
    set_kw, opt_kw = split_overrides(overrides)
    st, opt = mujoco_settings(settings)
    opt = dataclasses.replace(options or opt, **opt_kw)
    opt.validate()
    st = st.replace(**set_kw)
    base = g.default_gains
    gains = Gains(base.kp if kp is None else kp, base.kd if kd is None else kd)
    return run_gait(g, n_steps, build_controller(g, gains, None, st.torque_limit), st, opt, progress)
