"""Ideal hybrid simulator: rigid single support, instantaneous inelastic impacts.

Continuous phase: dx/dt = f(x) + g(x) u with the stance foot pinned.  Methods:
"compiled" runs the whole phase -- HZD law, plant closed form, DOP853 with event
location -- in a numba kernel (:mod:`walker_mj.sim.compiled`, extra ``walker_mj[fast]``);
"dop853" integrates the scalar closed form of the plant (:mod:`walker_mj.sim.scalar_plant`)
under the controller's scalar law (``controller.scalar()``) with scipy's Fortran DOP853
and exact event location (:mod:`walker_mj.sim.phase_integrator`), for any controller;
"auto" (the default) is "compiled" where it can run (numba installed, an
:class:`~walker_mj.control.hzd.HZDController`), else "dop853"; "solve_ivp" is the
reference (numpy right-hand side under ``scipy.integrate.solve_ivp``), kept to check
the fast paths.

Impact: when the swing foot reaches the ground moving down while the guard is armed
(swing foot at least :data:`~walker_mj.sim.records.ARM_DISTANCE` ahead of the stance
foot), the impact map with relabelling gives the next step's initial state, and the
engine calls ``controller.on_impact(q_plus, dq_plus)``.

Before the guard arms (the mid-stance pass) the floor is ignored for the swing foot.  A foot
that went under the floor there and is still under it when the guard arms has struck the
ground already: the run ends ``scuffed`` at the arming, naming the depth (more than
:data:`~walker_mj.sim.scalar_plant.FLOOR_TOLERANCE`; a foot at the floor and moving down there
touches down there).  The deepest unarmed dip of every step is recorded in
``info["unarmed_dip"]`` (sampled); it does not end the run (the model's mid-stance pass).

The pinned stance foot is only physical while the ground can push (normal force
Fy > 0) and, with a friction coefficient ``mu``, while |Fx| <= mu Fy; the impact
impulse must push too.  A run that needs otherwise ends ``lost_contact`` there.  A
step that exhausts its work budget (accepted integrator steps) or wall-clock budget
ends ``diverged``.  Falls and numerical failures end the run with a status, never an
exception.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from typing import Callable

import numpy as np
from scipy.integrate import solve_ivp

from walker_mj.control.base import Controller
from walker_mj.model.actuation import peak, to_motor
from walker_mj.model.scalar_form import ARMS_CLEAR, arming_verdict
from walker_mj.model.three_link import ThreeLinkModel
from walker_mj.sim import compiled
from walker_mj.sim.phase_integrator import ClosedLoopRHS, Event, hermite_sample, integrate_phase
from walker_mj.sim.outcome import OrbitReference, OrbitRule, Saturation, conclude
from walker_mj.sim.records import ARM_DISTANCE, RunResult, StepRecord
from walker_mj.sim.scalar_plant import FALL_HIP, FLOOR_TOLERANCE, ScalarPlant, arming_outcome
from walker_mj.util.limits import check_steps

ControllerLike = Controller | Callable[[np.ndarray, np.ndarray], np.ndarray]

METHODS = ("auto", "compiled", "dop853", "solve_ivp")


def scalar_law(controller: ControllerLike):
    """The controller's pure-float law f(q1, q2, q3, dq1, dq2, dq3) -> (u2, u3) [N m].

    A :class:`Controller` gives its own ``scalar()``; a plain callable (q, dq) -> u is wrapped.
    """
    if isinstance(controller, Controller):
        return controller.scalar()

    def law(q1, q2, q3, d1, d2, d3):
        u = controller(np.array([q1, q2, q3]), np.array([d1, d2, d3]))
        return float(u[0]), float(u[1])

    return law


def resolve_method(method: str, controller) -> str:
    """The method a run uses: "auto" becomes "compiled" where the kernel can run ``controller``, else "dop853".

    Raises:
        ValueError: for an unknown method, or "compiled" where the kernel cannot run (the reason).
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    why = compiled.why_not(controller) if method in ("auto", "compiled") else ""
    if method == "compiled" and why:
        raise ValueError(f"method 'compiled' cannot run here: {why}")
    if method == "auto":
        return "dop853" if why else "compiled"
    return method


