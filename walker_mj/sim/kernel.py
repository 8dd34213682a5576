"""Compiled (numba) single-support phase: HZD law, plant and DOP853 with event location in one loop.

The law is :func:`walker_mj.control.hzd_fast.law`, the controller's own source, compiled; the plant the
equations of :class:`~walker_mj.sim.scalar_plant.ScalarPlant`; and the same integrator as ``scipy.integrate.solve_ivp(method="DOP853")`` (Hairer's 8(5,3)
pair, its coefficients read from scipy, its error norm, step-size control and
starting step), written as numba ``njit`` functions on flat float arrays so that
the whole phase -- thousands of law and plant evaluations -- runs without Python.
Only :mod:`walker_mj.sim.compiled` imports this module (numba is an optional extra).

Layouts (built in one place, :mod:`walker_mj.sim.compiled`):

* plant ``pp``: the 13 constants of :func:`walker_mj.model.scalar_form.closed_form_constants` |
  p0 p1 p2 [kg m] | m g [N] | rho, r - rho, m rho, r [m, m, kg m, m] (indices ``PP_*``);
* law ``lp``, ``bz`` and ``stats``: :mod:`walker_mj.control.hzd_fast`'s layouts.

Events: :data:`TOUCH` (the swing foot reaches the floor moving down, counted once the guard is
armed), :data:`FALL`, :data:`REVERSE`, and :data:`ARM` (the guard arms with the swing foot under
the floor: see :func:`walker_mj.model.scalar_form.arming_verdict`; a foot at the floor there is a
TOUCH, one deeper an ARM event).

Phase outcomes (``run_phase``'s first return): :data:`EVENT`, :data:`T_MAX`, :data:`STOPPED`
(the pinned foot cannot hold: detail 1 lift-off, 2 slip) or :data:`FAILED` (detail
:data:`NONFINITE`, :data:`POINTS`, :data:`EVALS`, :data:`SMALL_STEP`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from scipy.integrate._ivp import dop853_coefficients as _dop

from walker_mj.control import hzd_fast
from walker_mj.control.chain import compile_chain
from walker_mj.model import scalar_form
from walker_mj.sim import phase_integrator

PP_P, PP_WEIGHT, PP_RHO, PP_RC, PP_MRHO, PP_R = 13, 16, 17, 18, 19, 20
EVENT, T_MAX, STOPPED, FAILED = 0, 1, 2, 3
TOUCH, FALL, REVERSE, ARM = 0, 1, 2, 3
N_EVENTS = 4
LIFT_OFF, SLIP = 1, 2
NONFINITE, POINTS, EVALS, SMALL_STEP = 1, 2, 3, 4
ARMS_CLEAR = scalar_form.ARMS_CLEAR

N_STAGES = _dop.N_STAGES
A = np.ascontiguousarray(_dop.A[:N_STAGES, :N_STAGES], dtype=np.float64)
B = np.ascontiguousarray(_dop.B, dtype=np.float64)
C = np.ascontiguousarray(_dop.C[:N_STAGES], dtype=np.float64)
E3 = np.ascontiguousarray(_dop.E3, dtype=np.float64)
E5 = np.ascontiguousarray(_dop.E5, dtype=np.float64)
ERROR_EXPONENT = -1.0 / 8.0  # DOP853's error estimator is of order 7
SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 10.0

_JIT = dict(cache=True, nogil=True, error_model="numpy")


_LAW = compile_chain(hzd_fast.CHAIN, force=True, **_JIT)  # the controller's own law, compiled
law = _LAW["law"]
"""Seed-basis torques (u2, u3) [N m] of the HZD law (:func:`walker_mj.control.hzd_fast.law`, compiled):
``law(q1, q2, q3, d1, d2, d3, lp, bz, stats)``."""
_dynamics, _cofactors = _LAW["dynamics"], _LAW["cofactors"]
_stance_force = njit(**_JIT)(scalar_form.stance_force)
_foot_height = njit(**_JIT)(scalar_form.foot_height)
_foot_height_rate = njit(**_JIT)(scalar_form.foot_height_rate)
_foot_ahead = njit(**_JIT)(scalar_form.foot_ahead)
_foot_ahead_rate = njit(**_JIT)(scalar_form.foot_ahead_rate)
_arming_verdict = njit(**_JIT)(scalar_form.arming_verdict)
_hip_height = njit(**_JIT)(scalar_form.hip_height)
_hermite_root = njit(**_JIT)(phase_integrator.hermite_root)


@njit(**_JIT)
def accel(q1, q2, q3, d1, d2, d3, u2, u3, pp):
    """ddq = D^-1 (B u - H) [rad/s^2] of the plant (ScalarPlant.accel)."""
    D00, D01, D02, D11, D12, D22, H0, H1, H2 = _dynamics(q1, q2, q3, d1, d2, d3, pp)
    A00, A01, A02, A11, A12, A22, inv = _cofactors(D00, D01, D02, D11, D12, D22)
    b0, b1, b2 = -H0, u2 - H1, u3 - H2
    return (
        (A00 * b0 + A01 * b1 + A02 * b2) * inv,
        (A01 * b0 + A11 * b1 + A12 * b2) * inv,
        (A02 * b0 + A12 * b1 + A22 * b2) * inv,
    )


@njit(**_JIT)
def stance_force(y, f, pp):
    """Ground force (Fx, Fy) [N] the pinned stance foot needs at state y with derivative f."""
    return _stance_force(
        y[0],
        y[1],
        y[2],
        y[3],
        y[4],
        y[5],
        f[3],
        f[4],
        f[5],
        pp[PP_P],
        pp[PP_P + 1],
        pp[PP_P + 2],
        pp[PP_WEIGHT],
        pp[PP_MRHO],
    )


@njit(**_JIT)
def rhs(y, out, lp, bz, pp, stats):
    """out = (dq, ddq) of the closed loop at y; returns the torques (u2, u3) [N m]."""
    u2, u3 = law(y[0], y[1], y[2], y[3], y[4], y[5], lp, bz, stats)
    a1, a2, a3 = accel(y[0], y[1], y[2], y[3], y[4], y[5], u2, u3, pp)
    out[0], out[1], out[2], out[3], out[4], out[5] = y[3], y[4], y[5], a1, a2, a3
    return u2, u3


@njit(**_JIT)
def _event_values(y, f, pp, fall_height, arm, out):
    """out = (g, dg/dt) of touch (swing foot height), fall (hip height - limit), reverse (dq1) and
    arm (swing foot lead - arm)."""
    rc, rho = pp[PP_RC], pp[PP_RHO]
    out[0] = _foot_height(y[0], y[1], rc)
    out[1] = _foot_height_rate(y[0], y[1], y[3], y[4], rc)
    out[2] = _hip_height(y[0], rc, rho) - fall_height
    out[3] = -pp[PP_R] * math.sin(y[0]) * y[3]
    out[4], out[5] = y[3], f[3]
    out[6] = _foot_ahead(y[0], y[1], rc, rho) - arm
    out[7] = _foot_ahead_rate(y[0], y[1], y[3], y[4], rc, rho)


@njit(**_JIT)
def _rk_step(y, f, h, K, ynew, fnew, tmp, lp, bz, pp, stats):
    """One DOP853 step of size h from (y, f): ynew, fnew, stages in K; returns (u2, u3) at ynew."""
    K[0, :] = f
    for s in range(1, N_STAGES):
        for i in range(6):
            acc = 0.0
            for j in range(s):
                acc += A[s, j] * K[j, i]
            tmp[i] = y[i] + h * acc
        rhs(tmp, K[s], lp, bz, pp, stats)
    for i in range(6):
        acc = 0.0
        for j in range(N_STAGES):
            acc += B[j] * K[j, i]
        ynew[i] = y[i] + h * acc
    u2, u3 = rhs(ynew, fnew, lp, bz, pp, stats)
    K[N_STAGES, :] = fnew
    return u2, u3


@njit(**_JIT)
def _error_norm(K, h, y, ynew, rtol, atol):
    """DOP853's error norm (solve_ivp's ``_estimate_error_norm``)."""
    e5, e3 = 0.0, 0.0
    for i in range(6):
        sc = atol + max(abs(y[i]), abs(ynew[i])) * rtol
        a5, a3 = 0.0, 0.0
        for j in range(N_STAGES + 1):
            a5 += E5[j] * K[j, i]
            a3 += E3[j] * K[j, i]
        e5 += (a5 / sc) ** 2
        e3 += (a3 / sc) ** 2
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    return abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * 6.0)


@njit(**_JIT)
def _initial_step(y, f, span, rtol, atol, lp, bz, pp, stats):
    """Hairer's starting step (solve_ivp's ``select_initial_step``, order 7) [s]."""
    d0 = d1 = 0.0
    for i in range(6):
        sc = atol + abs(y[i]) * rtol
        d0 += (y[i] / sc) ** 2
        d1 += (f[i] / sc) ** 2
    d0, d1 = math.sqrt(d0 / 6.0), math.sqrt(d1 / 6.0)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, span)
    y1 = y + h0 * f
    f1 = np.empty(6)
    rhs(y1, f1, lp, bz, pp, stats)
    d2 = 0.0
    for i in range(6):
        d2 += ((f1[i] - f[i]) / (atol + abs(y[i]) * rtol)) ** 2
    d2 = math.sqrt(d2 / 6.0) / h0
    h1 = max(1e-6, h0 * 1e-3) if (d1 <= 1e-15 and d2 <= 1e-15) else (0.01 / max(d1, d2)) ** 0.125
    return min(100.0 * h0, h1, span)


@njit(**_JIT)
def _locate(ev, t0, y0, f0, t1, g0, d0, g1, d1, ye, fe, K, tmp, lp, bz, pp, stats, fall_height, arm):
    """Time of event ev's zero in [t0, t1]: Hermite guess, then Newton on the state integrated from t0
    (one DOP853 step, shorter than the accepted one); ye, fe hold the state there."""
    te = t0 + _hermite_root(g0, d0, g1, d1, t1 - t0) * (t1 - t0)
    vals = np.empty(2 * N_EVENTS)
    for _ in range(5):
        _rk_step(y0, f0, te - t0, K, ye, fe, tmp, lp, bz, pp, stats)
        _event_values(ye, fe, pp, fall_height, arm, vals)
        g, dg = vals[2 * ev], vals[2 * ev + 1]
        if dg == 0.0 or not math.isfinite(g):
            return te
        new = min(max(te - g / dg, t0), t1)
        if abs(new - te) <= 1e-14 * max(1.0, abs(te)):
            return te
        te = new
    _rk_step(y0, f0, te - t0, K, ye, fe, tmp, lp, bz, pp, stats)
    return te


@njit(**_JIT)
def _crossed(ev, a, b):
    """Whether event ev's value went from a to b across zero in its direction (touch, fall: down; reverse, arm: up)."""
    if ev == REVERSE or ev == ARM:
        return a < 0.0 <= b
    return a > 0.0 >= b


