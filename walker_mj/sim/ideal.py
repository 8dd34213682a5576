"""Ideal hybrid simulator: rigid single support, instantaneous inelastic impacts.

Continuous phase: dx/dt = f(x) + g(x) u with the stance foot pinned, integrated
by ``scipy.integrate.solve_ivp``.  Impact: when the swing foot reaches the ground
moving down while the guard is armed (swing foot at least
:data:`~walker_mj.sim.records.ARM_DISTANCE` ahead of the stance foot), the impact
map with relabelling gives the next step's initial state.  Falls and numerical
failures end the run with a status, never an exception.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
from scipy.integrate import solve_ivp

from walker_mj.model.three_link import ThreeLinkModel
from walker_mj.sim.records import ARM_DISTANCE, RunResult, StepRecord

Controller = Callable[[np.ndarray, np.ndarray], np.ndarray]


def _step_once(model: ThreeLinkModel, controller: Controller, q0: np.ndarray, dq0: np.ndarray,
               t0: float, t_max: float, rtol: float, atol: float):
    """Integrate one single-support phase until an armed impact, a fall or t_max."""
    r = model.params.r

    fused = getattr(controller, "model", None) is model and hasattr(controller, "closed_loop")

    def rhs(t, x):
        q, dq = x[:3], x[3:]
        if fused:
            ddq = controller.closed_loop(q, dq)[1]
        else:
            ddq = model.accel(q, dq, controller(q, dq))
        return np.concatenate([dq, ddq])

    def height(t, x):
        return model.swing_foot(x[:3])[1]

    height.terminal = True
    height.direction = -1

    def fall(t, x):
        # hip below half the leg length, or stance leg past horizontal
        return model.hip(x[:3])[1] - 0.5 * r

    fall.terminal = True
    fall.direction = -1

    def reverse(t, x):
        # the stance leg stops and rotates back: the robot falls backwards
        return x[3]

    reverse.terminal = True
    reverse.direction = 1

    x = np.concatenate([q0, dq0])
    t = t0
    pieces = []
    while True:
        sol = solve_ivp(rhs, (t, t0 + t_max), x, method="DOP853", rtol=rtol, atol=atol,
                        events=(height, fall, reverse), dense_output=True)
        if sol.status == -1 or not np.all(np.isfinite(sol.y)):
            pieces.append(sol)
            return pieces, "diverged", sol.message, None
        pieces.append(sol)
        if sol.t_events[1].size:
            return pieces, "fell", f"hip below {0.5 * r:.2f} m at t={sol.t_events[1][0]:.3f} s", None
        if sol.t_events[2].size:
            return pieces, "fell", f"stance leg reversed (falls backwards) at t={sol.t_events[2][0]:.3f} s", None
        if sol.t_events[0].size:
            te = float(sol.t_events[0][0])
            xe = sol.y_events[0][0]
            if model.swing_foot(xe[:3])[0] >= ARM_DISTANCE:
                return pieces, "impact", "", (te, xe)
            # touch before the guard is armed (mid-stance pass): keep going
            t = te + 1e-9
            x = sol.sol(t)
            continue
        return pieces, "no_impact", f"no impact within {t_max:.2f} s of the step start", None


def simulate_ideal(model: ThreeLinkModel, controller: Controller, q0: np.ndarray, dq0: np.ndarray,
                   n_steps: int, t_max_step: float = 2.0, rtol: float = 1e-9, atol: float = 1e-9,
                   sample_dt: float = 1e-3, progress: Callable[[str], None] | None = None) -> RunResult:
    """Walk ``n_steps`` steps of the ideal hybrid model under ``controller``.

    Args:
        model: The plant (analytic model).
        controller: Function (q, dq) -> u [N m].
        q0, dq0: Initial state, normally a post-impact state [rad, rad/s].
        n_steps: Number of impacts to simulate.
        t_max_step: Longest allowed step duration before ``no_impact`` [s].
        rtol, atol: Integrator tolerances.
        sample_dt: Spacing of the sampled trajectory [s].
        progress: Optional callable(str), called once per completed step.

    Returns:
        A :class:`RunResult` with per-step records and the sampled trajectory.
    """
    q = np.asarray(q0, dtype=float).copy()
    dq = np.asarray(dq0, dtype=float).copy()
    t = 0.0
    foot_x = 0.0
    stance = 0
    steps: list[StepRecord] = []
    cols: dict[str, list] = {k: [] for k in ("t", "q", "dq", "u", "stance", "foot_x")}
    status, message = "ok", ""
    contact: dict[str, list[float]] = {"min_normal_force": [], "max_friction_ratio": []}
    for k in range(n_steps):
        t_start = t
        try:
            pieces, outcome, msg, event = _step_once(model, controller, q, dq, t, t_max_step, rtol, atol)
        except (np.linalg.LinAlgError, ValueError, FloatingPointError) as exc:
            status, message = "diverged", f"step {k}: {exc}"
            break
        t_end = event[0] if event is not None else float(pieces[-1].t[-1])
        # sample the step on a uniform grid (plus its end point)
        ts = np.arange(np.ceil(t_start / sample_dt) * sample_dt, t_end, sample_dt)
        ts = np.append(ts, t_end)
        xs = np.empty((ts.size, 6))
        for sol in pieces:
            lo, hi = sol.t[0], sol.t[-1]
            mask = (ts >= lo - 1e-12) & (ts <= hi + 1e-12)
            if np.any(mask) and sol.sol is not None:
                xs[mask] = sol.sol(np.clip(ts[mask], lo, hi)).T
        us = np.array([controller(x[:3], x[3:]) for x in xs])
        ddq = model.accel(xs[:, :3], xs[:, 3:], us)
        grf = model.stance_force(xs[:, :3], xs[:, 3:], ddq)
        fy = grf[:, 1]
        # the pinned foot's assumption needs Fy > 0 (no lift-off) and |Fx| <= mu Fy (no slip)
        contact["min_normal_force"].append(float(np.min(fy)))
        contact["max_friction_ratio"].append(float(np.max(np.abs(grf[:, 0]) / np.maximum(fy, 1e-9))))
        cols["t"].append(ts)
        cols["q"].append(xs[:, :3])
        cols["dq"].append(xs[:, 3:])
        cols["u"].append(us)
        cols["stance"].append(np.full(ts.size, stance))
        cols["foot_x"].append(np.full(ts.size, foot_x))
        if outcome != "impact":
            status, message = outcome, f"step {k}: {msg}"
            break
        te, xe = event
        q_m, dq_m = xe[:3], xe[3:]
        q_p, dq_p, F2 = model.impact(q_m, dq_m)
        length = float(model.step_advance(q_m))  # the stance frame's shift (arc feet roll)
        steps.append(StepRecord(
            index=k, t_touchdown=te, period=te - t_start, step_length=length, dq1_minus=float(dq_m[0]),
            q_minus=q_m.tolist(), dq_minus=dq_m.tolist(), peak_torque=float(np.max(np.abs(us))),
            peak_normal_force=float(np.max(fy)), slip=0.0, impulse=F2.tolist()))
        if not (np.all(np.isfinite(q_p)) and np.all(np.isfinite(dq_p))):
            status, message = "diverged", f"step {k}: non-finite state after impact"
            break
        if progress is not None:
            progress(f"step {k}: t={te:.3f} s period {te - t_start:.4f} s length {length:.4f} m")
        q, dq, t = q_p, dq_p, te
        foot_x += length
        stance = 1 - stance
    traj = {k: (np.concatenate(v) if v else np.zeros((0,))) for k, v in cols.items()}
    info = {"stance_contact": contact,
            "note": "stance_contact: per step, least vertical ground force [N] and largest |Fx/Fy| the "
                    "pinned stance foot needed (the ideal model does not enforce them)"}
    return RunResult(engine="ideal", status=status, message=message, steps=steps, traj=traj, info=info)
