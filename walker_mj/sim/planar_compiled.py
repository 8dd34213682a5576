"""The robot-generic HZD law, plant and single-support phase compiled with numba: the fast ideal engine.

:meth:`walker_mj.gait.planar_hzd.PlanarHZD.closed_loop` (feedback linearisation, ddy = -kp y - kd dy)
on :class:`~walker_mj.model.planar.PlanarModel`'s closed form (point feet), written as loops on
flat float arrays so that numba compiles it for any n = 2 N + 1:

    phi = W q,  D = W^T (P cos(phi_k - phi_l)) W + D_rot,  H = W^T (P sin(phi_k - phi_l) w^2 - g p sin phi),
    y = q[1:] - b(s),  J = H0 - b'(s) r / dtheta,  u = (J D^-1 B)^-1 (v + J D^-1 H + b''(s) ds^2 + b'(s) k / dtheta),

with the phase theta = c q + g(q) of :mod:`walker_mj.gait.planar_phase` (the hip line's angle), r = d theta/dq and
k = dq^T (d^2 theta/dq^2) dq (g = 0, r = c, k = 0 for the linear phase: ``L`` empty).

The same equations as the reference, so the two agree to rounding (tests/test_planar_fast.py).  The one law is
:func:`_flat_law`, on one float and one integer array (:func:`pack_law`: the mass matrix's constant part and its
coupled pairs' coefficients computed once, the Bezier coefficients times their binomials, the impact-aware
correction's slots armed by :func:`arm_correction`) and one work buffer (:func:`work_layout`): cos and sin of n
angles, no powers, nothing allocated per evaluation, and loops of known length where n is in :data:`SIZED` (a copy
of the law compiled for that n).  The ideal phase, the Python controller (:class:`CompiledHZD`), the compiled MuJoCo
ticks (:func:`law_at`, :func:`flat_phase`), the compliant plant's ticks and the MJWarp batch law run it.

:func:`run_phase` integrates a whole single-support phase under that law without returning to Python:
DOP853 (Hairer's 8(5,3) pair, its coefficients read from scipy) with solve_ivp's error norm, step-size
control and starting step, the touchdown event (swing foot height crossing zero downwards) located by
Illinois regula falsi on the state re-integrated from the bracket's left end (one DOP853 step), and
the largest motor torque on the dense solution (DOP853's own dense output, as solve_ivp's: sampled inside
every accepted step and refined in the best one; the accepted points alone missed RABBIT's peak by 0.1 N m).  numba is the optional extra ``walker_mj[fast]``:
:func:`available` says whether this path can run.
"""

from __future__ import annotations

import math
import os

import numpy as np

from scipy.integrate._ivp import dop853_coefficients as _dop

from walker_mj.control.correction import hermite_basis as _hermite
from walker_mj.gait.bezier import bezier_derivative_coefficients
from walker_mj.sim.records import ARM_DISTANCE

try:  # numba is optional (walker_mj[fast]); WALKER_MJ_NO_JIT switches it off, as for the CLF-QP's core
    from numba import njit
except ImportError:  # pragma: no cover - exercised where numba is missing
    njit = None
if os.environ.get("WALKER_MJ_NO_JIT"):
    njit = None


def available() -> bool:
    """Whether numba is importable (the compiled law can run)."""
    return njit is not None


def _solve_in_place(A, X):
    """X <- A^-1 X by Gaussian elimination with partial pivoting (A is overwritten; small dense systems)."""
    n, m = A.shape[0], X.shape[1]
    for k in range(n):
        piv = k
        for i in range(k + 1, n):
            if abs(A[i, k]) > abs(A[piv, k]):
                piv = i
        if piv != k:
            for j in range(n):
                A[k, j], A[piv, j] = A[piv, j], A[k, j]
            for j in range(m):
                X[k, j], X[piv, j] = X[piv, j], X[k, j]
        for i in range(k + 1, n):
            f = A[i, k] / A[k, k]
            for j in range(k + 1, n):
                A[i, j] -= f * A[k, j]
            for j in range(m):
                X[i, j] -= f * X[k, j]
    for k in range(n - 1, -1, -1):
        for j in range(m):
            acc = X[k, j]
            for i in range(k + 1, n):
                acc -= A[k, i] * X[i, j]
            X[k, j] = acc / A[k, k]


