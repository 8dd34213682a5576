"""Controller in the loop: the analytic HZD controller walking the MJCF walker in MuJoCo.

Loop (one iteration per control period, default 1 kHz):

1. read MuJoCo's (qpos, qvel), map them to seed coordinates for the current
   stance leg (:mod:`walker_mj.sim.mujoco_model`);
2. compute u = (u2, u3) with the HZD controller on the analytic model (a scalar
   re-implementation of :meth:`HZDController.torque`, equal to it to rounding,
   see :class:`FastHZD`), map u to the two hip motor torques;
3. hold the torques over the physics substeps (zero-order hold) with
   ``mujoco.mj_step(m, d, nstep)``;
4. bookkeeping: arming of the swing foot's floor collision (the mid-stance
   pass assumption of ``models/README.md``), touchdown from MuJoCo's contact
   forces (the swing foot's touch sensor) with a debounce, stance switch,
   falls, scuffs, divergence.

Near touchdown (armed swing foot within ``fine_zone`` of the floor) and during
the impact transient the substeps are taken one by one, so touchdown time,
pre-impact state and the touchdown impulse are resolved at the physics timestep;
elsewhere no Python runs per substep.

The impact takes a few milliseconds in MuJoCo.  What the controller does between
the first contact and the stance switch is an option (``impact_torque``):
``"zero"`` (passive impact, like the ideal model where finite torques give no
impulse), ``"hold"`` (keep the last torque) or ``"old"`` (keep running the
old stance leg's law).  ``debounce`` sets how long the contact must persist
before the switch; ``debounce=0`` switches at the first contact.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from walker_mj.control.hzd import HZDController
from walker_mj.exceptions import SimulationError
from walker_mj.model.three_link import ThreeLinkModel
from walker_mj.params import WalkerParams
from walker_mj.sim.mujoco_model import MujocoWalker
from walker_mj.sim.mujoco_settings import MujocoSettings, default_settings
from walker_mj.sim.records import ARM_DISTANCE, RunResult, StepRecord

IMPACT_TORQUES = ("zero", "hold", "old")


@dataclasses.dataclass
class MujocoOptions:
    """Settings of a controller-in-the-loop run.

    The MuJoCo side (timestep, contact, foot radius, control period, torque limit) is
    :class:`~walker_mj.sim.mujoco_settings.MujocoSettings`, built into the walker.

    Attributes:
        debounce: The swing foot's contact must persist this long before the stance
            switch [s]; a shorter touch (bounce) is ignored.
        impact_torque: Torque between first contact and the switch: "zero", "hold" or "old".
        release_at_contact: Switch the old stance foot's floor collision off at the swing
            foot's first contact (the ideal impact's assumption: the old stance foot leaves
            without an impulse); False keeps it until the stance switch.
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

    debounce: float = 2e-3
    impact_torque: str = "zero"
    release_at_contact: bool = True
    t_max_step: float = 2.0
    fall_height: float = 0.5
    torso_limit: float = 0.5 * math.pi
    scuff_depth: float | None = 5e-3
    fine_zone: float = 0.02
    impulse_window: float = 0.01
    record_traj: bool = True

    def validate(self) -> None:
        """Raise :class:`SimulationError` naming the first bad field."""
        for name in ("t_max_step", "fall_height", "torso_limit", "fine_zone"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise SimulationError(f"option '{name}' must be positive, got {v!r}")
        for name in ("debounce", "impulse_window"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise SimulationError(f"option '{name}' must be >= 0, got {v!r}")
        for name in ("scuff_depth",):
            v = getattr(self, name)
            if v is not None and not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise SimulationError(f"option '{name}' must be positive or None, got {v!r}")
        if self.impact_torque not in IMPACT_TORQUES:
            raise SimulationError(f"option 'impact_torque' must be one of {', '.join(IMPACT_TORQUES)}, "
                                  f"got {self.impact_torque!r}")


class FastHZD:
    """Scalar (pure-Python) evaluation of :meth:`HZDController.torque`.

    Same law, same analytic model, same gains and saturation; it avoids numpy's
    per-call overhead on 3x3 problems (about 5x faster), so that the control
    loop costs less than the physics it drives.  A test checks it against
    :meth:`HZDController.torque`.
    """

    def __init__(self, controller: HZDController) -> None:
        model, vc = controller.model, controller.vc
        self.P = [[float(x) for x in row] for row in model._P]
        self.gp = [float(model.params.g * x) for x in model._p1]
        c0, c1, c2 = vc._poly
        self.c0 = [[float(x) for x in row[::-1]] for row in c0]  # highest power first (Horner)
        self.c1 = [[float(x) for x in row[::-1]] for row in c1]
        self.c2 = [[float(x) for x in row[::-1]] for row in c2]
        self.q1p = vc.q1_plus
        self.inv_dth = 1.0 / vc.dtheta
        self.kp, self.kd = controller.kp, controller.kd
        self.limit = controller.torque_limit

    def phase(self, q1: float) -> float:
        """Gait phase s(q1)."""
        return (q1 - self.q1p) * self.inv_dth

    def torque(self, q1: float, q2: float, q3: float, d1: float, d2: float, d3: float) -> tuple[float, float]:
        """u = (u2, u3) [N m] at seed state (q [rad], dq [rad/s])."""
        cos, sin = math.cos, math.sin
        s = (q1 - self.q1p) * self.inv_dth
        b = []
        for coeffs in (self.c0, self.c1, self.c2):
            vals = []
            for row in coeffs:
                acc = 0.0
                for c in row:
                    acc = acc * s + c
                vals.append(acc)
            b.append(vals)
        k = self.inv_dth
        b0, b1 = b[0]
        db0, db1 = b[1][0] * k, b[1][1] * k
        ddb0, ddb1 = b[2][0] * k * k, b[2][1] * k * k
        # absolute angles and rates
        p0, p1, p2 = q1, q1 + q2, q1 + q3
        w0, w1, w2 = d1, d1 + d2, d1 + d3
        P = self.P
        c01, c02, c12 = cos(p0 - p1), cos(p0 - p2), cos(p1 - p2)
        s01, s02, s12 = sin(p0 - p1), sin(p0 - p2), sin(p1 - p2)
        X00, X11, X22 = P[0][0], P[1][1], P[2][2]
        X01, X02, X12 = P[0][1] * c01, P[0][2] * c02, P[1][2] * c12
        # H in absolute angles: sum_l P_kl sin(p_k - p_l) w_l^2 - g p1_k sin p_k
        w0s, w1s, w2s = w0 * w0, w1 * w1, w2 * w2
        gp = self.gp
        h0 = P[0][1] * s01 * w1s + P[0][2] * s02 * w2s - gp[0] * sin(p0)
        h1 = -P[0][1] * s01 * w0s + P[1][2] * s12 * w2s - gp[1] * sin(p1)
        h2 = -P[0][2] * s02 * w0s - P[1][2] * s12 * w1s - gp[2] * sin(p2)
        # D = W^T X W, H = W^T h
        D00 = X00 + X11 + X22 + 2.0 * (X01 + X02 + X12)
        D01 = X01 + X11 + X12
        D02 = X02 + X12 + X22
        D11, D12, D22 = X11, X12, X22
        H0, H1, H2 = h0 + h1 + h2, h1, h2
        # inverse of the symmetric D by cofactors
        A00 = D11 * D22 - D12 * D12
        A01 = D02 * D12 - D01 * D22
        A02 = D01 * D12 - D02 * D11
        A11 = D00 * D22 - D02 * D02
        A12 = D01 * D02 - D00 * D12
        A22 = D00 * D11 - D01 * D01
        det = D00 * A00 + D01 * A01 + D02 * A02
        inv = 1.0 / det
        # free acceleration -D^-1 H
        f0 = -(A00 * H0 + A01 * H1 + A02 * H2) * inv
        f1 = -(A01 * H0 + A11 * H1 + A12 * H2) * inv
        f2 = -(A02 * H0 + A12 * H1 + A22 * H2) * inv
        # D^-1 B: columns 1 and 2 of D^-1
        g01, g11, g21 = A01 * inv, A11 * inv, A12 * inv
        g02, g12, g22 = A02 * inv, A12 * inv, A22 * inv
        d1s = d1 * d1
        lf2h0 = -db0 * f0 + f1 - ddb0 * d1s
        lf2h1 = -db1 * f0 + f2 - ddb1 * d1s
        L00 = -db0 * g01 + g11
        L01 = -db0 * g02 + g12
        L10 = -db1 * g01 + g21
        L11 = -db1 * g02 + g22
        e0 = q2 - b0
        e1 = q3 - b1
        de0 = d2 - db0 * d1
        de1 = d3 - db1 * d1
        r0 = -self.kp * e0 - self.kd * de0 - lf2h0
        r1 = -self.kp * e1 - self.kd * de1 - lf2h1
        ldet = L00 * L11 - L01 * L10
        u2 = (L11 * r0 - L01 * r1) / ldet
        u3 = (L00 * r1 - L10 * r0) / ldet
        lim = self.limit
        if lim is not None:
            u2 = -lim if u2 < -lim else (lim if u2 > lim else u2)
            u3 = -lim if u3 < -lim else (lim if u3 > lim else u3)
        return u2, u3


def _warnings(d: mujoco.MjData) -> list[str]:
    """Names of the MuJoCo warnings raised so far."""
    out = []
    for i in range(int(mujoco.mjtWarning.mjNWARNING)):
        if d.warning[i].number > 0:
            out.append(mujoco.mjtWarning(i).name)
    return out


def run_mujoco(walker: MujocoWalker, controller: HZDController, q0, dq0, n_steps: int,
               options: MujocoOptions | None = None, progress=None, hook=None, measure=None) -> RunResult:
    """Walk ``n_steps`` steps of the MJCF walker under ``controller``, from seed state (q0, dq0).

    Args:
        walker: The MuJoCo model and data (its data is reset and overwritten).
        controller: HZD controller on an analytic model (may differ from the plant).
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

    Returns:
        A :class:`RunResult` (engine "mujoco"); falls, scuffs, divergence and
        missing impacts are statuses, never exceptions.
    """
    opt = options or MujocoOptions()
    opt.validate()
    if isinstance(n_steps, bool) or not isinstance(n_steps, (int, np.integer)) or n_steps < 1:
        raise SimulationError(f"n_steps must be a positive integer, got {n_steps!r}")
    m, d = walker.model, walker.data
    dt = float(m.opt.timestep)
    nsub = walker.substeps
    fast = FastHZD(controller)
    r = walker.r
    rho = walker.foot_radius
    pi = math.pi
    fall_z = opt.fall_height * r
    n_debounce = int(round(opt.debounce / dt))
    n_impulse = int(round(opt.impulse_window / dt))

    mujoco.mj_resetData(m, d)
    q0 = np.asarray(q0, dtype=float)
    dq0 = np.asarray(dq0, dtype=float)
    # the stance foot sphere rests on the floor (its lowest point at z = 0)
    walker.set_foot_collision(0, True)
    walker.set_foot_collision(1, False)
    walker.set_state(0, q0, dq0, foot=(0.0, rho * (1.0 - math.cos(q0[0]))))

    qpos, qvel, ctrl, sd, gx = d.qpos, d.qvel, d.ctrl, d.sensordata, d.geom_xpos
    touch = walker.touch_adr
    fgeom = walker.foot_geom
    force6 = np.zeros(6)
    state_sig = mujoco.mjtState.mjSTATE_INTEGRATION
    state_buf = np.zeros(mujoco.mj_stateSize(m, state_sig))

    steps: list[StepRecord] = []
    samples: list[tuple] = []
    stance = 0
    status, message = "ok", ""
    t_step_start = 0.0
    armed = False
    pending = 0          # substeps the swing foot has been in contact (0: none)
    t_first = 0.0
    q_minus = dq_minus = None
    impulse_left = 0     # substeps of impulse integration left
    impulse = [0.0, 0.0]
    imp_geom = -1
    impulse_for = None   # StepRecord that receives the impulse
    peak_u = 0.0
    peak_f = 0.0

    def stance_contact_x() -> float:
        # rolling-corrected contact point of the stance foot: x_centre + rho * absolute leg angle
        return float(gx[fgeom[stance], 0]) + rho * (float(qpos[2]) + float(qpos[3 + stance]))

    slip_start = stance_contact_x()
    u2 = u3 = 0.0
    tick = 0
    t_last = d.time
    try:
        while True:
            x = qpos.tolist()
            v = qvel.tolist()
            s_idx, w_idx = 3 + stance, 4 - stance
            ps = x[s_idx]
            q1 = x[2] + ps
            q2 = x[w_idx] - ps
            q3 = pi - ps
            dps = v[s_idx]
            d1 = v[2] + dps
            d2 = v[w_idx] - dps
            d3 = -dps
            if not (math.isfinite(q1) and math.isfinite(q2) and math.isfinite(d1) and math.isfinite(d2)
                    and math.isfinite(x[0]) and math.isfinite(x[1]) and math.isfinite(d3)):
                status, message = "diverged", f"non-finite state at t={d.time:.4f} s"
                break
            t = d.time
            # ---- falls and timeouts
            if x[1] + r < fall_z:
                status, message = "fell", f"hip below {fall_z:.2f} m at t={t:.3f} s"
                break
            if abs(x[2]) > opt.torso_limit:
                status, message = "fell", f"torso past {opt.torso_limit:.2f} rad at t={t:.3f} s"
                break
            if t - t_step_start > opt.t_max_step:
                status, message = "no_impact", f"step {len(steps)}: no impact within {opt.t_max_step:.2f} s"
                break
            # ---- arming and scuffs (swing foot geometry)
            swing = 1 - stance
            foot_h = float(gx[fgeom[swing], 2]) - rho
            if not armed:
                if r * (math.sin(q1 + q2) - math.sin(q1)) >= ARM_DISTANCE:
                    armed = True
                    walker.set_foot_collision(swing, True)
                elif opt.scuff_depth is not None and foot_h < -opt.scuff_depth:
                    status = "scuffed"
                    message = (f"step {len(steps)}: swing foot {-foot_h * 1000:.1f} mm below the floor "
                               f"before the guard is armed at t={t:.3f} s")
                    break
            # ---- control (zero-order hold over the control period)
            if hook is not None:
                hook(walker, len(steps), fast.phase(q1))
            if pending and opt.impact_torque != "old":
                if opt.impact_torque == "zero":
                    u2 = u3 = 0.0
            else:
                if measure is None:
                    u2, u3 = fast.torque(q1, q2, q3, d1, d2, d3)
                else:
                    u2, u3 = fast.torque(*measure(q1, q2, q3, d1, d2, d3))
            if not (math.isfinite(u2) and math.isfinite(u3)):
                status, message = "diverged", f"non-finite torque at t={t:.4f} s"
                break
            ctrl[stance] = -u2 - u3
            ctrl[swing] = u2
            au = abs(u2) if abs(u2) > abs(u3) else abs(u3)
            if au > peak_u:
                peak_u = au
            if opt.record_traj:
                samples.append((t, q1, q2, q3, d1, d2, d3, u2, u3, stance, x[0] + r * math.sin(q1),
                                x[1] + r - r * math.cos(q1), fast.phase(q1), *x))
            # ---- physics
            fine = armed and (foot_h < opt.fine_zone or pending or impulse_left)
            if not fine and not impulse_left:
                mujoco.mj_step(m, d, nsub)
                f = sd[touch[stance]]
                if f > peak_f:
                    peak_f = f
            else:
                switched = False
                for _ in range(nsub):
                    watch = armed and not pending and not switched
                    if watch:
                        xs, vs, ts = qpos.copy(), qvel.copy(), d.time
                        if opt.release_at_contact:
                            mujoco.mj_getState(m, d, state_buf, state_sig)
                    mujoco.mj_step(m, d)
                    if watch and sd[touch[swing]] > 0.0 and opt.release_at_contact:
                        # first contact of the swing foot: redo this substep without the old
                        # stance foot (the ideal impact's assumption: it leaves without an
                        # impulse; even 20 us of its contact during the impact shifts the
                        # new swing leg's rate by several %)
                        mujoco.mj_setState(m, d, state_buf, state_sig)
                        walker.set_foot_collision(stance, False)
                        mujoco.mj_step(m, d)
                    if impulse_left:
                        impulse_left -= 1
                        _add_impulse(m, d, imp_geom, force6, impulse, dt)
                        if not impulse_left and impulse_for is not None:
                            impulse_for.impulse = [impulse[0], impulse[1]]
                    f = sd[touch[stance]]
                    if f > peak_f:
                        peak_f = f
                    if switched:
                        continue
                    if armed and sd[touch[swing]] > 0.0:
                        if not pending:
                            pending = 1
                            t_first = ts
                            q_minus, dq_minus, _, _ = walker.seed_state(stance, _FakeData(xs, vs))
                            impulse = [0.0, 0.0]
                            imp_geom = fgeom[swing]
                            impulse_for = None
                            impulse_left = n_impulse
                            if opt.impact_torque == "zero":
                                ctrl[0] = ctrl[1] = 0.0  # passive impact from this substep on
                            if impulse_left:  # this substep's contact force is already applied
                                impulse_left -= 1
                                _add_impulse(m, d, imp_geom, force6, impulse, dt)
                        else:
                            pending += 1
                        if pending > n_debounce:
                            # ---- stance switch
                            slip = stance_contact_x() - slip_start
                            length = r * (math.sin(q_minus[0] + q_minus[1]) - math.sin(q_minus[0]))
                            rec = StepRecord(
                                index=len(steps), t_touchdown=t_first, period=t_first - t_step_start,
                                step_length=length, dq1_minus=float(dq_minus[0]), q_minus=q_minus.tolist(),
                                dq_minus=dq_minus.tolist(), peak_torque=peak_u, peak_normal_force=float(peak_f),
                                slip=float(slip), impulse=None)
                            steps.append(rec)
                            if impulse_left:
                                impulse_for = rec
                            else:
                                rec.impulse = [impulse[0], impulse[1]]
                            if progress is not None:
                                progress(f"step {rec.index}: t={t_first:.3f} s period {rec.period:.4f} s "
                                         f"length {length:.4f} m dq1- {rec.dq1_minus:.4f} rad/s")
                            walker.set_foot_collision(stance, False)
                            stance = swing
                            swing = 1 - stance
                            armed = False
                            pending = 0
                            t_step_start = t_first
                            peak_u = 0.0
                            peak_f = 0.0
                            slip_start = stance_contact_x()
                            switched = True
                    elif pending:
                        # contact lost before the debounce ended: a bounce, not a touchdown
                        pending = 0
                        walker.set_foot_collision(stance, True)
                if len(steps) >= n_steps and not impulse_left:
                    break
            if d.time < t_last:  # MuJoCo resets the data on bad accelerations
                status, message = "diverged", f"MuJoCo reset the simulation ({', '.join(_warnings(d))})"
                break
            t_last = d.time
            tick += 1
            if len(steps) >= n_steps and not impulse_left:
                break
    except (FloatingPointError, ZeroDivisionError, ValueError, np.linalg.LinAlgError) as exc:
        status, message = "diverged", f"{type(exc).__name__}: {exc} at t={d.time:.4f} s"
    warn = _warnings(d)
    if status == "ok" and warn:
        status, message = "diverged", f"MuJoCo warnings: {', '.join(warn)}"
    if status == "ok" and len(steps) < n_steps:
        status, message = "no_impact", f"only {len(steps)} of {n_steps} steps"
    if impulse_for is not None and impulse_for.impulse is None:
        impulse_for.impulse = [impulse[0], impulse[1]]
    traj = {}
    if opt.record_traj:
        a = np.array(samples, dtype=float).reshape(-1, 18)
        traj = {"t": a[:, 0], "q": a[:, 1:4], "dq": a[:, 4:7], "u": a[:, 7:9], "stance": a[:, 9].astype(int),
                "foot_x": a[:, 10], "foot_z": a[:, 11], "s": a[:, 12], "qpos": a[:, 13:18]}
    info = {"timestep": dt, "control_dt": walker.control_dt, "substeps": nsub, "ticks": tick,
            "sim_time": float(d.time), "options": dataclasses.asdict(opt), "warnings": warn,
            "mujoco": walker.effective}
    return RunResult(engine="mujoco", status=status, message=message, steps=steps, traj=traj, info=info)


def _add_impulse(m, d, geom: int, force6: np.ndarray, impulse: list, dt: float) -> None:
    """Add dt times the world (x, z) contact force on ``geom`` to ``impulse`` [N s]."""
    for i in range(d.ncon):
        c = d.contact[i]
        g1, g2 = c.geom
        if g1 == geom or g2 == geom:
            mujoco.mj_contactForce(m, d, i, force6)
            fw = c.frame.reshape(3, 3).T @ force6[:3]  # force of geom1 on geom2, world frame
            sign = 1.0 if g2 == geom else -1.0
            impulse[0] += sign * fw[0] * dt
            impulse[1] += sign * fw[2] * dt


class _FakeData:
    """(qpos, qvel) holder for :meth:`MujocoWalker.seed_state` on a saved state."""

    def __init__(self, qpos, qvel) -> None:
        self.qpos, self.qvel = qpos, qvel


def split_overrides(overrides: dict) -> tuple[dict, dict]:
    """Split keyword overrides into (MujocoSettings fields, MujocoOptions fields)."""
    names = {f.name for f in dataclasses.fields(MujocoSettings)} - {"name"}
    return ({k: v for k, v in overrides.items() if k in names},
            {k: v for k, v in overrides.items() if k not in names})


def simulate_mujoco(gait, n_steps: int, kp: float = 3200.0, kd: float = 320.0,
                    params: WalkerParams | None = None, options: MujocoOptions | None = None,
                    progress=None, settings: MujocoSettings | None = None, **overrides) -> RunResult:
    """Walk a gait in MuJoCo from its post-impact state (the ``simulate --engine mujoco`` entry).

    Args:
        gait: A :class:`~walker_mj.gait.gaitfile.Gait`.
        n_steps: Number of steps.
        kp, kd: HZD gains [1/s^2, 1/s].
        params: Plant parameters (default: the gait's); the controller always uses
            the gait's parameters.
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
    st = (settings or default_settings()).replace(**set_kw)
    opt = dataclasses.replace(options or MujocoOptions(), **opt_kw)
    opt.validate()
    walker = MujocoWalker(params or gait.params, scene=True, settings=st)
    ctrl = HZDController(ThreeLinkModel(gait.params), gait.vc, kp=kp, kd=kd, torque_limit=st.torque_limit)
    q0, dq0 = gait.post_impact_state()
    return run_mujoco(walker, ctrl, q0, dq0, n_steps, opt, progress=progress)
