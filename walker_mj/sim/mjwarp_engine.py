"""The ``mjwarp`` engine of the registry (:mod:`walker_mj.engines`): a gait walked in MuJoCo Warp.

The same settings as the ``mujoco`` engine (:func:`walker_mj.sim.mujoco_sim.mujoco_settings`: presets, files,
mappings, flags), the same model (built by the MuJoCo C loader under them), the same loop and rules; the
three-link walker or any described robot.  :func:`settings_of` is the one place a walk's settings are
resolved, :func:`run` walks one gait, :func:`run_many` many settings as worlds of MJWarp batches
(:mod:`walker_mj.sim.mjwarp_batch`).
"""

from __future__ import annotations

from walker_mj.control import build_controller
from walker_mj.control.gains import DEFAULT_GAINS
from walker_mj.gait.robot_gait import RobotGait
from walker_mj.sim.mjwarp_batch import walk_batch, walk_settings, walker_of
from walker_mj.sim.mjwarp_world import require
from walker_mj.sim.mujoco_settings import resolve
from walker_mj.sim.mujoco_sim import check_work, mujoco_settings
from walker_mj.walk.loop import check_steps, walk
from walker_mj.walk.rules import OrbitReference


def settings_of(gait, settings=None, torque_limit=None):
    """(MuJoCo settings, loop options) of an MJWarp walk of ``gait`` (as the ``mujoco`` engine resolves them)."""
    st, opt = mujoco_settings(settings)
    changes = {} if torque_limit is None else {"torque_limit": float(torque_limit)}
    if isinstance(gait, RobotGait):
        return st.replace(**changes), opt
    return resolve(st, params=gait.params, **changes), opt


def reference_of(gait):
    """The designed orbit a walk of ``gait`` is judged against."""
    return gait.reference() if isinstance(gait, RobotGait) else OrbitReference.from_gait(gait)


def run_many(gait, steps, settings_list, *, gains=None, controller=None, options=None):
    """Walk ``gait`` at each of ``settings_list`` (resolved :class:`MujocoSettings`), in MJWarp batches."""
    require()
    g = gains if gains is not None else (gait.default_gains if isinstance(gait, RobotGait) else DEFAULT_GAINS)
    for st in settings_list:
        check_work(st, check_steps(steps), options)
    runs = walk_settings(
        gait,
        settings_list,
        steps,
        lambda st: build_controller(gait, g, controller, st.torque_limit),
        options,
        reference_of(gait),
    )
    if isinstance(gait, RobotGait):
        for r in runs:
            r.info.update(robot=gait.plant.name, gait=gait.name)
    return runs


def run(gait, steps, *, settings=None, gains, controller=None, torque_limit=None, progress=None):
    """The registry's runner (:mod:`walker_mj.engines`); ``progress`` is called once per walked step."""
    require()
    st, opt = settings_of(gait, settings, torque_limit)
    check_work(st, check_steps(steps), opt)
    ctrl = build_controller(gait, gains, controller, st.torque_limit)
    q0, dq0 = gait.post_impact_state()
    (out,) = walk_batch(
        [walker_of(gait, st)],
        lambda k, plant: walk(plant, ctrl, q0, dq0, steps, opt, progress=progress, reference=reference_of(gait)),
    )
    if isinstance(gait, RobotGait):
        out.info.update(robot=gait.plant.name, gait=gait.name)
    return out
