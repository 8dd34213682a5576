"""Controller in the loop in Drake: the HZD controller walking the Drake walker.

The loop is MuJoCo's (:mod:`walker_mj.sim.mujoco_sim`) with Drake's plant underneath, and
takes :class:`DrakeOptions` (control period, debounce,
impact torque, release of the old stance foot at first contact, arming at
:data:`~walker_mj.sim.records.ARM_DISTANCE`, falls, scuffs, impulse window), so both
compliant engines are judged by one set of rules and return the same
:class:`~walker_mj.sim.records.RunResult` records.  Only the physics step differs: the
plant's discrete update (time step from :class:`~walker_mj.sim.drake_model.DrakeContact`).

Every physics substep computes the contact forces *of that step* from the state at its
start (Drake's cached contact solve, reused by the step), so a first contact is seen
before the step that applies it; at that moment the old stance foot's floor contact is
switched off (``release_at_contact``) and the step is solved without it -- MuJoCo's
loop redoes the substep to the same effect.  ``controller.on_impact(q+, dq+)`` is called
at every stance switch with the state in the new stance leg's coordinates.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from walker_mj.control.base import Controller
from walker_mj.exceptions import SimulationError
from walker_mj.sim.drake_model import DrakeContact, DrakeWalker
from walker_mj.sim.mujoco_model import step_length
from walker_mj.sim.mujoco_sim import (IMPACT_TORQUES, MujocoOptions, OrbitReference, check_options,
                                      classify_orbit)
from walker_mj.sim.records import ARM_DISTANCE, RunResult, StepRecord



@dataclasses.dataclass
class DrakeOptions:
    """Settings of Drake's controller-in-the-loop run (arming, release at first contact and zero
    torque until the switch as in the MuJoCo loop; the stance switch at the end of the impact's
    compression, as the MuJoCo loop's ``sim.contact.Touchdown``, or after a debounce).

    Attributes:
        control_dt: Control period [s] (default 1 ms = 1 kHz); a multiple of the timestep.
        timestep: Physics timestep [s] (default: the MJCF's 0.2 ms).
        foot_radius: Foot collision sphere radius [m].
        switch: "contact" (default): the stance switches once the impacting foot's normal
            velocity has vanished (>= 0), or has fallen to ``impact_end`` of its approach speed
            with its force down to the robot's weight, at most ``impact_max`` after the first
            contact (the MuJoCo loop's rule); "debounce": after ``debounce`` of contact.
        impact_end: Fraction of the approach speed that ends the impact ("contact") [-].
        impact_max: Longest impact before the switch happens anyway ("contact") [s].
        debounce: ("debounce") the swing foot's contact must persist this long before the
            stance switch [s]; a shorter touch (bounce) is ignored.
        impact_torque: Torque between first contact and the switch: "zero", "hold" or "old".
        release_at_contact: Switch the old stance foot's floor collision off at the swing
            foot's first contact (the ideal impact's assumption: the old stance foot leaves
            without an impulse); False keeps it until the stance switch.
        torque_limit: Saturation |u_i| <= torque_limit [N m] (None: none).
        t_max_step: Longest step before the run stops with ``no_impact`` [s].
        fall_height: The run ``fell`` when the hip is below this fraction of r.
        torso_limit: The run ``fell`` when |torso angle from upright| exceeds this [rad].
        scuff_depth: The run is ``scuffed`` when the unarmed swing foot's lowest point is
            more than this below the floor [m] (None: no scuff check).
        fine_zone: Armed swing foot height below which substeps are taken one by one [m].
        impulse_window: Time from first contact over which the touchdown foot's contact
            force is integrated into the recorded impulse [s].
        record_traj: Keep the sampled trajectory (one sample per control period, at the
            start of the period): the ideal engine's keys ``t, q, dq, u, stance, foot_x, s``
            plus ``foot_z`` (stance foot point height [m]) and ``qpos`` (N, 5).
    """

    control_dt: float = 1e-3
    timestep: float | None = None
    foot_radius: float = 0.001
    switch: str = "contact"
    # the rules shared with the MuJoCo loop take its defaults, so the two loops cannot drift apart
    impact_end: float = MujocoOptions.impact_end
    impact_max: float = MujocoOptions.impact_max
    debounce: float = 2e-3
    impact_torque: str = MujocoOptions.impact_torque
    release_at_contact: bool = MujocoOptions.release_at_contact
    torque_limit: float | None = None
    t_max_step: float = MujocoOptions.t_max_step
    fall_height: float = MujocoOptions.fall_height
    torso_limit: float = MujocoOptions.torso_limit
    scuff_depth: float | None = MujocoOptions.scuff_depth
    fine_zone: float = MujocoOptions.fine_zone
    impulse_window: float = MujocoOptions.impulse_window
    record_traj: bool = MujocoOptions.record_traj

    def validate(self) -> None:
        """Raise :class:`SimulationError` naming the first bad field."""
        check_options(self, positive=("control_dt", "t_max_step", "fall_height", "torso_limit", "fine_zone",
                                      "foot_radius", "impact_end", "impact_max"),
                      nonneg=("debounce", "impulse_window"), positive_or_none=("torque_limit", "scuff_depth", "timestep"))
        if self.switch not in ("contact", "debounce"):
            raise SimulationError(f"option 'switch' must be 'contact' or 'debounce', got {self.switch!r}")
        if self.impact_torque not in IMPACT_TORQUES:
            raise SimulationError(f"option 'impact_torque' must be one of {', '.join(IMPACT_TORQUES)}, "
                                  f"got {self.impact_torque!r}")


class _Loop:
    """State of one run (one instance per :func:`run_drake` call)."""

    def __init__(self, walker: DrakeWalker, controller: Controller, opt: DrakeOptions, progress, hook) -> None:
        self.w, self.ctrl, self.opt, self.progress, self.hook = walker, controller, opt, progress, hook
        self.law = controller.scalar()
        self.phase = controller.phase
        dt = walker.dt
        self.nsub = int(round(opt.control_dt / dt))
        if self.nsub < 1 or abs(self.nsub * dt - opt.control_dt) > 1e-9 * opt.control_dt + 1e-15:
            raise SimulationError(f"control_dt {opt.control_dt} s is not a multiple of Drake's time step {dt} s")
        self.n_debounce = int(round(opt.debounce / dt))
        self.n_impulse = int(round(opt.impulse_window / dt))
        self.steps: list[StepRecord] = []
        self.samples: list[tuple] = []
        self.stance, self.armed, self.pending, self.impulse_left = 0, False, 0, 0
        self.t_step_start = self.t_first = 0.0
        self.q_minus = self.dq_minus = None
        self.impulse = [0.0, 0.0]
        self.impulse_for: StepRecord | None = None
        self.peak_u = self.peak_f = 0.0
        self.u = (0.0, 0.0)
        self.status, self.message = "ok", ""
        self.ticks = 0

    # geometry helpers ----------------------------------------------------------
    def contact_x(self, leg: int) -> float:
        """Rolling-corrected contact point x of a foot sphere [m] (centre x + rho * leg angle)."""
        x = self.w.qpos()
        phi = x[2] + x[3 + leg]
        rho = self.w.foot_radius
        return float(x[0] + (self.w.r - rho) * math.sin(phi) + rho * phi)

    def seed(self):
        """Seed (q, dq) lists and the raw qpos of the current stance leg's frame."""
        x, v = self.w.qpos().tolist(), self.w.qvel().tolist()
        s, sw = 3 + self.stance, 4 - self.stance
        ps, dps = x[s], v[s]
        q = (x[2] + ps, x[sw] - ps, math.pi - ps)
        dq = (v[2] + dps, v[sw] - dps, -dps)
        return q, dq, x

    # one control period ----------------------------------------------------------
    def checks(self, q, dq, x, t: float) -> bool:
        """Falls, timeouts, non-finite states; True when the run must stop."""
        opt, r = self.opt, self.w.r
        if not all(math.isfinite(v) for v in (*q, *dq, *x)):
            self.status, self.message = "diverged", f"non-finite state at t={t:.4f} s"
        elif x[1] + r < opt.fall_height * r:
            self.status, self.message = "fell", f"hip below {opt.fall_height * r:.2f} m at t={t:.3f} s"
        elif abs(x[2]) > opt.torso_limit:
            self.status, self.message = "fell", f"torso past {opt.torso_limit:.2f} rad at t={t:.3f} s"
        elif t - self.t_step_start > opt.t_max_step:
            self.status, self.message = "no_impact", f"step {len(self.steps)}: no impact within {opt.t_max_step:.2f} s"
        else:
            return False
        return True

    def arm(self, q, t: float) -> bool:
        """Arm the swing foot's floor contact past mid-stance; True when the unarmed foot scuffed."""
        swing = 1 - self.stance
        if self.armed:
            return False
        if self.w.r * (math.sin(q[0] + q[1]) - math.sin(q[0])) >= ARM_DISTANCE:
            self.armed = True
            self.w.set_foot_collision(swing, True)
            return False
        depth = self.opt.scuff_depth
        h = self.w.foot_bottom(swing)
        if depth is not None and h < -depth:
            self.status = "scuffed"
            self.message = (f"step {len(self.steps)}: swing foot {-h * 1000:.1f} mm below the floor before the "
                            f"guard is armed at t={t:.3f} s")
            return True
        return False

    def control(self, q, dq, x, t: float) -> bool:
        """Compute and apply the torques for this period; record the sample. True on a bad torque."""
        if self.hook is not None:
            self.hook(self.w, len(self.steps), self.phase(q[0]))
        if self.pending and self.opt.impact_torque != "old":
            if self.opt.impact_torque == "zero":
                self.u = (0.0, 0.0)
        else:
            self.u = self.law(*q, *dq)
        u2, u3 = self.u
        if not (math.isfinite(u2) and math.isfinite(u3)):
            self.status, self.message = "diverged", f"non-finite torque at t={t:.4f} s"
            return True
        tau = [0.0, 0.0]
        tau[self.stance], tau[1 - self.stance] = -u2 - u3, u2
        self.w.set_torques(*tau)
        self.peak_u = max(self.peak_u, abs(u2 + u3), abs(u2))  # motor basis
        if self.opt.record_traj:
            r = self.w.r
            self.samples.append((t, *q, *dq, u2, u3, self.stance, x[0] + r * math.sin(q[0]),
                                 x[1] + r - r * math.cos(q[0]), self.phase(q[0]), *x))
        return False

    # physics ----------------------------------------------------------------
    def physics(self) -> None:
        """One control period: ``nsub`` discrete steps, one by one near and during touchdown."""
        w = self.w
        fine = self.impulse_left or (self.armed and (self.pending or w.foot_bottom(1 - self.stance)
                                                      < self.opt.fine_zone))
        switched = False
        for k in range(self.nsub):
            if fine:
                switched = self.substep(switched)
                continue
            if k == self.nsub - 1:  # the stance force of the period's last step (as MuJoCo's loop reads it)
                self.peak_f = max(self.peak_f, float(w.foot_forces()[self.stance, 1]))
            w.step()

    def substep(self, switched: bool) -> bool:
        """One discrete step with touchdown bookkeeping; returns whether the stance has switched."""
        w = self.w
        stance, swing = self.stance, 1 - self.stance
        F = w.foot_forces()
        if self.armed and not self.pending and not switched and F[swing, 1] > 0.0:
            self.first_contact(stance, swing)
            F = w.foot_forces()  # without the released old stance foot, with the impact torque
        if self.impulse_left:
            self.impulse_left -= 1
            self.impulse[0] += float(F[self.imp_leg, 0]) * w.dt
            self.impulse[1] += float(F[self.imp_leg, 1]) * w.dt
            if not self.impulse_left and self.impulse_for is not None:
                self.impulse_for.impulse = list(self.impulse)
        self.peak_f = max(self.peak_f, float(F[stance, 1]))
        w.step()
        if switched:
            return True
        if self.opt.switch == "contact" and (self.pending or (self.armed and F[swing, 1] > 0.0)):
            self.pending += 1
            if self.impact_over(swing, float(F[swing, 1])):
                self.switch()
                return True
            return False
        if self.armed and F[swing, 1] > 0.0:
            self.pending += 1
            if self.pending > self.n_debounce:
                self.switch()
                return True
        elif self.pending:  # contact lost before the debounce ended: a bounce, not a touchdown
            self.pending = 0
            w.set_foot_collision(stance, True)
        return False

    def impact_over(self, leg: int, fz: float) -> bool:
        """Whether the impact of ``leg`` has ended: its compression is over (normal velocity >= 0), or
        its speed is down to ``impact_end`` of the approach speed with the force down to the weight,
        or ``impact_max`` has passed (the MuJoCo loop's rule, ``sim.contact.Touchdown``)."""
        vz = float(self.w.seed_state(leg)[3][1])
        self.imp_peak_f = max(self.imp_peak_f, fz)
        if fz > 0.0 and vz >= 0.0:
            return True
        weight = self.w.params.m_total * self.w.params.g
        if abs(vz) <= self.opt.impact_end * self.v_approach and fz <= max(weight, 0.02 * self.imp_peak_f):
            return True
        return self.w.time - self.t_first >= self.opt.impact_max

    def first_contact(self, stance: int, swing: int) -> None:
        """The swing foot's first contact force: remember the pre-impact state, start the impulse."""
        w = self.w
        self.t_first = w.time
        q, dq, _, _ = w.seed_state(stance)
        self.q_minus, self.dq_minus = q, dq
        self.slip = self.contact_x(stance) - self.slip_start  # before the release: the stance foot's own travel
        self.impulse, self.imp_leg, self.impulse_for = [0.0, 0.0], swing, None
        self.v_approach = max(-float(w.seed_state(swing)[3][1]), 1e-6)  # the impacting foot's approach speed
        self.imp_peak_f = 0.0
        self.impulse_left = self.n_impulse
        if self.opt.release_at_contact:
            w.set_foot_collision(stance, False)
        if self.opt.impact_torque == "zero":
            self.u = (0.0, 0.0)
            w.set_torques(0.0, 0.0)

    def switch(self) -> None:
        """Stance switch: record the step, relabel, tell the controller."""
        w, r = self.w, self.w.r
        stance, swing = self.stance, 1 - self.stance
        qm, dqm = self.q_minus, self.dq_minus
        length = step_length(qm, r, w.foot_radius)
        rec = StepRecord(index=len(self.steps), t_touchdown=self.t_first, period=self.t_first - self.t_step_start,
                         step_length=float(length), dq1_minus=float(dqm[0]), q_minus=qm.tolist(),
                         dq_minus=dqm.tolist(), peak_torque=self.peak_u, peak_motor_torque=self.peak_u, peak_normal_force=self.peak_f,
                         slip=float(self.slip), impulse=None, impact_duration=float(w.time - self.t_first))
        self.steps.append(rec)
        if self.impulse_left:
            self.impulse_for = rec
        else:
            rec.impulse = list(self.impulse)
        if self.progress is not None:
            self.progress(f"step {rec.index}: t={rec.t_touchdown:.3f} s period {rec.period:.4f} s "
                          f"length {length:.4f} m dq1- {rec.dq1_minus:.4f} rad/s")
        w.set_foot_collision(stance, False)
        self.stance, self.armed, self.pending = swing, False, 0
        self.t_step_start, self.peak_u, self.peak_f = self.t_first, 0.0, 0.0
        self.slip_start = self.contact_x(swing)
        q_plus, dq_plus, _, _ = w.seed_state(swing)
        self.ctrl.on_impact(q_plus, dq_plus)


def run_drake(walker: DrakeWalker, controller: Controller, q0, dq0, n_steps: int,
              options: DrakeOptions | None = None, progress=None, hook=None, reference=None) -> RunResult:
    """Walk ``n_steps`` steps of the Drake walker under ``controller``, from seed state (q0, dq0).

    Args:
        walker: The Drake plant (its state is overwritten); its time step and foot radius
            come from its :class:`DrakeContact`.
        controller: Controller on the analytic model (the controller seam).
        q0, dq0: Initial seed state with leg 0 in stance [rad, rad/s]; the stance foot
            sphere starts resting on the floor at x = 0.
        n_steps: Number of touchdowns to walk.
        options: Loop settings, MuJoCo's (``timestep`` must be None or Drake's time step;
            ``foot_radius`` is the walker's).
        progress: Optional callable(str), called once per step.
        hook: Optional callable(walker, n_steps_done, s), once per control period.
        reference: The designed orbit (:class:`~walker_mj.sim.mujoco_sim.OrbitReference`); with
            it a walk of all steps is ``ok`` only on that orbit, else ``other_orbit`` (the MuJoCo
            loop's rule, :func:`~walker_mj.sim.mujoco_sim.classify_orbit`).

    Returns:
        A :class:`RunResult` (engine "drake"); falls, scuffs, divergence, missing impacts and
        another orbit are statuses, never exceptions.
    """
    opt = options or DrakeOptions()
    opt.validate()
    if isinstance(n_steps, bool) or not isinstance(n_steps, (int, np.integer)) or n_steps < 1:
        raise SimulationError(f"n_steps must be a positive integer, got {n_steps!r}")
    if opt.timestep is not None and abs(opt.timestep - walker.dt) > 1e-12:
        raise SimulationError(f"Drake's time step is {walker.dt} s (set it in DrakeContact), not {opt.timestep}")
    loop = _Loop(walker, controller, opt, progress, hook)
    q0 = np.asarray(q0, float)
    walker.context.SetTime(0.0)
    walker.set_foot_collision(0, True)
    walker.set_foot_collision(1, False)
    walker.set_resting_state(q0, np.asarray(dq0, float))
    controller.on_impact(q0, np.asarray(dq0, float))  # a run starts from a post-impact state
    loop.slip_start = loop.contact_x(0)
    try:
        while True:
            t = walker.time
            q, dq, x = loop.seed()
            if loop.checks(q, dq, x, t) or loop.arm(q, t) or loop.control(q, dq, x, t):
                break
            loop.physics()
            loop.ticks += 1
            if len(loop.steps) >= n_steps and not loop.impulse_left:
                break
    except (RuntimeError, FloatingPointError, ZeroDivisionError, ValueError) as exc:  # Drake's solver failures
        first = str(exc).splitlines()[0] if str(exc) else ""
        loop.status, loop.message = "diverged", f"{type(exc).__name__}: {first} at t={walker.time:.4f} s"
    return _result(loop, n_steps, reference)


def _result(loop: _Loop, n_steps: int, reference=None) -> RunResult:
    """The :class:`RunResult` of a finished loop (the orbit check included)."""
    if loop.status == "ok" and len(loop.steps) < n_steps:
        loop.status, loop.message = "no_impact", f"only {len(loop.steps)} of {n_steps} steps"
    orbit = classify_orbit(loop.steps, reference, MujocoOptions())
    if loop.status == "ok" and orbit["on_orbit"] is False:
        loop.status = "other_orbit"
        loop.message = f"walked {len(loop.steps)} steps, not on the designed orbit: {orbit['reason']}"
    if loop.impulse_for is not None and loop.impulse_for.impulse is None:
        loop.impulse_for.impulse = list(loop.impulse)
    traj = {}
    if loop.opt.record_traj:
        a = np.array(loop.samples, dtype=float).reshape(-1, 18)
        traj = {"t": a[:, 0], "q": a[:, 1:4], "dq": a[:, 4:7], "u": a[:, 7:9], "stance": a[:, 9].astype(int),
                "foot_x": a[:, 10], "foot_z": a[:, 11], "s": a[:, 12], "qpos": a[:, 13:18]}
    w = loop.w
    info = {"timestep": w.dt, "control_dt": loop.opt.control_dt, "substeps": loop.nsub, "ticks": loop.ticks,
            "sim_time": float(w.time), "options": dataclasses.asdict(loop.opt), "contact": w.contact.to_dict(),
            "orbit": orbit}
    return RunResult(engine="drake", status=loop.status, message=loop.message, steps=loop.steps, traj=traj,
                     info=info)


def simulate_drake(gait, n_steps: int, kp: float = 3200.0, kd: float = 320.0, contact: DrakeContact | None = None,
                   params=None, options: DrakeOptions | None = None, progress=None, controller=None) -> RunResult:
    """Walk a gait in Drake from its post-impact state (the ``simulate --engine drake`` entry).

    Args:
        gait: A :class:`~walker_mj.gait.gaitfile.Gait`.
        n_steps: Number of steps.
        kp, kd: HZD gains [1/s^2, 1/s].
        contact: Drake contact settings (default: mapped from the MJCF at the gait's
            pre-impact state, :meth:`DrakeContact.from_mujoco`).
        params: Plant parameters (default: the gait's); the controller uses the gait's.
        options: Loop settings (:class:`DrakeOptions`).
        progress: Optional callable(str), called once per step.
        controller: A :class:`~walker_mj.control.base.Controller` instead of the gait's HZD one
            (``kp``, ``kd`` and the options' torque limit are then its own).
    """
    from walker_mj.control.hzd import HZDController
    from walker_mj.model.three_link import ThreeLinkModel

    p = params or gait.params
    c = contact or DrakeContact.from_mujoco(p, gait.q_minus)
    walker = DrakeWalker(p, c)
    ctrl = controller
    if ctrl is None:
        ctrl = HZDController(ThreeLinkModel(gait.params), gait.vc, kp=kp, kd=kd,
                             torque_limit=(options.torque_limit if options else None))
    q0, dq0 = gait.post_impact_state()
    return run_drake(walker, ctrl, q0, dq0, n_steps, options, progress=progress,
                     reference=OrbitReference.from_gait(gait))
