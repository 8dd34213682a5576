"""The robot-generic HZD law on flat arrays, compiled with numba where it is installed: one source for every engine.

:meth:`walker_mj.gait.planar_hzd.PlanarHZD.closed_loop` (feedback linearisation, ddy = -kp y - kd dy) on
:class:`~walker_mj.model.planar.PlanarModel`'s closed form (point feet), as loops on flat float arrays that numba
compiles for any n = 2 N + 1:

    phi = W q,  D = W^T (P cos(phi_k - phi_l)) W + D_rot,  H = W^T (P sin(phi_k - phi_l) w^2 - g p sin phi),
    y = q[1:] - b(s),  J = H0 - b'(s) r / dtheta,  u = (J D^-1 B)^-1 (v + J D^-1 H + b''(s) ds^2 + b'(s) k / dtheta),

with the phase theta = c q + g(q) of :mod:`walker_mj.gait.planar_phase` (the hip line's angle), r = d theta/dq and
k = dq^T (d^2 theta/dq^2) dq (g = 0, r = c, k = 0 for the linear phase: ``L`` empty).

The same equations as the reference, equal to rounding (tests/test_planar_fast.py).  The one law is :func:`_flat_law`
on one float and one integer array (:func:`pack_law`: the mass matrix's constant part and its coupled pairs'
coefficients computed once, the Bezier coefficients times their binomials, the impact-aware correction's slots of
:func:`arm_correction`) and one work buffer (:func:`work_layout`): cos and sin of n angles, no powers, nothing
allocated per evaluation, loops of known length where n is in :data:`SIZED`.  The ideal phase
(:mod:`walker_mj.sim.planar_compiled`), the Python controller (:class:`CompiledHZD`), the compiled MuJoCo ticks
(:func:`law_at`, :func:`flat_phase`), the compliant plant's ticks and the MJWarp batch law run it.  numba is the
optional extra ``walker_mj[fast]`` (:func:`available`).
"""

from __future__ import annotations

import math
import os

import numpy as np

from walker_mj.control.correction import hermite_basis as _hermite
from walker_mj.gait.bezier import bezier_derivative_coefficients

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
        if coef[k] == 0.0:  # a link off the point's chain (the hip's: the stance leg's only): its terms are zeros
            continue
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
    (layout_state, layout_motors, mat_vec, saturate, point_xz, _solve_in_place) = (
        _jit(fn) for fn in (layout_state, layout_motors, mat_vec, saturate, point_xz, _solve_in_place)
    )
    # the flat law: its parts inlined into it (one call site each), the law itself called
    _flat_mass_bias, _flat_solve, _flat_phase, _flat_bezier = (
        _jit(fn, inline="always") for fn in (_flat_mass_bias, _flat_solve, _flat_phase, _flat_bezier)
    )
    work_layout = _jit(work_layout, inline="always")
    _solve_inline = _jit(_solve_in_place.py_func, inline="always")  # the same elimination, inlined (compliant LCP)
    _law_sized = _jit(_law_sized, inline="always")  # three copies in _flat_law: n = 3, 5 and any n
    _flat_law = _jit(_flat_law)
    law_at, flat_phase = _jit(law_at), _jit(flat_phase)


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
        law = (*(np.ascontiguousarray(a) for a in (m.W, m._P, m._p, m._Drot)), float(m.g))
        law += (np.ascontiguousarray(hzd.c, dtype=float), np.array(hzd.leg or (), dtype=float), float(hzd.theta_plus))
        law += (float(hzd.dtheta), alpha, np.ascontiguousarray(d1), np.ascontiguousarray(d2))
        self._lp, self._li = pack_law(law)
        self.n = m.n
        self._layout = work_layout(m.n, alpha.shape[1] - 1)
        self._ws = np.zeros(self._layout[-1])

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
