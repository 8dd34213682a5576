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

Causes of disagreement the functions separate (see :func:`gait_impact`'s keywords and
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

from walker_mj.exceptions import SimulationError
from walker_mj.model.three_link import ThreeLinkModel
from walker_mj.params import WalkerParams
from walker_mj.sim.contact import Feet, Rewinder, Touchdown, step_releasing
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
        duration: First contact to the end of the transient [s] (the impacting foot's normal
            velocity has vanished while it is on the floor: the walk's stance switch).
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
        settings: The MuJoCo settings used; effective: what MuJoCo used (``MujocoSettings.effective``).
        bounces: Times the impacting foot lost contact before the end of the impact.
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
    bounces: int = 0

    @property
    def velocity_error(self) -> float:
        """|dq+_mujoco - dq+_ideal| / |dq+_ideal| (Euclidean norms)."""
        return float(np.linalg.norm(self.dq_plus_mujoco - self.dq_plus_ideal) / np.linalg.norm(self.dq_plus_ideal))

    @property
    def velocity_error_passive_ref(self) -> float:
        """Velocity error against the ideal impact followed by ``duration`` of passive (zero-torque)
        single support: what is left once gravity acting during the finite transient is accounted for."""
        return float(np.linalg.norm(self.dq_plus_mujoco - self.dq_plus_passive) / np.linalg.norm(self.dq_plus_passive))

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
            "dq_plus_ideal": self.dq_plus_ideal.tolist(),
            "dq_plus_mujoco": self.dq_plus_mujoco.tolist(),
            "velocity_error": self.velocity_error,
            "dq_plus_passive_ref": self.dq_plus_passive.tolist(),
            "velocity_error_passive_ref": self.velocity_error_passive_ref,
            "velocity_error_per_joint": (np.abs(self.dq_plus_mujoco - self.dq_plus_ideal)).tolist(),
            "impulse_ideal": self.impulse_ideal.tolist(),
            "impulse_mujoco": self.impulse_mujoco.tolist(),
            "impulse_error": self.impulse_error,
            "impulse_stance": self.impulse_stance.tolist(),
            "momentum_change": self.momentum_change.tolist(),
            "momentum_error": self.momentum_error,
            "duration": self.duration,
            "peak_penetration": self.peak_penetration,
            "slip": self.slip,
            "release_velocity": self.release_velocity,
            "restitution": self.restitution,
            "bounce_height": self.bounce_height,
            "approach_velocity": self.approach_velocity.tolist(),
            "stance_liftoff": self.stance_liftoff,
            "bounces": self.bounces,
            "old_foot_velocity_ideal": self.old_foot_velocity_ideal.tolist(),
            "old_foot_velocity_mujoco": self.old_foot_velocity_mujoco.tolist(),
            "settings": self.settings.to_dict(),
            "effective": self.effective,
        }
        return out


def impact_transient(
    q_minus,
    dq_minus,
    params: WalkerParams | None = None,
    settings: MujocoSettings | None = None,
    window: float | None = None,
    gravity: bool = True,
    stance_contact: bool = True,
    release_at_contact: bool = True,
    end_fraction: float = 0.05,
    force_fraction: float = 0.02,
    lead: float = 0.0,
) -> ImpactResult:
    """Step MuJoCo through the touchdown from a pre-impact state and measure the transient.

    The contact code is the walk's (:mod:`walker_mj.sim.contact`): the first contact of the
    impacting foot, the release of the old stance foot and the end of the impact (the
    foot's normal velocity has vanished while it is on the floor) are decided exactly as
    in :func:`~walker_mj.sim.mujoco_sim.run_mujoco`.

    Args:
        q_minus, dq_minus: Pre-impact seed state (swing foot on the floor, q2 = -2 q1 for
            equal legs) [rad, rad/s].
        params: Physical parameters (plant and analytic model).
        settings: MuJoCo settings (default: the MJCF's).
        window: How long after the start to step [s] (bounce detection; default: 20 ms or five
            solref time constants times the damping ratio, whichever is longer).
        gravity: Keep gravity on (False isolates the contact law: no weight during the transient).
        stance_contact: Keep the old stance foot's floor contact (False: only the impacting foot collides).
        release_at_contact: Switch the old stance foot's collision off at the impacting
            foot's first contact (redoing that step), as the walking loop does: the ideal
            map's assumption that the old stance foot leaves without an impulse.  False
            keeps it (until the end of the window).
        end_fraction: The impact ends when the foot's normal velocity is below this
            fraction of its approach speed ([-], the walk's ``MujocoOptions.impact_end``)
            and its normal force below max(weight, ``force_fraction`` x its peak).
        lead: Start this long before the impact [s]: the state is moved back along the
            passive single-support motion (second-order Taylor step), so the swing foot
            starts about |v_z| lead above the floor.  A fraction of a timestep sets the
            phase of the first contact within MuJoCo's step (see :func:`phase_sensitivity`).

    Returns:
        An :class:`ImpactResult`.

    Raises:
        SimulationError: the state is not finite, the foot never reaches the floor within
            ``window``, MuJoCo diverges, or the impact does not end within the window.
    """
    p = params or WalkerParams()
    model = ThreeLinkModel(p)
    qm, dqm = np.asarray(q_minus, float), np.asarray(dq_minus, float)
    if not (np.all(np.isfinite(qm)) and np.all(np.isfinite(dqm))):
        raise SimulationError("impact transient: the pre-impact state is not finite")
    w = _walker(p, settings)
    q_start, dq_start = qm, dqm
    if lead > 0.0:
        ddq = model.accel(qm, dqm)
        q_start, dq_start = qm - dqm * lead + 0.5 * ddq * lead**2, dqm - ddq * lead
    if not gravity:
        w.model.opt.gravity[:] = 0.0
    w.set_foot_collision(0, stance_contact)
    w.set_foot_collision(1, True)
    w.data.ctrl[:] = 0.0
    w.set_resting_state(q_start, dq_start)
    if window is None:  # the contact's own time scale: a soft contact's impact lasts about its time constant
        tc = w.effective["contact"].get("timeconst")
        window = max(0.02, 5.0 * tc * max(1.0, w.effective["contact"].get("dampratio", 1.0))) if tc else 0.02
    tr = _Transient(w, p, window, release_at_contact and stance_contact, end_fraction, force_fraction)
    tr.run()
    return tr.result(model, qm, dqm, gravity)


class _Transient:
    """The stepping and bookkeeping of :func:`impact_transient` (old stance leg 0, impacting leg 1)."""

    def __init__(
        self, w: MujocoWalker, p: WalkerParams, window: float, release: bool, end_fraction: float, force_fraction: float
    ) -> None:
        self.w, self.p, self.m, self.d = w, p, w.model, w.data
        self.feet, self.rew = Feet(w), Rewinder(w.model, w.data)
        self.dt = float(w.model.opt.timestep)
        self.n = int(round(window / self.dt))
        self.release, self.end_fraction, self.force_fraction = release, end_fraction, force_fraction
        self.td: Touchdown | None = None
        self.J_old = np.zeros(2)
        self.t_lift = math.nan
        self.release_v = self.bounce = 0.0
        self.released = False
        self.end = None
        self.trace_t, self.trace_f, self.trace_dq = [], [], []

    def momentum(self) -> np.ndarray:
        """Total linear momentum (x, z) of the robot now [N s] (subtree of the root body).

        ``mj_forward`` first: after ``mj_step`` the derived quantities belong to the step's
        start, one step behind ``qvel``; it changes no state.
        """
        mujoco.mj_forward(self.m, self.d)
        mujoco.mj_subtreeVel(self.m, self.d)
        return self.p.m_total * self.d.subtree_linvel[1][[0, 2]].copy()

    def run(self) -> None:
        """Step through the window: find the first contact, follow the impact, then the bounce."""
        for _ in range(self.n):
            if self.td is None:
                self._before_contact()
            else:
                mujoco.mj_step(self.m, self.d)
                self._after_step()
            bad = self.d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0
            if bad or not np.all(np.isfinite(self.d.qvel)):
                raise SimulationError(
                    f"impact transient: MuJoCo diverged (bad accelerations) at t={self.d.time:.4f} s "
                    f"from the pre-impact state"
                )
            self.trace_t.append(float(self.d.time))
            self.trace_f.append(self.feet.force(1))
            self.trace_dq.append(self.w.seed_state(1)[1].copy())
        if self.td is None:
            vz = self.w.seed_state(1)[3][1]
            raise SimulationError(
                f"impact transient: the swing foot did not reach the floor within "
                f"{self.n * self.dt * 1e3:.0f} ms (its vertical velocity is {vz:+.3g} m/s)"
            )
        if self.end is None:
            raise SimulationError(f"impact transient: the impact did not end within {self.n * self.dt * 1e3:.0f} ms")

    def _before_contact(self) -> None:
        t0, p0 = float(self.d.time), self.momentum()
        self.approach = self.w.seed_state(1)[3].copy()
        pre = step_releasing(self.feet, self.rew, 1, 0, self.release)
        if pre is None:
            return
        self.p0, self.x0 = p0, self.feet.rolling_x(1)
        self.td = Touchdown(
            leg=1,
            t_first=t0,
            v_approach=float(self.approach[1]),
            end_fraction=self.end_fraction,
            settle_force=self.p.m_total * self.p.g,
            force_fraction=self.force_fraction,
            t_max=self.n * self.dt,
            impulse_window=math.inf,
        )
        self._after_step()

    def _after_step(self) -> None:
        feet, td, t = self.feet, self.td, float(self.d.time)
        ended = td.update(feet, self.dt)
        on_old = feet.touching(0)
        if self.end is None:
            self.J_old += feet.force(0) * self.dt
        if ended:
            self.end = {
                "t": t,
                "dq": self.w.seed_state(1)[1].copy(),
                "fv_old": self.w.seed_state(0)[3].copy(),
                "slip": feet.rolling_x(1) - self.x0,
                "dp": self.momentum() - self.p0,
                "impulse": td.impulse.copy(),
            }
        if math.isnan(self.t_lift) and not on_old and feet.bottom(0) > 0.0:
            self.t_lift = t - td.t_first
        if not self.released and not feet.touching(1):
            self.released = True  # the contact let go of the foot: a bounce if it moves up
            self.release_v = max(0.0, float(feet.normal_velocity(1)))
        if self.released:
            self.bounce = max(self.bounce, feet.bottom(1))

    def result(self, model: ThreeLinkModel, qm, dqm, gravity: bool) -> ImpactResult:
        """The measured transient against the ideal impact map."""
        _, dq_plus, F2 = model.impact(qm, dqm)
        dqe_plus, _ = model.impact_extended(qm, dqm)
        e, td = self.end, self.td
        ref_model = model if gravity else ThreeLinkModel(self.p.replace(g=1e-12))  # MuJoCo's conditions
        dq_passive = _passive(ref_model, model.impact(qm, dqm)[0], dq_plus, e["t"] - td.t_first)
        return ImpactResult(
            dq_plus_passive=dq_passive,
            dq_plus_ideal=dq_plus,
            dq_plus_mujoco=np.asarray(e["dq"]),
            impulse_ideal=np.asarray(F2),
            impulse_mujoco=e["impulse"],
            impulse_stance=self.J_old,
            momentum_change=e["dp"],
            duration=e["t"] - td.t_first,
            peak_penetration=td.peak_penetration,
            slip=float(e["slip"]),
            release_velocity=self.release_v,
            bounce_height=self.bounce,
            approach_velocity=self.approach,
            stance_liftoff=self.t_lift,
            old_foot_velocity_ideal=dqe_plus[3:].copy(),
            old_foot_velocity_mujoco=np.asarray(e["fv_old"]),
            settings=self.w.settings,
            effective=self.w.effective,
            bounces=td.bounces,
            trace={
                "t": np.array(self.trace_t),
                "force": np.array(self.trace_f),
                "dq": np.array(self.trace_dq),
                "t_first": td.t_first,
                "t_end": e["t"],
            },
        )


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
    return {
        "velocity_error": [min(ve), max(ve)],
        "impulse_error": [min(ie), max(ie)],
        "duration": [min(du), max(du)],
        "n": n,
        "dq_plus_spread": float(np.max(np.ptp([r.dq_plus_mujoco for r in res], axis=0))),
    }