def _events(plant: ScalarPlant) -> list[Event]:
    r = plant.r

    def touch(y, f):
        return plant.foot_height(y[0], y[1]), plant.foot_height_rate(y[0], y[1], y[3], y[4])

    def hip(y, f):
        return plant.hip_height(y[0]) - FALL_HIP * r, -r * math.sin(y[0]) * y[3]

    def reverse(y, f):
        return y[3], f[3]

    def arm(y, f):
        return plant.foot_ahead(y[0], y[1]) - ARM_DISTANCE, plant.foot_ahead_rate(y[0], y[1], y[3], y[4])

    return [Event("touch", touch, -1), Event("fall", hip, -1), Event("reverse", reverse, +1), Event("arm", arm, +1)]


def contact_check(plant: ScalarPlant, mu: float | None):
    """check(t, y, f, u2, u3) -> '' or why the pinned stance foot cannot hold (lift-off or slip)."""

    def check(t, y, f, u2, u3):
        fx, fy = plant.stance_force(y[0], y[1], y[2], y[3], y[4], y[5], f[3], f[4], f[5])
        if not fy > 0.0:
            return f"stance foot lifts off at t={t:.4f} s (normal force {fy:.4g} N)"
        if mu is not None and abs(fx) > mu * fy:
            return f"stance foot slips at t={t:.4f} s (|Fx/Fy| = {abs(fx) / fy:.3g} > mu = {mu:g})"
        return ""

    return check


def _step_fast(
    plant: ScalarPlant,
    rhs: ClosedLoopRHS,
    q0,
    dq0,
    t0,
    t_max,
    rtol,
    atol,
    mu,
    budget,
    kernel: "compiled.CompiledPhases | None" = None,
):
    """One single-support phase on DOP853 (Fortran, or the compiled ``kernel``):
    (sampler, outcome, message, (t_e, x_e) or None, t_end)."""
    r = plant.r

    def accept(name, y):
        if name == "arm":
            return (
                arming_verdict(
                    plant.foot_height(y[0], y[1]), plant.foot_height_rate(y[0], y[1], y[3], y[4]), FLOOR_TOLERANCE
                )
                != ARMS_CLEAR
            )
        return name != "touch" or plant.foot_ahead(y[0], y[1]) >= ARM_DISTANCE

    y0 = np.concatenate([q0, dq0])
    if kernel is not None:
        ph = kernel.run(
            y0, t0, t_max, rtol, atol, mu, FALL_HIP * r, ARM_DISTANCE, FLOOR_TOLERANCE, max_points=budget[0]
        )
    else:
        ph = integrate_phase(
            rhs,
            y0,
            t0,
            t_max,
            rtol,
            atol,
            _events(plant),
            accept,
            contact_check(plant, mu),
            max_points=budget[0],
            wall_budget=budget[1],
        )
    sampler = lambda ts: hermite_sample(ph, ts)  # noqa: E731
    if ph.outcome == "event":
        if ph.event == "arm":
            y = ph.y_end
            outcome, msg = arming_outcome(
                plant.foot_height(y[0], y[1]), plant.foot_height_rate(y[0], y[1], y[3], y[4]), ph.t_end
            )
            return sampler, outcome, msg, ((ph.t_end, ph.y_end) if outcome == "impact" else None), ph.t_end
        if ph.event == "touch":
            return sampler, "impact", "", (ph.t_end, ph.y_end), ph.t_end
        what = {"fall": f"hip below {FALL_HIP * r:.2f} m", "reverse": "stance leg reversed (falls backwards)"}
        return sampler, "fell", f"{what[ph.event]} at t={ph.t_end:.3f} s", None, ph.t_end
    if ph.outcome == "stopped":
        return sampler, "lost_contact", ph.event, None, ph.t_end
    if ph.outcome == "failed":
        return sampler, "diverged", f"{ph.event} at t={ph.t_end:.3f} s", None, ph.t_end
    return sampler, "no_impact", f"no impact within {t_max:.2f} s of the step start", None, ph.t_end