def layout_state(x, v, rows, Ainv, offset, q, dq):
    """PlanarLayout.state into q, dq: (pitch, joint angles in stance-first order ``rows``) + offset, mapped by Ainv
    (explicit loops: the walking loop and the compiled MuJoCo ticks share this arithmetic)."""
    n = q.size
    y, w = np.empty(n), np.empty(n)
    y[0], w[0] = x[2] + offset[0], v[2]
    for k in range(n - 1):
        y[k + 1] = x[3 + rows[k]] + offset[k + 1]
        w[k + 1] = v[3 + rows[k]]
    for i in range(n):
        a, b = 0.0, 0.0
        for j in range(n):
            a += Ainv[i, j] * y[j]
            b += Ainv[i, j] * w[j]
        q[i], dq[i] = a, b


def layout_motors(to_tau, u, rows, out):
    """PlanarLayout.motors into out: tau = to_tau u (stance leg's joints first), reordered leg 0 first by ``rows``."""
    m = out.size
    tau = np.empty(m)
    for i in range(m):
        a = 0.0
        for j in range(u.size):
            a += to_tau[i, j] * u[j]
        tau[i] = a
    for k in range(m):
        out[k] = tau[rows[k]]


def mat_vec(A, x, out):
    """out = A x (explicit loops: the controller's motor maps, shared with the compiled MuJoCo ticks)."""
    for i in range(out.size):
        a = 0.0
        for j in range(x.size):
            a += A[i, j] * x[j]
        out[i] = a


def saturate(T, to_u, limit, u, stats):
    """Clip the motor torques T u to [-limit, limit] and map them back into u (PlanarHZDController's torque limit):
    stats[1] counts the clipped evaluations, stats[2] keeps the largest demanded |tau| [N m]."""
    tau = np.empty(T.shape[0])
    mat_vec(T, u, tau)
    demand = 0.0
    for k in range(tau.size):
        demand = max(demand, abs(tau[k]))
    stats[2] = max(stats[2], demand)
    if demand <= limit:
        return
    stats[1] += 1.0
    for k in range(tau.size):
        tau[k] = min(max(tau[k], -limit), limit)
    mat_vec(to_u, tau, u)


def point_xz(coef, W, q):
    """(x, z) of the point sum_k coef_k e(phi_k), phi = W q, e = (-sin, cos) (PlanarModel.point, point feet)."""
    n = q.size
    x, z = 0.0, 0.0
    for k in range(n):
        phi = 0.0
        for j in range(n):
            phi += W[k, j] * q[j]
        x -= coef[k] * math.sin(phi)
        z += coef[k] * math.cos(phi)
    return x, z


LI_N, LI_K, LI_DEG, LI_NPAIR, LI_W, LI_C0, LI_GW, LI_E, LI_Q, LI_C, LI_L, LI_A0, LI_A1, LI_A2, LI_CORR, LI_SIZE = range(
    16
)
"""The flat law's integer layout ``li``: n, the phase leg's link count k, the Bezier degree M, the number of coupled
pairs (k < l with P_kl != 0), then the offsets in ``lp`` of W (n, n), C0 = D_rot + W^T diag(P) W (n, n), G (n, n:
G_ik = -g p_k W_ki), the pairs' P_kl, Q (pairs, n, n: Q_ij = P_kl (W_ki W_lj + W_li W_kj)), c (n), L (k), the
outputs' Bezier coefficients times the binomials C(M, j), C(M - 1, j), C(M - 2, j) ((n - 1) rows of M + 1, M, M - 1);
the impact-aware correction's slots (:func:`arm_correction`: armed (0/1), s0, 1/L, e (n - 1), v L (n - 1));
li[LI_SIZE]: the work buffer's size; the pairs (k, l) from li[LI_SIZE + 1] on.  ``lp[0:3]`` = (g, theta+, dtheta)."""


