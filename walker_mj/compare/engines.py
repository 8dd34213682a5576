"""Three engines side by side: the ideal hybrid model, MuJoCo and Drake.

A residual that MuJoCo shows against the ideal model may be MuJoCo's or may belong to
any compliant-contact simulator; running the same robot, controller and loop rules in a
second engine (Drake, :mod:`walker_mj.sim.drake_sim`) tells the two apart.  Measured
here, each against the analytic model:

* :func:`drake_mass_matrix_error`: Drake's ``CalcMassMatrix`` against ``J^T De J``;
* :func:`drake_impact`: the isolated impact (dq+, impulse, duration, penetration) from
  the gait's pre-impact state, torques off, old stance foot released at the first
  contact -- the same experiment as :func:`walker_mj.compare.impact.impact_transient`;
* :func:`orbit_row`: the closed-loop steady state (period, step length, dq1-) of a
  gait in every engine, each run timed (wall time [s]).

The Drake settings compared are :meth:`DrakeContact.from_mujoco` ("mapped": SAP at
MuJoCo's 0.2 ms with the stiffness and time scale of the MJCF's solref) and
:meth:`DrakeContact.defaults` (Drake's own: 1 ms, lagged, 1 mm penetration allowance).
"""

from __future__ import annotations

import math
import time
import dataclasses

import numpy as np

from walker_mj.control.gains import Gains
from walker_mj.engines import build_controller
from walker_mj.compare.closed_loop import KP, KD, run_ideal_gait, run_mujoco_gait, steady_state
from walker_mj.sim.outcome import OrbitReference, completed
from walker_mj.sim import contact_figures
from walker_mj.compare.dynamics import random_states, rot_inertia_matrix
from walker_mj.compare.impact import _passive, gait_impact
from walker_mj.model.three_link import ThreeLinkModel
from walker_mj.params import WalkerParams
from walker_mj.sim import mujoco_model as mm
from walker_mj.sim.drake_model import DrakeContact, DrakeWalker
from walker_mj.sim.mujoco_settings import default_settings

ORBIT_KEYS = ("period", "step_length", "dq1_minus")


def drake_settings(gait, settings=None) -> dict[str, DrakeContact]:
    """The two Drake settings of the comparison for a gait: ``mapped`` and ``defaults`` (both from
    the MuJoCo ``settings``' contact, default: the MJCF's)."""
    return {
        "mapped": DrakeContact.from_mujoco(gait.params, gait.q_minus, settings=settings),
        "defaults": DrakeContact.defaults(gait.params, settings),
    }


def drake_mass_matrix_error(params: WalkerParams | None = None, n: int = 20, seed: int = 0) -> dict:
    """max|M - J^T De J| / max|J^T De J| of Drake's mass matrix over random states, both stance legs.

    Returns:
        dict with ``max_rel_error`` (point-mass model), ``max_rel_error_with_rot_inertia``
        (after adding the MJCF's 1e-9 kg m^2 rotational inertias) and ``n_states``.
    """
    p = params or WalkerParams()
    w = DrakeWalker(p)
    model = ThreeLinkModel(p)
    worst = worst_rot = 0.0
    for k, (q, dq, foot, fv, _) in enumerate(random_states(n, seed)):
        stance = k % 2
        w.set_state(stance, q, dq, foot, fv)
        M = w.mass_matrix()
        J = mm.extended_jacobian(w.qpos(), stance, p.r)
        expected = J.T @ model.De(q) @ J
        scale = np.max(np.abs(expected))
        worst = max(worst, float(np.max(np.abs(M - expected)) / scale))
        worst_rot = max(worst_rot, float(np.max(np.abs(M - expected - rot_inertia_matrix())) / scale))
    return {"max_rel_error": worst, "max_rel_error_with_rot_inertia": worst_rot, "n_states": n}


