"""Closed loop, step by step: the same gait and initial state in both engines.

Both engines start from the gait's post-impact state with the same HZD controller
(analytic model, seed gains).  Compared: per-step period, step length, dq1- and the
pre-impact state; joint trajectories as functions of the phase s (RMS difference per
step); the steady states (mean over the last steps); the full-order Poincare eigenvalues
(ideal: :mod:`walker_mj.gait.poincare`; MuJoCo: central differences of its own step map
on the pre-impact state, see :func:`mujoco_poincare`); the torque profiles; and MuJoCo's
stance ground reaction force against ``ThreeLinkModel.stance_force`` (:func:`stance_grf`).
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from walker_mj.control.gains import DEFAULT_GAINS, Gains
from walker_mj.engines import build_controller
from walker_mj.exceptions import GaitError
from walker_mj.control.hzd import DEFAULT_CORRECTION_PHASE, HZDController
from walker_mj.gait.poincare import state_to_z, z_to_state
from walker_mj.model.three_link import ThreeLinkModel
from walker_mj.sim.mujoco_model import MujocoWalker
from walker_mj.sim.mujoco_settings import MujocoSettings
from walker_mj.sim.mujoco_sim import FastHZD, MujocoOptions
from walker_mj.sim.outcome import OrbitReference
from walker_mj.sim.records import ARM_DISTANCE, RunResult
from walker_mj.api import simulate
from walker_mj import engines
from walker_mj.gait.poincare import full_order_analysis
from walker_mj.sim.contact import Feet
from walker_mj.sim import contact_figures

KP, KD = DEFAULT_GAINS.kp, DEFAULT_GAINS.kd
"""The seed's output gains [1/s^2], [1/s]."""


def run_mujoco_gait(
    gait,
    n_steps: int,
    settings: MujocoSettings | None = None,
    kp: float = KP,
    kd: float = KD,
    q0=None,
    dq0=None,
    record_traj: bool = True,
    torque_limit: float | None = None,
    correction_phase: float | None = DEFAULT_CORRECTION_PHASE,
    controller: str = "fl",
    **option_overrides,
) -> RunResult:
    """Walk a gait in MuJoCo with contact ``settings`` applied (default: the MJCF's options).

    Args:
        gait: The gait (controller and plant use its parameters).
        n_steps: Steps to walk.
        settings: MuJoCo settings (:class:`~walker_mj.sim.mujoco_settings.MujocoSettings`; default: the MJCF's).
        kp, kd: Output gains.
        q0, dq0: Initial state (default: the gait's post-impact state).
        record_traj: Keep the sampled trajectory.
        torque_limit: Motor torque limit [N m] (None: none).
        correction_phase: Phase where the impact-aware correction ends (None: plain outputs).
        controller: ``fl`` (feedback linearisation) or ``clf-qp``.
        **option_overrides: Fields of :class:`~walker_mj.sim.mujoco_sim.MujocoOptions`.
    """
    start = None if q0 is None else (q0, dq0)  # from the designed orbit's own start: 'ok' only on that orbit
    return engines.get("mujoco").run(
        gait,
        n_steps,
        settings=settings,
        gains=Gains(kp, kd),
        controller=controller,
        torque_limit=torque_limit,
        options=MujocoOptions(record_traj=record_traj, **option_overrides),
        start=start,
        controller_options={"correction_phase": correction_phase},
    )


def run_ideal_gait(
    gait,
    n_steps: int,
    kp: float = KP,
    kd: float = KD,
    rtol: float = 1e-9,
    torque_limit: float | None = None,
    controller: str = "fl",
) -> RunResult:
    """Walk a gait in the ideal hybrid model from its post-impact state (motor limit [N m] optional;
    ``controller``: ``fl`` or ``clf-qp``): :func:`walker_mj.simulate` at tolerances ``rtol``."""
    return simulate(
        gait,
        "ideal",
        n_steps,
        settings={"rtol": rtol, "atol": rtol},
        gains=Gains(kp, kd),
        controller=controller,
        torque_limit=torque_limit,
    )


def designed_orbit(gait) -> OrbitReference:
    """The gait's designed orbit (:meth:`OrbitReference.from_gait`); GaitError when it has none."""
    ref = OrbitReference.from_gait(gait)
    if ref is None:
        raise GaitError(
            f"gait '{gait.name or 'unnamed'}' has no periodic orbit to compare against "
            f"(its zero dynamics have none and its file gives no step_period)"
        )
    return ref