def _step_reference(model: ThreeLinkModel, ddq, q0, dq0, t0, t_max, rtol, atol):
    """One single-support phase on solve_ivp (the reference; ``ddq(q, dq)`` the closed loop):
    same return as :func:`_step_fast`."""
    r = model.params.r

    def rhs(t, x):
        return np.concatenate([x[3:], ddq(x[:3], x[3:])])

    def height(t, x):
        return model.swing_foot(x[:3])[1]

    def fall(t, x):
        return model.hip(x[:3])[1] - FALL_HIP * r

    def reverse(t, x):
        return x[3]

    def arm(t, x):
        return model.swing_foot(x[:3])[0] - ARM_DISTANCE

    height.terminal = fall.terminal = reverse.terminal = arm.terminal = True
    height.direction, fall.direction, reverse.direction, arm.direction = -1, -1, 1, 1
    x, t, pieces = np.concatenate([q0, dq0]), t0, []

    def sampler(ts):
        xs = np.empty((ts.size, 6))
        for sol in pieces:
            lo, hi = sol.t[0], sol.t[-1]
            mask = (ts >= lo - 1e-12) & (ts <= hi + 1e-12)
            if np.any(mask):
                xs[mask] = sol.sol(np.clip(ts[mask], lo, hi)).T
        return xs

    while True:
        sol = solve_ivp(
            rhs,
            (t, t0 + t_max),
            x,
            method="DOP853",
            rtol=rtol,
            atol=atol,
            events=(height, fall, reverse, arm),
            dense_output=True,
        )
        pieces.append(sol)
        t_last = float(sol.t[-1])
        if sol.status == -1 or not np.all(np.isfinite(sol.y)):
            return sampler, "diverged", sol.message, None, t_last
        if sol.t_events[1].size:
            return sampler, "fell", f"hip below {FALL_HIP * r:.2f} m at t={sol.t_events[1][0]:.3f} s", None, t_last
        if sol.t_events[2].size:
            return (
                sampler,
                "fell",
                f"stance leg reversed (falls backwards) at t={sol.t_events[2][0]:.3f} s",
                None,
                t_last,
            )
        if sol.t_events[0].size:
            te, xe = float(sol.t_events[0][0]), sol.y_events[0][0]
            if model.swing_foot(xe[:3])[0] >= ARM_DISTANCE:
                return sampler, "impact", "", (te, xe), te
            t = te + 1e-9  # touch before the guard is armed (mid-stance pass): keep going
            x = sol.sol(t)
            continue
        if sol.t_events[3].size:
            te, xe = float(sol.t_events[3][0]), sol.y_events[3][0]
            foot = model.swing_foot(xe[:3])[1], model.point_velocity("swing_foot", xe[:3], xe[3:])[1]
            if arming_verdict(*foot, FLOOR_TOLERANCE) != ARMS_CLEAR:
                outcome, msg = arming_outcome(*foot, te)
                return sampler, outcome, msg, ((te, xe) if outcome == "impact" else None), te
            t = te + 1e-9  # the guard arms with the foot above the floor: keep going
            x = sol.sol(t)
            continue
        return sampler, "no_impact", f"no impact within {t_max:.2f} s of the step start", None, t_last


def _reference_controller(model: ThreeLinkModel, controller: ControllerLike):
    """(q, dq) -> ddq of the reference: the controller's fused closed loop when it runs on the plant."""
    if getattr(controller, "model", None) is model and hasattr(controller, "closed_loop"):
        return lambda q, dq: controller.closed_loop(q, dq)[1]
    return lambda q, dq: model.accel(q, dq, controller(q, dq))


def _impact_feasible(F2: np.ndarray, mu: float | None, liftoff_vy: float = 1.0) -> str:
    """'' or why the impact is not one the ground can give: impulse F2 (horizontal, vertical) [N s],
    vertical velocity of the trailing foot right after it [m/s] (it must lift off)."""
    if not liftoff_vy > 0.0:
        return f"the trailing foot does not lift off after the impact (vertical velocity {liftoff_vy:.3g} m/s)"
    if not F2[1] > 0.0:
        return f"impact impulse pulls the foot into the ground (vertical impulse {F2[1]:.4g} N s)"
    if mu is not None and abs(F2[0]) > mu * F2[1]:
        return f"impact impulse outside the friction cone (|Ix/Iy| = {abs(F2[0]) / F2[1]:.3g} > mu = {mu:g})"
    return ""


def _first_contact_violation(ts, grf, mu: float | None) -> str:
    """'' or the first sampled violation of the stance contact (the reference's check)."""
    bad = np.flatnonzero(~(grf[:, 1] > 0.0) | ((np.abs(grf[:, 0]) > mu * grf[:, 1]) if mu is not None else False))
    if not bad.size:
        return ""
    i = bad[0]
    if not grf[i, 1] > 0.0:
        return f"stance foot lifts off at t={ts[i]:.4f} s (normal force {grf[i, 1]:.4g} N)"
    return f"stance foot slips at t={ts[i]:.4f} s (|Fx/Fy| = {abs(grf[i, 0]) / grf[i, 1]:.3g} > mu = {mu:g})"


