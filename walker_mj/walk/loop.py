"""The one walking loop of every contact engine (MuJoCo, Drake, the Gymnasium environment).

One iteration per control period, a whole number of physics steps of a
:class:`~walker_mj.walk.plant.ContactPlant`:

1. read the planar state and map it to the robot's analytic coordinates for the current stance leg
   (the plant's :class:`~walker_mj.walk.layout.PlanarLayout`: any robot's, the three-link walker's seed
   coordinates included);
2. checks: falls, a missing impact, arming of the swing foot's floor collision past
   :data:`~walker_mj.walk.records.ARM_DISTANCE` (the mid-stance pass), scuffs before it;
3. the torques: the controller's scalar law (or, for the environment, the given motor
   torques), mapped to the motors by the layout and held over the period;
4. physics: the whole period in one call, or -- near a touchdown (armed swing foot within
   ``fine_zone`` of the floor) and through the impact -- one physics step at a time.

The stance switch follows the contact itself: at the first contact of the armed swing foot
the old stance foot is released (its collision off, the contact step taken without it) and
a :class:`~walker_mj.walk.plant.Touchdown` follows the impact; the switch happens when the
new foot's normal velocity has vanished while it is on the floor, and
``controller.on_impact(q+, dq+)`` is called with the new stance leg's state.  Between the
first contact and the switch the torque is ``impact_torque``: ``"zero"`` (passive, as the
ideal impact), ``"hold"`` or ``"old"`` (the old stance law).

Per step the records hold the ideal engine's fields plus the impact's duration and bounces,
the time the stance foot spent off the floor, the true slip of its rolling contact point and
the peak motor torque.  Given a reference (the gait's designed orbit) a walk that completes
but settles elsewhere is ``other_orbit``, never ``ok``; one whose stance foot leaves the floor or slides past the
rules' limits on the steady steps is ``bouncing`` or ``slipping`` (:func:`walker_mj.walk.outcome.conclude`, told the
timestep: the periods are whole timesteps).
"""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np

from walker_mj.walk.outcome import Saturation, conclude
from walker_mj.walk.records import ARM_DISTANCE, RunResult, StepRecord
from walker_mj.util import limits
from walker_mj.walk.plant import LIFT, ContactPlant, Touchdown, may_arm, scuff_depth
from walker_mj.walk.rules import OrbitReference, WalkOptions


def check_steps(n_steps) -> int:
    """``n_steps`` through the one step-count check (:func:`walker_mj.util.limits.check_steps`)."""
    return limits.check_steps(n_steps, "n_steps")


def walk(
    plant: ContactPlant,
    controller,
    q0,
    dq0,
    n_steps: int,
    options: WalkOptions | None = None,
    progress=None,
    hook=None,
    measure=None,
    reference: OrbitReference | None = None,
) -> RunResult:
    """Walk ``n_steps`` steps of ``plant`` under ``controller`` from seed state (q0, dq0).

    Args:
        plant: The engine adapter (its state is reset and overwritten).
        controller: A :class:`~walker_mj.control.base.Controller`; ``on_impact(q+, dq+)`` is
            called at the start and at every stance switch.
        q0, dq0: Initial state in the plant's analytic coordinates (its layout's) with leg 0 in
            stance [rad, rad/s], normally a post-impact state; the stance foot starts at x = 0,
            resting on the floor.
        n_steps: Number of touchdowns to walk.
        options: The loop's rules (:class:`~walker_mj.walk.rules.WalkOptions`).
        progress: Optional callable(str), called once per step.
        hook: Optional callable(walker, n_steps_done, s), once per control period before the
            torque is computed (e.g. a push through MuJoCo's ``xfrc_applied``).
        measure: Optional callable(*q, *dq) -> the 2 n values the controller sees (e.g. sensor
            noise; three-link: q1, q2, q3, dq1, dq2, dq3); default: the true state.
        reference: The designed orbit; with it a walk of all steps is ``ok`` only on that orbit.

    Returns:
        A :class:`RunResult` (engine ``plant.engine``); falls, scuffs, divergence, missing
        impacts and another orbit are statuses, never exceptions.
    """
    opt = options or WalkOptions()
    opt.validate()
    w = ContactWalk(plant, controller, opt, check_steps(n_steps), progress, hook, measure)
    w.start(q0, dq0)
    w.run()
    return w.result(reference)