def _number(v) -> float:
    """A metrics entry as a float (nan when it is missing or not a number)."""
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else math.nan


def _rel(a, b) -> np.ndarray:
    b = np.asarray(b, float)
    return (np.asarray(a, float) - b) / np.where(np.abs(b) > 0, np.abs(b), 1.0)


def step_blocks(run: RunResult) -> list[slice]:
    """Sample ranges of each completed step in ``run.traj`` (one per stance period)."""
    st = run.traj["stance"]
    breaks = np.flatnonzero(np.diff(st) != 0) + 1
    starts = np.r_[0, breaks]
    ends = np.r_[breaks, len(st)]
    return [slice(int(a), int(b)) for a, b in zip(starts, ends)][: run.n_steps]


def _phase_grid(s_a, s_b, n=201):
    lo = max(0.0, float(np.min(s_a)), float(np.min(s_b)))
    hi = min(1.0, float(np.max(s_a)), float(np.max(s_b)))
    return np.linspace(lo, hi, n)


def _interp_s(s, y, grid):
    order = np.argsort(s, kind="stable")
    return np.stack([np.interp(grid, s[order], y[order, k]) for k in range(y.shape[1])], axis=-1)


def phase_rms(ideal: RunResult, mj: RunResult) -> dict:
    """Per-step RMS difference of the joint trajectories as functions of the phase s, for any robot.

    For each step k both engines' samples are interpolated on a common grid of the phase each engine recorded
    (``traj["s"]``, within [0, 1] and both ranges); ``q_rms`` is the RMS over s of the actuated coordinates q[1:]
    (the outputs' q_b; the unactuated q[0] is tied to s), ``q_max`` their largest difference, ``dq_rms`` the RMS of
    every rate, ``u_rms`` of the torques (where both runs record them; else empty).

    Returns:
        dict of per-step lists ``q_rms`` [rad], ``q_max`` [rad], ``dq_rms`` [rad/s], ``u_rms`` [N m].
    """
    out = {"q_rms": [], "q_max": [], "dq_rms": [], "u_rms": []}
    torques = "u" in ideal.traj and "u" in mj.traj
    for a, b in zip(step_blocks(ideal), step_blocks(mj)):
        si, sm = ideal.traj["s"][a], mj.traj["s"][b]
        grid = _phase_grid(si, sm)
        dq_ = _interp_s(sm, mj.traj["q"][b], grid) - _interp_s(si, ideal.traj["q"][a], grid)
        ddq = _interp_s(sm, mj.traj["dq"][b], grid) - _interp_s(si, ideal.traj["dq"][a], grid)
        out["q_rms"].append(float(np.sqrt(np.mean(dq_[:, 1:] ** 2))))
        out["q_max"].append(float(np.max(np.abs(dq_[:, 1:]))))
        out["dq_rms"].append(float(np.sqrt(np.mean(ddq**2))))
        if torques:
            du = _interp_s(sm, mj.traj["u"][b], grid) - _interp_s(si, ideal.traj["u"][a], grid)
            out["u_rms"].append(float(np.sqrt(np.mean(du**2))))
    return out


def last_step_rms(ideal: RunResult, run: RunResult) -> float | None:
    """RMS over the phase of the actuated coordinates (:func:`phase_rms`), ``run``'s last step against the ideal
    walk's last step (both on the orbit at the steady state); None where either recorded no phase or no complete
    step."""
    if not (ideal.n_steps and run.n_steps and "s" in ideal.traj and "s" in run.traj):
        return None
    last = lambda r: RunResult(r.engine, r.status, steps=r.steps[-1:], traj=_block(r, r.n_steps - 1))  # noqa: E731
    rms = phase_rms(last(ideal), last(run))["q_rms"]
    return rms[0] if rms else None


def last_block(run: RunResult) -> dict:
    """The sampled trajectory of ``run``'s last complete step (every per-sample array)."""
    return _block(run, run.n_steps - 1)


def _block(run: RunResult, k: int) -> dict:
    b = step_blocks(run)[k]
    return {key: v[b] for key, v in run.traj.items() if np.ndim(v) and len(v) == len(run.traj["stance"])}


