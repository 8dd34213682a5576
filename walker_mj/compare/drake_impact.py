"""The isolated impact of any described robot in Drake against the rigid impact map of its model.

The experiment of :mod:`walker_mj.compare.robot_impact` in Drake (:class:`~walker_mj.sim.drake_model.DrakeWalker`
on the robot's generated MJCF): leg 0 stands with its sphere resting on the floor, the swing foot touches the floor,
the motors are at zero; at the swing foot's first contact force the old stance foot's contact is switched off (the
rigid map's assumption, as the walking loop does).  The impact ends when the impacting foot's normal force, having
exceeded the robot's weight, falls below it.  Measured against :meth:`~walker_mj.model.planar.PlanarModel.impact`:
the rates after it in the new stance leg's coordinates (``velocity_error``; ``velocity_error_passive_ref`` against
the map's dq+ carried on passively over the impact, :func:`walker_mj.compare.robot_impact.passive`), the impacting
foot's impulse (``impulse`` [N s]) against F2 (``impulse_ideal``, ``impulse_error``), the duration [s] and the peak
penetration [m].
"""

from __future__ import annotations

import dataclasses

import numpy as np

from walker_mj.compare.robot_impact import passive
from walker_mj.exceptions import SimulationError

WINDOW = 0.02
"""How long the transient is stepped at most [s]."""


def contacts(gait, settings=None) -> dict:
    """The Drake contacts compared: ``mapped`` (MuJoCo's solref at the gait's pre-impact state, as the ``drake``
    engine walks) and ``defaults`` (Drake's own), each with the MJCF's (or ``settings``') foot sphere and friction."""
    from walker_mj.sim.drake_model import DrakeContact  # Drake is the optional [drake] extra

    return {
        "mapped": DrakeContact.from_mujoco(None, gait.q_minus, settings=settings, robot=gait.plant),
        "defaults": DrakeContact.defaults(settings=settings, robot=gait.plant),
    }


def refined(contact, time_step: float):
    """``contact`` at another plant time step [s] (the same stiffness and time scale)."""
    return dataclasses.replace(contact, time_step=float(time_step), label=f"{contact.label}, dt={time_step:g}")


def drake_impact(gait, contact, window: float = WINDOW) -> dict:
    """The isolated impact of ``gait`` (a :class:`~walker_mj.gait.robot_gait.RobotGait`) in Drake at ``contact``
    (:func:`contacts`); the figures of the module docstring."""
    from walker_mj.sim.drake_model import DrakeWalker  # Drake is the optional [drake] extra

    model = gait.model()
    qm, dqm = np.asarray(gait.q_minus, float), np.asarray(gait.dq_minus, float)
    q_plus, dq_plus, F2 = model.impact(qm, dqm)
    w = DrakeWalker(contact=contact, robot=gait.plant)
    weight = float(model.m_total * model.g)
    w.set_foot_collision(0, True)
    w.set_foot_collision(1, True)
    w.set_torques(*np.zeros(w.layout.n_motors))
    w.set_resting_state(qm, dqm)
    t_first, impulse, peak, pen = None, np.zeros(2), 0.0, 0.0
    for _ in range(int(round(window / w.dt))):
        F = w.foot_forces()
        if t_first is None and F[1, 1] > 0.0:
            t_first = w.time
            w.set_foot_collision(0, False)
            F = w.foot_forces()
        w.step()
        if t_first is None:
            continue
        impulse += F[1] * w.dt
        peak, pen = max(peak, float(F[1, 1])), min(pen, w.foot_bottom(1))
        if peak > weight > F[1, 1]:
            dq = w.layout.state(w.qpos(), w.qvel(), 1)[1]
            T = w.time - t_first
            rel = lambda a, b: float(np.linalg.norm(a - b) / np.linalg.norm(b))  # noqa: E731
            return {
                "velocity_error": rel(dq, dq_plus),
                "velocity_error_passive_ref": rel(dq, passive(model, q_plus, dq_plus, T)),
                "impulse_error": rel(impulse, np.asarray(F2, float)),
                "impulse": impulse.tolist(),
                "impulse_ideal": np.asarray(F2, float).tolist(),
                "duration": T,
                "peak_penetration": -pen,
            }
    raise SimulationError(f"Drake impact transient: the impact did not end within {window:g} s")