class ContactWalk:
    """The state of one walk on one plant, shared by the loop's pieces (see the module docstring)."""

    def __init__(
        self, plant: ContactPlant, controller, opt: WalkOptions, n_steps: int, progress=None, hook=None, measure=None
    ) -> None:
        self.p, self.feet, self.lay = plant, plant.feet, plant.layout
        self.n = self.lay.n
        self.controller = controller
        self.law = controller.scalar() if controller is not None else None
        self.opt, self.n_steps, self.progress, self.hook, self.measure = opt, n_steps, progress, hook, measure
        self.dt, self.nsub = plant.dt, plant.substeps
        self.r, self.rho = plant.r, plant.foot_radius
        self.failures = (FloatingPointError, ZeroDivisionError, ValueError, np.linalg.LinAlgError, *plant.failures)

    def start(self, q0, dq0) -> None:
        """Reset the plant to the seed state and the bookkeeping to a new walk."""
        self.status, self.message = "ok", ""
        self.steps: list[StepRecord] = []
        self.samples: list = []  # the Python ticks' rows (tuples) and the compiled ticks' blocks (arrays)
        self.stance, self.armed, self.past_arm = 0, False, False
        self.touch: Touchdown | None = None  # impact in progress
        self.open_imp: tuple | None = None  # (Touchdown, StepRecord) whose impulse window is open
        self.pending: StepRecord | None = None  # the step that the impact in progress ends
        self.switched: tuple | None = None  # (record, q+, dq+) of the last tick's switch
        self.u = (0.0,) * self.lay.n_u
        self.ticks = 0
        self.t_switch, self.bounce_rec, self.stance_on = 0.0, None, True
        self.saturation = Saturation(self.controller) if self.controller is not None else None
        q0, dq0 = np.asarray(q0, dtype=float), np.asarray(dq0, dtype=float)
        self.p.start(q0, dq0)
        self.t_last = self.p.time
        if self.controller is not None:
            self.controller.on_impact(q0, dq0)  # a run starts from a post-impact state
        self._new_step(0.0, self.feet.rolling_x(0))

    def _new_step(self, t_start: float, slip_start: float) -> None:
        self.t_step_start, self.slip_start = t_start, slip_start
        self.peak_u = self.peak_tau = self.peak_f = self.off_time = 0.0

    def stop(self, status: str, message: str) -> None:
        self.status, self.message = status, message

    def done(self) -> bool:
        return self.status != "ok" or (len(self.steps) >= self.n_steps and self.open_imp is None)

    def run(self) -> None:
        """Ticks until the steps are walked or the run ends; the plant's accelerator (if any) takes the quiet ones."""
        fast = self.p.accelerator(self)
        while not self.done():
            if fast is not None:
                code = fast.advance()
                if code == fast.k.FULL:
                    continue
                if code == fast.k.RESET:
                    self.after_physics()
                    break
            if not self.tick():
                break

    def tick(self, motors: tuple | None = None) -> bool:
        """One control period; ``motors`` [N m] instead of the controller's law (the stance leg's motors, then the
        swing leg's: (tau_stance, tau_swing) for the three-link walker).

        Returns False when the walk ended before the physics of this period."""
        self.switched = None
        try:
            s = self.read()
            if s is None or self.check(s):
                return False
            self.control(s, motors)
            if self.status != "ok":
                return False
            if (
                self.touch is not None
                or self.open_imp is not None
                or (self.armed and self.feet.bottom(1 - self.stance) < self.opt.fine_zone)
            ):
                self.fine_period()
            else:
                self.coarse_period()
        except self.failures as exc:
            first = str(exc).splitlines()[0] if str(exc) else ""
            self.stop("diverged", f"{type(exc).__name__}: {first} at t={self.p.time:.4f} s")
            return False
        self.after_physics()
        return True

    def after_physics(self) -> None:
        """After a control period's physics: a clock gone back or an engine's own reset ends the walk."""
        if self.p.time < self.t_last or self.p.was_reset():  # MuJoCo resets the data on bad accelerations
            self.stop("diverged", f"{self.p.label} reset the simulation ({', '.join(self.p.warnings())})")
        self.t_last = self.p.time
        self.ticks += 1

    def read(self):
        """The layout's state (q..., dq..., x_hip, z_hip - L, torso angle); None if non-finite."""
        s = self.lay.read(self.p.qpos(), self.p.qvel(), self.stance)
        if not all(math.isfinite(val) for val in s):
            self.stop("diverged", f"non-finite state at t={self.p.time:.4f} s")
            return None
        return s

    def check(self, s) -> bool:
        """Falls, timeouts, arming and scuffs; True when the run ends here."""
        t, opt, L = self.p.time, self.opt, self.lay.leg_length
        if s[-2] + L < opt.fall_height * L:
            self.stop("fell", f"hip below {opt.fall_height * L:.2f} m at t={t:.3f} s")
        elif abs(s[-1]) > opt.torso_limit:
            self.stop("fell", f"torso past {opt.torso_limit:.2f} rad at t={t:.3f} s")
        elif t - self.t_step_start > opt.t_max_step:
            self.stop("no_impact", f"step {len(self.steps)}: no impact within {opt.t_max_step:.2f} s")
        elif not self.armed:
            self._arm(s, t)
        return self.status != "ok"

    def _arm(self, s, t: float) -> None:
        """Arm the swing foot's floor collision past ARM_DISTANCE (once above the floor or descending); scuffs
        before; a foot found under the stance foot's floor level when it reaches the guard is a ground strike."""
        swing, opt = 1 - self.stance, self.opt
        self.past_arm = self.past_arm or self.lay.guard_passed(s)
        depth = scuff_depth(self.feet, self.stance) if opt.scuff_depth is not None else -math.inf
        if self.past_arm:
            if depth > LIFT:  # under the floor by more than contact chatter; at it (a start at touchdown): arm
                self.stop(
                    "scuffed",
                    f"step {len(self.steps)}: ground strike: swing foot {1e3 * depth:.2f} mm under "
                    f"the stance foot's floor level where its guard arms ({ARM_DISTANCE:g} m ahead) "
                    f"at t={t:.3f} s",
                )
            elif may_arm(self.feet, swing):
                self.armed = True
                self.feet.enable(swing, True)
        elif opt.scuff_depth is not None and depth > opt.scuff_depth:
            self.stop(
                "scuffed",
                f"step {len(self.steps)}: swing foot {1e3 * depth:.1f} mm below the stance "
                f"foot's floor level before the guard is armed at t={t:.3f} s",
            )

    def control(self, s, motors=None) -> None:
        """Torques for this period (zero-order hold), peaks and the trajectory sample."""
        lay, state = self.lay, s[: 2 * self.n]
        if self.hook is not None:
            self.hook(self.p.walker, len(self.steps), lay.phase(self.controller, s) if self.controller else math.nan)
        if self.touch is not None and self.opt.impact_torque != "old":
            if self.opt.impact_torque == "zero":
                self.u = (0.0,) * lay.n_u
        elif motors is not None:
            self.u = lay.u_from_stance_motors(motors)
        elif self.measure is None:
            self.u = self.law(*state)
        else:
            self.u = self.law(*self.measure(*state))
        if not all(math.isfinite(v) for v in self.u):
            self.stop("diverged", f"non-finite torque at t={self.p.time:.4f} s")
            return
        tau = lay.motors(self.u, self.stance)
        self.p.set_motors(*tau)
        self.peak_u = max(self.peak_u, *(abs(v) for v in self.u))
        self.peak_tau = max(self.peak_tau, *(abs(v) for v in tau))
        if self.opt.record_traj:
            phase = lay.phase(self.controller, s) if self.controller is not None else math.nan
            self.samples.append((self.p.time, *state, *self.u, self.stance, *lay.stance_foot(s), phase, *self.p.qpos()))

    def coarse_period(self) -> None:
        """The whole control period in one call (no contact event is near)."""
        self.p.step(self.nsub)
        self._stance_force(self.nsub * self.dt)

    def fine_period(self) -> None:
        """The control period one physics step at a time, following the contact events."""
        for _ in range(self.nsub):
            if self.armed and self.touch is None and len(self.steps) < self.n_steps:
                pre = self.p.step_watching(1 - self.stance, self.stance, self.opt.release_at_contact)
                if pre is not None:
                    self.first_contact(*pre)
            else:
                self.p.step(1)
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
            if self.stance_on and self.bounce_rec is not None and self.p.time - self.t_switch <= self.opt.impact_max:
                self.bounce_rec.bounces += 1
        self.stance_on = on

    def _impulse_window(self) -> None:
        td, rec = self.open_imp
        td.update(self.feet, self.dt)
        if not td.integrating(float(self.p.time)):
            rec.impulse = td.impulse.tolist()
            self.open_imp = None

    def first_contact(self, t: float, qpos, qvel) -> None:
        """The armed swing foot touched the floor: record the step it ends, start following the impact."""
        swing, opt, lay = 1 - self.stance, self.opt, self.lay
        q_minus, dq_minus = lay.state(qpos, qvel, self.stance)
        slip_end = lay.rolling_x(qpos, self.stance)
        self.pending = StepRecord(
            index=len(self.steps),
            t_touchdown=t,
            period=t - self.t_step_start,
            step_length=lay.step_length(q_minus, qpos, self.stance),
            dq1_minus=float(dq_minus[0]),
            q_minus=q_minus.tolist(),
            dq_minus=dq_minus.tolist(),
            peak_torque=self.peak_tau,
            peak_normal_force=float(self.peak_f),
            slip=float(slip_end - self.slip_start),
            impulse=None,
            stance_off_time=self.off_time,
        )
        v_z = lay.foot_normal_velocity(qpos, qvel, swing)
        self.touch = Touchdown(
            leg=swing,
            t_first=t,
            v_approach=v_z,
            end_fraction=opt.impact_end,
            t_max=opt.impact_max,
            impulse_window=opt.impulse_window,
        )
        self.impact_x0 = lay.rolling_x(qpos, swing)
        if opt.impact_torque == "zero":
            self.p.set_motors(*(0.0,) * lay.n_motors)  # passive impact from the next physics step on

    def switch(self) -> None:
        """The impact is over: the touching-down leg becomes the stance leg."""
        td, rec = self.touch, self.pending
        rec.impact_duration, rec.bounces = float(td.duration), int(td.bounces)
        x_switch = self.feet.rolling_x(td.leg)
        rec.impact_slip = x_switch - self.impact_x0
        self.steps.append(rec)
        if self.saturation is not None:
            self.saturation.step_done()
        if self.progress is not None:
            self.progress(
                f"step {rec.index}: t={rec.t_touchdown:.3f} s period {rec.period:.4f} s length "
                f"{rec.step_length:.4f} m dq1- {rec.dq1_minus:.4f} rad/s impact "
                f"{1e3 * rec.impact_duration:.2f} ms"
            )
        self.feet.enable(self.stance, False)
        self.stance, self.armed, self.past_arm = td.leg, False, False
        self.t_switch, self.bounce_rec, self.stance_on = float(self.p.time), rec, True
        self.touch, self.pending = None, None
        if td.integrating(float(self.p.time)):
            self.open_imp = (td, rec)
        else:
            rec.impulse = td.impulse.tolist()
        q, dq = self.lay.state(self.p.qpos(), self.p.qvel(), self.stance)
        self.switched = (rec, q, dq)
        if self.controller is not None:
            self.controller.on_impact(q, dq)
        self._new_step(td.t_first, x_switch)

    def sample_array(self) -> np.ndarray:
        """The trajectory samples in their order as one (samples, the layout's ``traj_columns``) array."""
        cols = self.lay.traj_columns
        parts = [
            np.concatenate(list(g)) if block else np.array(list(g), dtype=float).reshape(-1, cols)
            for block, g in itertools.groupby(self.samples, lambda x: isinstance(x, np.ndarray))
        ]
        return np.concatenate(parts) if parts else np.zeros((0, cols))

    def result(self, reference: OrbitReference | None) -> RunResult:
        """The run's records, status and info (the orbit check included)."""
        warn = self.p.warnings()
        if self.status == "ok" and warn:
            self.stop("diverged", f"{self.p.label} warnings: {', '.join(warn)}")
        if self.status == "ok" and len(self.steps) < self.n_steps:
            self.stop("no_impact", f"only {len(self.steps)} of {self.n_steps} steps")
        if self.open_imp is not None:
            self.open_imp[1].impulse = self.open_imp[0].impulse.tolist()
        self.status, self.message, verdict = conclude(
            self.status,
            self.message,
            self.steps,
            reference,
            self.opt,
            self.saturation,
            friction=self.p.friction(),
            contact=True,
            timestep=self.dt,
        )
        traj = self.lay.trajectory([self.sample_array()]) if self.opt.record_traj else {}
        info = {
            "timestep": self.dt,
            "control_dt": self.p.control_dt,
            "substeps": self.nsub,
            "ticks": self.ticks,
            "sim_time": float(self.p.time),
            "options": dataclasses.asdict(self.opt),
            "warnings": warn,
            **self.p.info(),
            **verdict,
        }
        return RunResult(
            engine=self.p.engine, status=self.status, message=self.message, steps=self.steps, traj=traj, info=info
        )
