"""The ideal engine's single-support phase under the flat HZD law (:mod:`walker_mj.control.flat_law`), in numba.

:func:`run_phase` integrates a whole single-support phase under that law without returning to Python: DOP853 (Hairer's
8(5,3) pair, its coefficients read from scipy) with solve_ivp's error norm, step-size control and starting step, the
touchdown event (swing foot height crossing zero downwards) located by Illinois regula falsi on the state re-integrated
from the bracket's left end (one DOP853 step), and the largest motor torque on the dense solution (DOP853's own dense
output, as solve_ivp's: sampled inside every accepted step and refined in the best one; the accepted points alone missed
RABBIT's peak by 0.1 N m).
"""

from __future__ import annotations

import math

import numpy as np

from scipy.integrate._ivp import dop853_coefficients as _dop

from walker_mj.control.flat_law import LI_N, LI_SIZE, LI_W, CompiledHZD, _flat_law, _flat_phase, _jit, available
from walker_mj.walk.records import ARM_DISTANCE

N_STAGES, N_EXTENDED = _dop.N_STAGES, _dop.N_STAGES_EXTENDED
_A, _B, _E3, _E5, _AX, _DX = (
    np.ascontiguousarray(c, dtype=np.float64)
    for c in (_dop.A[:N_STAGES, :N_STAGES], _dop.B, _dop.E3, _dop.E5, _dop.A[N_STAGES + 1 :], _dop.D)
)
"""DOP853's tableau, error estimators and dense-output coefficients, as scipy's solve_ivp uses them."""
DENSE_SAMPLES = 3
"""Interior points per accepted step at which the peak torque is sampled on DOP853's dense output (at 1/4, 1/2,
3/4 of the step); the best step is then refined by golden-section search (:data:`REFINE_ITERATIONS`)."""
REFINE_ITERATIONS = 40
"""Golden-section iterations of the peak's refinement (the bracket shrinks by 0.618 each: 1e-9 of a step)."""
TOUCHDOWN, NO_TOUCHDOWN, FAILED, FELL = 0, 1, 2, 3
"""run_phase's outcomes: the event was located, t_max reached, the integration failed (non-finite state,
step size below rounding, or more than max_steps accepted steps), or the hip or the torso's centre of mass reached
the floor (at an accepted point)."""
ST_PEAK, ST_MIN, ST_TMIN, ST_DEMAND, ST_TDEMAND, ST_BACK, ST_FALL, ST_WHAT, ST_SIZE = range(9)
"""run_phase's contact record ``stats`` over the accepted points: the stance foot's largest and smallest normal
force [N] (the time of the smallest [s]), the largest friction demand |F_t| / F_n where F_n > 0 (its time), the
first time the phase's rate ds/dt < 0 (-1: none), the fall's time (-1: none) and what reached the floor (1: the
hip, 2: the torso's centre of mass)."""


def _dop_step(y, f, h, K, lp, li, ws, kp, kd, u, ys, y_new):
    """One DOP853 step of size h from (y, f): the new state into y_new, its derivative in K[N_STAGES], its input in
    u (ys: the stages' state; the stages' sums in the order of ``dy += A[s, j] K[j]``, nothing allocated)."""
    n2 = y.size
    for i in range(n2):
        K[0, i] = f[i]
    for s in range(1, N_STAGES):
        for i in range(n2):
            acc = 0.0
            for j in range(s):
                acc += _A[s, j] * K[j, i]
            ys[i] = y[i] + h * acc
        _flat_law(ys, K[s], u, lp, li, ws, kp, kd)
    for i in range(n2):
        acc = 0.0
        for j in range(N_STAGES):
            acc += _B[j] * K[j, i]
        y_new[i] = y[i] + h * acc
    _flat_law(y_new, K[N_STAGES], u, lp, li, ws, kp, kd)


