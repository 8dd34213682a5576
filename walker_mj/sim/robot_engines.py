"""A robot's gait (:class:`~walker_mj.gait.robot_gait.RobotGait`) in each engine.

The registry's runners (:mod:`walker_mj.engines`) hand a gait here: MuJoCo and Drake walk it through the one walking
loop (:func:`walker_mj.walk.loop.walk`) on the robot's generated MJCF, judged against the zero dynamics' orbit; the
ideal engine (:func:`run_ideal`) is :func:`~walker_mj.sim.planar_ideal.simulate_planar`, one step at a time, its
verdict mapped onto the shared statuses and records; a walk on the designed orbit gets its trajectory from the orbit
(:func:`orbit_trajectory`, for the video's ghost).
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import cumulative_trapezoid, solve_ivp

from walker_mj.sim import drake_sim, mujoco_sim, planar_compiled
from walker_mj.sim.drake_model import DrakeContact, DrakeWalker  # pydrake itself is imported on use (an extra)
from walker_mj.control.planar import PlanarHZDController
from walker_mj.walk.outcome import OrbitRule, Saturation, conclude
from walker_mj.sim.planar_ideal import closed_loop_law, simulate_planar
from walker_mj.walk.records import RunResult, StepRecord
from walker_mj.util.arguments import mapping
from walker_mj.walk.loop import check_steps
from walker_mj.walk.rules import WalkOptions

IDEAL_STATUS = {
    "no touchdown": "no_impact",
    "early touchdown": "scuffed",
    "impulse outside the friction cone": "lost_contact",
    "stance foot lifts off": "lost_contact",
    "fell": "fell",
}
"""The robot-generic ideal engine's verdicts as the shared statuses (:data:`walker_mj.walk.outcome.STATUSES`)."""


FLOOR_TOLERANCE = 1e-6
"""How far under the floor [m] the ideal engine's swing foot may be at its touchdown (the integration's rounding):
deeper, its guard armed with the foot already in the ground (it went through the floor at the mid-stance pass), a
ground strike that ends the walk ``scuffed``."""


IDEAL_SETTINGS = {"rtol": 1e-10, "atol": 1e-10, "t_max_step": 2.0, "method": "auto", "sample_dt": None, "mu": None}
"""The ideal engine's settings and their defaults: the integrator's tolerances, the longest step [s] (then
``no_impact``), the law's ``method`` (:data:`~walker_mj.sim.planar_ideal.METHODS`), ``sample_dt`` [s] the spacing of
the sampled trajectory (None: a walk on the designed orbit is drawn from the orbit, :func:`orbit_trajectory`; a
number: every step integrated again and sampled, :func:`sampled`), ``mu`` the floor's friction coefficient for the
impulse's and the stance foot's cone (None: the gait's design mu)."""