def per_step(ideal: RunResult, mj: RunResult) -> dict:
    """Per-step relative differences (MuJoCo - ideal) / |ideal| of period, step length, dq1-.

    Also ``q_minus_err`` [rad] and ``dq_minus_err`` [rad/s]: norms of the pre-impact state differences.
    """
    n = min(ideal.n_steps, mj.n_steps)
    out = {}
    for key in ("period", "step_length", "dq1_minus"):
        out[key] = _rel(mj.column(key)[:n], ideal.column(key)[:n]).tolist()
    rows = lambda run, key: np.array([getattr(s, key) for s in run.steps[:n]], float).reshape(-1, 3)  # noqa: E731
    qi, qm = rows(ideal, "q_minus"), rows(mj, "q_minus")
    di, dm = rows(ideal, "dq_minus"), rows(mj, "dq_minus")
    out["q_minus_err"] = np.linalg.norm(qm - qi, axis=1).tolist()
    out["dq_minus_err"] = np.linalg.norm(dm - di, axis=1).tolist()
    return out


def steady_state(run: RunResult, tail: int = 10) -> dict:
    """Mean (and spread) of the per-step figures over the last ``tail`` steps."""
    steps = run.steps[-tail:]
    if not steps:
        return {}
    col = lambda k: np.array([getattr(s, k) for s in steps], dtype=float)  # noqa: E731
    out = {}
    for k in ("period", "step_length", "dq1_minus", "slip", "peak_torque"):
        v = col(k)
        out[k] = float(np.mean(v))
        out[k + "_spread"] = float(np.max(v) - np.min(v))
    out["q_minus"] = np.mean([s.q_minus for s in steps], axis=0).tolist()
    out["dq_minus"] = np.mean([s.dq_minus for s in steps], axis=0).tolist()
    out["speed"] = out["step_length"] / out["period"]
    out["n"] = len(steps)
    return out


# ---------------------------------------------------------------------- Poincare maps
def _to_section(model: ThreeLinkModel, ctrl: HZDController, q, dq) -> np.ndarray:
    """Section coordinates of a pre-impact sample, advanced to the analytic impact surface.

    MuJoCo records the state at the last substep before contact; the swing foot's point
    is then up to |v_z| dt above the floor.  One Taylor step (closed-loop acceleration of
    the analytic model) moves it onto ``swing foot height = 0`` so that finite differences
    compare states on one section.
    """
    q = np.asarray(q, float)
    dq = np.asarray(dq, float)
    y = model.swing_foot(q)[1]
    vy = model.point_velocity("swing_foot", q, dq)[1]
    dt = -y / vy if vy < 0 else 0.0
    ddq = ctrl.closed_loop(q, dq)[1]
    return state_to_z(q + dq * dt, dq + ddq * dt)


def mujoco_step_map(gait, z, settings: MujocoSettings | None = None, kp: float = KP, kd: float = KD) -> np.ndarray:
    """MuJoCo's own Poincare map: pre-impact section state -> next pre-impact section state.

    MuJoCo starts at the pre-impact state (swing foot on the floor), goes through its
    impact transient and one step of the closed loop; the next pre-impact state is mapped
    onto the section with :func:`_to_section`.
    """
    q, dq = z_to_state(z)
    run = run_mujoco_gait(gait, 2, settings, kp, kd, q0=q, dq0=dq, record_traj=False)
    if run.n_steps < 2:
        raise RuntimeError(f"MuJoCo step map: {run.status} ({run.message})")
    model = ThreeLinkModel(gait.params)
    ctrl = build_controller(gait, Gains(kp, kd), "fl", None)
    st = run.steps[1]
    return _to_section(model, ctrl, st.q_minus, st.dq_minus)