def _momentum(model: ThreeLinkModel, w: DrakeWalker, stance: int) -> np.ndarray:
    """Total linear momentum (x, z) [N s]: the foot rows of De times the extended velocities."""
    q, dq, _, fv = w.seed_state(stance)
    return model.De(q)[3:] @ np.concatenate([dq, fv])


def drake_impact(gait, contact: DrakeContact, window: float = 0.02, settle_force: float = 1.0) -> dict:
    """The isolated impact in Drake from the gait's pre-impact state (torques zero).

    Leg 0 stands with its sphere resting on the floor, the swing foot touches the floor;
    at the first contact force on the swing foot the old stance foot's contact is
    switched off (the ideal map's assumption, as the walking loops do).  The transient
    ends when the impacting foot's normal force falls below ``settle_force`` m_tot g
    after exceeding it (MuJoCo's criterion).

    Returns:
        dict: ``dq_plus`` (new stance leg's coordinates) [rad/s], ``velocity_error`` and
        ``velocity_error_passive_ref`` (against the ideal dq+ propagated passively over the
        transient), ``impulse`` and ``impulse_error`` (impacting foot, integrated over the
        transient) [N s], ``momentum_error``, ``duration`` [s], ``peak_penetration`` [m],
        ``trace`` (t from first contact [s], normal force [N]).
    """
    p = gait.params
    model = ThreeLinkModel(p)
    qm, dqm = np.asarray(gait.q_minus, float), np.asarray(gait.dq_minus, float)
    q_plus, dq_plus, F2 = model.impact(qm, dqm)
    w = DrakeWalker(p, contact)
    weight = p.m_total * p.g
    w.context.SetTime(0.0)
    w.set_foot_collision(0, True)
    w.set_foot_collision(1, True)
    w.set_torques(0.0, 0.0)
    w.set_resting_state(qm, dqm)
    t_first = t_end = None
    J = np.zeros(2)
    peak = pen = 0.0
    p0 = dp = dq_end = None
    trace_t, trace_f = [], []
    for _ in range(int(round(window / w.dt))):
        F = w.foot_forces()
        if t_first is None and F[1, 1] > 0.0:
            t_first, p0 = w.time, _momentum(model, w, 0)
            w.set_foot_collision(0, False)
            F = w.foot_forces()
        w.step()
        if t_first is None:
            continue
        trace_t.append(w.time - t_first)
        trace_f.append(float(F[1, 1]))
        if t_end is None:
            J += F[1] * w.dt
            peak = max(peak, float(F[1, 1]))
            pen = min(pen, w.foot_bottom(1))
            if peak > settle_force * weight and F[1, 1] < settle_force * weight:
                t_end = w.time
                dq_end = w.seed_state(1)[1]
                dp = _momentum(model, w, 1) - p0
    if t_end is None:
        raise RuntimeError("Drake impact transient did not end within the window")
    dq_passive = _passive(model, q_plus, dq_plus, t_end - t_first)
    rel = lambda a, b: float(np.linalg.norm(a - b) / np.linalg.norm(b))  # noqa: E731
    return {
        "dq_plus": dq_end.tolist(),
        "dq_plus_ideal": dq_plus.tolist(),
        "velocity_error": rel(dq_end, dq_plus),
        "velocity_error_passive_ref": rel(dq_end, dq_passive),
        "impulse": J.tolist(),
        "impulse_ideal": np.asarray(F2).tolist(),
        "impulse_error": rel(J, F2),
        "momentum_error": rel(dp, F2),
        "duration": t_end - t_first,
        "peak_penetration": -pen,
        "trace": {"t": trace_t, "force": trace_f},
        "settings": contact.to_dict(),
    }