def _dense(y, y_new, h, K, KX, F, lp, li, ws, kp, kd, u, ys):
    """F (7, n) of DOP853's dense output on the step y -> y_new of size h (K: its stages, the new derivative in
    K[N_STAGES]), as solve_ivp builds it: three more law evaluations (ys: a work buffer)."""
    n2 = y.size
    for s in range(N_STAGES + 1):
        for i in range(n2):
            KX[s, i] = K[s, i]
    for s in range(N_STAGES + 1, N_EXTENDED):
        for i in range(n2):
            acc = 0.0
            for j in range(s):
                acc += _AX[s - N_STAGES - 1, j] * KX[j, i]
            ys[i] = y[i] + h * acc
        _flat_law(ys, KX[s], u, lp, li, ws, kp, kd)
    for i in range(n2):
        dY = y_new[i] - y[i]
        F[0, i] = dY
        F[1, i] = h * K[0, i] - dY
        F[2, i] = 2.0 * dY - h * (K[N_STAGES, i] + K[0, i])
    for r in range(_DX.shape[0]):  # F[3:] = h (D KX)
        for i in range(n2):
            acc = 0.0
            for j in range(KX.shape[0]):
                acc += _DX[r, j] * KX[j, i]
            F[3 + r, i] = h * acc


def _peak_tau(T, u):
    """max |T u|."""
    best = 0.0
    for i in range(T.shape[0]):
        acc = 0.0
        for j in range(u.size):
            acc += T[i, j] * u[j]
        best = max(best, abs(acc))
    return best


def _torque_at(y, F, x, lp, li, ws, kp, kd, u, T, yb, fb):
    """Largest |T u| at the fraction x of a step on its dense output (y: the step's start, F: :func:`_dense`)."""
    m = F.shape[0]
    for j in range(y.size):  # the dense polynomial's nested form, solve_ivp's order of operations per entry
        acc = 0.0
        for i in range(m):
            acc += F[m - 1 - i, j]
            acc *= x if i % 2 == 0 else 1.0 - x
        yb[j] = acc + y[j]
    _flat_law(yb, fb, u, lp, li, ws, kp, kd)
    return _peak_tau(T, u)


def _refine(y, F, x, lp, li, ws, kp, kd, u, T, yb, fb):
    """The largest |T u| near the fraction x of a step (golden-section search on [x - 1/4, x + 1/4] within [0, 1])."""
    a, b = max(0.0, x - 0.25), min(1.0, x + 0.25)
    r = 0.5 * (math.sqrt(5.0) - 1.0)
    c, d = b - r * (b - a), a + r * (b - a)
    fc = _torque_at(y, F, c, lp, li, ws, kp, kd, u, T, yb, fb)
    fd = _torque_at(y, F, d, lp, li, ws, kp, kd, u, T, yb, fb)
    for _ in range(REFINE_ITERATIONS):
        if fc > fd:
            b, d, fd = d, c, fc
            c = b - r * (b - a)
            fc = _torque_at(y, F, c, lp, li, ws, kp, kd, u, T, yb, fb)
        else:
            a, c, fc = c, d, fd
            d = a + r * (b - a)
            fd = _torque_at(y, F, d, lp, li, ws, kp, kd, u, T, yb, fb)
    return max(fc, fd)


def _error_norm(K, h, y, y_new, rtol, atol):
    """solve_ivp's DOP853 error norm."""
    e5, e3 = 0.0, 0.0
    for i in range(y.size):
        scale = atol + max(abs(y[i]), abs(y_new[i])) * rtol
        a5, a3 = 0.0, 0.0
        for j in range(K.shape[0]):
            a5 += K[j, i] * _E5[j]
            a3 += K[j, i] * _E3[j]
        e5 += (a5 / scale) ** 2
        e3 += (a3 / scale) ** 2
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    return abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * y.size)


