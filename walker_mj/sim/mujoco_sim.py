"""Controller in the loop: the analytic HZD controller walking the MJCF walker in MuJoCo.

Loop (one iteration per control period, a whole number of physics steps):

1. read MuJoCo's (qpos, qvel), map them to seed coordinates for the current
   stance leg (:mod:`walker_mj.sim.mujoco_model`);
2. checks: falls, a missing impact, arming of the swing foot's floor collision (the
   mid-stance pass assumption of ``models/README.md``), scuffs;
3. compute u = (u2, u3) with the controller's scalar law (``controller.scalar()``; for
   the HZD controller :class:`~walker_mj.control.hzd_fast.FastHZD`, equal to
   :meth:`HZDController.torque` to rounding), map u to the two hip motor torques and hold
   them over the period;
4. physics: ``mj_step(m, d, nsub)``; near a touchdown (armed swing foot within
   ``fine_zone`` of the floor) and through the impact the steps are taken one by one with
   the contact code of :mod:`walker_mj.sim.contact`.

The stance switch follows the contact itself: at the first contact of the armed swing foot
the old stance foot is released (its collision off, the contact step redone without it) and
a :class:`~walker_mj.sim.contact.Touchdown` follows the impact; the switch happens when the
new foot's normal velocity has vanished while it is on the floor, and
``controller.on_impact(q+, dq+)`` is called with the new stance leg's state.  Between the
first contact and the switch the torque is ``impact_torque``: ``"zero"`` (passive, as the
ideal impact where finite torques give no impulse), ``"hold"`` or ``"old"`` (the old stance
law).

Per step the records hold, besides the ideal engine's fields, the impact's duration and
bounces, the time the stance foot spent off the floor, the true slip of its rolling contact
point and the peak motor torque.  Given a reference (the gait's ideal fixed point) a walk
that completes but settles elsewhere is ``other_orbit``, never ``ok``.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from walker_mj.control.gains import DEFAULT_GAINS
from walker_mj.control.hzd import HZDController
from walker_mj.control.hzd_fast import FastHZD  # noqa: F401  (re-export: it lives in control/)
from walker_mj.exceptions import SimulationError
from walker_mj.model.three_link import ThreeLinkModel
from walker_mj.params import WalkerParams
from walker_mj.sim.contact import (
    Feet,
    Rewinder,
    Touchdown,
    foot_normal_velocity,
    guard_passed,
    may_arm,
    scuff_depth,
    step_releasing,
)
from walker_mj.sim.mujoco_model import MujocoWalker, seed_from_state, step_length
from walker_mj.sim.mujoco_settings import MujocoSettings, default_settings
from walker_mj.sim.records import RunResult, StepRecord
from walker_mj.util.limits import check_mujoco_work

IMPACT_TORQUES = ("zero", "hold", "old")


def _real(v) -> bool:
    return not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)


def check_options(opt, positive=(), nonneg=(), positive_or_none=()) -> None:
    """Raise :class:`SimulationError` naming the first field of ``opt`` that is not a finite number
    > 0 (``positive``), >= 0 (``nonneg``), or > 0 or None (``positive_or_none``)."""
    for name in positive:
        v = getattr(opt, name)
        if not (_real(v) and v > 0):
            raise SimulationError(f"option '{name}' must be positive, got {v!r}")
    for name in nonneg:
        v = getattr(opt, name)
        if not (_real(v) and v >= 0):
            raise SimulationError(f"option '{name}' must be >= 0, got {v!r}")
    for name in positive_or_none:
        v = getattr(opt, name)
        if v is not None and not (_real(v) and v > 0):
            raise SimulationError(f"option '{name}' must be positive or None, got {v!r}")


@dataclasses.dataclass
class MujocoOptions:
    """Settings of the controller-in-the-loop (the MuJoCo side is :class:`MujocoSettings`).

    Attributes:
        impact_end: The impact ends once the new foot's normal velocity is below this
            fraction of its approach speed while it is on the floor [-].
        impact_max: Longest impact [s]; the switch happens then anyway (recorded).  A loss of
            the new stance foot's contact within this time after the switch is a bounce.
        impact_torque: Torque between first contact and the switch: "zero", "hold" or "old".
        release_at_contact: Switch the old stance foot's floor collision off at the swing
            foot's first contact (the ideal impact's assumption: it leaves without an
            impulse); False keeps it until the stance switch.
        t_max_step: Longest step before the run stops with ``no_impact`` [s].
        fall_height: The run ``fell`` when the hip is below this fraction of r.
        torso_limit: The run ``fell`` when |torso angle from upright| exceeds this [rad].
        scuff_depth: The run is ``scuffed`` when the unarmed swing foot's lowest point is
            more than this below the stance foot's own (the floor as the loaded stance
            foot has pressed it, so a soft floor's sinking is not a scuff) [m] (None: off).
        fine_zone: Armed swing foot height below which physics steps are taken one by one [m].
        impulse_window: Time from first contact over which the touchdown foot's contact
            force is integrated into the recorded impulse [s].
        orbit_tail: Steps at the end of the walk that decide ``ok`` vs ``other_orbit``.
        orbit_spread: Largest per-step period spread (max - min) / mean over the tail [-].
        orbit_period: Largest |period / ideal period - 1| of the tail's mean [-].
        orbit_dq1: Largest |dq1- / ideal dq1- - 1| of the tail's mean [-].
        record_traj: Keep the sampled trajectory (one sample per control period, at the
            start of the period): the ideal engine's keys ``t, q, dq, u, stance, foot_x, s``
            plus ``foot_z`` (stance foot point height [m]) and ``qpos`` (N, 5).
    """

    impact_end: float = 0.05
    impact_max: float = 0.05
    impact_torque: str = "zero"
    release_at_contact: bool = True
    t_max_step: float = 2.0
    fall_height: float = 0.5
    torso_limit: float = 0.5 * math.pi
    scuff_depth: float | None = 5e-3
    fine_zone: float = 0.02
    impulse_window: float = 0.01
    orbit_tail: int = 10
    orbit_spread: float = 0.005
    orbit_period: float = 0.01
    orbit_dq1: float = 0.02
    record_traj: bool = True

    def validate(self) -> None:
        """Raise :class:`SimulationError` naming the first bad field."""
        check_options(self, positive=("impact_end", "impact_max", "t_max_step", "fall_height", "torso_limit",
                                      "fine_zone", "orbit_spread", "orbit_period", "orbit_dq1"),
                      nonneg=("impulse_window",), positive_or_none=("scuff_depth",))
        if isinstance(self.orbit_tail, bool) or not isinstance(self.orbit_tail, int) or self.orbit_tail < 1:
            raise SimulationError(f"option 'orbit_tail' must be a positive integer, got {self.orbit_tail!r}")
        if self.impact_torque not in IMPACT_TORQUES:
            raise SimulationError(f"option 'impact_torque' must be one of {', '.join(IMPACT_TORQUES)}, "
                                  f"got {self.impact_torque!r}")


@dataclasses.dataclass(frozen=True)
class OrbitReference:
    """The designed orbit a walk is checked against: the ideal fixed point's period [s] and dq1- [rad/s]."""

    period: float
    dq1_minus: float

    @classmethod
    def from_gait(cls, gait) -> OrbitReference | None:
        """The gait's own fixed point (None when the gait file carries no period)."""
        T = gait.metrics.get("step_period") if isinstance(gait.metrics, dict) else None
        if T is None or not math.isfinite(float(T)) or T <= 0:
            return None
        return cls(period=float(T), dq1_minus=float(gait.dq_minus[0]))


