"""Ideal hybrid simulation of a described planar biped under the robot-generic HZD controller.

Single support: ``D ddq + H = B u``, ``u`` from :meth:`PlanarHZD.closed_loop` (feedback linearisation,
ddy = -kp y - kd dy) or from another controller (``controller(q, dq) -> u``, e.g.
:class:`~walker_mj.control.planar_clf_qp.PlanarCLFQP`), integrated (DOP853) to the touchdown: the swing foot's height
crossing zero downwards once the foot is :data:`~walker_mj.walk.records.ARM_DISTANCE` ahead of the stance foot (the
guard arms past mid-stance, as the seed's); then the rigid impact map with relabelling (:meth:`PlanarModel.impact`).
A touchdown before mid-step, a step longer than ``max_step_time``, an impulse outside the friction cone, a stance
foot pulling on the floor or a fall (:func:`_verdict`) ends the walk; a stance foot needing more friction than ``mu``
walks on, ``stance foot slips``.  ``method`` (:data:`METHODS`): ``"compiled"`` runs each whole phase in numba
(:func:`walker_mj.sim.planar_compiled.run_phase`), ``"reference"`` on solve_ivp and the numpy law, ``"auto"`` the
compiled one where numba is installed; a ``controller``'s phase runs on solve_ivp (the plant compiled where it can).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.integrate import solve_ivp

from walker_mj.gait.planar_hzd import PlanarHZD
from walker_mj.sim import planar_compiled
from walker_mj.walk.records import ARM_DISTANCE

METHODS = ("auto", "compiled", "reference")
"""How :func:`simulate_planar` evaluates the feedback-linearising law (see the module docstring; ``integration
failed`` where the compiled integrator stops on a non-finite state, a vanishing step or its step budget)."""


@dataclasses.dataclass
class PlanarWalk:
    """Result of :func:`simulate_planar`: per step the pre-impact state, the period and the status."""

    status: str
    q_minus: list[np.ndarray] = dataclasses.field(default_factory=list)
    dq_minus: list[np.ndarray] = dataclasses.field(default_factory=list)
    periods: list[float] = dataclasses.field(default_factory=list)
    post_impact_outputs: list[float] = dataclasses.field(default_factory=list)
    """max(|y|, |dy|) right after each impact."""
    peak_torque: float = 0.0
    """Largest |motor torque| of the walk on the dense solution [N m] (sampled inside every integrator step and
    refined in the best one: the accepted points alone miss a peak between them)."""
    impulses: list[np.ndarray] = dataclasses.field(default_factory=list)
    """Each impact's impulse on the touching-down foot (tangential, normal) [N s] (:meth:`PlanarModel.impact`)."""
    stats: np.ndarray | None = None
    """The last phase's stance-force record over its accepted points (:data:`~walker_mj.sim.planar_compiled.ST_PEAK`;
    peak normal force [N] at ``stats[0]``)."""
    detail: str = ""
    """What ended the walk, and when."""


def closed_loop_law(hzd: PlanarHZD, kp: float, kd: float, method: str = "auto", controller=None):
    """(q, dq) -> (u, ddq): the feedback-linearising law (``method``), or ``controller``'s u on the model."""
    fast = _compiled(hzd, method)
    if controller is not None:

        def law(q, dq):
            u = np.asarray(controller(q, dq), dtype=float)
            if fast is None:
                return u, hzd.model.accel(q, dq, u)
            io = fast.io_map(q, dq)  # the plant D^-1 B and D^-1 H
            return u, io["DiB"] @ u - io["DiH"]

        return law
    if fast is not None:
        return lambda q, dq: fast.closed_loop(q, dq, kp, kd)
    return lambda q, dq: hzd.closed_loop(q, dq, kp, kd)


def _compiled(hzd: PlanarHZD, method: str):
    """The compiled law where ``method`` asks for it (or "auto" finds numba), else None."""
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    if method == "compiled" or (method == "auto" and planar_compiled.available() and not hzd.model.rho):
        return planar_compiled.CompiledPhase(hzd)  # arc feet: the numpy law ("auto"; the compiled one has no rolling)
    return None


