"""A sketch: a described planar biped in MuJoCo (its generated ``models/NAME/scene.xml``) under the HZD controller.

Not the project's walking loop (``walker_mj.walk``, three-link only today): a minimal contact loop
for the one-loop redesign (issue 21) to absorb.  Each control period (the model's ``control_dt``)
the MuJoCo state is mapped to the pinned model's (q, dq) with the current stance leg
(:func:`model_state`, the inverse of :mod:`walker_mj.robot.floating` in the angles), the
controller's motor torques are applied (zero-order hold), and a step ends at the swing foot's first
contact past mid-step (the state recorded is the one before that contact's first force); the stance label then swaps.  Status ``ok`` only for
``steps`` steps each with the phase advancing and the hip above ``min_hip_height``.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import mujoco
import numpy as np

from walker_mj.gait.planar_hzd import PlanarHZD
from walker_mj.robot.floating import _leg_rows, floating_qpos, floating_qvel


@dataclasses.dataclass
class MujocoPlanarWalk:
    """Per step: the period and the pre-touchdown (q, dq) of the pinned model; the status."""

    status: str
    periods: list[float] = dataclasses.field(default_factory=list)
    q_minus: list[np.ndarray] = dataclasses.field(default_factory=list)
    dq_minus: list[np.ndarray] = dataclasses.field(default_factory=list)


def model_state(hzd: PlanarHZD, qpos: np.ndarray, qvel: np.ndarray, stance: int) -> tuple[np.ndarray, np.ndarray]:
    """The pinned model's (q, dq) from the floating coordinates, ``stance`` the leg on the ground."""
    m = hzd.model
    A = np.vstack([m.W[m.tree.torso], m.T])  # (torso angle, motor angles) = A q + offset
    rows = _leg_rows(m, stance)
    psi = np.empty(m.n - 1)
    dpsi = np.empty(m.n - 1)
    psi[rows], dpsi[rows] = qpos[3:], qvel[3:]  # leg-0-first -> stance-first (the map is a swap)
    q = np.linalg.solve(A, np.r_[qpos[2] + np.pi, psi - m.motor_offset])
    dq = np.linalg.solve(A, np.r_[qvel[2], dpsi])
    return q, dq


def _touches(data: mujoco.MjData, geom: int) -> bool:
    """Whether the geom is in contact (MuJoCo's contact list: distance <= margin = 0)."""
    return any(geom in (c.geom1, c.geom2) for c in data.contact[: data.ncon])


def walk_mujoco(hzd: PlanarHZD, scene: Path, q0: np.ndarray, dq0: np.ndarray, steps: int, kp: float = 400.0,
                kd: float = 40.0, max_step_time: float = 2.0, min_hip_height: float = 0.4) -> MujocoPlanarWalk:
    """Walk ``steps`` steps in MuJoCo from the pinned state (q0, dq0), leg 0 on the ground at x = 0."""
    if not isinstance(steps, int) or steps < 1:
        raise ValueError(f"steps must be a positive integer, got {steps!r}")
    m = hzd.model
    mj = mujoco.MjModel.from_xml_path(str(scene))
    data = mujoco.MjData(mj)
    data.qpos[:] = floating_qpos(m, q0, stance=0)
    data.qvel[:] = floating_qvel(m, q0, dq0, stance=0)
    mujoco.mj_forward(mj, data)
    dt = mj.opt.timestep
    cid = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_NUMERIC, "control_dt")
    hold = max(1, round(float(mj.numeric_data[mj.numeric_adr[cid]]) / dt)) if cid >= 0 else 1
    feet = [mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_GEOM, f"foot_{k}") for k in (0, 1)]
    walk, stance, t_start = MujocoPlanarWalk(status="ok"), 0, 0.0
    for i in range(int(steps * max_step_time / dt) + 1):
        mujoco.mj_step1(mj, data)  # collisions at the current state, before this step's forces act
        q, dq = model_state(hzd, data.qpos, data.qvel, stance)
        s = float(hzd.phase(q))
        if s > 0.5 and _touches(data, feet[1 - stance]):
            walk.periods.append(data.time - t_start)
            walk.q_minus.append(q)
            walk.dq_minus.append(dq)
            if len(walk.periods) == steps:
                return walk
            stance, t_start = 1 - stance, data.time
            q, dq = model_state(hzd, data.qpos, data.qvel, stance)
        if data.time - t_start > max_step_time or data.qpos[1] + m.robot.leg_length < min_hip_height:
            walk.status = "fell" if data.qpos[1] + m.robot.leg_length < min_hip_height else "no touchdown"
            return walk
        if i % hold == 0:
            tau = hzd.motor_torque(hzd.closed_loop(q, dq, kp, kd)[0])
            data.ctrl[:] = tau[_leg_rows(m, stance)]
        mujoco.mj_step2(mj, data)
    walk.status = "no touchdown"
    return walk