def mujoco_poincare(
    gait, z_star, settings: MujocoSettings | None = None, h: float = 1e-2, kp: float = KP, kd: float = KD
) -> dict:
    """Eigenvalues of MuJoCo's step map by central differences at ``z_star``.

    Args:
        z_star: Section point (normally MuJoCo's own steady pre-impact state).
        h: Perturbation [rad, rad/s].  MuJoCo's map is not smooth below ~1e-3: the
            contact starts at a random fraction of a timestep (initial penetration 0 to
            |v_z| dt = 0.16 mm against a 0.6 mm peak), so h = 1e-2 (1 % of the rates):
            the dominant eigenvalue is stable to 0.01 between h = 5e-3 and 2e-2.

    Returns:
        dict with ``eigenvalues`` (list of [re, im]), ``abs`` (moduli, decreasing),
        ``spectral_radius``, ``fixed_point_residual`` |P(z*) - z*|, ``jacobian``.
    """
    z_star = np.asarray(z_star, float)
    J = np.empty((5, 5))
    for i in range(5):
        e = np.zeros(5)
        e[i] = h
        J[:, i] = (
            mujoco_step_map(gait, z_star + e, settings, kp, kd) - mujoco_step_map(gait, z_star - e, settings, kp, kd)
        ) / (2 * h)
    res = float(np.linalg.norm(mujoco_step_map(gait, z_star, settings, kp, kd) - z_star))
    return _eig_dict(J) | {"fixed_point_residual": res}


def _eig_dict(J: np.ndarray) -> dict:
    eig = np.linalg.eigvals(J)
    eig = eig[np.argsort(-np.abs(eig))]
    return {
        "eigenvalues": [[float(e.real), float(e.imag)] for e in eig],
        "abs": np.abs(eig).tolist(),
        "spectral_radius": float(np.max(np.abs(eig))),
        "jacobian": J.tolist(),
    }


def ideal_poincare(gait, kp: float = KP, kd: float = KD) -> dict:
    """Eigenvalues of the ideal closed loop's full-order map (:mod:`walker_mj.gait.poincare`)."""
    res = full_order_analysis(gait, kp=kp, kd=kd)
    return _eig_dict(res.jacobian) | {
        "fixed_point_residual": res.residual,
        "z": res.z.tolist(),
        "period": res.period,
        "step_length": res.step_length,
    }


# ---------------------------------------------------------------------- ground reaction force
def stance_grf(
    gait,
    settings: MujocoSettings | None = None,
    kp: float = KP,
    kd: float = KD,
    q0=None,
    dq0=None,
    settle: float = 0.03,
) -> dict:
    """MuJoCo's stance-foot contact force over one single-support phase against the analytic one.

    MuJoCo walks one stance phase (from ``q0, dq0``, default the gait's post-impact state;
    swing foot collision off) under the HZD controller at the settings' control period.  At each control tick the
    torque is computed, then ``mj_forward`` gives the contact force on the stance foot
    (``mj_contactForce``, rotated to the world) for exactly that state and torque; the
    analytic ``ThreeLinkModel.stance_force(q, dq, ddq)`` with ``ddq = accel(q, dq, u)`` is
    evaluated at the same state.  The phase ends when the armed swing foot reaches the floor.

    The stance foot starts unloaded (sphere just touching the floor), so the soft contact
    first sinks to its static penetration and rings for a few time constants: ``settle``
    seconds are left out of the ``*_settled`` figures.

    Returns:
        dict with arrays ``t``, ``s``, ``f_mujoco`` (N, 2), ``f_analytic`` (N, 2) [N]; the
        relative RMS difference ``rel_rms`` (both components, relative to the RMS normal
        force), ``max_abs`` [N], the same after ``settle`` (``rel_rms_settled``,
        ``max_abs_settled``), and the mean normal force of each (``mean_normal_*``) [N].
    """
    w = MujocoWalker(gait.params, settings=settings)
    feet = Feet(w)
    m, d = w.model, w.data
    model = ThreeLinkModel(gait.params)
    ctrl = build_controller(gait, Gains(kp, kd), "fl", None)
    fast = FastHZD(ctrl)
    if q0 is None:
        q0, dq0 = gait.post_impact_state()
    w.set_foot_collision(0, True)
    w.set_foot_collision(1, False)
    w.set_resting_state(q0, dq0)
    nsub = w.substeps
    S, FM, FA, T = [], [], [], []
    for _ in range(5000):
        q, dq, _, _ = w.seed_state(0)
        if model.swing_foot(q)[0] >= ARM_DISTANCE and model.swing_foot(q)[1] <= 0.0:
            break
        u = np.array(fast.torque(*q, *dq))
        d.ctrl[:] = [-u[0] - u[1], u[0]]  # ctrl_from_u for stance leg 0
        mujoco.mj_forward(m, d)
        FM.append(feet.force(0))
        FA.append(model.stance_force(q, dq, model.accel(q, dq, u)))
        S.append(fast.phase(q[0]))
        T.append(d.time)
        mujoco.mj_step(m, d, nsub)
    FM, FA, T = np.array(FM), np.array(FA), np.array(T)
    diff = FM - FA
    scale = float(np.sqrt(np.mean(FA[:, 1] ** 2)))
    late = T >= settle
    return {
        "t": T,
        "s": np.array(S),
        "f_mujoco": FM,
        "f_analytic": FA,
        "rel_rms": float(np.sqrt(np.mean(diff**2)) / scale),
        "max_abs": float(np.max(np.abs(diff))),
        "rel_rms_settled": float(np.sqrt(np.mean(diff[late] ** 2)) / scale),
        "max_abs_settled": float(np.max(np.abs(diff[late]))),
        "mean_normal_mujoco": float(np.mean(FM[:, 1])),
        "mean_normal_analytic": float(np.mean(FA[:, 1])),
        "duration": float(T[-1] - T[0]) if len(T) else 0.0,
        "lost_contact_fraction": float(np.mean((FM[:, 1] <= 0.0) & (FA[:, 1] > 0.0))),
    }