def mujoco_impact(gait, settings=None) -> dict:
    """MuJoCo's isolated impact at ``settings`` (default: the MJCF's), in :func:`drake_impact`'s keys."""
    r = gait_impact(gait, settings)
    tr = r.trace
    t = np.asarray(tr["t"]) - tr["t_first"]
    keep = t >= 0.0
    return {
        "dq_plus": r.dq_plus_mujoco.tolist(),
        "dq_plus_ideal": r.dq_plus_ideal.tolist(),
        "velocity_error": r.velocity_error,
        "velocity_error_passive_ref": r.velocity_error_passive_ref,
        "impulse": r.impulse_mujoco.tolist(),
        "impulse_ideal": r.impulse_ideal.tolist(),
        "impulse_error": r.impulse_error,
        "momentum_error": r.momentum_error,
        "duration": r.duration,
        "peak_penetration": r.peak_penetration,
        "trace": {"t": t[keep].tolist(), "force": np.asarray(tr["force"])[keep, 1].tolist()},
    }


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def orbit_row(
    gait, n_steps: int = 30, engines=("ideal", "mujoco", "drake"), tail: int = 10, progress=None, settings=None
) -> dict:
    """Closed-loop runs of one gait in each engine (and both Drake settings), timed.

    ``settings``: MuJoCo's settings (default: the MJCF's); the Drake settings are mapped from
    their contact, and their ``torque_limit`` saturates the motors in every engine.

    Returns:
        dict engine label -> {``status``, ``message``, ``n_steps``, ``wall_s``, ``steady``
        (:func:`steady_state`), ``rel`` (relative error of the steady period, step length,
        dq1- against the ideal run), ``run`` (the RunResult)}.  Labels: ``ideal``,
        ``mujoco``, ``drake_mapped``, ``drake_defaults``.
    """
    from walker_mj.sim.drake_sim import run_drake

    limit = settings.torque_limit if settings is not None else None
    jobs = {"ideal": lambda: run_ideal_gait(gait, n_steps, torque_limit=limit)}
    if "mujoco" in engines:
        jobs["mujoco"] = lambda: run_mujoco_gait(gait, n_steps, settings)
    if "drake" in engines:
        for label, c in drake_settings(gait, settings).items():

            def job(c=c):
                ctrl = build_controller(gait, Gains(KP, KD), "fl", limit)
                return run_drake(
                    DrakeWalker(gait.params, c),
                    ctrl,
                    *gait.post_impact_state(),
                    n_steps,
                    reference=OrbitReference.from_gait(gait),
                )

            jobs[f"drake_{label}"] = job
    out = {}
    for label, job in jobs.items():
        run, wall = _timed(job)
        info = run.info.get("contact") or run.info.get("options") or {}
        rho = float(info.get("foot_radius", info.get("mujoco", {}).get("foot_radius", 0.001)))
        out[label] = {
            "status": run.status,
            "message": run.message,
            "n_steps": run.n_steps,
            "wall_s": wall,
            "steady": steady_state(run, tail),
            "contact": contact_figures.summary(run.steps),
            "run": run,
            "per_step": {k: run.column(k).tolist() for k in ORBIT_KEYS},
            "slip_to_touchdown": (0.0 if label == "ideal" else slip_to_touchdown(run, gait.params.r, rho, tail)),
        }
        if progress is not None:
            progress(f"[engines] {gait.name or 'gait'}: {label} {run.status} {run.n_steps} steps in {wall:.1f} s")
    ref = out["ideal"]["steady"]
    for row in out.values():
        st = row["steady"]
        row["rel"] = {k: (st[k] - ref[k]) / abs(ref[k]) if st and ref else math.nan for k in ORBIT_KEYS}
    return out


def drake_impact_convergence(gait, time_steps=(2e-4, 1e-4, 5e-5, 2e-5), settings=None) -> list[dict]:
    """The mapped Drake impact at shrinking time steps (same K and tau): what is discretisation.

    Returns:
        One dict per time step: ``time_step`` [s], ``velocity_error``,
        ``velocity_error_passive_ref``, ``impulse_error``, ``duration`` [s], ``peak_penetration`` [m].
    """
    base = drake_settings(gait, settings)["mapped"]
    out = []
    for dt in time_steps:
        r = drake_impact(gait, dataclasses.replace(base, time_step=float(dt), label=f"mapped, dt={dt:g}"))
        out.append(
            {
                "time_step": float(dt),
                **{
                    k: r[k]
                    for k in (
                        "velocity_error",
                        "velocity_error_passive_ref",
                        "impulse_error",
                        "duration",
                        "peak_penetration",
                    )
                },
            }
        )
    return out


