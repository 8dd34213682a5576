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

from walker_mj.compare.report_sections import measured
from walker_mj.compare.robot_impact import passive
from walker_mj.exceptions import SimulationError
from walker_mj.util.report import md_lines, pct

WINDOW = 0.02
"""How long the transient is stepped at most [s]."""

FINE_STEP = 2e-5
"""The refined plant time step of the report's third contact (the mapped one at 0.02 ms) [s]."""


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


def measure(gait, settings=None) -> dict:
    """``walker-mj compare``'s Drake section: each contact of :func:`contacts` (and the mapped one at
    :data:`FINE_STEP`), its settings and its isolated impact (``{"error": ...}`` where the transient did not end)."""
    c = contacts(gait, settings)
    return {
        k.label: {"contact": k.to_dict(), **measured(drake_impact, gait, k)}
        for k in (c["mapped"], refined(c["mapped"], FINE_STEP), c["defaults"])
    }


def section(drake: dict | None) -> list[str]:
    """The report's lines for :func:`measure` (nothing when Drake was not walked)."""
    if not drake:
        return []
    head = "contact|time step [ms]|approximation|K [N/m]|tau [ms]|dq+ error|vs passive ref|impulse error|"
    rows = [(head + "duration [ms]|peak pen. [mm]").split("|")]
    given = lambda v, scale, fmt: "Drake default" if v is None else f"{scale * v:{fmt}}"  # noqa: E731
    for label, m in drake.items():
        c = m["contact"]
        rows.append([label, f"{1e3 * c['time_step']:g}", c["approximation"], given(c["stiffness"], 1, ".3g")])
        rows[-1].append(given(c["relaxation_time"], 1e3, "g"))
        if "error" in m:
            rows[-1] += [m["error"], "", "", "", ""]
            continue
        rows[-1] += [pct(m[key]) for key in ("velocity_error", "velocity_error_passive_ref", "impulse_error")]
        rows[-1] += [f"{1e3 * m['duration']:.2f}", f"{1e3 * m['peak_penetration']:.3f}"]
    return [
        "",
        "## Drake's contacts and its isolated impact against the model's impact map",
        "",
        "Mapped: MuJoCo's solref as Drake's SAP point contact f = K (-phi - tau v)+ at the gait's pre-impact state "
        "(walker_mj.sim.drake_model); defaults: Drake's MultibodyPlantConfig(); the foot sphere and friction are the "
        "MJCF's in both.  The isolated impact: the pre-impact state, motors at zero, the old stance foot released at "
        "the first contact, until the impacting foot's normal force falls below the weight after its peak "
        "(walker_mj.compare.drake_impact); dq+ in the new stance leg's coordinates, 'vs passive ref' against the "
        "rigid dq+ carried on passively over the transient.",
        "",
        *md_lines(rows),
    ]