@dataclasses.dataclass
class _Context:
    """What every step of one run needs (built once per run)."""

    model: ThreeLinkModel
    plant: ScalarPlant
    rhs: ClosedLoopRHS
    law: Callable
    ref: Callable | None
    t_max: float
    rtol: float
    atol: float
    sample_dt: float
    mu: float | None
    budget: tuple[int, float]
    kernel: "compiled.CompiledPhases | None" = None
    controller: object = None  # whose saturation counts a measurement must leave alone


def _phase(ctx: _Context, q, dq, t: float):
    """One single-support phase from (q, dq) at time t, sampled: (ts, xs, us, grf, outcome, message, event),
    or the message of a numerical failure (str)."""
    m = ctx.model
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            if ctx.ref is None:
                sampler, outcome, msg, event, t_end = _step_fast(
                    ctx.plant, ctx.rhs, q, dq, t, ctx.t_max, ctx.rtol, ctx.atol, ctx.mu, ctx.budget, ctx.kernel
                )
            else:
                sampler, outcome, msg, event, t_end = _step_reference(
                    m, ctx.ref, q, dq, t, ctx.t_max, ctx.rtol, ctx.atol
                )
            dt = ctx.sample_dt
            ts = np.append(np.arange(np.ceil(t / dt) * dt, t_end, dt), t_end)
            xs = sampler(ts)
            if ctx.kernel is not None:
                us, grf = ctx.kernel.loads(xs)
            else:
                us = np.array([ctx.law(*x) for x in xs.tolist()]).reshape(-1, 2)
                grf = m.stance_force(xs[:, :3], xs[:, 3:], m.accel(xs[:, :3], xs[:, 3:], us))
    except (np.linalg.LinAlgError, ValueError, FloatingPointError, ZeroDivisionError, OverflowError) as exc:
        return str(exc)
    if outcome != "diverged" and ctx.ref is not None:  # the reference checks the contact on its samples
        violation = _first_contact_violation(ts, grf, ctx.mu)
        if violation:
            outcome, msg = "lost_contact", violation
    return ts, xs, us, grf, outcome, msg, event, _dense_peak(ctx, sampler, ts, us)


PEAK_GRID = 201
"""Points of the dense solution on which the peak torque is refined, across the two sample intervals around the
largest sample (10 us apart at the 1 ms samples)."""


def _dense_peak(ctx: _Context, sampler, ts: np.ndarray, us: np.ndarray) -> float:
    """The phase's largest motor torque [N m] on its dense solution: the samples', refined on :data:`PEAK_GRID`
    points around the largest (the 1 ms samples alone read up to 2e-3 N m low).  A measurement, not control: the
    controller's saturation counts are left as the walk made them."""
    if not ts.size:
        return 0.0
    i = int(np.argmax(np.abs(to_motor(us)).max(axis=1)))
    grid = np.linspace(ts[max(i - 1, 0)], ts[min(i + 1, ts.size - 1)], PEAK_GRID)
    ctrl = ctx.controller
    kept = {k: getattr(ctrl, k) for k in ("n_saturated", "demand_peak") if hasattr(ctrl, k)}
    xs = sampler(grid)
    fine = ctx.kernel.loads(xs)[0] if ctx.kernel is not None else np.array([ctx.law(*x) for x in xs.tolist()])
    for k, v in kept.items():
        setattr(ctrl, k, v)
    return max(peak(us), peak(fine.reshape(-1, 2)))


def _armed_under_floor(plant: ScalarPlant, q, dq, t: float) -> str:
    """'' or why a step that starts at time t [s] from (q, dq) with its guard armed cannot be walked
    (the swing foot is in the floor already: a ground strike)."""
    if plant.foot_ahead(q[0], q[1]) < ARM_DISTANCE:
        return ""
    outcome, msg = arming_outcome(plant.foot_height(q[0], q[1]), 1.0, t)  # at the start only depth counts
    return msg if outcome == "scuffed" else ""