def static_stiffness(contact: DrakeContact, params: WalkerParams | None = None, settle: float = 0.3) -> float:
    """The pair's stiffness as Drake applies it [N/m]: m_tot g over the static penetration of
    the robot standing still on one upright leg (torques zero, ``settle`` seconds)."""
    p = params or WalkerParams()
    w = DrakeWalker(p, contact)
    w.set_foot_collision(1, False)
    w.set_torques(0.0, 0.0)
    w.set_state(0, [0.0, 0.0, math.pi], [0.0, 0.0, 0.0])
    for _ in range(int(round(settle / w.dt))):
        w.step()
    return float(p.m_total * p.g / -w.foot_bottom(0))


def slip_to_touchdown(run, r: float, rho: float, tail: int = 10) -> float:
    """Mean stance-foot travel per step [m] from the stance switch to the next first contact.

    From the sampled trajectory (``qpos``, 1 kHz), the rolling-corrected contact point
    ``x_centre + rho phi`` of the stance foot, one value per step, averaged over the last
    ``tail`` steps.  Stopping at the first contact (not at the switch, a debounce later)
    keeps the released old stance foot's lift-off out of it; the same measure for every
    compliant engine.
    """
    tr = run.traj
    if not tr or "qpos" not in tr or run.n_steps == 0:
        return math.nan
    st, t, x = tr["stance"], tr["t"], tr["qpos"]
    breaks = np.r_[0, np.flatnonzero(np.diff(st) != 0) + 1]
    vals = []
    for k, step in enumerate(run.steps):
        if k >= len(breaks):
            break
        a = breaks[k]
        b = a + int(np.searchsorted(t[a:], step.t_touchdown, side="right")) - 1
        s = int(st[a])
        phi = x[[a, b], 2] + x[[a, b], 3 + s]
        cx = x[[a, b], 0] + (r - rho) * np.sin(phi) + rho * phi
        vals.append(cx[1] - cx[0])
    return float(np.mean(vals[-tail:])) if vals else math.nan


def foot_radius_study(gait, radius: float = 2.5e-4, n_steps: int = 20, tail: int = 10, settings=None) -> dict:
    """Steady period error of MuJoCo and Drake (mapped) with the MJCF's foot sphere and a smaller one.

    The 1 mm sphere rolls (a curved foot); if a residual shrinks with the radius in both
    engines it is the geometry, not the contact law.

    Returns:
        dict radius [m] -> {"mujoco": rel. period error, "drake_mapped": rel. period error}.
    """
    from walker_mj.sim.drake_sim import run_drake

    st = settings if settings is not None else default_settings()
    ref = steady_state(run_ideal_gait(gait, n_steps, torque_limit=st.torque_limit), tail)["period"]
    base = drake_settings(gait, settings)["mapped"]
    out = {}
    for rad in (base.foot_radius, float(radius)):
        mj = run_mujoco_gait(gait, n_steps, st.replace(foot_radius=rad), record_traj=False)
        ctrl = build_controller(gait, Gains(KP, KD), "fl", st.torque_limit)
        dk = run_drake(
            DrakeWalker(gait.params, dataclasses.replace(base, foot_radius=rad)),
            ctrl,
            *gait.post_impact_state(),
            n_steps,
        )
        out[rad] = {
            name: (steady_state(run, tail)["period"] - ref) / ref if completed(run.status) else math.nan
            for name, run in (("mujoco", mj), ("drake_mapped", dk))
        }
    return out