# ---------------------------------------------------------------------- the whole comparison
@dataclasses.dataclass
class ClosedLoopComparison:
    """Everything the closed-loop comparison measured (runs kept for the figures)."""

    ideal: RunResult
    mujoco: RunResult
    metrics: dict
    grf: dict | None = None


TARGETS = {"period": 0.01, "step_length": 0.01, "dq1_minus": 0.02, "q_rms": 0.02}
"""Steady-state targets of the issue: relative errors (period, step length, dq1-) and joint RMS [rad]."""


def compare_closed_loop(
    gait,
    n_steps: int = 40,
    settings: MujocoSettings | None = None,
    tail: int = 10,
    poincare: bool = True,
    ideal_poincare_eigs: dict | None = None,
    grf: bool = True,
    ideal_rtol: float = 1e-9,
    progress=None,
    torque_limit: float | None = None,
    controller: str = "fl",
) -> ClosedLoopComparison:
    """Run both engines ``n_steps`` steps from the gait's post-impact state and compare.

    Args:
        gait: The gait.
        n_steps: Steps in both engines (>= 2; the issue asks for >= 20).
        settings: MuJoCo contact settings (default: the MJCF's).
        tail: Steps averaged for the steady state (MuJoCo's steps scatter by +-0.2 % in
            period around their mean: the contact starts at a random fraction of a timestep).
        poincare: Also estimate both engines' Poincare eigenvalues.
        ideal_poincare_eigs: Precomputed ideal eigenvalues (skips that computation).
        grf: Also compare the stance ground reaction force.
        ideal_rtol: Ideal integrator tolerance.
        progress: Optional callable(str) for progress lines.
        torque_limit: Motor torque limit of both engines' walks [N m] (None: none).
        controller: Output controller of both engines' walks (``fl`` or ``clf-qp``); the Poincare maps
            and the ground-force comparison keep feedback linearisation.
    """
    say = progress or (lambda msg: None)
    say(f"ideal hybrid model: {n_steps} steps")
    ideal = run_ideal_gait(gait, n_steps, rtol=ideal_rtol, torque_limit=torque_limit, controller=controller)
    say(f"MuJoCo: {n_steps} steps")
    mj = run_mujoco_gait(gait, n_steps, settings, torque_limit=torque_limit, controller=controller)
    ss_i, ss_m = steady_state(ideal, tail), steady_state(mj, tail)
    rms = phase_rms(ideal, mj)
    tail_rms = rms["q_rms"][-tail:] if rms["q_rms"] else [math.nan]
    steady = {
        "ideal": ss_i,
        "mujoco": ss_m,
        "period_rel_error": float(_rel(ss_m["period"], ss_i["period"])) if ss_m else math.nan,
        "step_length_rel_error": float(_rel(ss_m["step_length"], ss_i["step_length"])) if ss_m else math.nan,
        "dq1_minus_rel_error": float(_rel(ss_m["dq1_minus"], ss_i["dq1_minus"])) if ss_m else math.nan,
        "q_rms": float(np.mean(tail_rms)),
        "dq_rms": float(np.mean(rms["dq_rms"][-tail:])) if rms["dq_rms"] else math.nan,
        "u_rms": float(np.mean(rms["u_rms"][-tail:])) if rms["u_rms"] else math.nan,
        "q_minus_err": float(np.linalg.norm(np.subtract(ss_m["q_minus"], ss_i["q_minus"]))) if ss_m else math.nan,
        "dq_minus_err": float(np.linalg.norm(np.subtract(ss_m["dq_minus"], ss_i["dq_minus"]))) if ss_m else math.nan,
    }
    metrics = {
        "n_steps": n_steps,
        "status": {"ideal": ideal.status, "mujoco": mj.status},
        "messages": {"ideal": ideal.message, "mujoco": mj.message},
        "steps_walked": {"ideal": ideal.n_steps, "mujoco": mj.n_steps},
        "per_step": per_step(ideal, mj),
        "phase_rms": rms,
        "steady_state": steady,
        "targets": TARGETS,
        "gains": {"kp": KP, "kd": KD},
        "torque": {
            "peak_ideal": ss_i.get("peak_torque"),
            "peak_mujoco": ss_m.get("peak_torque"),
            "rms_difference": steady["u_rms"],
        },
        "settings": mj.info.get("mujoco", {}),
        "stance_slide": mj.info.get("stance_slide", {}),
        "contact": {"ideal": contact_figures.summary(ideal.steps), "mujoco": contact_figures.summary(mj.steps)},
        "saturation": {"ideal": ideal.info.get("saturation"), "mujoco": mj.info.get("saturation")},
    }
    if poincare and mj.n_steps >= tail:
        say("Poincare eigenvalues (ideal: full-order map; MuJoCo: finite differences)")
        eig_i = ideal_poincare_eigs or ideal_poincare(gait)
        model = ThreeLinkModel(gait.params)
        ctrl = build_controller(gait, Gains(KP, KD), "fl", None)
        last = mj.steps[-1]
        z_star = _to_section(model, ctrl, last.q_minus, last.dq_minus)
        eig_m = mujoco_poincare(gait, z_star, settings)
        metrics["poincare"] = {"ideal": eig_i, "mujoco": eig_m}
    g = None
    if grf:
        say("stance ground reaction force")
        g = stance_grf(gait, settings)
        metrics["grf"] = {
            k: g[k]
            for k in (
                "rel_rms",
                "max_abs",
                "rel_rms_settled",
                "max_abs_settled",
                "mean_normal_mujoco",
                "mean_normal_analytic",
                "duration",
                "lost_contact_fraction",
            )
        } | {
            "peak_normal_mujoco": float(np.max(g["f_mujoco"][:, 1])),
            "peak_normal_analytic": float(np.max(g["f_analytic"][:, 1])),
        }
    return ClosedLoopComparison(ideal=ideal, mujoco=mj, metrics=metrics, grf=g)