def _unarmed_dip(model: ThreeLinkModel, ts: np.ndarray, xs: np.ndarray) -> tuple[float, float]:
    """(depth [m], time [s]) of the deepest sample of the unarmed swing foot under the floor ((0, nan): none
    deeper than :data:`~walker_mj.sim.scalar_plant.FLOOR_TOLERANCE`)."""
    foot = model.swing_foot(xs[:, :3])
    below = np.where(foot[:, 0] < ARM_DISTANCE, -foot[:, 1], 0.0)
    i = int(np.argmax(below)) if below.size else 0
    return (float(below[i]), float(ts[i])) if below.size and below[i] > FLOOR_TOLERANCE else (0.0, math.nan)


def _impact(ctx: _Context, k: int, t: float, event, dense_peak: float, fy: np.ndarray):
    """The impact ending step k (started at t [s]): (its StepRecord, q+, dq+, None or the run's
    (status, message) when the impact is not one the ground can give)."""
    m = ctx.model
    te, xe = event
    q_m, dq_m = np.asarray(xe[:3]), np.asarray(xe[3:])
    q_p, dq_p, F2 = m.impact(q_m, dq_m)
    length = float(m.step_advance(q_m))  # the stance frame's shift (arc feet roll)
    rec = StepRecord(
        index=k,
        t_touchdown=te,
        period=te - t,
        step_length=length,
        dq1_minus=float(dq_m[0]),
        q_minus=q_m.tolist(),
        dq_minus=dq_m.tolist(),
        peak_torque=dense_peak,
        peak_normal_force=float(np.max(fy)),
        slip=0.0,
        impulse=F2.tolist(),
    )
    if not (np.all(np.isfinite(q_p)) and np.all(np.isfinite(dq_p))):
        return rec, q_p, dq_p, ("diverged", f"step {k}: non-finite state after impact")
    bad = _impact_feasible(F2, ctx.mu, ctx.plant.foot_height_rate(q_p[0], q_p[1], dq_p[0], dq_p[1]))
    if bad:
        return rec, q_p, dq_p, ("lost_contact", f"step {k}: {bad} at t={te:.4f} s")
    return rec, q_p, dq_p, None