def _initial_step(y, f, span, rtol, atol, lp, li, ws, kp, kd, u, y1, f1):
    """solve_ivp's starting step (Hairer's, error order 7; loops, no array expressions: y1, f1 work buffers)."""
    n2 = y.size
    d0, d1 = 0.0, 0.0
    for i in range(n2):
        scale = atol + abs(y[i]) * rtol
        d0 += (y[i] / scale) ** 2
        d1 += (f[i] / scale) ** 2
    d0, d1 = math.sqrt(d0 / n2), math.sqrt(d1 / n2)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, span)
    for i in range(n2):
        y1[i] = y[i] + h0 * f[i]
    _flat_law(y1, f1, u, lp, li, ws, kp, kd)
    d2 = 0.0
    for i in range(n2):
        d2 += ((f1[i] - f[i]) / (atol + abs(y[i]) * rtol)) ** 2
    d2 = math.sqrt(d2 / n2) / h0
    h1 = max(1e-6, h0 * 1e-3) if (d1 <= 1e-15 and d2 <= 1e-15) else (0.01 / max(d1, d2)) ** 0.125
    return min(100.0 * h0, h1, span)


def _height(y, lp, li, foot):
    """The touchdown guard: the swing foot's height ``sum_k foot_k cos(phi_k)`` (point feet) once the foot is
    :data:`~walker_mj.walk.records.ARM_DISTANCE` ahead of the stance foot (armed, as the seed's ideal engine), and
    before that ``|height| + (ARM_DISTANCE - ahead)`` > 0: the floor is ignored for the swing foot at the mid-stance
    pass (legs of one link cross the stance leg with the foot at the floor), continuously up to the arming."""
    n, oW = li[LI_N], li[LI_W]
    h, ahead = 0.0, 0.0
    for k in range(n):
        phi = 0.0
        for j in range(n):
            phi += lp[oW + k * n + j] * y[j]
        h += foot[k] * math.cos(phi)
        ahead -= foot[k] * math.sin(phi)
    return h if ahead >= ARM_DISTANCE else abs(h) + (ARM_DISTANCE - ahead)


def _locate(t0, y0, f0, g0, t1, g1, K, lp, li, ws, kp, kd, u, foot, ys, ye):
    """te: the touchdown in [t0, t1] by Illinois regula falsi on the re-integrated state, the state there into ye
    (u at ye)."""
    a, ga, b, gb, side = 0.0, g0, t1 - t0, g1, 0
    h = b
    ye[:] = y0
    for _ in range(100):
        h = (a * gb - b * ga) / (gb - ga)
        _dop_step(y0, f0, h, K, lp, li, ws, kp, kd, u, ys, ye)
        g = _height(ye, lp, li, foot)
        if g > 0.0:
            a, ga = h, g
            if side == -1:
                gb *= 0.5
            side = -1
        elif g < 0.0:
            b, gb = h, g
            if side == 1:
                ga *= 0.5
            side = 1
        else:
            break
        if b - a <= 1e-13:
            break
    return t0 + h


def _sample_step(y, y_new, h, K, lp, li, ws, kp, kd, T, sc, best, by, bF):
    """Sample |T u| inside one accepted step on its dense output; keep the best step's start and F in (by, bF) and
    (its sample, its fraction) in best."""
    KX, F, ud, yb, fb = sc
    _dense(y, y_new, h, K, KX, F, lp, li, ws, kp, kd, ud, yb)
    for i in range(DENSE_SAMPLES):
        x = (i + 1.0) / (DENSE_SAMPLES + 1.0)
        v = _torque_at(y, F, x, lp, li, ws, kp, kd, ud, T, yb, fb)
        if v > best[0]:
            best[0], best[1] = v, x
            by[:] = y
            bF[:] = F


def _dense_peak(peak, lp, li, ws, kp, kd, T, sc, best, by, bF):
    """The phase's peak |T u|: the accepted points' and the refined maximum of the best sampled step."""
    if best[1] < 0.0:
        return peak
    _, _, ud, yb, fb = sc
    return max(peak, best[0], _refine(by, bF, best[1], lp, li, ws, kp, kd, ud, T, yb, fb))


def _finite(y):
    """Whether every entry of y is finite."""
    for i in range(y.size):
        if not math.isfinite(y[i]):
            return False
    return True


