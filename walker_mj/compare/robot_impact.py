"""The isolated impact of any described robot in MuJoCo against the rigid impact map of its model.

The robot (its generated MJCF under one map point's settings) is placed in the gait's pre-impact state, leg 0 in
stance on the floor, the swing foot's sphere at the floor, the motors at zero (the ideal impact is passive: finite
torques give no impulse), and MuJoCo is stepped through the touchdown with the walk's contact code
(:mod:`walker_mj.sim.contact`: the first contact, the release of the old stance foot at that contact, the end of
the impact when the foot's normal velocity has vanished).  Measured against
:meth:`~walker_mj.model.planar.PlanarModel.impact`: the rates after the transient in the new stance leg's
coordinates (``dq_plus_error``, ``dq1_plus_rel_error``), the impacting foot's impulse (``impulse_error`` against
the map's F2), duration, peak penetration, rebound (release velocity over the approach speed) and bounce height;
and the angular momentum about the point c of the floor below the impacting sphere at first contact, after over
before (``ratio_mujoco``; the rigid map's ``ratio_ideal`` is 1 up to rounding, its impulse acts at c), with what
gravity's moment alone gives over the impact's duration T, ``ratio_gravity = 1 - m g x_com T / L-``.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from scipy.integrate import solve_ivp

from walker_mj.exceptions import SimulationError
from walker_mj.sim.contact import Feet, Rewinder, step_releasing
from walker_mj.walk.plant import Touchdown
from walker_mj.sim.mujoco_robot import RobotWalker

WINDOW = 0.08
"""How long the transient is stepped at most [s] (first contact, impact and the rebound after it)."""


def _about(w: RobotWalker, root: int, c: np.ndarray, m_tot: float) -> float:
    """The robot's angular momentum about the floor point c [kg m^2/s], counter-clockwise seen from -y."""
    m, d = w.model, w.data
    mujoco.mj_forward(m, d)  # after mj_step the derived quantities are those of the step's start
    mujoco.mj_subtreeVel(m, d)
    lin = m_tot * d.subtree_linvel[root]
    return float(-(d.subtree_angmom[root] + np.cross(d.subtree_com[root] - c, lin))[1])


class _Transient:
    """The stepping of :func:`isolated_impact` (old stance leg 0, impacting leg 1)."""

    def __init__(self, w: RobotWalker, m_tot: float, g: float, window: float) -> None:
        self.w, self.m_tot, self.g = w, m_tot, g
        self.feet, self.rew = Feet(w), Rewinder(w.model, w.data)
        self.dt = float(w.model.opt.timestep)
        self.n = int(round(window / self.dt))
        self.root = int(w.model.body_rootid[w.leg_body[0]])
        self.td: Touchdown | None = None
        self.end: dict | None = None
        self.released, self.release_v, self.bounce = False, 0.0, 0.0

    def run(self) -> None:
        for _ in range(self.n):
            if self.td is None:
                self._before_contact()
            else:
                mujoco.mj_step(self.w.model, self.w.data)
                self._after_step()
            if not np.all(np.isfinite(self.w.data.qvel)):
                raise SimulationError(f"impact transient: MuJoCo diverged at t={self.w.data.time:.4f} s")
            if self.end is not None and self.released and self.feet.touching(1):
                break  # the rebound is over: the foot is back on the floor
        if self.td is None:
            raise SimulationError(f"impact transient: the swing foot did not reach the floor in {self.n * self.dt:g} s")
        if self.end is None:
            raise SimulationError(f"impact transient: the impact did not end within {self.n * self.dt:g} s")

    def _before_contact(self) -> None:
        t0, v0 = float(self.w.data.time), self.feet.normal_velocity(1)
        c = np.array([self.w.data.geom_xpos[self.w.foot_geom[1]][0], 0.0, 0.0])
        L0 = _about(self.w, self.root, c, self.m_tot)
        if step_releasing(self.feet, self.rew, 1, 0, True) is None:
            return
        self.c, self.L_minus, self.v_approach = c, L0, float(v0)
        self.td = Touchdown(
            leg=1,
            t_first=t0,
            v_approach=float(v0),
            settle_force=self.m_tot * self.g,
            t_max=self.n * self.dt,
            impulse_window=math.inf,
        )
        self._after_step()

    def _after_step(self) -> None:
        feet, td = self.feet, self.td
        if td.update(feet, self.dt):
            q, dq = self.w.seed_state(1)
            L = _about(self.w, self.root, self.c, self.m_tot)
            self.end = {"t": feet.time, "q": np.array(q), "dq": np.array(dq), "impulse": td.impulse.copy(), "L_plus": L}
        if self.end is not None and not self.released and not feet.touching(1):
            self.released = True  # the contact let go of the foot: a bounce if it moves up
            self.release_v = max(0.0, float(feet.normal_velocity(1)))
        if self.released:
            self.bounce = max(self.bounce, feet.bottom(1))