@njit(**_JIT)
def _contact(y, f, pp, mu):
    """0 when the pinned foot holds at (y, f), else LIFT_OFF or SLIP; and the value that tells (Fy or |Fx/Fy|)."""
    fx, fy = stance_force(y, f, pp)
    if not fy > 0.0:
        return LIFT_OFF, fy
    if abs(fx) > mu * fy:
        return SLIP, abs(fx) / fy
    return 0, 0.0


@njit(**_JIT)
def _accepted(ev, y, pp, arm, floor_tol):
    """Whether a located crossing of event ev at state y counts: a touch once the guard is armed
    (before, the mid-stance pass ignores the floor), the arming only with the foot under the floor."""
    if ev == TOUCH:
        return _foot_ahead(y[0], y[1], pp[PP_RC], pp[PP_RHO]) >= arm
    if ev == ARM:
        rc = pp[PP_RC]
        return (
            _arming_verdict(_foot_height(y[0], y[1], rc), _foot_height_rate(y[0], y[1], y[3], y[4], rc), floor_tol)
            != ARMS_CLEAR
        )
    return True


@njit(**_JIT)
def _first_event(n, T, Y, F, gprev, gnew, K, tmp, ye, fe, lp, bz, pp, stats, fall_height, arm, floor_tol):
    """(event, t) of the earliest accepted crossing in the last bracket [T[n-2], T[n-1]], or (-1, inf)."""
    best, t_best = -1, math.inf
    crossed = False
    for ev in range(N_EVENTS):
        crossed = crossed or _crossed(ev, gprev[2 * ev], gnew[2 * ev])
    if not crossed:
        return best, t_best  # the common case, every accepted step: nothing to locate, nothing allocated
    yb, fb = np.empty(6), np.empty(6)
    for ev in range(N_EVENTS):
        if not _crossed(ev, gprev[2 * ev], gnew[2 * ev]):
            continue
        te = _locate(
            ev,
            T[n - 2],
            Y[n - 2],
            F[n - 2],
            T[n - 1],
            gprev[2 * ev],
            gprev[2 * ev + 1],
            gnew[2 * ev],
            gnew[2 * ev + 1],
            yb,
            fb,
            K,
            tmp,
            lp,
            bz,
            pp,
            stats,
            fall_height,
            arm,
        )
        if not _accepted(ev, yb, pp, arm, floor_tol):
            continue
        if te < t_best:
            best, t_best = ev, te
            ye[:] = yb
            fe[:] = fb
    return best, t_best


