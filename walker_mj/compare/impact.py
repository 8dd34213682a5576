"""The impact: MuJoCo's soft-contact transient against the rigid impact map.

The robot is placed in the gait's pre-impact state (leg 0 in stance, its foot sphere
resting on the floor, the swing foot's sphere touching the floor) and MuJoCo is stepped
with the hip torques at zero (the ideal model's impact is passive: finite torques give
no impulse) through the contact transient.  Measured:

* the velocities after the transient, mapped to seed coordinates of the *new* stance
  leg (this is the relabelling), against ``ThreeLinkModel.impact``'s dq+;
* the impulse on the impacting foot (``mj_contactForce`` rotated to the world and
  integrated over the transient) against F2;
* the transient's duration, peak penetration, the impacting foot's slip (rolling-
  corrected contact point) and bounce (its outward velocity when the contact releases
  and its largest height above the floor afterwards), and the old stance foot's lift-off.

Causes of disagreement the functions separate (see :func:`impact_breakdown` and
``velocity_error_passive_ref``): gravity acting on the passive robot during the finite
transient (the weight m_tot g T is carried by the impacting foot and the joints fall
freely for T), the loaded old stance foot's contact (friction and normal force until it
lifts, unless released at first contact as in the walking loop), and the soft contact law
itself (a critically damped spring-damper releases the foot with ``e^-2 = 13.5 %`` of its
approach speed: a bounce; over-damping removes it).
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from walker_mj.model.three_link import ThreeLinkModel
from walker_mj.params import WalkerParams
from walker_mj.sim.mujoco_model import MujocoWalker
from walker_mj.sim.mujoco_settings import MujocoSettings, default_settings

def _walker(params: WalkerParams | None, settings: MujocoSettings | None) -> MujocoWalker:
    """A fresh scene walker with ``settings`` built in (default: the MJCF's)."""
    return MujocoWalker(params, scene=True, settings=settings)


@dataclasses.dataclass
class ImpactResult:
    """One impact in MuJoCo against the analytic impact map (all in seed coordinates).

    Attributes:
        dq_plus_ideal: Analytic post-impact rates, relabelled [rad/s].
        dq_plus_mujoco: MuJoCo's rates after the transient, new stance leg [rad/s].
        impulse_ideal: F2 (horizontal, vertical) [N s].
        impulse_mujoco: Integrated contact force on the impacting foot over the transient [N s].
        impulse_stance: Integrated contact force on the old stance foot over the transient [N s].
        momentum_change: MuJoCo's change of the robot's linear momentum over the transient [N s]
            (= impulse_mujoco + impulse_stance - m_tot g T e_z; the ideal value is F2).
        duration: First contact to the end of the transient [s].
        peak_penetration: Deepest penetration of the impacting foot [m].
        slip: Horizontal travel of the impacting foot's contact point over the transient [m].
        release_velocity: Upward velocity of the impacting foot's point when its contact force
            first drops to zero within the window (a bounce), 0 if it stays in contact [m/s].
        bounce_height: Largest height of the impacting foot's sphere above the floor within
            ``window`` after first contact [m].
        approach_velocity: Impacting foot point's velocity (vx, vz) at first contact [m/s].
        stance_liftoff: Time from first contact until the old stance foot leaves the floor [s]
            (nan if it never does within the window).
        old_foot_velocity_ideal / old_foot_velocity_mujoco: Old stance foot's velocity after the
            impact (ideal extended map) and after the transient [m/s].
        settings: The MuJoCo settings used.
        trace: Time series over the window (t, impacting-foot force, dq in new labels).
        dq_plus_passive: The ideal dq+ propagated over ``duration`` by the passive (zero-torque)
            pinned dynamics of the new stance leg [rad/s] (the finite-duration reference).
    """

    dq_plus_ideal: np.ndarray
    dq_plus_mujoco: np.ndarray
    impulse_ideal: np.ndarray
    impulse_mujoco: np.ndarray
    impulse_stance: np.ndarray
    momentum_change: np.ndarray
    duration: float
    peak_penetration: float
    slip: float
    release_velocity: float
    bounce_height: float
    approach_velocity: np.ndarray
    stance_liftoff: float
    old_foot_velocity_ideal: np.ndarray
    old_foot_velocity_mujoco: np.ndarray
    settings: MujocoSettings
    trace: dict
    dq_plus_passive: np.ndarray = dataclasses.field(default_factory=lambda: np.full(3, np.nan))
    effective: dict = dataclasses.field(default_factory=dict)

    @property
    def velocity_error(self) -> float:
        """|dq+_mujoco - dq+_ideal| / |dq+_ideal| (Euclidean norms)."""
        return float(np.linalg.norm(self.dq_plus_mujoco - self.dq_plus_ideal) / np.linalg.norm(self.dq_plus_ideal))

    @property
    def velocity_error_passive_ref(self) -> float:
        """Velocity error against the ideal impact followed by ``duration`` of passive (zero-torque)
        single support: what is left once gravity acting during the finite transient is accounted for."""
        return float(np.linalg.norm(self.dq_plus_mujoco - self.dq_plus_passive)
                     / np.linalg.norm(self.dq_plus_passive))

    @property
    def impulse_error(self) -> float:
        """|J_mujoco - F2| / |F2| for the impacting foot's integrated contact force."""
        return float(np.linalg.norm(self.impulse_mujoco - self.impulse_ideal) / np.linalg.norm(self.impulse_ideal))

    @property
    def momentum_error(self) -> float:
        """|dp_mujoco - F2| / |F2|: the impulse with the weight carried during the transient removed."""
        return float(np.linalg.norm(self.momentum_change - self.impulse_ideal) / np.linalg.norm(self.impulse_ideal))

    @property
    def restitution(self) -> float:
        """Release velocity over the approach speed normal to the floor (0: perfectly inelastic)."""
        return float(self.release_velocity / max(abs(self.approach_velocity[1]), 1e-12))

    def metrics(self) -> dict:
        """JSON-ready numbers."""
        out = {
            "dq_plus_ideal": self.dq_plus_ideal.tolist(), "dq_plus_mujoco": self.dq_plus_mujoco.tolist(),
            "velocity_error": self.velocity_error,
            "dq_plus_passive_ref": self.dq_plus_passive.tolist(),
            "velocity_error_passive_ref": self.velocity_error_passive_ref,
            "velocity_error_per_joint": (np.abs(self.dq_plus_mujoco - self.dq_plus_ideal)).tolist(),
            "impulse_ideal": self.impulse_ideal.tolist(), "impulse_mujoco": self.impulse_mujoco.tolist(),
            "impulse_error": self.impulse_error, "impulse_stance": self.impulse_stance.tolist(),
            "momentum_change": self.momentum_change.tolist(), "momentum_error": self.momentum_error,
            "duration": self.duration, "peak_penetration": self.peak_penetration, "slip": self.slip,
            "release_velocity": self.release_velocity, "restitution": self.restitution,
            "bounce_height": self.bounce_height, "approach_velocity": self.approach_velocity.tolist(),
            "stance_liftoff": self.stance_liftoff,
            "old_foot_velocity_ideal": self.old_foot_velocity_ideal.tolist(),
            "old_foot_velocity_mujoco": self.old_foot_velocity_mujoco.tolist(),
            "settings": self.settings.to_dict(), "effective": self.effective,
        }
        return out


def _foot_force(walker: MujocoWalker, d: mujoco.MjData, geom: int, buf: np.ndarray) -> np.ndarray:
    """World (x, z) contact force on ``geom`` from the floor, summed over its contacts [N]."""
    out = np.zeros(2)
    m = walker.model
    for i in range(d.ncon):
        c = d.contact[i]
        if c.geom[0] == geom or c.geom[1] == geom:
            mujoco.mj_contactForce(m, d, i, buf)
            fw = c.frame.reshape(3, 3).T @ buf[:3]  # contact frame rows: normal, tangents
            sign = 1.0 if c.geom[1] == geom else -1.0  # force acts on geom[1], from geom[0]
            out += sign * fw[[0, 2]]
    return out


def impact_transient(q_minus, dq_minus, params: WalkerParams | None = None,
                     settings: MujocoSettings | None = None, window: float = 0.02,
                     gravity: bool = True, stance_contact: bool = True, release_at_contact: bool = True,
                     settle_force: float = 1.0, lead: float = 0.0) -> ImpactResult:
    """Step MuJoCo through the touchdown from a pre-impact state and measure the transient.

    Args:
        q_minus, dq_minus: Pre-impact seed state (swing foot on the floor, q2 = -2 q1 for
            equal legs) [rad, rad/s].
        params: Physical parameters (plant and analytic model).
        settings: MuJoCo settings (default: the MJCF's).
        window: How long after the start to step [s] (bounce detection).
        gravity: Keep gravity on (False isolates the contact law: no weight during the transient).
        stance_contact: Keep the old stance foot's floor contact (False: only the impacting foot collides).
        release_at_contact: Switch the old stance foot's collision off at the impacting
            foot's first contact (redoing that substep), as the walking loop
            (``MujocoOptions.release_at_contact``) does: the ideal map's assumption that the
            old stance foot leaves without an impulse.  False keeps it until it lifts.
        settle_force: The transient ends when the impacting foot's contact force falls below
            this fraction of m_tot g after having exceeded it [-].
        lead: Start this long before the impact [s]: the state is moved back along the
            passive single-support motion (second-order Taylor step), so the swing foot
            starts about |v_z| lead above the floor.  A fraction of a timestep sets the
            phase of the first contact within MuJoCo's step (see :func:`phase_sensitivity`).

    Returns:
        An :class:`ImpactResult`.
    """
    p = params or WalkerParams()
    model = ThreeLinkModel(p)
    qm = np.asarray(q_minus, float)
    dqm = np.asarray(dq_minus, float)
    _, dq_plus, F2 = model.impact(qm, dqm)
    dqe_plus, _ = model.impact_extended(qm, dqm)
    w = _walker(p, settings)
    st = w.settings
    m, d = w.model, w.data
    q_start, dq_start = qm, dqm
    if lead > 0.0:
        ddq = model.accel(qm, dqm)
        q_start = qm - dqm * lead + 0.5 * ddq * lead ** 2
        dq_start = dqm - ddq * lead
    if not gravity:
        m.opt.gravity[:] = 0.0
    weight = p.m_total * p.g
    rho = w.foot_radius
    w.set_foot_collision(0, stance_contact)
    w.set_foot_collision(1, True)
    d.ctrl[:] = 0.0
    w.set_state(0, q_start, dq_start, foot=(0.0, rho * (1.0 - math.cos(q_start[0]))))
    dt = float(m.opt.timestep)
    geom_new, geom_old = w.foot_geom[1], w.foot_geom[0]
    buf = np.zeros(6)
    n = int(round(window / dt))
    t_first = t_end = None
    t_lift = math.nan
    J_new = np.zeros(2)
    J_old = np.zeros(2)
    peak_f = 0.0
    pen = 0.0
    release_v = 0.0
    bounce = 0.0
    x_contact0 = None
    approach = np.zeros(2)
    p0 = None
    dq_end = fv_old_end = None
    slip = 0.0
    released = False
    state_sig = mujoco.mjtState.mjSTATE_INTEGRATION
    state_buf = np.empty(mujoco.mj_stateSize(m, state_sig))
    trace_t, trace_f, trace_dq = [], [], []

    def momentum() -> np.ndarray:
        # total linear momentum (x, z): subtree of the root body (the whole robot)
        mujoco.mj_subtreeVel(m, d)
        return p.m_total * d.subtree_linvel[1][[0, 2]].copy()

    def contact_x() -> float:
        # rolling-corrected contact point of the new stance foot: centre x + rho * absolute leg angle
        return float(d.geom_xpos[geom_new, 0]) + rho * (float(d.qpos[2]) + float(d.qpos[4]))

    for k in range(n):
        before = (d.time, momentum(), w.seed_state(0)[3]) if t_first is None else None
        # swing-foot point velocity before this step (approach velocity if contact starts now)
        if t_first is None:
            approach = w.seed_state(1)[3].copy()
        if t_first is None and release_at_contact and stance_contact:
            mujoco.mj_getState(m, d, state_buf, state_sig)
        mujoco.mj_step(m, d)
        if t_first is None and release_at_contact and stance_contact and np.any(_foot_force(w, d, geom_new, buf)):
            mujoco.mj_setState(m, d, state_buf, state_sig)
            w.set_foot_collision(0, False)
            mujoco.mj_step(m, d)
        f_new = _foot_force(w, d, geom_new, buf)
        f_old = _foot_force(w, d, geom_old, buf)
        if t_first is None and np.any(f_new != 0.0):
            t_first, p0 = before[0], before[1]
            x_contact0 = contact_x()
        if t_first is not None and t_end is None:
            J_new += f_new * dt
            J_old += f_old * dt
            pen = min(pen, w.foot_bottom(1))
            peak_f = max(peak_f, f_new[1])
            if math.isnan(t_lift) and not np.any(f_old != 0.0) and w.foot_bottom(0) > 0.0:
                t_lift = d.time - t_first
            if peak_f > settle_force * weight and f_new[1] < settle_force * weight:
                t_end = d.time
                q_new, dq_end, _, fv_new = w.seed_state(1)
                fv_old_end = w.seed_state(0)[3].copy()
                slip = contact_x() - x_contact0
                p_end = momentum()
                dp = p_end - p0
        elif t_end is not None:
            if math.isnan(t_lift) and not np.any(f_old != 0.0) and w.foot_bottom(0) > 0.0:
                t_lift = d.time - t_first
        if t_first is not None and not released and f_new[1] == 0.0:
            # the contact let go of the foot: a bounce if it moves up
            released = True
            release_v = max(0.0, float(w.seed_state(1)[3][1]))
        if released:
            bounce = max(bounce, w.foot_bottom(1))
        trace_t.append(d.time)
        trace_f.append(f_new.copy())
        trace_dq.append(w.seed_state(1)[1].copy())
    if t_end is None:
        raise RuntimeError("impact transient did not end within the window (no contact or no release)")
    # finite-duration reference: ideal impact, then passive single support for the transient's length
    q_plus = model.impact(qm, dqm)[0]
    ref_model = model if gravity else ThreeLinkModel(p.replace(g=1e-12))  # same conditions as MuJoCo's
    dq_passive = _passive(ref_model, q_plus, dq_plus, t_end - t_first)
    # the weight carried during the transient: dp = J_new + J_old - m g T e_z
    return ImpactResult(dq_plus_passive=dq_passive,
        dq_plus_ideal=dq_plus, dq_plus_mujoco=np.asarray(dq_end), impulse_ideal=np.asarray(F2),
        impulse_mujoco=J_new, impulse_stance=J_old, momentum_change=dp, duration=t_end - t_first,
        peak_penetration=-pen, slip=float(slip), release_velocity=release_v, bounce_height=bounce,
        approach_velocity=approach, stance_liftoff=t_lift, old_foot_velocity_ideal=dqe_plus[3:].copy(),
        old_foot_velocity_mujoco=np.asarray(fv_old_end), settings=st, effective=w.effective,
        trace={"t": np.array(trace_t), "force": np.array(trace_f), "dq": np.array(trace_dq),
               "t_first": t_first, "t_end": t_end})


def _passive(model: ThreeLinkModel, q, dq, T: float, n: int = 50) -> np.ndarray:
    """Rates after ``T`` seconds of zero-torque single support (RK4, n steps) [rad/s]."""
    q, dq = np.asarray(q, float).copy(), np.asarray(dq, float).copy()
    h = T / n
    f = lambda a, b: (b, model.accel(a, b))  # noqa: E731
    for _ in range(n):
        k1 = f(q, dq)
        k2 = f(q + h / 2 * k1[0], dq + h / 2 * k1[1])
        k3 = f(q + h / 2 * k2[0], dq + h / 2 * k2[1])
        k4 = f(q + h * k3[0], dq + h * k3[1])
        q = q + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        dq = dq + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    return dq


def gait_impact(gait, settings: MujocoSettings | None = None, **kw) -> ImpactResult:
    """:func:`impact_transient` at a gait's pre-impact fixed point (plant = the gait's parameters)."""
    return impact_transient(gait.q_minus, gait.dq_minus, gait.params, settings, **kw)


def phase_sensitivity(gait, settings: MujocoSettings | None = None, n: int = 5) -> dict:
    """Spread of the impact measures over the phase of the first contact within a timestep.

    MuJoCo detects the contact at the end of a step, so the first contact happens with a
    penetration anywhere between 0 and |v_z| dt; starting ``lead = k dt / n`` earlier
    (k = 0 .. n-1) samples that phase.  This roughness is what makes MuJoCo's step map
    non-smooth below ~1e-3 (Poincare finite differences) and its steps jitter.

    Returns:
        dict with ``velocity_error`` and ``impulse_error`` (min, max) and ``duration`` (min, max) [s].
    """
    st = settings or default_settings()
    dt = st.timestep
    res = [gait_impact(gait, st, lead=k * dt / n) for k in range(n)]
    ve = [r.velocity_error for r in res]
    ie = [r.impulse_error for r in res]
    du = [r.duration for r in res]
    return {"velocity_error": [min(ve), max(ve)], "impulse_error": [min(ie), max(ie)],
            "duration": [min(du), max(du)], "n": n, "dq_plus_spread": float(np.max(np.ptp([r.dq_plus_mujoco for r in res], axis=0)))}


def impact_breakdown(gait, settings: MujocoSettings | None = None) -> dict:
    """Velocity and impulse errors with the non-ideal effects removed one at a time.

    Returns:
        dict: ``walking`` (as in the walking loop: old stance foot loaded, released at the
        first contact), ``old_foot_kept`` (the old stance foot keeps its contact until it
        lifts), ``no_stance_contact`` (only the impacting foot ever collides),
        ``contact_law_only`` (that, and no gravity: no weight during the transient) -- each
        with velocity_error, impulse_error, momentum_error, restitution, duration.
    """
    out = {}
    for name, kw in (("walking", {}), ("old_foot_kept", {"release_at_contact": False}),
                     ("no_stance_contact", {"stance_contact": False}),
                     ("contact_law_only", {"stance_contact": False, "gravity": False})):
        r = gait_impact(gait, settings, **kw)
        out[name] = {"velocity_error": r.velocity_error, "velocity_error_passive_ref": r.velocity_error_passive_ref,
                     "impulse_error": r.impulse_error,
                     "momentum_error": r.momentum_error, "restitution": r.restitution, "duration": r.duration}
    return out