def pack_law(law: tuple) -> tuple[np.ndarray, np.ndarray]:
    """(lp, li): the law's arrays (W, P, p, D_rot, g, c, L, theta+, dtheta, alpha, alpha', alpha'') as the flat float
    and integer arrays of :func:`_flat_law` (layout :data:`LI_N`): the mass matrix's constant part and its coupled
    pairs' coefficients computed here once."""
    W, P, p, Drot, g, c, L, tp, dth, a0, a1, a2 = law
    n, deg = W.shape[0], a0.shape[1] - 1
    pairs = [(k, l) for k in range(n) for l in range(k + 1, n) if P[k, l] != 0.0]
    C0 = Drot + W.T @ np.diag(np.diag(P)) @ W
    G = -g * (W * p[:, None]).T
    Q = np.array([P[k, l] * (np.outer(W[k], W[l]) + np.outer(W[l], W[k])) for k, l in pairs]).reshape(-1, n, n)
    E = np.array([P[k, l] for k, l in pairs])
    coef = [a * np.array([math.comb(a.shape[1] - 1, j) for j in range(a.shape[1])]) for a in (a0, a1, a2)]
    parts = [np.array([g, tp, dth]), W, C0, G, E, Q, c, L, *coef, np.zeros(3 + 2 * (n - 1))]
    offsets = np.cumsum([0] + [x.size for x in parts])
    work = work_layout(n, deg)[-2]
    li = np.array([n, L.size, deg, len(pairs), *offsets[1:-1], work, *np.ravel(pairs)], dtype=np.int64)
    lp = np.concatenate([np.ravel(x) for x in parts]).astype(np.float64)
    return lp, li


def arm_correction(lp: np.ndarray, li: np.ndarray, packed: np.ndarray | None) -> None:
    """Write the impact-aware correction ``packed`` ([s0, 1/L, e, v L]: :meth:`~walker_mj.control.correction.Correction.packed`)
    into the flat law's slots, or unarm it (None): the flat law then runs on b(s) + p(s) until s_c."""
    o = li[LI_CORR]
    if packed is None:
        lp[o] = 0.0
        return
    lp[o] = 1.0
    lp[o + 1 : o + 1 + packed.size] = packed


def _flat_mass_bias(y, lp, li, ws, oD, oX, n):
    """D (ws[oD:], n x n) and X = [B | H] beside it (ws[oX:]), at y = (q, dq): phi = W q, w = W dq, D = C0 +
    sum over the coupled pairs of cos(phi_k - phi_l) Q, H = G sin(phi) + sum P_kl sin(phi_k - phi_l) (W_k w_l^2 -
    W_l w_k^2) (W^T (P cos) W + D_rot and W^T (P sin w^2 - g p sin) by pairs; cos and sin of n angles)."""
    npair, oW, oC, oG, oE, oQ = li[LI_NPAIR], li[LI_W], li[LI_C0], li[LI_GW], li[LI_E], li[LI_Q]
    oH = 3 * n  # ws[0:n] cos phi, [n:2n] sin phi, [2n:3n] w, [3n:4n] H
    for k in range(n):
        a, b = 0.0, 0.0
        for j in range(n):
            a += lp[oW + k * n + j] * y[j]
            b += lp[oW + k * n + j] * y[n + j]
        ws[k], ws[n + k], ws[2 * n + k] = math.cos(a), math.sin(a), b
    for i in range(n):
        acc = 0.0
        for k in range(n):
            acc += lp[oG + i * n + k] * ws[n + k]
        ws[oH + i] = acc
        for j in range(i, n):
            ws[oD + i * n + j] = lp[oC + i * n + j]
    for r in range(npair):
        k, l = li[LI_SIZE + 1 + 2 * r], li[LI_SIZE + 2 + 2 * r]
        ck, sk, cl, sl = ws[k], ws[n + k], ws[l], ws[n + l]
        cp, e = ck * cl + sk * sl, lp[oE + r] * (sk * cl - ck * sl)
        wk2, wl2 = ws[2 * n + k] * ws[2 * n + k], ws[2 * n + l] * ws[2 * n + l]
        o = oQ + r * n * n
        for i in range(n):
            ws[oH + i] += e * (lp[oW + k * n + i] * wl2 - lp[oW + l * n + i] * wk2)
            for j in range(i, n):
                ws[oD + i * n + j] += lp[o + i * n + j] * cp
    for i in range(n):
        for j in range(i + 1, n):
            ws[oD + j * n + i] = ws[oD + i * n + j]
        for j in range(n - 1):
            ws[oX + i * n + j] = 1.0 if j == i - 1 else 0.0
        ws[oX + i * n + n - 1] = ws[oH + i]