def transient(
    gait, settings, q_minus, dq_minus, window: float = WINDOW, lead: float = 0.0, contact_only: bool = False
) -> _Transient:
    """The stepped transient of the touchdown from the pre-impact state (``q_minus``, ``dq_minus``) of ``gait``'s
    robot at ``settings`` (its ``end``: the state after the impact, in the new stance leg's coordinates).  ``lead``
    [s]: start that long before the touchdown, the state moved back along the passive single-support motion (a
    second-order Taylor step), so that the first contact falls at another phase of MuJoCo's time step.
    ``contact_only``: the contact law alone, without gravity and without the old stance foot's contact."""
    model = gait.model()
    q, dq = np.asarray(q_minus, float), np.asarray(dq_minus, float)
    if lead > 0.0:
        ddq = model.accel(q, dq)
        q, dq = q - dq * lead + 0.5 * ddq * lead**2, dq - ddq * lead
    w = RobotWalker(gait.plant, settings)
    if contact_only:
        w.model.opt.gravity[:] = 0.0
    w.set_foot_collision(0, not contact_only)
    w.set_foot_collision(1, True)
    w.data.ctrl[:] = 0.0
    w.set_resting_state(q, dq)
    tr = _Transient(w, float(model.m_total), float(model.g), window)
    tr.run()
    return tr


def passive(model, q, dq, duration: float) -> np.ndarray:
    """The rates after ``duration`` [s] of zero-torque single support from (q, dq): what gravity does during a finite
    impact, which the rigid map leaves out."""
    n = q.size
    rhs = lambda _t, x: np.r_[x[n:], model.accel(x[:n], x[n:])]  # noqa: E731
    return solve_ivp(rhs, (0.0, duration), np.r_[q, dq], rtol=1e-10, atol=1e-12).y[n:, -1]


def isolated_impact(gait, settings, window: float = WINDOW, lead: float = 0.0, contact_only: bool = False) -> dict:
    """The isolated impact of ``gait`` (a :class:`~walker_mj.gait.robot_gait.RobotGait`) in MuJoCo at ``settings``
    (:class:`~walker_mj.sim.mujoco_settings.MujocoSettings`; ``lead``, ``contact_only``: :func:`transient`'s), against
    its model's impact map; the figures named in the module docstring, JSON-ready, with ``dq_plus_error_passive_ref``
    against the map's dq+ carried on passively for the transient's duration (:func:`passive`).

    Raises:
        SimulationError: the foot never reaches the floor, MuJoCo diverges or the impact does not end in ``window``.
    """
    model = gait.model()
    qm, dqm = np.asarray(gait.q_minus, float), np.asarray(gait.dq_minus, float)
    q_plus, dq_plus, F2 = model.impact(qm, dqm)
    L_ideal = float(model.angular_momentum(q_plus, dq_plus)) / float(
        model.angular_momentum(qm, dqm, about=model.swing_foot(qm))
    )
    tr = transient(gait, settings, qm, dqm, window, lead, contact_only)
    e, td = tr.end, tr.td
    dq, T = e["dq"], e["t"] - td.t_first
    F2, dq_p = np.asarray(F2, float), passive(model, q_plus, dq_plus, T)
    return {
        "dq_plus_error": float(np.linalg.norm(dq - dq_plus) / np.linalg.norm(dq_plus)),
        "dq_plus_error_passive_ref": float(np.linalg.norm(dq - dq_p) / np.linalg.norm(dq_p)),
        "dq1_plus_rel_error": float((dq[0] - dq_plus[0]) / abs(dq_plus[0])),
        "duration": float(T),
        "restitution": float(tr.release_v / max(abs(tr.v_approach), 1e-12)),
        "bounce_height": float(tr.bounce),
        "peak_penetration": float(td.peak_penetration),
        "bounces": int(td.bounces),
        "impulse_error": float(np.linalg.norm(e["impulse"] - F2) / np.linalg.norm(F2)),
        "L_minus": tr.L_minus,
        "ratio_ideal": L_ideal,
        "ratio_mujoco": e["L_plus"] / tr.L_minus,
        "ratio_gravity": 1.0 - float(model.m_total * model.g * model.com(q_plus)[0]) * T / tr.L_minus,
    }