def run_ideal(gait, steps: int, ctrl, progress=None, start=None, settings=None) -> RunResult:
    """Walk ``steps`` steps of the ideal hybrid model under ``ctrl`` on the gait's model: the gait's HZD law, unlimited
    (:class:`~walker_mj.control.planar.PlanarHZDController`: the compiled phase at its gains; the controller's own law,
    on solve_ivp, in a step whose impact-aware correction is armed: ``on_impact`` at each step), or any controller of
    the robot's coordinates (a motor limit, the CLF-QP, a plugin's law: integrated by solve_ivp, the limit's ticks a
    ``saturated`` status); the robot :func:`~walker_mj.gait.robot_gait.robot_gait` checked to be the one given (or
    recomputed for it); the impact's and the stance foot's friction cone is the settings' ``mu`` (default the gait's
    design mu; a stance foot pulling on the floor ends the walk ``lost_contact``, one needing more friction reads
    ``slipping``, a walk off the designed orbit keeps ``other_orbit`` and says it; a hip or torso at the floor, or no
    touchdown as the phase runs backwards, ``fell``); ``start``: a state (q0, dq0) off the designed one (then no orbit
    is judged); ``settings``: :data:`IDEAL_SETTINGS`' keys (another refused in one line)."""
    hzd, model = gait.hzd, gait.model()
    opts = IDEAL_SETTINGS | mapping("settings", settings, IDEAL_SETTINGS)
    mu = gait.mu if opts["mu"] is None else float(opts["mu"])
    plain = isinstance(ctrl, PlanarHZDController) and ctrl.torque_limit is None and ctrl.hzd is hzd
    kp, kd = (ctrl.kp, ctrl.kd) if plain else (1.0, 1.0)  # the compiled phase's gains (unused by another law)
    saturation = Saturation(ctrl)
    q, dq = gait.post_impact_state() if start is None else (np.asarray(start[0], float), np.asarray(start[1], float))
    records, starts, t, status, message, slip = [], [], 0.0, "ok", "", ""
    fall = path_fall(gait, WalkOptions())
    phase = (mu, opts["t_max_step"], opts["rtol"], opts["atol"], opts["method"])  # simulate_planar's settings
    for k in range(0 if fall else check_steps(steps)):
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(dq))):  # the integrators would not end on it
            status, message = "diverged", f"step {k}: non-finite state at its start"
            break
        ctrl.on_impact(q, dq)  # each step starts from a post-impact state, as in the walking loop
        # the HZD law's compiled phase (its impact-aware correction armed in it), else the controller's law (solve_ivp)
        corr = getattr(ctrl, "corr_packed", None) if plain else None
        compiled = plain and ctrl.compiled is not None and opts["method"] != "reference"
        law = None if plain and (corr is None or compiled) else ctrl
        w = simulate_planar(hzd, q, dq, 1, kp, kd, *phase, law, correction=corr if law is None else None)
        saturation.step_done()
        starts.append((q, dq))
        strike = _ground_strike(hzd.model, w)
        if strike:
            status, message = "scuffed", f"step {k}: {strike}"
            break
        slip = slip or (w.status == "stance foot slips" and f"step {k}: {w.detail}")
        if w.status not in ("ok", "stance foot slips"):
            status, message = IDEAL_STATUS.get(w.status, "diverged"), f"step {k}: {w.detail or w.status}"
            break
        qm, dqm, period = w.q_minus[0], w.dq_minus[0], w.periods[0]
        t += period
        records.append(
            StepRecord(
                index=k,
                t_touchdown=t,
                period=period,
                step_length=float(model.step_advance(qm)),
                dq1_minus=float(dqm[0]),
                q_minus=qm.tolist(),
                dq_minus=dqm.tolist(),
                peak_torque=w.peak_torque,
                peak_normal_force=float(w.stats[planar_compiled.ST_PEAK]),
                impulse=w.impulses[0].tolist(),
            )
        )
        if progress is not None:
            progress(f"step {k}: t={t:.3f} s period {period:.4f} s dq1- {dqm[0]:.4f} rad/s")
        q, dq, _ = model.impact(qm, dqm)
    if fall:
        status, message = "fell", fall
    reference = gait.reference() if start is None else None
    status, message, info = conclude(status, message, records, reference, OrbitRule(), saturation)
    if slip and status in ("ok", "saturated"):  # every step walked on a pinned foot that needed more friction than mu
        status, message = "slipping", f"walked {len(records)} steps, the stance foot slipping: {slip}"
    elif slip and status == "other_orbit":
        message += f"; the stance foot would slip: {slip}"
    traj = _trajectory(gait, records, starts, opts, ctrl, kp, kd, start, plain)
    info = {**gait.identity(), "gait": gait.name, **_gains(ctrl), **info}
    return RunResult(engine="ideal", status=status, message=message, steps=records, traj=traj, info=info)


def _ground_strike(model, w) -> str:
    """Why the step's touchdown is a ground strike ('' where the swing foot touched down at the floor): its guard
    armed with the foot more than :data:`FLOOR_TOLERANCE` under the floor."""
    if not w.q_minus:
        return ""
    q = w.q_minus[0]
    depth = -float((model.swing_foot(q) - model.contact_point(q))[1])
    if depth <= FLOOR_TOLERANCE:
        return ""
    return (
        f"swing foot {1e3 * depth:.2f} mm below the floor when its guard armed at t={w.periods[0]:.4f} s "
        "(it went through the ground during the mid-stance pass: a ground strike)"
    )


def _trajectory(gait, records, starts, opts, ctrl, kp, kd, start, plain: bool) -> dict:
    """The walk's trajectory (:func:`sampled` under ``ctrl``'s own law where it is not the plain HZD law or arms an
    impact-aware correction at each impact, else under the compiled law), or the orbit's (:func:`orbit_trajectory`)."""
    if opts["sample_dt"] is not None:
        corrects = getattr(ctrl, "correction_phase", None) is not None
        return sampled(gait, records, starts, opts, None if plain and not corrects else ctrl, kp, kd)
    return orbit_trajectory(gait, records) if records and start is None and len(records) == len(starts) else {}


def sampled(gait, records, starts, opts, controller, kp, kd) -> dict[str, np.ndarray]:
    """The walk's own trajectory: each step from its recorded start integrated again (DOP853 at the engine's
    tolerances, dense output) over its period (the last, unfinished step to ``t_max_step``) and sampled every
    ``sample_dt`` plus its end: arrays ``t``, ``q``, ``dq``, ``u``, ``stance``, ``foot_x``, ``s``."""
    hzd, n = gait.hzd, gait.hzd.model.n
    law = closed_loop_law(hzd, kp, kd, opts["method"], controller)
    cols = {k: [] for k in ("t", "q", "dq", "u", "stance", "foot_x", "s")}
    t0 = x0 = 0.0

    def rhs(_t, x):
        return np.concatenate([x[n:], law(x[:n], x[n:])[1]])

    for k, (q, dq) in enumerate(starts):
        if controller is not None:
            controller.on_impact(q, dq)  # the step's own correction, as the walk armed it
        T = records[k].period if k < len(records) else opts["t_max_step"]
        y0 = np.concatenate([q, dq])
        sol = solve_ivp(rhs, (0.0, T), y0, method="DOP853", rtol=opts["rtol"], atol=opts["atol"], dense_output=True)
        ts = np.append(np.arange(0.0, sol.t[-1], opts["sample_dt"]), sol.t[-1])
        x = sol.sol(ts).T
        u = np.array([law(a[:n], a[n:])[0] for a in x])
        step = (t0 + ts, x[:, :n], x[:, n:], u, np.full(ts.size, k % 2), np.full(ts.size, x0), hzd.phase(x[:, :n]))
        for key, v in zip(cols, step):
            cols[key].append(np.asarray(v))
        if k < len(records):
            t0, x0 = records[k].t_touchdown, x0 + records[k].step_length
    if not starts:
        return {}
    out = {k: np.concatenate(v) for k, v in cols.items()}
    out["tau"] = hzd.motor_torque(out["u"])
    return out