def _flat_solve(ws, oA, oX, n, m, pivot):
    """X (n x m at ws[oX:]) <- A^-1 X, A (n x n at ws[oA:], overwritten) by Gaussian elimination (partial pivoting
    where ``pivot``: D is symmetric positive definite and needs none)."""
    for k in range(n):
        if pivot:
            piv = k
            for i in range(k + 1, n):
                if abs(ws[oA + i * n + k]) > abs(ws[oA + piv * n + k]):
                    piv = i
            if piv != k:
                for j in range(n):
                    ws[oA + k * n + j], ws[oA + piv * n + j] = ws[oA + piv * n + j], ws[oA + k * n + j]
                for j in range(m):
                    ws[oX + k * m + j], ws[oX + piv * m + j] = ws[oX + piv * m + j], ws[oX + k * m + j]
        inv = 1.0 / ws[oA + k * n + k]
        for i in range(k + 1, n):
            f = ws[oA + i * n + k] * inv
            for j in range(k + 1, n):
                ws[oA + i * n + j] -= f * ws[oA + k * n + j]
            for j in range(m):
                ws[oX + i * m + j] -= f * ws[oX + k * m + j]
    for k in range(n - 1, -1, -1):
        for j in range(m):
            acc = ws[oX + k * m + j]
            for i in range(k + 1, n):
                acc -= ws[oA + k * n + i] * ws[oX + i * m + j]
            ws[oX + k * m + j] = acc / ws[oA + k * n + k]


def _flat_phase(y, lp, li, ws, orow, ograd, n):
    """(theta, dtheta/dt, dq^T theta'' dq) at y = (q, dq), d theta/dq into ws[orow:] (ws[ograd:] a scratch row)."""
    k, oc, oL = li[LI_K], li[LI_C], li[LI_L]
    th, curv = 0.0, 0.0
    for j in range(n):
        ws[orow + j] = lp[oc + j]
        th += lp[oc + j] * y[j]
    if k > 0:
        X, Y, dX, dY, ddX, ddY, psi, dpsi = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
        for j in range(k):
            if j > 0:
                psi += y[j]
                dpsi += y[n + j]
            Lj, cj, sj = lp[oL + j], math.cos(psi), math.sin(psi)
            X += Lj * sj
            Y += Lj * cj
            dX += Lj * cj * dpsi
            dY -= Lj * sj * dpsi
            ddX -= Lj * sj * dpsi * dpsi
            ddY -= Lj * cj * dpsi * dpsi
        r2 = X * X + Y * Y
        th += math.atan(X / Y)
        cross = Y * dX - X * dY
        curv = (Y * ddX - X * ddY) / r2 - 2.0 * cross * (X * dX + Y * dY) / (r2 * r2)
        psi, acc = 0.0, 0.0
        for j in range(k):
            if j > 0:
                psi += y[j]
            ws[ograd + j] = lp[oL + j] * (Y * math.cos(psi) + X * math.sin(psi)) / r2
        for j in range(k - 1, 0, -1):  # psi_j depends on q_i for i <= j
            acc += ws[ograd + j]
            ws[orow + j] += acc
    rate = 0.0
    for j in range(n):
        rate += ws[orow + j] * y[n + j]
    return th, rate, curv


def _flat_bezier(lp, off, deg, i, ws, ops, opt):
    """Row i's Bezier sum of degree ``deg`` (coefficients times the binomials at lp[off:]) on the powers s^j, (1 -
    s)^j at ws[ops:], ws[opt:]."""
    acc = 0.0
    for j in range(deg + 1):
        acc += lp[off + i * (deg + 1) + j] * (ws[ops + j] * ws[opt + deg - j])
    return acc


def work_layout(n, deg):
    """Offsets in the flat law's work buffer ``ws`` for n coordinates and Bezier degree ``deg``: D, X = [D^-1 B |
    D^-1 H] (row-major, n x n, kept after the law for :meth:`CompiledHZD.io_map`), row . D^-1 B, the phase's row,
    s^j, (1 - s)^j, the right side, J D^-1 B, the outputs y, dy and their LgLf (kept), the phase's gradient; then the
    law's size and that of a tick's buffer (:func:`law_at`: the state y and f = dy/dt beyond it)."""
    m = n - 1
    oD, oX, oG = 4 * n + n * n, 4 * n + 2 * n * n, 4 * n + 3 * n * n
    orow, ops = oG + n, oG + 2 * n
    opt, oR = ops + deg + 1, ops + 2 * deg + 2
    oA = oR + m
    oY = oA + m * m
    ograd = oY + 2 * m + m * m
    return oD, oX, oG, orow, ops, opt, oR, oA, oY, ograd, ograd + n, ograd + 5 * n


