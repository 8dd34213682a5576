"""MuJoCo's stance-foot ground force over one single-support phase of any robot against the analytic one.

MuJoCo (the robot's generated MJCF at the report's settings) walks one stance phase from the gait's post-impact
state under the feedback-linearising HZD law (plain outputs; the swing foot's collision off).  At each control tick
the law's input u is computed, MuJoCo's motors set from it (the walk's own mapping,
:meth:`~walker_mj.walk.layout.PlanarLayout.motors`) and ``mj_forward`` gives the floor force on the stance foot for
exactly that state and input; the analytic force is :meth:`~walker_mj.model.planar.PlanarModel.stance_force` with
the single-support accelerations of the same state and input.  The phase ends when the swing foot, past the guard's
arming distance, reaches the floor.  The stance foot starts unloaded (its sphere just touching the floor): the soft
contact sinks to its static penetration and rings for a few time constants, so ``settle`` seconds are left out of
the ``*_settled`` figures.
"""

from __future__ import annotations

import mujoco
import numpy as np

from walker_mj.control import controller_for
from walker_mj.sim.contact import Feet
from walker_mj.sim.mujoco_robot import RobotWalker
from walker_mj.walk.records import ARM_DISTANCE

SETTLE = 0.03
"""Time left out of the settled figures [s] (the unloaded start's ringing)."""

MAX_TICKS = 5000
"""Control ticks at most (5 s at 1 kHz)."""


def samples(gait, gains, settings=None) -> dict[str, np.ndarray]:
    """t, s, MuJoCo's and the analytic stance force (N, 2) at each control tick of one stance phase."""
    w = RobotWalker(gait.plant, settings)
    feet, model = Feet(w), gait.model()
    ctrl = controller_for(gait, gains, correction_phase=None)
    w.set_foot_collision(0, True)
    w.set_foot_collision(1, False)
    w.set_resting_state(*gait.post_impact_state())
    out = {"t": [], "s": [], "f_mujoco": [], "f_analytic": []}
    for _ in range(MAX_TICKS):
        q, dq = w.seed_state(0)
        foot = model.swing_foot(q)
        if foot[0] >= ARM_DISTANCE and foot[1] <= 0.0:
            break
        u = ctrl.torque(q, dq)
        w.data.ctrl[:] = w.layout.motors(u, 0)
        mujoco.mj_forward(w.model, w.data)
        for key, value in zip(
            out, (w.data.time, ctrl.phase(q), feet.force(0), model.stance_force(q, dq, model.accel(q, dq, u)))
        ):
            out[key].append(np.asarray(value, float))
        mujoco.mj_step(w.model, w.data, w.substeps)
    return {k: np.array(v) for k, v in out.items()}


def stance_force(gait, gains, settings=None, settle: float = SETTLE) -> dict:
    """The comparison's figures (JSON-ready): relative RMS difference of both components over the RMS analytic
    normal force, from the start and after ``settle`` (``rel_rms``, ``rel_rms_settled``), the largest difference
    after it [N], both mean normal forces [N], the fraction of ticks where MuJoCo's foot carries nothing while the
    analytic force presses, the largest friction ratio |fx / fz| the phase needs (analytic) and the phase's
    duration [s]."""
    d = samples(gait, gains, settings)
    fm, fa, t = d["f_mujoco"], d["f_analytic"], d["t"]
    diff, late = fm - fa, t - t[0] >= settle
    scale = float(np.sqrt(np.mean(fa[:, 1] ** 2)))
    return {
        "ticks": int(t.size),
        "rel_rms": float(np.sqrt(np.mean(diff**2)) / scale),
        "rel_rms_settled": float(np.sqrt(np.mean(diff[late] ** 2)) / scale),
        "max_abs_settled": float(np.abs(diff[late]).max()),
        "mean_normal_mujoco": float(fm[:, 1].mean()),
        "mean_normal_analytic": float(fa[:, 1].mean()),
        "lost_contact_fraction": float(np.mean((fm[:, 1] <= 0.0) & (fa[:, 1] > 0.0))),
        "friction_needed": float(np.max(np.abs(fa[:, 0]) / np.maximum(fa[:, 1], 1e-9))),
        "duration": float(t[-1] - t[0]),
        "settle": settle,
    }


def section(grf: dict | None) -> list[str]:
    """The report's lines (nothing when not measured)."""
    if not grf:
        return []
    head = ["", "## The stance foot's ground force: MuJoCo against the analytic model", ""]
    if "error" in grf:
        return [*head, f"Not measured: {grf['error']}."]
    return [
        *head,
        f"One stance phase from the post-impact state, {grf['ticks']} control ticks ({1e3 * grf['duration']:.0f} ms), "
        "MuJoCo's floor force at each tick against PlanarModel.stance_force at the same state and input "
        "(walker_mj.compare.ground_force).",
        "",
        "| quantity | value |",
        "|---|---|",
        f"| RMS difference / RMS analytic normal force, from the start | {100 * grf['rel_rms']:.2f} % |",
        f"| the same after {1e3 * grf['settle']:.0f} ms (the unloaded start's ringing left out) | "
        f"{100 * grf['rel_rms_settled']:.2f} % |",
        f"| largest difference after it [N] | {grf['max_abs_settled']:.2f} |",
        f"| mean normal force: MuJoCo, analytic [N] | {grf['mean_normal_mujoco']:.2f}, "
        f"{grf['mean_normal_analytic']:.2f} |",
        f"| ticks with the foot unloaded in MuJoCo while the analytic force presses | "
        f"{100 * grf['lost_contact_fraction']:.2f} % |",
        f"| largest friction ratio the phase needs (analytic) | {grf['friction_needed']:.2f} |",
    ]