def _contact(y, f, t, lp, li, pts, stats, ws):
    """Fold the stance foot's force at y (f = dy/dt) into ``stats`` (:data:`ST_PEAK`): the pinned model's ground
    reaction sum_k p_k (e'(phi_k) ddphi_k - e(phi_k) dphi_k^2) + m g e_z (PlanarModel.stance_force, point feet;
    pts[3]: p, pts[4, 0]: m g); the phase's rate; True where the hip (pts[1]) or the torso's centre of mass (pts[2])
    is at or under the floor."""
    n, oW = li[LI_N], li[LI_W]
    ft, fn, hip, torso = 0.0, pts[4, 0], 0.0, 0.0
    for k in range(n):
        phi, w, dw = 0.0, 0.0, 0.0
        for j in range(n):
            phi += lp[oW + k * n + j] * y[j]
            w += lp[oW + k * n + j] * y[n + j]
            dw += lp[oW + k * n + j] * f[n + j]
        c, s = math.cos(phi), math.sin(phi)
        ft += pts[3, k] * (s * w * w - c * dw)
        fn -= pts[3, k] * (s * dw + c * w * w)
        hip += pts[1, k] * c
        torso += pts[2, k] * c
    if fn > stats[ST_PEAK]:
        stats[ST_PEAK] = fn
    if fn < stats[ST_MIN]:
        stats[ST_MIN], stats[ST_TMIN] = fn, t
    if fn > 0.0 and abs(ft) > stats[ST_DEMAND] * fn:
        stats[ST_DEMAND], stats[ST_TDEMAND] = abs(ft) / fn, t
    _, rate, _ = _flat_phase(y, lp, li, ws, 0, n, n)
    if rate / lp[2] < 0.0 and stats[ST_BACK] < 0.0:  # ds/dt < 0
        stats[ST_BACK] = t
    if min(hip, torso) > 0.0:
        return False
    stats[ST_FALL], stats[ST_WHAT] = t, 1.0 if hip <= 0.0 else 2.0
    return True


