"""The compliant-contact reference engine's runner (``--engine compliant`` and ``compliant_discrete``).

The plant (:mod:`walker_mj.sim.compliant_plant`) takes its inputs from the MuJoCo walker the same
settings build (the robot's :class:`~walker_mj.sim.mujoco_robot.RobotWalker`), and walks in the one loop under the same loop
options, so a compliant walk and a MuJoCo walk of one gait and settings differ only in the engine.
"""

from __future__ import annotations

from walker_mj.control import build_controller
from walker_mj.exceptions import ArgumentError
from walker_mj.gait.robot_gait import as_robot_gait
from walker_mj.sim.compliant_plant import from_walker
from walker_mj.sim.mujoco_robot import RobotWalker
from walker_mj.sim.mujoco_sim import mujoco_settings
from walker_mj.walk.loop import walk
from walker_mj.util.limits import MAX_MUJOCO_SECONDS, check_steps, duration_text

EVAL_SECONDS = 2.5e-4
"""About the CPU time of one dynamics evaluation of the compliant plant [s] (numpy; AMD EPYC, loaded)."""


def check_work(plant, n_steps: int, t_max_step: float) -> None:
    """Refuse (one line, before any work) a walk whose worst case -- every step lasting ``t_max_step`` --
    would take longer than MuJoCo's limit (:data:`~walker_mj.util.limits.MAX_MUJOCO_SECONDS`)."""
    evals = check_steps(n_steps) * t_max_step / plant.dt * (1 if plant.euler else 4 * plant.fine_steps)
    seconds = evals * EVAL_SECONDS
    if seconds > MAX_MUJOCO_SECONDS:
        raise ArgumentError(
            f"the compliant engine at timestep {plant.dt:g} s with {n_steps} step(s) asks for up to {evals:.3g} "
            f"dynamics evaluations (each step may last {t_max_step:g} s), about {duration_text(seconds)}: more "
            f"than the {duration_text(MAX_MUJOCO_SECONDS)} one walk may take; use fewer steps or the discretised mode"
        )


def run(gait, steps, *, settings=None, gains, controller=None, torque_limit=None, progress=None, discrete=False):
    """Walk ``gait`` ``steps`` steps in the compliant engine under MuJoCo ``settings`` (the registry's runner): the
    plant built from the robot's generated MJCF compiled under those settings (any gait on the generic stack,
    :func:`~walker_mj.gait.robot_gait.as_robot_gait`)."""
    gait = as_robot_gait(gait)
    st, opt = mujoco_settings(settings)
    st = st.replace(**({} if torque_limit is None else {"torque_limit": float(torque_limit)}))
    ctrl = build_controller(gait, gains, controller, st.torque_limit)
    plant = from_walker(RobotWalker(gait.plant, st), discrete)
    check_work(plant, steps, opt.t_max_step)
    q0, dq0 = gait.post_impact_state()
    out = walk(plant, ctrl, q0, dq0, steps, opt, progress=progress, reference=gait.reference())
    out.info.update(robot=gait.plant.name, gait=gait.name)
    return out