def dense_peak(hzd: PlanarHZD, law, sol, t_end: float) -> float:
    """The largest |motor torque| of a solve_ivp phase on its dense solution up to ``t_end``: at the accepted
    points, at :data:`~walker_mj.sim.planar_compiled.DENSE_SAMPLES` points inside each step, refined by a bounded
    scalar search in the best step (as the compiled phase does)."""
    from scipy.optimize import minimize_scalar

    n = hzd.model.n

    def tau(t: float) -> float:
        x = sol.sol(t)
        return float(np.abs(hzd.motor_torque(law(x[:n], x[n:])[0])).max())

    knots = np.append(sol.t[sol.t < t_end], t_end)
    k = planar_compiled.DENSE_SAMPLES
    inner = [a + (b - a) * (i + 1) / (k + 1) for a, b in zip(knots[:-1], knots[1:]) for i in range(k)]
    ts = np.concatenate([knots, inner])
    vals = np.array([tau(t) for t in ts])
    i = int(np.argmax(vals))
    if i < knots.size:
        return float(vals[i])
    j = (i - knots.size) // k
    lo, hi = knots[j], knots[j + 1]
    best = minimize_scalar(lambda t: -tau(t), bounds=(lo, hi), method="bounded", options={"xatol": 1e-12 * (hi - lo)})
    return float(max(vals[i], -best.fun))