def run_phase(y0, t_max, rtol, atol, lp, li, kp, kd, pts, T, max_steps, stats):
    """Integrate from y0 (t = 0) to the touchdown under the flat law (lp, li: :func:`pack_law`): (outcome, t_end,
    y_end, largest |T u| on the dense solution: at the accepted points, at :data:`DENSE_SAMPLES` points inside each
    step, refined in the best step); pts: the swing foot's, hip's and torso's centre of mass's coefficients and the
    stance force's (:func:`_contact`), whose record over the accepted points goes into ``stats``.  The work arrays
    are allocated here, once per phase."""
    n2 = y0.size
    ws = np.empty(li[LI_SIZE])
    K = np.empty((N_STAGES + 1, n2))
    u = np.empty(n2 // 2 - 1)
    f, ys = np.empty(n2), np.empty(n2)
    sc = (np.empty((N_EXTENDED, n2)), np.empty((7, n2)), np.empty(n2 // 2 - 1), np.empty(n2), np.empty(n2))
    best, by, bF = np.array([-1.0, -1.0]), np.empty(n2), np.empty((7, n2))
    _flat_law(y0, f, u, lp, li, ws, kp, kd)
    peak = _peak_tau(T, u)
    foot = pts[0]
    stats[:] = 0.0
    stats[ST_MIN], stats[ST_BACK], stats[ST_FALL] = np.inf, -1.0, -1.0
    _contact(y0, f, 0.0, lp, li, pts, stats, ws)
    t, y, y_new, g = 0.0, y0.copy(), np.empty(n2), _height(y0, lp, li, foot)
    h_abs = _initial_step(y0, f, t_max, rtol, atol, lp, li, ws, kp, kd, u, ys, y_new)
    for _ in range(max_steps):
        rejected = False
        while True:
            if h_abs < 10.0 * (np.nextafter(t, np.inf) - t):
                return FAILED, t, y, _dense_peak(peak, lp, li, ws, kp, kd, T, sc, best, by, bF)
            h = min(h_abs, t_max - t)
            _dop_step(y, f, h, K, lp, li, ws, kp, kd, u, ys, y_new)
            err = _error_norm(K, h, y, y_new, rtol, atol)
            if err < 1.0:
                factor = 10.0 if err == 0.0 else min(10.0, 0.9 * err**-0.125)
                h_abs = h * (min(1.0, factor) if rejected else factor)
                break
            h_abs = h * max(0.2, 0.9 * err**-0.125)
            rejected = True
        if not _finite(y_new):
            return FAILED, t, y, _dense_peak(peak, lp, li, ws, kp, kd, T, sc, best, by, bF)
        g_new = _height(y_new, lp, li, foot)
        if g >= 0.0 and g_new <= 0.0 and not (g == 0.0 and g_new == 0.0):
            te = _locate(t, y, f, g, t + h, g_new, K, lp, li, ws, kp, kd, u, foot, ys, y_new)
            peak = max(peak, _peak_tau(T, u))
            _sample_step(y, y_new, te - t, K, lp, li, ws, kp, kd, T, sc, best, by, bF)  # K: the located step's
            _contact(y_new, K[N_STAGES], te, lp, li, pts, stats, ws)
            return TOUCHDOWN, te, y_new, _dense_peak(peak, lp, li, ws, kp, kd, T, sc, best, by, bF)
        peak = max(peak, _peak_tau(T, u))
        _sample_step(y, y_new, h, K, lp, li, ws, kp, kd, T, sc, best, by, bF)
        t, y, y_new, g = t + h, y_new, y, g_new  # swap the buffers: the old state's is free
        for i in range(n2):
            f[i] = K[N_STAGES, i]
        if _contact(y, f, t, lp, li, pts, stats, ws):
            return FELL, t, y, _dense_peak(peak, lp, li, ws, kp, kd, T, sc, best, by, bF)
        if t >= t_max:
            return NO_TOUCHDOWN, t, y, _dense_peak(peak, lp, li, ws, kp, kd, T, sc, best, by, bF)
    return FAILED, t, y, _dense_peak(peak, lp, li, ws, kp, kd, T, sc, best, by, bF)


if available():
    # the phase's small helpers are inlined into their callers (fewer libraries to link: compiles faster)
    _error_norm, _initial_step, _height, _peak_tau, _finite = (
        _jit(fn, inline="always") for fn in (_error_norm, _initial_step, _height, _peak_tau, _finite)
    )
    _dop_step, _locate, _dense, _torque_at, _refine, _sample_step, _dense_peak, _contact, run_phase = (
        _jit(fn)
        for fn in (_dop_step, _locate, _dense, _torque_at, _refine, _sample_step, _dense_peak, _contact, run_phase)
    )


class CompiledPhase(CompiledHZD):
    """The ideal engine's compiled law (:class:`~walker_mj.control.flat_law.CompiledHZD`) with its phase, :meth:`phase`."""

    def __init__(self, hzd) -> None:
        super().__init__(hzd)
        m = hzd.model
        names = ("swing_foot", "hip", f"{m.robot.torso.name}_com")
        self._pts = np.array([*(m.coef[k] for k in names), m._p, np.full(m.n, m.m_total * m.g)])
        self.stats = np.zeros(ST_SIZE)
        """The last phase's contact record (:data:`ST_PEAK`)."""
        self._T = np.ascontiguousarray(np.linalg.inv(m.B_motor[1:]))

    def phase(
        self,
        q0: np.ndarray,
        dq0: np.ndarray,
        kp: float,
        kd: float,
        t_max: float,
        rtol: float,
        atol: float,
        max_steps: int = 100_000,
        correction: np.ndarray | None = None,
    ) -> tuple[int, float, np.ndarray, float]:
        """:func:`run_phase` from (q0, dq0): (outcome, duration [s], state (q, dq) at the end, peak |tau| [N m]);
        ``correction``: the step's impact-aware correction, packed, or None: armed in this law (:meth:`arm`; the ideal
        engine runs a law of its own, not a controller's)."""
        y0 = np.ascontiguousarray(np.concatenate([q0, dq0]), dtype=float)
        self.arm(correction)
        args = (float(t_max), float(rtol), float(atol), self._lp, self._li, float(kp), float(kd), self._pts, self._T)
        return run_phase(y0, *args, int(max_steps), self.stats)
