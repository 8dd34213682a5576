"""Any described robot's analytic model against MuJoCo without contact: free accelerations and energy.

Through the exact coordinate change of :mod:`walker_mj.model.floating` (qvel = J dqe, the extended coordinates
qe = (q, x_st, z_st) with the stance leg's end free):

* MuJoCo's free accelerations (constraints disabled: contacts and joint limits; random motor commands) must satisfy
  ``qacc = J ddqe + dJ/dt dqe`` with ``ddqe = De^-1 (J^T qfrc_actuator - He)``: the model's extended dynamics under
  the generalised force MuJoCo's motors apply;
* MuJoCo's energy (``mjENBL_ENERGY``, ``data.energy = (potential, kinetic)``) at a state whose stance end is at rest
  must equal the model's ``energy(q, dq)`` (ground at height zero under the stance end) plus ``m_tot g z_st``.

Both residuals are relative to the quantity's scale (max |a - b| / max(1, max |b|)), both legs taking the stance
role, as in :mod:`walker_mj.compare.dynamics`.
"""

from __future__ import annotations

import mujoco
import numpy as np
from scipy.integrate import solve_ivp

from walker_mj.compare.dynamics import scaled_rel
from walker_mj.model.planar import PlanarModel
from walker_mj.robot.description import RobotDescription
from walker_mj.model.floating import floating_bias, floating_jacobian, floating_qpos, floating_qvel
from walker_mj.robot.mjcf import robot_xml
from walker_mj.sim.mujoco_settings import MujocoSettings
from walker_mj.walk.layout import PlanarLayout

COMMAND = 20.0
"""Scale of the random motor commands of the free-acceleration check [MuJoCo ctrl units, N m at unit gear]."""


def _loaded(robot: RobotDescription) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The generated MJCF with every constraint off (contacts, and the joint limits a random state may pass) and the
    energy computed."""
    m = mujoco.MjModel.from_xml_string(robot_xml(robot, MujocoSettings.from_mjcf()))
    m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
    m.opt.enableflags |= int(mujoco.mjtEnableBit.mjENBL_ENERGY)
    return m, mujoco.MjData(m)


def free_residuals(robot: RobotDescription, states, model: PlanarModel | None = None, seed: int = 3) -> dict:
    """Largest free-acceleration and energy residuals of MuJoCo (the MJCF of ``robot``) against ``model`` over
    ``states`` (:func:`walker_mj.compare.dynamics.model_states`), each with both legs as stance."""
    model = PlanarModel(robot) if model is None else model
    m, d = _loaded(robot)
    rng = np.random.default_rng(seed)
    out = {"free_acceleration": 0.0, "energy": 0.0}
    for q, dq, base, vb in states:
        for stance in (0, 1):
            d.qpos[:] = floating_qpos(model, q, base, stance)
            d.qvel[:] = floating_qvel(model, q, dq, vb, stance)
            d.ctrl[:] = COMMAND * rng.uniform(-1.0, 1.0, m.nu)
            mujoco.mj_forward(m, d)
            J = floating_jacobian(model, q, stance)
            dqe_rate = np.linalg.solve(model.De(q), J.T @ d.qfrc_actuator - model.He(q, dq))
            acceleration = scaled_rel(d.qacc, J @ dqe_rate + floating_bias(model, q, dq))
            out["free_acceleration"] = max(out["free_acceleration"], acceleration)
            d.qvel[:] = floating_qvel(model, q, dq, (0.0, 0.0), stance)  # the stance end at rest
            mujoco.mj_forward(m, d)
            expected = float(model.energy(q, dq)) + float(model.m_total * model.g * base[1])
            out["energy"] = max(out["energy"], scaled_rel(d.energy[0] + d.energy[1], expected))
    return out


def free_swing(robot: RobotDescription, q0, dq0, duration=0.5, timestep=1e-4, integrator="rk4") -> dict:
    """A passive free swing (no contact, no torque) of ``robot`` thrown from (``q0``, ``dq0``), its stance end at
    (0, 0.5) m moving at (0.3, 1.5) m/s, in MuJoCo (``integrator`` at ``timestep`` [s]) and in the model's extended
    dynamics (DOP853, rtol 1e-12): MuJoCo's energy drift relative to its start (``energy_drift_rel``) and its largest
    distance from the model's trajectory in the extended positions (``state_error`` [m, rad])."""
    model = PlanarModel(robot)
    m, d = _loaded(robot)
    m.opt.timestep, m.opt.integrator = timestep, getattr(mujoco.mjtIntegrator, f"mjINT_{integrator.upper()}")
    x0 = np.r_[q0, 0.0, 0.5, dq0, 0.3, 1.5].astype(float)
    n = model.n
    d.qpos[:] = floating_qpos(model, x0[:n], x0[n : n + 2], 0)
    d.qvel[:] = floating_qvel(model, x0[:n], x0[n + 2 : 2 * n + 2], x0[2 * n + 2 :], 0)
    layout, steps = PlanarLayout(model, 0.0), int(round(duration / timestep))
    energy, states = [], []
    for k in range(steps + 1):
        if k:
            mujoco.mj_step(m, d)
        mujoco.mj_forward(m, d)  # the energy of the new state (mj_step reports the old one's)
        energy.append(float(d.energy[0] + d.energy[1]))
        q, _ = layout.state(d.qpos, d.qvel, 0)  # MuJoCo's extended positions (q, base), leg 0 in stance
        states.append(np.r_[q, np.r_[d.qpos[0], d.qpos[1] + model.robot.leg_length] - model.hip(q)])

    def rhs(_t, x):
        q, dqe = x[:n], x[n + 2 :]
        return np.r_[dqe, np.linalg.solve(model.De(q), -model.He(q, dqe[:n]))]

    t = np.arange(steps + 1) * timestep
    ref = solve_ivp(rhs, (0.0, t[-1]), x0, method="DOP853", rtol=1e-12, atol=1e-12, t_eval=t).y.T
    energy = np.array(energy)
    return {
        "energy_drift_rel": float(np.abs(energy - energy[0]).max() / abs(energy[0])),
        "state_error": float(np.abs(np.array(states) - ref[:, : n + 2]).max()),
    }