def impact_aware_effect(
    gait, settings: MujocoSettings | None = None, n_steps: int = 20, torque_limit: float | None = None
) -> dict:
    """Peak motor torque [N m], steady period and dq1- of MuJoCo walks with plain and with impact-aware
    outputs (the default correction), against the gait's design peak and ideal orbit."""
    ref = designed_orbit(gait)
    out = {
        "design_peak": _number(gait.metrics.get("max_torque_motor", gait.metrics.get("max_torque"))),
        "ideal_period": ref.period,
        "ideal_dq1_minus": ref.dq1_minus,
        "n_steps": n_steps,
        "correction_phase": DEFAULT_CORRECTION_PHASE,
    }
    for name, phase in (("plain", None), ("impact_aware", DEFAULT_CORRECTION_PHASE)):
        run = run_mujoco_gait(
            gait, n_steps, settings, record_traj=False, torque_limit=torque_limit, correction_phase=phase
        )
        ss = steady_state(run, min(10, max(1, run.n_steps // 2)))
        out[name] = {
            "status": run.status,
            "steps": run.n_steps,
            "peak_motor_torque": max((s.peak_torque for s in run.steps[1:] or run.steps), default=math.nan),
            "period": ss.get("period", math.nan),
            "dq1_minus": ss.get("dq1_minus", math.nan),
        }
    return out