def classify_orbit(steps: list, reference: OrbitReference | None, opt: MujocoOptions) -> dict:
    """Whether the last steps are the designed orbit (JSON-ready; ``on_orbit`` None without a reference).

    Decided over the last ``min(orbit_tail, n // 2)`` steps (at least 1): the per-step
    period spread, and the tail's mean period and dq1- against the reference.
    """
    n = len(steps)
    if not n:
        return {"on_orbit": None, "reason": "no steps"}
    tail = steps[-max(1, min(opt.orbit_tail, n // 2)):]
    T = np.array([s.period for s in tail])
    dq1 = np.array([s.dq1_minus for s in tail])
    out = {"tail": len(tail), "period": float(T.mean()), "dq1_minus": float(dq1.mean()),
           "period_spread": float((T.max() - T.min()) / T.mean())}
    if reference is None:
        return out | {"on_orbit": None, "reason": "no reference orbit given"}
    out["period_rel_error"] = float(T.mean() / reference.period - 1.0)
    out["dq1_minus_rel_error"] = float((dq1.mean() - reference.dq1_minus) / abs(reference.dq1_minus))  # as the report
    why = []
    if out["period_spread"] > opt.orbit_spread:
        why.append(f"per-step period spread {100 * out['period_spread']:.2f} % > {100 * opt.orbit_spread:g} %")
    if abs(out["period_rel_error"]) > opt.orbit_period:
        why.append(f"period {100 * out['period_rel_error']:+.2f} % from the ideal (limit {100 * opt.orbit_period:g} %)")
    if abs(out["dq1_minus_rel_error"]) > opt.orbit_dq1:
        why.append(f"dq1- {100 * out['dq1_minus_rel_error']:+.2f} % from the ideal (limit {100 * opt.orbit_dq1:g} %)")
    return out | {"on_orbit": not why, "reason": "; ".join(why)}


def _warnings(d: mujoco.MjData) -> list[str]:
    """Names of the MuJoCo warnings raised so far."""
    out = []
    for i in range(int(mujoco.mjtWarning.mjNWARNING)):
        if d.warning[i].number > 0:
            out.append(mujoco.mjtWarning(i).name)
    return out


def check_work(settings: MujocoSettings, n_steps: int, options: MujocoOptions | None = None) -> dict:
    """Refuse a walk of ``n_steps`` under ``settings`` whose worst case (every step lasting
    ``t_max_step``) cannot finish in a sane time; returns that worst case's work
    (:func:`walker_mj.util.limits.check_mujoco_work`, which raises the ArgumentError)."""
    opt = options or MujocoOptions()
    return check_mujoco_work(n_steps, opt.t_max_step, settings.timestep, settings.integrator)


_RESET_WARNINGS = ("mjWARN_BADQACC", "mjWARN_BADQVEL", "mjWARN_BADQPOS")
"""The warnings MuJoCo raises when it resets the data (the state became non-finite or huge)."""


def _was_reset(d: mujoco.MjData) -> bool:
    """Whether MuJoCo has reset the data (a reset at the walk's first period leaves the time at 0, so the
    clock alone cannot tell)."""
    return any(d.warning[int(getattr(mujoco.mjtWarning, w))].number > 0 for w in _RESET_WARNINGS)


def run_mujoco(walker: MujocoWalker, controller: HZDController, q0, dq0, n_steps: int,
               options: MujocoOptions | None = None, progress=None, hook=None, measure=None,
               reference: OrbitReference | None = None) -> RunResult:
    """Walk ``n_steps`` steps of the MJCF walker under ``controller``, from seed state (q0, dq0).

    Args:
        walker: The MuJoCo model and data (its data is reset and overwritten); its
            ``settings`` give the timestep and the control period.
        controller: HZD controller on an analytic model (may differ from the plant);
            ``controller.on_impact(q+, dq+)`` is called at every stance switch.
        q0, dq0: Initial seed state with leg 0 in stance [rad, rad/s], normally a
            post-impact state; the stance foot starts at x = 0, resting on the floor.
        n_steps: Number of touchdowns to walk.
        options: Loop settings (:class:`MujocoOptions`).
        progress: Optional callable(str), called once per step.
        hook: Optional callable(walker, n_steps_done, s), called once per control period
            before the torque is computed (e.g. to apply a push through
            ``walker.data.xfrc_applied``).
        measure: Optional callable(q1, q2, q3, dq1, dq2, dq3) -> the 6 values the
            controller sees (e.g. sensor noise); default: the true seed state.
        reference: The designed orbit (:class:`OrbitReference`); with it a walk of all
            steps is ``ok`` only on that orbit, else ``other_orbit``.

    Returns:
        A :class:`RunResult` (engine "mujoco"); falls, scuffs, divergence, missing impacts
        and another orbit are statuses, never exceptions.
    """
    opt = options or MujocoOptions()
    opt.validate()
    if isinstance(n_steps, bool) or not isinstance(n_steps, (int, np.integer)) or n_steps < 1:
        raise SimulationError(f"n_steps must be a positive integer, got {n_steps!r}")
    check_work(walker.settings, int(n_steps), opt)
    walk = _Walk(walker, controller, opt, int(n_steps), progress, hook, measure)
    walk.start(q0, dq0)
    try:
        walk.loop()
    except (FloatingPointError, ZeroDivisionError, ValueError, np.linalg.LinAlgError) as exc:
        walk.stop("diverged", f"{type(exc).__name__}: {exc} at t={walker.data.time:.4f} s")
    return walk.result(reference)


class _Walk:
    """The state of one :func:`run_mujoco` walk, shared by the loop's pieces."""

    def __init__(self, walker: MujocoWalker, controller, opt: MujocoOptions, n_steps: int, progress, hook,
                 measure) -> None:
        self.w, self.m, self.d = walker, walker.model, walker.data
        self.feet, self.rew = Feet(walker), Rewinder(walker.model, walker.data)
        self.controller, self.law = controller, controller.scalar()
        self.opt, self.n_steps, self.progress, self.hook, self.measure = opt, n_steps, progress, hook, measure
        self.dt, self.nsub = float(walker.model.opt.timestep), walker.substeps
        self.r, self.rho = walker.r, walker.foot_radius
        self.status, self.message = "ok", ""
        self.steps: list[StepRecord] = []
        self.samples: list[tuple] = []
        self.stance, self.armed, self.past_arm = 0, False, False
        self.touch: Touchdown | None = None      # impact in progress
        self.open_imp: tuple | None = None        # (Touchdown, StepRecord) whose impulse window is open
        self.pending: StepRecord | None = None    # the step that the impact in progress ends
        self.u = (0.0, 0.0)
        self.ticks = 0
        self.t_switch, self.bounce_rec, self.stance_on = 0.0, None, True

    def start(self, q0, dq0) -> None:
        """Reset MuJoCo to the seed state with leg 0's foot sphere resting on the floor."""
        mujoco.mj_resetData(self.m, self.d)
        q0 = np.asarray(q0, dtype=float)
        self.feet.enable(0, True)
        self.feet.enable(1, False)
        self.w.set_resting_state(q0, np.asarray(dq0, dtype=float))
        self.controller.on_impact(q0, np.asarray(dq0, dtype=float))  # a run starts from a post-impact state
        self._new_step(0.0, self.feet.rolling_x(0))

    def _new_step(self, t_start: float, slip_start: float) -> None:
        self.t_step_start, self.slip_start = t_start, slip_start
        self.peak_u = self.peak_tau = self.peak_f = self.off_time = 0.0

    def stop(self, status: str, message: str) -> None:
        self.status, self.message = status, message

    def done(self) -> bool:
        return self.status != "ok" or (len(self.steps) >= self.n_steps and self.open_imp is None)

    def loop(self) -> None:
        """One iteration per control period until the steps are walked or the run ends."""
        t_last = self.d.time
        while not self.done():
            s = self.read()
            if s is None or self.check(s):
                break
            self.control(s)
            if self.status != "ok":
                break
            if self.touch is not None or self.open_imp is not None or (
                    self.armed and self.feet.bottom(1 - self.stance) < self.opt.fine_zone):
                self.fine_period()
            else:
                self.coarse_period()
            if self.d.time < t_last or _was_reset(self.d):  # MuJoCo resets the data on bad accelerations
                self.stop("diverged", f"MuJoCo reset the simulation ({', '.join(_warnings(self.d))})")
            t_last = self.d.time
            self.ticks += 1

    def read(self):
        """Seed state (q1, q2, q3, d1, d2, d3) and (x_hip, z_hip - r) of the current stance; None if non-finite."""
        x, v, si, wi = self.d.qpos.tolist(), self.d.qvel.tolist(), 3 + self.stance, 4 - self.stance
        ps, dps = x[si], v[si]
        s = (x[2] + ps, x[wi] - ps, math.pi - ps, v[2] + dps, v[wi] - dps, -dps, x[0], x[1])
        if not all(math.isfinite(val) for val in s):
            self.stop("diverged", f"non-finite state at t={self.d.time:.4f} s")
            return None
        return s

    def check(self, s) -> bool:
        """Falls, timeouts, arming and scuffs; True when the run ends here."""
        q1, q2, t, opt = s[0], s[1], self.d.time, self.opt
        if s[7] + self.r < opt.fall_height * self.r:
            self.stop("fell", f"hip below {opt.fall_height * self.r:.2f} m at t={t:.3f} s")
        elif abs(self.d.qpos[2]) > opt.torso_limit:
            self.stop("fell", f"torso past {opt.torso_limit:.2f} rad at t={t:.3f} s")
        elif t - self.t_step_start > opt.t_max_step:
            self.stop("no_impact", f"step {len(self.steps)}: no impact within {opt.t_max_step:.2f} s")
        elif not self.armed:
            self._arm(q1, q2, t)
        return self.status != "ok"

    def _arm(self, q1: float, q2: float, t: float) -> None:
        """Arm the swing foot's floor collision past ARM_DISTANCE (once above the floor or descending); scuffs before."""
        swing, opt = 1 - self.stance, self.opt
        self.past_arm = self.past_arm or guard_passed(self.r, q1, q2)
        if self.past_arm:
            if may_arm(self.feet, swing):
                self.armed = True
                self.feet.enable(swing, True)
        elif opt.scuff_depth is not None:
            depth = scuff_depth(self.feet, self.stance)
            if depth > opt.scuff_depth:
                self.stop("scuffed", f"step {len(self.steps)}: swing foot {1e3 * depth:.1f} mm below the stance "
                                     f"foot's floor level before the guard is armed at t={t:.3f} s")

    def control(self, s) -> None:
        """Torques for this period (zero-order hold), peaks and the trajectory sample."""
        q1, q2, q3, d1, d2, d3 = s[:6]
        if self.hook is not None:
            self.hook(self.w, len(self.steps), self.controller.phase(q1))
        if self.touch is not None and self.opt.impact_torque != "old":
            if self.opt.impact_torque == "zero":
                self.u = (0.0, 0.0)
        elif self.measure is None:
            self.u = self.law(q1, q2, q3, d1, d2, d3)
        else:
            self.u = self.law(*self.measure(q1, q2, q3, d1, d2, d3))
        u2, u3 = self.u
        if not (math.isfinite(u2) and math.isfinite(u3)):
            self.stop("diverged", f"non-finite torque at t={self.d.time:.4f} s")
            return
        ctrl = self.d.ctrl
        ctrl[self.stance] = -u2 - u3
        ctrl[1 - self.stance] = u2
        self.peak_u = max(self.peak_u, abs(u2), abs(u3))
        self.peak_tau = max(self.peak_tau, abs(u2 + u3), abs(u2))
        if self.opt.record_traj:
            x = self.d.qpos.tolist()
            self.samples.append((self.d.time, q1, q2, q3, d1, d2, d3, u2, u3, self.stance,
                                 s[6] + self.r * math.sin(q1), s[7] + self.r - self.r * math.cos(q1),
                                 self.controller.phase(q1), *x))

    def coarse_period(self) -> None:
        """The whole control period in one ``mj_step`` call (no contact event is near)."""
        mujoco.mj_step(self.m, self.d, self.nsub)
        self._stance_force(self.nsub * self.dt)

    def fine_period(self) -> None:
        """The control period one physics step at a time, following the contact events."""
        for _ in range(self.nsub):
            if self.armed and self.touch is None and len(self.steps) < self.n_steps:
                pre = step_releasing(self.feet, self.rew, 1 - self.stance, self.stance, self.opt.release_at_contact)
                if pre is not None:
                    self.first_contact(*pre)
            else:
                mujoco.mj_step(self.m, self.d)
            if self.touch is None:
                self._stance_force(self.dt)
            elif self.touch.update(self.feet, self.dt):
                self.switch()
            if self.open_imp is not None:
                self._impulse_window()
            if self.done():
                return

    def _stance_force(self, dt: float) -> None:
        """Peak stance force, time off the floor, and rebounds right after the switch (bounces)."""
        self.peak_f = max(self.peak_f, self.feet.normal_force(self.stance))
        on = not self.feet.off_floor(self.stance)
        if not on:
            self.off_time += dt
            if self.stance_on and self.bounce_rec is not None and self.d.time - self.t_switch <= self.opt.impact_max:
                self.bounce_rec.bounces += 1
        self.stance_on = on

    def _impulse_window(self) -> None:
        td, rec = self.open_imp
        td.update(self.feet, self.dt)
        if not td.integrating(float(self.d.time)):
            rec.impulse = td.impulse.tolist()
            self.open_imp = None

    def first_contact(self, t: float, qpos: np.ndarray, qvel: np.ndarray) -> None:
        """The armed swing foot touched the floor: record the step it ends, start following the impact."""
        swing, opt = 1 - self.stance, self.opt
        q_minus, dq_minus, _, _ = seed_from_state(qpos, qvel, self.stance, self.r)
        slip_end = _rolling_x(qpos, self.stance, self.r, self.rho)
        length = step_length(q_minus, self.r, self.rho)
        self.pending = StepRecord(
            index=len(self.steps), t_touchdown=t, period=t - self.t_step_start, step_length=length,
            dq1_minus=float(dq_minus[0]), q_minus=q_minus.tolist(), dq_minus=dq_minus.tolist(),
            peak_torque=self.peak_tau, peak_normal_force=float(self.peak_f), slip=float(slip_end - self.slip_start),
            impulse=None, stance_off_time=self.off_time, peak_motor_torque=self.peak_tau)
        v_z = foot_normal_velocity(qpos, qvel, swing, self.r, self.rho)
        self.touch = Touchdown(leg=swing, t_first=t, v_approach=v_z, end_fraction=opt.impact_end,
                               t_max=opt.impact_max, impulse_window=opt.impulse_window)
        self.impact_x0 = _rolling_x(qpos, swing, self.r, self.rho)
        if opt.impact_torque == "zero":
            self.d.ctrl[:] = 0.0  # passive impact from the next physics step on

    def switch(self) -> None:
        """The impact is over: the touching-down leg becomes the stance leg."""
        td, rec = self.touch, self.pending
        rec.impact_duration, rec.bounces = float(td.duration), int(td.bounces)
        x_switch = self.feet.rolling_x(td.leg)
        rec.impact_slip = x_switch - self.impact_x0
        self.steps.append(rec)
        if self.progress is not None:
            self.progress(f"step {rec.index}: t={rec.t_touchdown:.3f} s period {rec.period:.4f} s length "
                          f"{rec.step_length:.4f} m dq1- {rec.dq1_minus:.4f} rad/s impact "
                          f"{1e3 * rec.impact_duration:.2f} ms")
        self.feet.enable(self.stance, False)
        self.stance, self.armed, self.past_arm = td.leg, False, False
        self.t_switch, self.bounce_rec, self.stance_on = float(self.d.time), rec, True
        self.touch, self.pending = None, None
        if td.integrating(float(self.d.time)):
            self.open_imp = (td, rec)
        else:
            rec.impulse = td.impulse.tolist()
        q, dq, _, _ = self.w.seed_state(self.stance)
        self.controller.on_impact(q, dq)
        self._new_step(td.t_first, x_switch)

    def result(self, reference: OrbitReference | None) -> RunResult:
        """The run's records, status and info (the orbit check included)."""
        warn = _warnings(self.d)
        if self.status == "ok" and warn:
            self.stop("diverged", f"MuJoCo warnings: {', '.join(warn)}")
        if self.status == "ok" and len(self.steps) < self.n_steps:
            self.stop("no_impact", f"only {len(self.steps)} of {self.n_steps} steps")
        if self.open_imp is not None:
            self.open_imp[1].impulse = self.open_imp[0].impulse.tolist()
        orbit = classify_orbit(self.steps, reference, self.opt)
        if self.status == "ok" and orbit["on_orbit"] is False:
            self.stop("other_orbit", f"walked {len(self.steps)} steps, not on the designed orbit: {orbit['reason']}")
        traj = {}
        if self.opt.record_traj:
            a = np.array(self.samples, dtype=float).reshape(-1, 18)
            traj = {"t": a[:, 0], "q": a[:, 1:4], "dq": a[:, 4:7], "u": a[:, 7:9], "stance": a[:, 9].astype(int),
                    "foot_x": a[:, 10], "foot_z": a[:, 11], "s": a[:, 12], "qpos": a[:, 13:18]}
        info = {"timestep": self.dt, "control_dt": self.w.control_dt, "substeps": self.nsub, "ticks": self.ticks,
                "sim_time": float(self.d.time), "options": dataclasses.asdict(self.opt), "warnings": warn,
                "mujoco": self.w.effective, "orbit": orbit}
        return RunResult(engine="mujoco", status=self.status, message=self.message, steps=self.steps, traj=traj,
                         info=info)


def _rolling_x(qpos, leg: int, r: float, rho: float) -> float:
    """Rolling-corrected contact point x_centre + rho phi of ``leg``'s foot at ``qpos`` [m] (see :mod:`.contact`)."""
    phi = float(qpos[2] + qpos[3 + leg])
    return float(qpos[0]) + (r - rho) * math.sin(phi) + rho * phi


def split_overrides(overrides: dict) -> tuple[dict, dict]:
    """Split keyword overrides into (MujocoSettings fields, MujocoOptions fields)."""
    names = {f.name for f in dataclasses.fields(MujocoSettings)} - {"name"}
    return ({k: v for k, v in overrides.items() if k in names},
            {k: v for k, v in overrides.items() if k not in names})


def plant_settings(params: WalkerParams, settings: MujocoSettings | None = None, **changes) -> MujocoSettings:
    """The MuJoCo settings of a walk: ``settings`` (default: the MJCF's) with ``changes``; with arc
    feet (``params.foot_radius > 0``) and no ``foot_radius`` change the foot sphere gets the arc's
    radius, so one number drives both engines."""
    if params.foot_radius > 0 and "foot_radius" not in changes:
        changes["foot_radius"] = params.foot_radius
    return (settings or default_settings()).replace(**changes)


def simulate_mujoco(gait, n_steps: int, kp: float = DEFAULT_GAINS.kp, kd: float = DEFAULT_GAINS.kd,
                    params: WalkerParams | None = None, options: MujocoOptions | None = None,
                    progress=None, settings: MujocoSettings | None = None, **overrides) -> RunResult:
    """Walk a gait in MuJoCo from its post-impact state (the ``simulate --engine mujoco`` entry).

    Args:
        gait: A :class:`~walker_mj.gait.gaitfile.Gait`.
        n_steps: Number of steps.
        kp, kd: HZD gains [1/s^2, 1/s].
        params: Plant parameters (default: the gait's); the controller always uses
            the gait's parameters.  With arc feet (``params.foot_radius > 0``) and no
            ``foot_radius`` override, the foot sphere gets that radius (one number drives
            both engines).
        options: Loop settings.
        progress: Optional callable(str), called once per step.
        settings: MuJoCo settings (default: the MJCF's own).
        **overrides: Fields of :class:`MujocoSettings` (e.g. ``timestep=1e-3``,
            ``torque_limit=40``) or of :class:`MujocoOptions` (e.g. ``debounce=0``),
            applied on top.

    Returns:
        A :class:`RunResult` with the same per-step fields as the ideal engine.
    """
    set_kw, opt_kw = split_overrides(overrides)
    st = plant_settings(params or gait.params, settings, **set_kw)
    opt = dataclasses.replace(options or MujocoOptions(), **opt_kw)
    opt.validate()
    walker = MujocoWalker(params or gait.params, scene=True, settings=st)
    ctrl = HZDController(ThreeLinkModel(gait.params), gait.vc, kp=kp, kd=kd, torque_limit=st.torque_limit)
    q0, dq0 = gait.post_impact_state()
    return run_mujoco(walker, ctrl, q0, dq0, n_steps, opt, progress=progress, reference=OrbitReference.from_gait(gait))