def _gains(ctrl) -> dict:
    """The controller's output gains where it has them (a plugin's law may have none)."""
    return {k: float(getattr(ctrl, k)) for k in ("kp", "kd") if isinstance(getattr(ctrl, k, None), (int, float))}


def _orbit_times(gait) -> np.ndarray:
    """Time from the step's start at each point of the zero dynamics' phase grid on the designed orbit [s]."""
    return gait.hzd.dtheta * cumulative_trapezoid(1.0 / gait.orbit["w"], gait.zero_dynamics.s, initial=0.0)


def path_fall(gait, options) -> str:
    """The walking loop's fall rules (``options``: :class:`~walker_mj.walk.rules.WalkOptions`' ``torso_limit`` from
    upright and ``fall_height`` of the leg's length for the hip) on the gait's virtual-constraint path q(s), the
    path an ideal walk from the designed post-impact state follows: '' where it stands, else why it fell and when."""
    model, q = gait.hzd.model, gait.orbit["q"]
    pitch = np.angle(np.exp(1j * (model.phi(q)[:, model.tree.torso] - np.pi)))
    low = model.hip(q)[:, 1] < options.fall_height * gait.plant.leg_length
    over = np.abs(pitch) > options.torso_limit
    if not (low.any() or over.any()):
        return ""
    k = int(np.argmax(low | over))
    t = abs(float(_orbit_times(gait)[k]))
    if over[k]:
        return f"torso past {options.torso_limit:.2f} rad at t={t:.3f} s (on the gait's path, s = {gait.zero_dynamics.s[k]:.2f})"
    return f"hip below {options.fall_height * gait.plant.leg_length:.2f} m at t={t:.3f} s (on the gait's path)"


def orbit_trajectory(gait, records: list[StepRecord]) -> dict[str, np.ndarray]:
    """The trajectory of an ideal walk on the designed orbit: each walked step is the orbit's path q(s) on the zero
    dynamics' phase grid (the one path of the virtual constraints), timed by the orbit (t(s) = dtheta int ds / w,
    trapezoidal) scaled to the step's own period, from the step's start, the stance leg alternating and the stance
    foot advancing by the recorded step lengths: arrays ``t``, ``q``, ``dq``, ``u`` and ``tau`` (the orbit's inputs, as
    :func:`sampled` gives them), ``stance``, ``foot_x``, ``s``."""
    zd, o = gait.zero_dynamics, gait.orbit
    t_grid = _orbit_times(gait)
    cols = {k: [] for k in ("t", "q", "dq", "u", "tau", "stance", "foot_x", "s")}
    t0 = x0 = 0.0
    for k, rec in enumerate(records):
        scale = rec.period / t_grid[-1]
        step = (t0 + t_grid * scale, o["q"], o["dq"] / scale, o["u"], o["tau"], np.full(t_grid.size, k % 2))
        for key, v in zip(cols, (*step, np.full(t_grid.size, x0), zd.s)):
            cols[key].append(v)
        t0, x0 = rec.t_touchdown, x0 + rec.step_length
    return {k: np.concatenate(v) for k, v in cols.items()} if records else {}


run_mujoco = mujoco_sim.run_gait
"""The MuJoCo engine's walk of a gait (:func:`walker_mj.sim.mujoco_sim.run_gait`)."""


def run_drake(gait, steps: int, ctrl, progress=None, defaults: bool = False) -> RunResult:
    """Walk ``steps`` steps of the robot in Drake, its contact mapped from the MJCF at the gait's pre-impact state
    (``defaults``: Drake's own defaults, :meth:`~walker_mj.sim.drake_model.DrakeContact.defaults`)."""
    if defaults:
        contact = DrakeContact.defaults(robot=gait.plant)
    else:
        contact = DrakeContact.from_mujoco(None, gait.q_minus, robot=gait.plant)
    w, (q0, dq0) = DrakeWalker(contact=contact, robot=gait.plant), gait.post_impact_state()
    out = drake_sim.run_drake(w, ctrl, q0, dq0, steps, progress=progress, reference=gait.reference())
    out.info.update(**gait.identity(), gait=gait.name)
    return out