def _law_sized(y, f, u, lp, li, ws, kp, kd, dims):
    """f = (dq, ddq) at y = (q, dq) under feedback linearisation at gains (kp, kd), u its input (on q[1:]): the
    equations of :meth:`walker_mj.gait.planar_hzd.PlanarHZD.closed_loop` on flat arrays (lp, li of
    :func:`pack_law`, ws of li[LI_SIZE] floats), one pass, nothing allocated (equal to it to rounding); the
    outputs' map left in ws (:func:`work_layout`); n = len(dims), a compile-time constant where ``dims`` is a tuple
    (:func:`_flat_law`)."""
    n, deg = len(dims), li[LI_DEG]  # n: a constant where dims is a tuple
    m = n - 1
    oD, oX, oG, orow, ops, opt, oR, oA, oY, ograd, _, _ = work_layout(n, deg)
    _flat_mass_bias(y, lp, li, ws, oD, oX, n)
    _flat_solve(ws, oD, oX, n, n, False)  # X = [D^-1 B | D^-1 H]
    th, rate, curv = _flat_phase(y, lp, li, ws, orow, ograd, n)
    dth = lp[2]
    s, ds = (th - lp[1]) / dth, rate / dth
    ws[ops], ws[opt] = 1.0, 1.0
    for j in range(deg):
        ws[ops + j + 1], ws[opt + j + 1] = ws[ops + j] * s, ws[opt + j] * (1.0 - s)
    cH = 0.0
    for j in range(n):
        cH += ws[orow + j] * ws[oX + j * n + n - 1]
    for j in range(m):  # ws[oG:]: row . D^-1 B
        acc = 0.0
        for k in range(n):
            acc += ws[orow + k] * ws[oX + k * n + j]
        ws[oG + j] = acc
    oc = li[LI_CORR]
    armed = lp[oc] != 0.0
    h00, h10, d00, d10, e00, e10 = _hermite(s, lp[oc + 1], lp[oc + 2]) if armed else (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    for i in range(m):
        b = _flat_bezier(lp, li[LI_A0], deg, i, ws, ops, opt)
        db = _flat_bezier(lp, li[LI_A1], deg - 1, i, ws, ops, opt) / dth
        ddb = _flat_bezier(lp, li[LI_A2], deg - 2, i, ws, ops, opt)
        if armed:  # the corrected constraint b(s) + p(s) (control/correction.py: Morris and Grizzle)
            e, w = lp[oc + 3 + i], lp[oc + 3 + m + i]
            b += e * h00 + w * h10
            db += (e * d00 + w * d10) / dth
            ddb += e * e00 + w * e10
        ws[oY + i], ws[oY + m + i] = y[i + 1] - b, y[n + i + 1] - db * rate  # the outputs y, dy
        r = ws[oX + (i + 1) * n + n - 1] - db * cH + ddb * ds * ds + db * curv  # J D^-1 H + b'' ds^2 + b' k
        ws[oR + i] = r - (kp * ws[oY + i] + kd * ws[oY + m + i])  # - kp y - kd dy
        for j in range(m):
            a = ws[oX + (i + 1) * n + j] - db * ws[oG + j]  # J D^-1 B
            ws[oA + i * m + j], ws[oY + 2 * m + i * m + j] = a, a
    _flat_solve(ws, oA, oR, m, 1, True)
    for i in range(m):
        u[i] = ws[oR + i]
    for i in range(n):
        acc = -ws[oX + i * n + n - 1]
        for j in range(m):
            acc += ws[oX + i * n + j] * u[j]
        f[i], f[n + i] = y[n + i], acc


SIZED = (3, 5)
"""The numbers of coordinates for which :func:`_flat_law` runs a copy of the law compiled for that size (loops of
known length, unrolled: about 1.6x faster on the three-link robot, 2.6x on RABBIT: 0.45 us against 1.14 us per
evaluation, AMD EPYC, load 4); any other n runs the copy for any size (each sized copy costs about 5 s of cold
compile)."""


def _flat_law(y, f, u, lp, li, ws, kp, kd):
    """:func:`_law_sized` with n = li[LI_N] fixed at compile time for the sizes of :data:`SIZED` (the seed's
    three-link walker, RABBIT), for any n otherwise."""
    n = li[LI_N]
    if n == 3:
        _law_sized(y, f, u, lp, li, ws, kp, kd, (0, 0, 0))
    elif n == 5:
        _law_sized(y, f, u, lp, li, ws, kp, kd, (0, 0, 0, 0, 0))
    else:
        _law_sized(y, f, u, lp, li, ws, kp, kd, lp[:n])  # an array: n at run time


def law_at(q, dq, lp, li, ws, kp, kd, u, ddq):
    """The flat law at (q, dq) for the tick kernels (MuJoCo's, the compliant plant's): u (on q[1:]) into ``u`` and
    ddq into ``ddq``; ws: a tick's buffer (:func:`work_layout`'s last size: y and f kept beyond the law's part)."""
    n, o = q.size, li[LI_SIZE]
    for i in range(n):
        ws[o + i], ws[o + n + i] = q[i], dq[i]
    _flat_law(ws[o : o + 2 * n], ws[o + 2 * n : o + 4 * n], u, lp, li, ws, kp, kd)
    for i in range(n):
        ddq[i] = ws[o + 3 * n + i]


def flat_phase(q, lp, li, ws):
    """The phase s(q) = (theta(q) - theta+) / dtheta of the flat law (ws: a tick's buffer, as :func:`law_at`'s)."""
    n, o = q.size, li[LI_SIZE]
    for i in range(n):
        ws[o + i], ws[o + n + i] = q[i], 0.0
    th, _, _ = _flat_phase(ws[o : o + 2 * n], lp, li, ws, 0, n, n)
    return (th - lp[1]) / lp[2]


N_STAGES = _dop.N_STAGES
_A = np.ascontiguousarray(_dop.A[:N_STAGES, :N_STAGES], dtype=np.float64)
_B = np.ascontiguousarray(_dop.B, dtype=np.float64)
_E3 = np.ascontiguousarray(_dop.E3, dtype=np.float64)
_E5 = np.ascontiguousarray(_dop.E5, dtype=np.float64)
N_EXTENDED = _dop.N_STAGES_EXTENDED
_AX = np.ascontiguousarray(_dop.A[N_STAGES + 1 :], dtype=np.float64)
_DX = np.ascontiguousarray(_dop.D, dtype=np.float64)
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
    :data:`~walker_mj.sim.records.ARM_DISTANCE` ahead of the stance foot (armed, as the seed's ideal engine), and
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


def _jit(fn, **options):
    """fn compiled with numba, cached on disk where numba finds a writable cache folder; with reference counting
    named (``_nrt``): a caller compiled without it (the compliant ticks) would otherwise compile these helpers without
    it too, which fails where they allocate (a fresh cache's first walk)."""
    try:
        return njit(cache=True, nogil=True, _nrt=True, **options)(fn)
    except RuntimeError:  # no writable cache folder (read-only install): compile in each process
        return njit(nogil=True, _nrt=True, **options)(fn)


if njit is not None:
    _hermite = _jit(_hermite, inline="always")
    # the phase's small helpers are inlined into their callers (fewer libraries to link: compiles faster)
    _error_norm, _initial_step, _height, _peak_tau, _finite = (
        _jit(fn, inline="always") for fn in (_error_norm, _initial_step, _height, _peak_tau, _finite)
    )
    (layout_state, layout_motors, mat_vec, saturate, point_xz, _solve_in_place) = (
        _jit(fn) for fn in (layout_state, layout_motors, mat_vec, saturate, point_xz, _solve_in_place)
    )
    # the flat law: its parts inlined into it (one call site each), the law itself called
    _flat_mass_bias, _flat_solve, _flat_phase, _flat_bezier = (
        _jit(fn, inline="always") for fn in (_flat_mass_bias, _flat_solve, _flat_phase, _flat_bezier)
    )
    work_layout = _jit(work_layout, inline="always")
    _law_sized = _jit(_law_sized, inline="always")  # three copies in _flat_law: n = 3, 5 and any n
    _flat_law = _jit(_flat_law)
    law_at, flat_phase = _jit(law_at), _jit(flat_phase)
    _dop_step, _locate, _dense, _torque_at, _refine, _sample_step, _dense_peak, _contact, run_phase = (
        _jit(fn)
        for fn in (_dop_step, _locate, _dense, _torque_at, _refine, _sample_step, _dense_peak, _contact, run_phase)
    )


class CompiledHZD:
    """The compiled law of one :class:`~walker_mj.gait.planar_hzd.PlanarHZD`: the flat law (:func:`_flat_law`) on its
    packed arrays (:attr:`flat`), armed with an impact-aware correction by :meth:`arm`; :meth:`closed_loop` and
    :meth:`io_map` with the signatures and results (to rounding) of :class:`~walker_mj.gait.planar_hzd.PlanarHZD`'s,
    of the corrected outputs while armed."""

    def __init__(self, hzd) -> None:
        if njit is None:
            raise RuntimeError("numba is not installed; install walker_mj[fast]")
        m = hzd.model
        if m.rho:
            raise ValueError("hzd: the compiled law needs point feet")
        alpha = np.ascontiguousarray(hzd.alpha, dtype=float)
        d1 = bezier_derivative_coefficients(alpha)
        d2 = bezier_derivative_coefficients(d1) if d1.shape[1] > 1 else np.zeros((alpha.shape[0], 1))
        law = (
            np.ascontiguousarray(m.W),
            np.ascontiguousarray(m._P),
            np.ascontiguousarray(m._p),
            np.ascontiguousarray(m._Drot),
            float(m.g),
            np.ascontiguousarray(hzd.c, dtype=float),
            np.array(hzd.leg or (), dtype=float),
            float(hzd.theta_plus),
            float(hzd.dtheta),
            alpha,
            np.ascontiguousarray(d1),
            np.ascontiguousarray(d2),
        )
        self._lp, self._li = pack_law(law)
        self.n = m.n
        self._layout = work_layout(m.n, alpha.shape[1] - 1)
        self._ws = np.zeros(self._layout[-1])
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
        return run_phase(
            y0,
            float(t_max),
            float(rtol),
            float(atol),
            self._lp,
            self._li,
            float(kp),
            float(kd),
            self._pts,
            self._T,
            int(max_steps),
            self.stats,
        )

    def arm(self, packed: np.ndarray | None) -> None:
        """Arm the impact-aware correction ``packed`` (:meth:`~walker_mj.control.correction.Correction.packed`) in
        the law, or unarm it (None): :func:`arm_correction`."""
        arm_correction(self._lp, self._li, packed)

    @property
    def flat(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(lp, li, ws): the packed law as armed (:meth:`arm`) and a tick's work buffer, for :func:`law_at` and
        :func:`flat_phase` (the compiled MuJoCo ticks run them on these arrays, as the Python controller does)."""
        return self._lp, self._li, self._ws

    def phase_of(self, q: np.ndarray) -> float:
        """s(q) of the law's phase."""
        return flat_phase(np.ascontiguousarray(q, dtype=float), self._lp, self._li, self._ws)

    def closed_loop(self, q: np.ndarray, dq: np.ndarray, kp: float, kd: float) -> tuple[np.ndarray, np.ndarray]:
        """(u, ddq) of feedback linearisation at gains (kp, kd) (of the corrected outputs while armed)."""
        u, ddq = np.empty(self.n - 1), np.empty(self.n)
        q, dq = np.ascontiguousarray(q, dtype=float), np.ascontiguousarray(dq, dtype=float)
        law_at(q, dq, self._lp, self._li, self._ws, float(kp), float(kd), u, ddq)
        return u, ddq

    def io_map(self, q: np.ndarray, dq: np.ndarray) -> dict[str, np.ndarray]:
        """{"y", "dy", "LgLf", "u0", "DiB", "DiH"} as :meth:`PlanarHZD.io_map` (of the corrected outputs while
        armed): the law at zero gains (its input is u0) and the map it leaves in its work buffer."""
        n, k, ws = self.n, self.n - 1, self._ws
        u0, _ = self.closed_loop(q, dq, 0.0, 0.0)
        _, oX, _, _, _, _, _, _, oY, _, _, _ = self._layout
        X = ws[oX : oX + n * n].reshape(n, n)
        return {
            "y": ws[oY : oY + k].copy(),
            "dy": ws[oY + k : oY + 2 * k].copy(),
            "LgLf": ws[oY + 2 * k : oY + 2 * k + k * k].reshape(k, k).copy(),
            "u0": u0,
            "DiB": X[:, :k].copy(),
            "DiH": X[:, k].copy(),
        }