@njit(**_JIT)
def _finite(y, f):
    """Whether the state and its derivative are finite."""
    for i in range(6):
        if not (math.isfinite(y[i]) and math.isfinite(f[i])):
            return False
    return True


@njit(**_JIT)
def _store(n, t, y, f, u2, u3, T, Y, F, U):
    """Row n of the recorded phase."""
    T[n] = t
    Y[n, :] = y
    F[n, :] = f
    U[n, 0], U[n, 1] = u2, u3


@njit(**_JIT)
def run_phase(
    y0, t0, t_max, rtol, atol, lp, bz, pp, mu, fall_height, arm, floor_tol, max_points, max_evals, T, Y, F, U, stats
):
    """Integrate one single-support phase from (t0, y0) until an armed touch, the guard arming with
    the foot under the floor (more than ``floor_tol`` [m] deep, or at the floor moving down), a fall,
    the stance leg reversing, a contact violation, a budget, or t0 + t_max.

    Accepted points go to T (s), Y (q, dq), F (dq, ddq), U (u2, u3), each with room for
    max_points + 2 rows; an event point is the last row.  Returns (outcome, detail, n, value):
    detail is the event (TOUCH, FALL, REVERSE, ARM), the contact violation or the failure; value the
    violating force or ratio.
    """
    K = np.empty((N_STAGES + 1, 6))
    tmp, ynew, fnew = np.empty(6), np.empty(6), np.empty(6)
    gprev, gnew = np.empty(2 * N_EVENTS), np.empty(2 * N_EVENTS)
    y, f = y0.copy(), np.empty(6)
    u2, u3 = rhs(y, f, lp, bz, pp, stats)
    t, t_end = t0, t0 + t_max
    _store(0, t, y, f, u2, u3, T, Y, F, U)
    _event_values(y, f, pp, fall_height, arm, gprev)
    n = 1
    if not _finite(y, f):
        return FAILED, NONFINITE, n, 0.0
    code, value = _contact(y, f, pp, mu)
    if code:
        return STOPPED, code, n, value
    h_abs = _initial_step(y, f, t_max, rtol, atol, lp, bz, pp, stats)
    rejected = False
    while True:
        if stats[0] >= max_evals:
            return FAILED, EVALS, n, stats[0]
        min_step = 10.0 * abs(np.nextafter(t, math.inf) - t)
        if h_abs < min_step:
            return FAILED, SMALL_STEP, n, h_abs
        t_new = min(t + h_abs, t_end)
        h = t_new - t
        u2, u3 = _rk_step(y, f, h, K, ynew, fnew, tmp, lp, bz, pp, stats)
        err = _error_norm(K, h, y, ynew, rtol, atol)
        if not math.isfinite(err):
            return FAILED, NONFINITE, n, err
        if err >= 1.0:
            h_abs *= max(MIN_FACTOR, SAFETY * err**ERROR_EXPONENT)
            rejected = True
            continue
        factor = MAX_FACTOR if err == 0.0 else min(MAX_FACTOR, SAFETY * err**ERROR_EXPONENT)
        h_abs *= min(1.0, factor) if rejected else factor
        rejected = False
        t = t_new
        y[:] = ynew
        f[:] = fnew
        _store(n, t, y, f, u2, u3, T, Y, F, U)
        n += 1
        _event_values(y, f, pp, fall_height, arm, gnew)
        ev, te = _first_event(
            n, T, Y, F, gprev, gnew, K, tmp, ynew, fnew, lp, bz, pp, stats, fall_height, arm, floor_tol
        )
        if ev >= 0:
            n -= 1  # the event point replaces the accepted point past it
            u2, u3 = law(ynew[0], ynew[1], ynew[2], ynew[3], ynew[4], ynew[5], lp, bz, stats)
            _store(n, te, ynew, fnew, u2, u3, T, Y, F, U)
            return EVENT, ev, n + 1, te
        gprev[:] = gnew
        if not _finite(y, f):
            return FAILED, NONFINITE, n, 0.0
        code, value = _contact(y, f, pp, mu)
        if code:
            return STOPPED, code, n, value
        if n > max_points:
            return FAILED, POINTS, n, float(max_points)
        if t >= t_end:
            return T_MAX, 0, n, t


