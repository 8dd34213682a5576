"""The compliant-contact reference engine's runner (``--engine compliant`` and ``compliant_discrete``).

The plant (:mod:`walker_mj.sim.compliant_plant`) takes its inputs from the MuJoCo walker the same
settings build (:func:`walker_mj.sim.mujoco_sim.mujoco_setup`, or a described robot's
:class:`~walker_mj.sim.mujoco_robot.RobotWalker`), and walks in the one loop under the same loop
options, so a compliant walk and a MuJoCo walk of one gait and settings differ only in the engine.
"""

from __future__ import annotations

from walker_mj.control import build_controller
from walker_mj.sim.compliant_plant import from_walker
from walker_mj.sim.mujoco_robot import RobotWalker
from walker_mj.sim.mujoco_sim import mujoco_settings, mujoco_setup
from walker_mj.walk.loop import walk
from walker_mj.walk.rules import OrbitReference


def run(gait, steps, *, settings=None, gains, controller=None, torque_limit=None, progress=None, discrete=False):
    """Walk ``gait`` ``steps`` steps in the compliant engine under MuJoCo ``settings`` (the registry's runner)."""
    from walker_mj.engines import described

    if described(gait):
        st, opt = mujoco_settings(settings)
        st = st.replace(**({} if torque_limit is None else {"torque_limit": float(torque_limit)}))
        walker = RobotWalker(gait.plant, st)
        ctrl = build_controller(gait, gains, controller, st.torque_limit)
        reference = gait.reference()
    else:
        walker, opt, ctrl = mujoco_setup(gait, settings, gains=gains, controller=controller, torque_limit=torque_limit)
        reference = OrbitReference.from_gait(gait)
    plant = from_walker(walker, discrete)
    q0, dq0 = gait.post_impact_state()
    out = walk(plant, ctrl, q0, dq0, steps, opt, progress=progress, reference=reference)
    if described(gait):
        out.info.update(robot=gait.plant.name, gait=gait.name)
    return out