def simulate_ideal(
    model: ThreeLinkModel,
    controller: ControllerLike,
    q0: np.ndarray,
    dq0: np.ndarray,
    n_steps: int,
    t_max_step: float = 2.0,
    rtol: float = 1e-9,
    atol: float = 1e-9,
    sample_dt: float = 1e-3,
    progress: Callable[[str], None] | None = None,
    *,
    mu: float | None = None,
    method: str = "auto",
    max_points: int = 4000,
    wall_budget: float = 10.0,
    reference: OrbitReference | None = None,
    orbit_rule: OrbitRule | None = None,
) -> RunResult:
    """Walk ``n_steps`` steps of the ideal hybrid model under ``controller``.

    Args:
        model: The plant (analytic model).
        controller: A :class:`~walker_mj.control.base.Controller` (or a function (q, dq) -> u [N m]);
            its ``on_impact`` is called after every impact, its saturation is its own.
        q0, dq0: Initial state, normally a post-impact state [rad, rad/s].
        n_steps: Number of impacts to simulate.
        t_max_step: Longest allowed step duration before ``no_impact`` [s].
        rtol, atol: Integrator tolerances.
        sample_dt: Spacing of the sampled trajectory [s].
        progress: Optional callable(str), called once per completed step.
        mu: Friction coefficient of the stance foot and the impact (None: no slip limit,
            the pinned foot's assumption); lift-off (normal force <= 0) is always checked.
        method: "auto" (default: "compiled" where it can run, else "dop853"), "compiled" (the numba
            kernel; an error where it cannot run), "dop853" (Fortran DOP853, any controller) or
            "solve_ivp" (the reference).
        max_points: Work budget per step: most accepted integrator steps (a step of the
            shipped gaits takes 350-420 at rtol 1e-9), and 40 law evaluations per allowed step.
        wall_budget: Wall-clock budget per step [s] ("dop853"; the compiled kernel's work
            budget bounds a step to well under a second).
        reference: The designed orbit (:class:`~walker_mj.sim.outcome.OrbitReference`); with it a
            walk of every step is ``ok`` only on that orbit (the rule of every engine,
            :func:`~walker_mj.sim.outcome.conclude`), else ``other_orbit``.
        orbit_rule: The orbit rule's thresholds (default :class:`~walker_mj.sim.outcome.OrbitRule`).

    Returns:
        A :class:`RunResult` with per-step records and the sampled trajectory; status
        ``ok``, ``saturated``, ``other_orbit``, ``fell``, ``no_impact``, ``diverged``, ``lost_contact`` or
        ``scuffed`` (the swing foot under the floor when its guard arms).
    """
    n_steps = check_steps(n_steps, "n_steps")
    method = resolve_method(method, controller)
    q = np.asarray(q0, dtype=float).copy()
    dq = np.asarray(dq0, dtype=float).copy()
    law = scalar_law(controller)
    plant = ScalarPlant(model)
    ref = _reference_controller(model, controller) if method == "solve_ivp" else None
    kernel = compiled.CompiledPhases(model, controller) if method == "compiled" else None
    ctx = _Context(
        model,
        plant,
        ClosedLoopRHS(plant, law),
        law,
        ref,
        t_max_step,
        rtol,
        atol,
        sample_dt,
        mu,
        (max_points, wall_budget),
        kernel,
        controller,
    )
    t, foot_x, stance = 0.0, 0.0, 0
    steps: list[StepRecord] = []
    cols: dict[str, list] = {k: [] for k in ("t", "q", "dq", "u", "stance", "foot_x")}
    status, message = "ok", ""
    saturation = Saturation(controller)
    contact: dict[str, list[float]] = {"min_normal_force": [], "max_friction_ratio": []}
    dip: dict[str, list[float]] = {"depth": [], "t": []}
    if isinstance(controller, Controller):
        controller.on_impact(q, dq)  # the run starts from a post-impact state, as the MuJoCo loop's
    for k in range(n_steps):
        strike = _armed_under_floor(plant, q, dq, t)
        if strike:
            status, message = "scuffed", f"step {k}: {strike}"
            break
        out = _phase(ctx, q, dq, t)
        if isinstance(out, str):
            status, message = "diverged", f"step {k}: numerical failure ({out})"
            break
        ts, xs, us, grf, outcome, msg, event, dense_peak = out
        fy = grf[:, 1]
        # the pinned foot's assumption needs Fy > 0 (no lift-off) and |Fx| <= mu Fy (no slip)
        contact["min_normal_force"].append(float(np.min(fy)))
        contact["max_friction_ratio"].append(float(np.max(np.abs(grf[:, 0]) / np.maximum(fy, 1e-9))))
        for key, v in zip(("depth", "t"), _unarmed_dip(model, ts, xs)):
            dip[key].append(v)
        for name, v in (
            ("t", ts),
            ("q", xs[:, :3]),
            ("dq", xs[:, 3:]),
            ("u", us),
            ("stance", np.full(ts.size, stance)),
            ("foot_x", np.full(ts.size, foot_x)),
        ):
            cols[name].append(v)
        if outcome != "impact":
            status, message = outcome, f"step {k}: {msg}"
            break
        rec, q_p, dq_p, end = _impact(ctx, k, t, event, dense_peak, fy)
        steps.append(rec)
        saturation.step_done()
        if end is not None:
            status, message = end
            break
        te, length = rec.t_touchdown, rec.step_length
        if isinstance(controller, Controller):
            controller.on_impact(q_p, dq_p)
        if progress is not None:
            progress(f"step {k}: t={te:.3f} s period {te - t:.4f} s length {length:.4f} m")
        q, dq, t = q_p, dq_p, te
        foot_x += length
        stance = 1 - stance
    traj = {k: (np.concatenate(v) if v else np.zeros((0,))) for k, v in cols.items()}
    status, message, verdict = conclude(status, message, steps, reference, orbit_rule or OrbitRule(), saturation)
    info = {
        "stance_contact": contact,
        "unarmed_dip": dip,
        "method": method,
        "mu": mu,
        "note": "stance_contact: per step, least vertical ground force [N] and largest |Fx/Fy| the "
        "pinned stance foot needed; a run that needs Fy <= 0 (or |Fx/Fy| > mu) ends lost_contact. "
        "unarmed_dip: per step, the deepest sampled point [m] (and its time [s]) of the swing foot "
        "under the floor before its guard armed (the mid-stance pass ignores the floor there; "
        "MuJoCo's scuff_depth makes a deeper one a scuff); a foot still under the floor when the guard "
        "arms ends the run scuffed",
    } | verdict
    return RunResult(engine="ideal", status=status, message=message, steps=steps, traj=traj, info=info)
