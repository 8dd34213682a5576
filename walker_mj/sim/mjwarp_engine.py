"""The ``mjwarp`` engine of the registry (:mod:`walker_mj.engines`): a gait walked in MuJoCo Warp.

The same settings as the ``mujoco`` engine (:func:`walker_mj.sim.mujoco_sim.mujoco_settings`), the same model (the
robot's generated MJCF, built by the MuJoCo C loader under them), the same loop and rules, for any robot.
:func:`settings_of` is the one place a walk's settings are resolved, :func:`run` walks one gait, :func:`run_many` many
settings as worlds of MJWarp batches (:mod:`walker_mj.sim.mjwarp_batch`).
"""

from __future__ import annotations

from walker_mj.control import build_controller
from walker_mj.gait.robot_gait import as_robot_gait
from walker_mj.sim.mjwarp_batch import walk_settings
from walker_mj.sim.mjwarp_world import device, require
from walker_mj.sim.mujoco_sim import mujoco_settings
from walker_mj.util.limits import MAX_MUJOCO_SECONDS, duration_text
from walker_mj.exceptions import ArgumentError
from walker_mj.walk.loop import check_steps
from walker_mj.walk.rules import WalkOptions


STEP_SECONDS = {"cpu": 3.5e-3, "cuda": 1e-3}
"""Wall time of one MJWarp physics step of a batch and the loop's work per world [s], by device kind: on the CPU
measured here (AMD EPYC, 2 cores, loaded: ``mjw.step`` 2.2-2.3 ms for 1 to 32 worlds, a 3-step walk 3 ms per
physics step); on a GPU a guess (no GPU was lent to measure it: kernel launches without CUDA graphs)."""


def check_work(settings, n_steps: int, options=None, nworld: int = 1) -> dict:
    """Refuse an MJWarp walk whose worst case (every step lasting ``t_max_step``) would run over
    :data:`~walker_mj.util.limits.MAX_MUJOCO_SECONDS`, in one line; returns the worst case's physics steps and seconds."""
    opt = options or WalkOptions()
    physics = n_steps * opt.t_max_step / settings.timestep
    per = STEP_SECONDS["cpu" if device().startswith("cpu") else "cuda"] * (1 + nworld / 256)
    seconds = physics * per
    if seconds > MAX_MUJOCO_SECONDS:
        raise ArgumentError(
            f"timestep {settings.timestep:g} s with {n_steps} step(s) asks for up to {physics:.3g} MJWarp physics "
            f"steps, about {duration_text(seconds)} on {device()} (limit {duration_text(MAX_MUJOCO_SECONDS)}): "
            "fewer steps or a larger timestep"
        )
    return {"physics_steps": physics, "seconds": seconds}


def settings_of(settings=None, torque_limit=None):
    """(MuJoCo settings, loop options) of an MJWarp walk (as the ``mujoco`` engine resolves a described robot's)."""
    st, opt = mujoco_settings(settings)
    changes = {} if torque_limit is None else {"torque_limit": float(torque_limit)}
    return st.replace(**changes), opt


def run_many(
    gait, steps, settings_list, *, gains=None, controller=None, options=None, controller_options=None, progress=None
):
    """Walk ``gait`` at each of ``settings_list`` (resolved :class:`MujocoSettings`), in MJWarp batches
    (``controller_options``: further arguments of the gait's controller, as the ``mujoco`` engine's)."""
    require()
    gait = as_robot_gait(gait)
    g = gains if gains is not None else gait.default_gains
    for st in settings_list:
        check_work(st, check_steps(steps), options, len(settings_list))

    def ctrl_of(st):
        return build_controller(gait, g, controller, st.torque_limit, **(controller_options or {}))

    runs = walk_settings(gait, settings_list, steps, ctrl_of, options, gait.reference(), progress)
    for r in runs:
        r.info.update(robot=gait.plant.name, gait=gait.name)
    return runs


def run(gait, steps, *, settings=None, gains, controller=None, torque_limit=None, progress=None):
    """The registry's runner (:mod:`walker_mj.engines`); ``progress`` is called once per walked step."""
    require()
    st, opt = settings_of(settings, torque_limit)
    (out,) = run_many(gait, steps, [st], gains=gains, controller=controller, options=opt, progress=progress)
    return out