@njit(**_JIT)
def sample_loads(xs, lp, bz, pp, stats, us, grf):
    """Torques us (n, 2) [N m] and stance-foot ground force grf (n, 2) [N] at sampled states xs (n, 6)."""
    f = np.empty(6)
    for i in range(xs.shape[0]):
        y = xs[i]
        u2, u3 = rhs(y, f, lp, bz, pp, stats)
        us[i, 0], us[i, 1] = u2, u3
        grf[i, 0], grf[i, 1] = stance_force(y, f, pp)


@njit(**_JIT)
def run_batch(
    Y0,
    LP,
    bz,
    pp,
    t_max,
    rtol,
    atol,
    mu,
    fall_height,
    arm,
    floor_tol,
    max_points,
    max_evals,
    Y_END,
    T_END,
    CODES,
    STATS,
):
    """One phase from each row of Y0 (laws LP[i], statistics STATS[i]), from t = 0, in one call.

    Writes each phase's end state Y_END[i], end time T_END[i] [s] and (outcome, detail) CODES[i].
    """
    rows = max_points + 2
    T, Y, F, U = np.empty(rows), np.empty((rows, 6)), np.empty((rows, 6)), np.empty((rows, 2))
    for i in range(Y0.shape[0]):
        outcome, detail, n, _ = run_phase(
            Y0[i],
            0.0,
            t_max,
            rtol,
            atol,
            LP[i],
            bz,
            pp,
            mu,
            fall_height,
            arm,
            floor_tol,
            max_points,
            max_evals,
            T,
            Y,
            F,
            U,
            STATS[i],
        )
        Y_END[i, :] = Y[n - 1]
        T_END[i] = T[n - 1]
        CODES[i, 0], CODES[i, 1] = outcome, detail