def contact_stats(hzd: PlanarHZD, law, ts: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """The compiled phase's stance-force record (:data:`~walker_mj.sim.planar_compiled.ST_PEAK`) on the points
    ``ts`` (states ``ys``, (2 n, k)) of a solve_ivp phase, a fall ending it at the first point past the floor."""
    m, n, pc = hzd.model, hzd.model.n, planar_compiled
    q, dq = ys[:n].T, ys[n:].T
    F = m.stance_force(q, dq, np.array([law(a, b)[1] for a, b in zip(q, dq)]))
    low = np.minimum(m.hip(q)[:, 1], m.point(f"{m.robot.torso.name}_com", q)[:, 1])
    stop = int(np.argmax(low <= 0.0)) if (low <= 0.0).any() else ts.size - 1
    ft, fn, t = np.abs(F[: stop + 1, 0]), F[: stop + 1, 1], ts[: stop + 1]
    demand = np.where(fn > 0.0, ft / np.where(fn > 0.0, fn, 1.0), 0.0)
    back = np.flatnonzero(np.diff(hzd.phase(q[: stop + 1])) < 0.0)
    out = np.zeros(pc.ST_SIZE)
    out[[pc.ST_PEAK, pc.ST_MIN, pc.ST_TMIN]] = fn.max(), fn.min(), t[np.argmin(fn)]
    out[[pc.ST_DEMAND, pc.ST_TDEMAND]] = demand.max(), t[np.argmax(demand)]
    out[pc.ST_BACK] = t[back[0] + 1] if back.size else -1.0
    out[pc.ST_FALL], out[pc.ST_WHAT] = (t[stop], 1.0 + float(m.hip(q[stop])[1] > 0.0)) if low[stop] <= 0.0 else (-1, 0)
    return out


def _solve_ivp_phase(hzd: PlanarHZD, law, y0: np.ndarray, t_max: float, rtol: float, atol: float):
    """One phase on solve_ivp: (outcome, duration, state at its end, peak |tau| on the dense solution, the
    stance-force record :func:`contact_stats` on its accepted points)."""
    m, n = hzd.model, hzd.model.n

    def rhs(_t: float, x: np.ndarray) -> np.ndarray:
        return np.concatenate([x[n:], law(x[:n], x[n:])[1]])

    def touchdown(_t: float, x: np.ndarray) -> float:  # armed past mid-stance, as the compiled phase's guard
        foot = m.swing_foot(x[:n]) - m.contact_point(x[:n])
        return float(foot[1] if foot[0] >= ARM_DISTANCE else abs(foot[1]) + ARM_DISTANCE - foot[0])

    touchdown.terminal, touchdown.direction = True, -1.0
    sol = solve_ivp(rhs, (0.0, t_max), y0, method="DOP853", events=touchdown, rtol=rtol, atol=atol, dense_output=True)
    touched = sol.t_events[0].size > 0
    ts = np.append(sol.t[:-1], sol.t_events[0][0]) if touched else sol.t
    ys = np.column_stack([sol.y[:, :-1], sol.y_events[0][0]]) if touched else sol.y
    stats = contact_stats(hzd, law, ts, ys)
    if stats[planar_compiled.ST_FALL] >= 0.0:
        te = stats[planar_compiled.ST_FALL]
        return "fell", te, sol.sol(te), dense_peak(hzd, law, sol, te), stats
    outcome = "touchdown" if touched else "no touchdown"
    return outcome, float(ts[-1]), ys[:, -1], dense_peak(hzd, law, sol, float(ts[-1])), stats


_OUTCOMES = {
    planar_compiled.TOUCHDOWN: "touchdown",
    planar_compiled.NO_TOUCHDOWN: "no touchdown",
    planar_compiled.FAILED: "integration failed",
    planar_compiled.FELL: "fell",
}


def _verdict(outcome: str, stats: np.ndarray, mu: float) -> tuple[str, str]:
    """(status, detail) of a phase from its outcome and stance-force record: a fall (the hip or torso at the floor,
    or the phase running backwards in a phase with no touchdown), a stance foot pulling on the floor (F_n <= 0: it would lift
    off), one needing more friction than ``mu`` ("stance foot slips", the walk goes on), else the outcome."""
    pc, t = planar_compiled, stats[planar_compiled.ST_FALL]
    if outcome == "fell":
        return "fell", f"{('hip', 'torso centre of mass')[int(stats[pc.ST_WHAT]) - 1]} reached the floor at t={t:.4f} s"
    if outcome in ("no touchdown", "integration failed") and stats[pc.ST_BACK] >= 0.0:
        return "fell", f"the phase ran backwards from t={stats[pc.ST_BACK]:.4f} s, then {outcome} (it fell back)"
    if outcome == "touchdown" and not stats[pc.ST_MIN] > 0.0:
        fn, t = stats[pc.ST_MIN], stats[pc.ST_TMIN]
        return "stance foot lifts off", f"stance foot normal force {fn:.4g} N at t={t:.4f} s (it would lift off)"
    if outcome == "touchdown" and stats[pc.ST_DEMAND] > mu:
        d, t = stats[pc.ST_DEMAND], stats[pc.ST_TDEMAND]
        return "stance foot slips", f"stance foot needs friction {d:.3f} > mu {mu:g} at t={t:.4f} s (it would slip)"
    return outcome, ""


def simulate_planar(
    hzd: PlanarHZD,
    q0: np.ndarray,
    dq0: np.ndarray,
    steps: int,
    kp: float = 400.0,
    kd: float = 40.0,
    mu: float = 0.6,
    max_step_time: float = 2.0,
    rtol: float = 1e-10,
    atol: float = 1e-10,
    method: str = "auto",
    controller=None,
    correction: np.ndarray | None = None,
) -> PlanarWalk:
    """Walk ``steps`` steps from (q0, dq0) at the start of a step (``controller``: u(q, dq) on q[1:]
    instead of the feedback-linearising law at (kp, kd); ``correction``: one step's impact-aware correction, packed,
    in the compiled law)."""
    if not isinstance(steps, int) or steps < 1:
        raise ValueError(f"steps must be a positive integer, got {steps!r}")
    for name, v in (("kp", kp), ("kd", kd), ("max_step_time", max_step_time)):
        if not np.isfinite(v) or v <= 0:
            raise ValueError(f"{name} must be a positive finite number, got {v!r}")
    m, n = hzd.model, hzd.model.n
    q, dq = np.asarray(q0, dtype=float).copy(), np.asarray(dq0, dtype=float).copy()
    if q.shape != (n,) or dq.shape != (n,):
        raise ValueError(f"q0 and dq0 must have shape ({n},)")
    walk = PlanarWalk(status="ok")
    fast = _compiled(hzd, method) if controller is None else None
    if correction is not None and (fast is None or steps != 1):
        raise ValueError("correction: one step of the compiled law only (else give the controller)")
    if fast is not None:  # the whole phase compiled

        def phase(y0):
            outcome, t, y, peak = fast.phase(y0[:n], y0[n:], kp, kd, max_step_time, rtol, atol, correction=correction)
            return _OUTCOMES[outcome], t, y, peak, fast.stats.copy()
    else:
        law = closed_loop_law(hzd, kp, kd, method, controller)

        def phase(y0):
            return _solve_ivp_phase(hzd, law, y0, max_step_time, rtol, atol)

    for _ in range(steps):
        outcome, t, x, peak, walk.stats = phase(np.concatenate([q, dq]))
        walk.peak_torque = max(walk.peak_torque, peak)
        verdict, detail = _verdict(outcome, walk.stats, mu)
        walk.detail = walk.detail or detail
        if verdict not in ("touchdown", "stance foot slips"):
            walk.status = verdict
            return walk
        walk.status = "ok" if verdict == "touchdown" and walk.status == "ok" else "stance foot slips"
        if hzd.phase(x[:n]) < 0.5:
            walk.status = "early touchdown"
            return walk
        walk.periods.append(t)
        walk.q_minus.append(x[:n].copy())
        walk.dq_minus.append(x[n:].copy())
        q, dq, F2 = m.impact(x[:n], x[n:])
        walk.impulses.append(F2)
        if F2[1] <= 0 or abs(F2[0]) > mu * F2[1]:
            walk.status = "impulse outside the friction cone"
            return walk
        y, dy = hzd.outputs(q, dq)
        walk.post_impact_outputs.append(float(max(np.abs(y).max(), np.abs(dy).max())))
    return walk
