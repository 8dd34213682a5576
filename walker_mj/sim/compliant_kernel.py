"""The compliant plant's physics steps compiled with numba: the same equations as the numpy path, in loops.

Only :mod:`walker_mj.sim.compliant_plant` imports this module, through :func:`walker_mj.sim.compiled.load`
(numba's import takes about a second: only when the compiled path runs).  One call takes ``n`` physics steps
of MuJoCo's semi-implicit Euler (or classical RK4 on ``fine`` sub-steps) under held motor torques, without
returning to Python.  Each dynamics evaluation is :class:`~walker_mj.sim.compliant_plant.CompliantPlant`'s
``accel`` written out for a point-foot analytic model in the closed form both models share::

    phi = W q,  De = [[W^T (P cos(phi_k - phi_l)) W + D_rot, A^T], [A, m I]],  A = sum_k p_k de(phi_k) W_k,
    He = [W^T (P sin(phi_k - phi_l) w^2 - g p sin phi), sum_k p_k (sin phi_k, -cos phi_k) w_k^2 + (0, m g)],

with the model's coordinates MuJoCo's joint angles themselves (q = Ainv qpos[2:] + c0 folded into ``W``, ``D_rot``
and an angle offset ``d0`` once per plant), so only the foot's two coordinates are mapped: ``qpos = (foot + hip(q) -
(0, L), q)`` (``M = J^-T De J^-1``, ``bias = J^-T He - M dJ/dt dqe``, J^-1 written out and the products taken in its
blocks), then the contact law of :mod:`walker_mj.sim.compliant_law`: impedance, reference, the edge problem solved by
the same least-index principal pivoting with the same warm start per problem size, and NoSlip's sweeps.  The mass
matrix is factorised by Cholesky (symmetric positive definite; its diagonal's reciprocals kept, so the solves
multiply), the Delassus matrix taken as ``Y^T Y`` with ``Y = L^-1 J^T`` (one forward solve per contact row, one
backward solve for the contact's acceleration), the edge problem's small systems by Gaussian elimination with partial
pivoting (:func:`~walker_mj.sim.planar_compiled._solve_in_place`; numpy's LAPACK differs in rounding only), so records
agree with the numpy path to rounding (tests/test_compliant_kernel.py).

Parameters travel in flat arrays: ``geo`` (the model's ``W, P, p, D_rot`` on qpos[2:], the hip's coefficients
``hipc``, the angle offset ``d0`` with phi = W qpos[2:] + d0, the legs' sphere-centre lengths ``centre``) and ``sc``
(the scalars at the ``S_*`` indices).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from walker_mj.control import flat_law as planar_compiled  # the flat law and its loops (moved from sim/)
from walker_mj.sim import compliant_law
from walker_mj.sim import mujoco_kernel as mk

_JIT = dict(cache=True, nogil=True, error_model="numpy")
_INLINE = dict(_JIT, inline="always")
_NO_NRT = dict(_JIT, _nrt=False)
"""The physics steps allocate nothing: compiled without numba's reference counting, whose atomic counts on every
array taken from the workspace tuples cost more than the arithmetic (docs/theory.md, section 7)."""

S_G, S_MASS, S_L, S_RHO, S_MU, S_IMPRATIO, S_NOSLIP, S_ELLIPTIC = 0, 1, 2, 3, 4, 5, 6, 7
S_SOLREF, S_SOLIMP, S_TRAN, S_DT, S_FINE, S_EULER, S_N, S_RATE, S_QUIET = 8, 10, 15, 17, 18, 19, 20, 21, 22
S_SIZE = 23
OK, NOT_FINITE, NO_LCP = 0, 1, 2
TD_MODE, TD_LEG, TD_T_FIRST, TD_V_APPROACH, TD_END_FRACTION, TD_SETTLE_FORCE, TD_FORCE_FRACTION, TD_T_MAX = range(8)
TD_WINDOW, TD_IMPULSE, TD_IMPULSE_Z, TD_BOUNCES, TD_PEAK_PEN, TD_PEAK_F, TD_IN_CONTACT, TD_LAST, TD_SIZE = range(8, 17)
"""The ticks' touchdown array ``td`` (its second half: the tick's snapshot): the mode (QUIET; IMPACT: an impact in
progress under zero motor torque; WINDOW: the switch done, the impulse window open: QUIET once it closed in the call)
and the fields of the loop's :class:`~walker_mj.sim.contact.Touchdown` that its ``update`` reads and writes; LAST: the
walk's steps are done (the loop ends the walk inside the tick the window closes in)."""
QUIET, IMPACT, WINDOW = 0, 1, 2


@njit(**_INLINE)
def _cholesky(M, Lf, n):
    """The lower Cholesky factor of the symmetric positive definite M[:n, :n] into Lf, its diagonal's reciprocals on
    the diagonal (the solves multiply); False where M is not positive definite."""
    for j in range(n):
        d = M[j, j]
        for k in range(j):
            d -= Lf[j, k] * Lf[j, k]
        if not d > 0.0:
            return False
        r = 1.0 / math.sqrt(d)
        Lf[j, j] = r
        for i in range(j + 1, n):
            acc = M[i, j]
            for k in range(j):
                acc -= Lf[i, k] * Lf[j, k]
            Lf[i, j] = acc * r
    return True


@njit(**_INLINE)
def _forward(Lf, b, out, n):
    """out <- L^-1 b of :func:`_cholesky`'s Lf (out may be b)."""
    for i in range(n):
        acc = b[i]
        for k in range(i):
            acc -= Lf[i, k] * out[k]
        out[i] = acc * Lf[i, i]


@njit(**_INLINE)
def _backward(Lf, out, n):
    """out <- L^-T out of :func:`_cholesky`'s Lf."""
    for i in range(n - 1, -1, -1):
        acc = out[i]
        for k in range(i + 1, n):
            acc -= Lf[k, i] * out[k]
        out[i] = acc * Lf[i, i]


@njit(**_INLINE)
def _extended(q, dq, W, P, p, Drot, d0, g, mass, De, He, ph, w, PW, sn, cs, n):
    """De, He of the extended coordinates (q, x_st, z_st), point feet; phi = W q + d0 and w = W dq into ph, w."""
    for k in range(n):
        a, b = d0[k], 0.0
        for j in range(n):
            a += W[k, j] * q[j]
            b += W[k, j] * dq[j]
        ph[k], w[k] = a, b
    for i in range(n + 2):  # the rest of De's lower triangle, the only part read, is written below
        He[i] = 0.0
    for j in range(n):
        De[n, j], De[n + 1, j] = 0.0, 0.0
    for k in range(n):
        sn[k], cs[k] = math.sin(ph[k]), math.cos(ph[k])
    for k in range(n):
        sk, ck = sn[k], cs[k]
        s = -g * p[k] * sk
        for m in range(n):
            s += P[k, m] * (sk * cs[m] - ck * sn[m]) * w[m] * w[m]  # sin(phi_k - phi_m)
        for j in range(n):
            He[j] += W[k, j] * s
            De[n, j] -= p[k] * ck * W[k, j]
            De[n + 1, j] -= p[k] * sk * W[k, j]
        He[n] += p[k] * sk * w[k] * w[k]
        He[n + 1] -= p[k] * ck * w[k] * w[k]
    He[n + 1] += mass * g
    for k in range(n):
        for j in range(n):
            PW[k, j] = 0.0
        for m in range(n):
            c = P[k, m] * (cs[k] * cs[m] + sn[k] * sn[m])  # cos(phi_k - phi_m)
            for j in range(n):
                PW[k, j] += c * W[m, j]
    for i in range(n):
        for j in range(i + 1):  # the lower triangle only (symmetric)
            acc = Drot[i, j]
            for k in range(n):
                acc += W[k, i] * PW[k, j]
            De[i, j] = acc
    De[n, n] = De[n + 1, n + 1] = mass


@njit(**_INLINE)
def mass_bias(x, v, W, P, p, Drot, hipc, d0, g, mass, M, bias, wm, wv, nv):
    """MuJoCo-coordinate M and bias at (x, v) into ``M``, ``bias`` (``wm``, ``wv``: :func:`workspace`'s).  The
    model's coordinates are MuJoCo's joint angles themselves (``W``, ``Drot``, ``d0``: :meth:`~walker_mj.sim.
    compliant_plant.PlanarDynamics.closed_form`'s), so only the foot's two coordinates are mapped."""
    n = nv - 2
    De, Jh, PW = wm[0], wm[4], wm[3]
    q, dq, ph, w, He, jd = wv[0], wv[1], wv[2], wv[3], wv[4], wv[5]
    for i in range(n):
        q[i], dq[i] = x[2 + i], v[2 + i]
    _extended(q, dq, W, P, p, Drot, d0, g, mass, De, He, ph, w, PW, wv[21], wv[22], n)
    jd[0], jd[1] = 0.0, 0.0
    sn, cs = wv[21], wv[22]  # sin, cos of phi from _extended
    B, C = Jh[0:2], Jh[2:4]
    for j in range(n):
        B[0, j], B[1, j] = 0.0, 0.0
    for k in range(n):  # B = -(the hip's Jacobian) and the hip's dJ/dt dq
        sk, ck = sn[k], cs[k]
        for j in range(n):
            B[0, j] += hipc[k] * ck * W[k, j]
            B[1, j] += hipc[k] * sk * W[k, j]
        jd[0] += hipc[k] * sk * w[k] * w[k]
        jd[1] -= hipc[k] * ck * w[k] * w[k]
    # J^-1 = [[0, I], [I, B]] (the foot's velocity = v[:2] + B v[2:]) and De = [[D, A^T], [A, m I]], in blocks:
    # M = [[m I, C], [C^T, D + A^T B + B^T C]] with C = A + m B; bias = J^-T He - M jd, jd zero but for the foot's rows.
    for r in range(2):
        for j in range(n):
            C[r, j] = De[n + r, j] + mass * B[r, j]
    M[0, 0], M[1, 1], M[0, 1], M[1, 0] = mass, mass, 0.0, 0.0
    for r in range(2):
        for j in range(n):
            M[r, 2 + j] = M[2 + j, r] = C[r, j]
    for i in range(n):
        for j in range(i + 1):  # the lower triangle only: all that _cholesky reads
            acc = De[i, j]
            for r in range(2):
                acc += De[n + r, i] * B[r, j] + B[r, i] * C[r, j]
            M[2 + i, 2 + j] = acc
    for r in range(2):
        bias[r] = He[n + r]
    for j in range(n):
        bias[2 + j] = He[j] + B[0, j] * He[n] + B[1, j] * He[n + 1]
    for i in range(nv):
        bias[i] -= M[i, 0] * jd[0] + M[i, 1] * jd[1]


def workspace(nv: int, geo: tuple) -> tuple:
    """The kernel's scratch arrays for ``nv`` coordinates, allocated once per plant: (matrices, vectors, the
    RK4 stages' vectors and forces, an index vector, ``nv`` zeros as a tuple: its length types the kernel's copy
    compiled for that ``nv``, whose loops LLVM then unrolls -- about 1.5x faster per physics step than run-time
    sizes, at one compile per robot size; per leg and link the model's angle that is the foot's link angle summed
    in the same order, so the same to the bit: its sin and cos shared, else -1)."""
    wm = (
        tuple(np.zeros((nv, nv)) for _ in range(8)) + (np.zeros((4, nv)),) + tuple(np.zeros((12, 12)) for _ in range(7))
    )
    wv = tuple(np.zeros(max(nv, 12)) for _ in range(24))
    wr = (np.zeros((4, nv)), np.zeros((4, nv)), np.zeros(nv), np.zeros((2, 2)))
    W, d0, N = geo[0], geo[5], len(geo[6])
    same = np.full((2, N), -1, dtype=np.int64)
    for leg, j in np.ndindex(2, N):
        row = np.zeros(nv - 2)
        row[0], row[1 + leg * N : 2 + leg * N + j] = 1.0, 1.0
        hits = np.flatnonzero((W == row).all(axis=1) & (d0 == 0.0))
        same[leg, j] = hits[0] if hits.size else -1
    return wm, wv, wr, np.zeros(12, dtype=np.int64), (0,) * nv, same


impedance = njit(**_INLINE)(compliant_law.impedance)
_reference_gains = njit(**_INLINE)(compliant_law.reference_gains)


@njit(**_INLINE)
def _gains(sc, d):
    """compliant_law.reference_gains of the kernel's scalars: (k, b)."""
    return _reference_gains(sc[S_SOLREF : S_SOLREF + 2], sc[S_SOLIMP + 1], d)


@njit(**_INLINE)
def lcp(Mq, qv, nz, basis, z, S, X, idx):
    """compliant_law.lcp on the leading ``nz`` rows: z from the start ``basis`` (updated); False: no convergence
    (S, X, idx: scratch)."""
    big = 0.0
    for i in range(nz):
        big = max(big, abs(qv[i]))
    scale = 1e-12 * (1.0 + big)
    for _ in range(2**nz + 1):
        nb = 0
        for i in range(nz):
            z[i] = 0.0
            if basis[i]:
                idx[nb] = i
                nb += 1
        if nb:
            for a in range(nb):
                X[a, 0] = -qv[idx[a]]
                for b in range(nb):
                    S[a, b] = Mq[idx[a], idx[b]]
            planar_compiled._solve_inline(S[:nb, :nb], X[:nb, :1])
            for a in range(nb):
                z[idx[a]] = X[a, 0]
        bad = -1
        for i in range(nz):
            wi = qv[i]
            for j in range(nz):
                wi += Mq[i, j] * z[j]
            if (basis[i] and z[i] < -scale) or (not basis[i] and wi < -scale):
                bad = i
                break
        if bad < 0:
            for i in range(nz):
                z[i] = max(z[i], 0.0)
            return True
        basis[bad] = not basis[bad]
    return False


@njit(**_INLINE)
def _sphere(x, leg, centre, L, jx, jz, dphi, nv, ws, fresh):
    """Legs.sphere: (x_c, z_c) into the return, the Jacobians into jx, jz, dphi (d foot angle / dqpos); ``fresh``:
    the model's sin, cos at x are in ``ws`` (:func:`mass_bias`'s), taken for the links :func:`workspace` mapped."""
    N = (nv - 3) // 2  # the links per leg (centre.size), known at compile time with nv
    for i in range(nv):
        jx[i], jz[i], dphi[i] = 0.0, 0.0, 0.0
    jx[0], jz[1], dphi[2] = 1.0, 1.0, 1.0
    cx, cz, phi, o = x[0], x[1] + L, x[2], 3 + leg * N
    for j in range(N):
        phi += x[o + j]
        dphi[o + j] = 1.0
        k = ws[5][leg, j] if fresh else -1
        sp, cp = (ws[1][21][k], ws[1][22][k]) if k >= 0 else (math.sin(phi), math.cos(phi))
        cx, cz = cx + centre[j] * sp, cz - centre[j] * cp
        a, b = centre[j] * cp, centre[j] * sp
        jx[2], jz[2] = jx[2] + a, jz[2] + b
        for i in range(o, o + j + 1):  # dphi's nonzero entries only (each 1)
            jx[i], jz[i] = jx[i] + a, jz[i] + b
    return cx, cz


@njit(**_INLINE)
def _edges(sc, E):
    """The edge matrix of one contact into E (2, k); returns k."""
    mu = sc[S_MU]
    E[0, 0], E[0, 1], E[1, 0], E[1, 1] = 1.0, 1.0, mu, -mu
    if sc[S_ELLIPTIC] > 0:
        return 2
    E[0, 2], E[1, 2] = 1.0, 0.0
    return 3


@njit(**_INLINE)
def _rows(sc, dist, vn, vt, tran, E, k, Re, Rf, aref, off):
    """ContactLaw.rows of one contact into its blocks (edges from ``off``); returns b."""
    d = impedance(dist, sc[S_SOLIMP : S_SOLIMP + 5])
    kk, b = _gains(sc, d)
    rn = (1.0 - d) / d * tran
    if k == 3:
        mu = sc[S_MU]
        r_edge = 2.0 * mu * mu * (1.0 + mu * mu) * rn / sc[S_IMPRATIO]
        Re[off, off], Re[off + 1, off + 1], Re[off + 2, off + 2] = r_edge, r_edge, 0.5 * r_edge
        for e in range(3):
            aref[off + e] = -b * (E[0, e] * vn + E[1, e] * vt) - kk * dist
        return b, 0.0, 0.0
    rf0, rf1 = rn, rn / sc[S_IMPRATIO]
    a0, a1 = -b * vn - kk * dist, -b * vt
    for e in range(2):
        aref[off + e] = E[0, e] * a0 + E[1, e] * a1
    return b, rf0, rf1


@njit(**_INLINE)
def accel(x, v, qfrc, on, geo, sc, warm, acc, forces, ws):
    """CompliantPlant.accel: qacc into ``acc``, the per-leg world (x, z) floor force into ``forces``;
    False where the edge problem did not converge (``ws``: :func:`workspace`'s)."""
    W, P, p, Drot, hipc, d0, centre = geo
    wm, wv = ws[0], ws[1]
    nv = len(ws[4])  # a compile-time constant: the loops are sized (workspace)
    M, Lf, J = wm[5], wm[6], wm[8]
    bias, a_u, dist, vn, vt, tran, jx, jz, dphi = wv[6], wv[7], wv[8], wv[9], wv[10], wv[11], wv[12], wv[13], wv[14]
    mass_bias(x, v, W, P, p, Drot, hipc, d0, sc[S_G], sc[S_MASS], M, bias, wm, wv, nv)
    if not _cholesky(M, Lf, nv):  # not a mass matrix: a non-finite state for advance to report
        for i in range(nv):
            acc[i] = math.nan
        return True
    for i in range(nv):
        a_u[i] = qfrc[i] - bias[i]
    _forward(Lf, a_u, a_u, nv)
    _backward(Lf, a_u, nv)
    for leg in range(2):
        forces[leg, 0], forces[leg, 1] = 0.0, 0.0
    rho, nc, legs = sc[S_RHO], 0, ws[3]
    for leg in range(2):
        if not on[leg]:
            continue
        _, cz = _sphere(x, leg, centre, sc[S_L], jx, jz, dphi, nv, ws, True)
        dd = cz - rho
        if dd >= 0.0:
            continue
        lever = rho + 0.5 * dd
        a, b = 0.0, 0.0
        for i in range(nv):
            J[2 * nc, i], J[2 * nc + 1, i] = jz[i], jx[i] + lever * dphi[i]
            a += jz[i] * v[i]
            b += J[2 * nc + 1, i] * v[i]
        dist[nc], tran[nc], legs[6 + nc] = dd, sc[S_TRAN + leg], leg
        vn[nc], vt[nc] = a, b
        nc += 1
    if nc == 0:
        for i in range(nv):
            acc[i] = a_u[i]
        return True
    if nc == 1:  # one contact (the stance): its own inlined copy, its sizes constants
        return _contact(1, nv, sc, warm, acc, forces, ws)
    return _contact(nc, nv, sc, warm, acc, forces, ws)


@njit(**_INLINE)
def _contact(nc, nv, sc, warm, acc, forces, ws):
    """compliant_law.solve for ``nc`` contacts (rows of :func:`accel` in ``ws``) and the resulting qacc."""
    wm, wv, idx = ws[0], ws[1], ws[3]
    Lf, JM, J, E, Re, Rf, A, Mq, S, X = wm[6], wm[7], wm[8], wm[9], wm[10], wm[11], wm[12], wm[13], wm[14], wm[15]
    a_u, dist, vn, vt, tran = wv[7], wv[8], wv[9], wv[10], wv[11]
    aref, base, qv, z, f, bs = wv[15], wv[16], wv[17], wv[18], wv[19], wv[20]
    k = _edges(sc, E)
    Ei0, Ei1 = wv[23][:3], wv[23][3:6]
    for e in range(3):
        Ei0[e], Ei1[e] = E[0, e], E[1, e]
    nf, ne = 2 * nc, k * nc
    for i in range(nf):  # only the blocks this problem uses (the workspace is sized for the largest)
        for j in range(ne):
            E[i, j] = 0.0
        for j in range(nf):
            Rf[i, j] = 0.0
    for i in range(ne):
        for j in range(ne):
            Re[i, j] = 0.0
    for i in range(nc):
        for e in range(k):
            E[2 * i, k * i + e], E[2 * i + 1, k * i + e] = Ei0[e], Ei1[e]
        b, rf0, rf1 = _rows(sc, dist[i], vn[i], vt[i], tran[i], E[2 * i : 2 * i + 2, k * i :], k, Re, Rf, aref, k * i)
        Rf[2 * i, 2 * i], Rf[2 * i + 1, 2 * i + 1], bs[i] = rf0, rf1, b
    for r in range(nf):
        _forward(Lf, J[r], JM[r], nv)  # Y = L^-1 J^T, row by row: J M^-1 J^T = Y^T Y
        b_r = 0.0
        for m in range(nv):
            b_r += J[r, m] * a_u[m]
        base[r] = b_r
    for r in range(nf):
        for c in range(nf):
            acc_r = Rf[r, c]
            for m in range(nv):
                acc_r += JM[r, m] * JM[c, m]
            A[r, c] = acc_r  # A + Rf (Rf is zero off the diagonal)
    for a in range(ne):
        acc_r = -aref[a]
        for r in range(nf):
            acc_r += E[r, a] * base[r]
        qv[a] = acc_r
        for b in range(ne):
            acc_r = Re[a, b]
            for r in range(nf):
                if E[r, a] != 0.0:
                    for c in range(nf):
                        acc_r += E[r, a] * A[r, c] * E[c, b]
            Mq[a, b] = acc_r
    if not lcp(Mq, qv, ne, warm[ne], z, S, X, idx):
        return False
    for r in range(nf):
        acc_r = 0.0
        for a in range(ne):
            acc_r += E[r, a] * z[a]
        f[r] = acc_r
    if sc[S_NOSLIP] > 0:
        for r in range(nf):
            A[r, r] -= Rf[r, r]
        _noslip(sc, f, A, base, vt, bs, z, k, nc)
    for i in range(nv):  # qacc = a_u + M^-1 J^T f = a_u + L^-T (Y f)
        acc_i = 0.0
        for r in range(nf):
            acc_i += JM[r, i] * f[r]
        acc[i] = acc_i
    _backward(Lf, acc, nv)
    for i in range(nv):
        acc[i] += a_u[i]
    for i in range(nc):
        leg = idx[6 + i]
        forces[leg, 0], forces[leg, 1] = f[2 * i + 1], f[2 * i]
    return True


@njit(**_INLINE)
def _noslip(sc, f, A, base, vt, b, z, k, nc):
    """compliant_law.noslip on the flat frame forces f."""
    for _ in range(int(sc[S_NOSLIP])):
        same = True
        for i in range(nc):
            t = 2 * i + 1
            rest = base[t] - A[t, t] * f[t]
            for j in range(2 * nc):
                rest += A[t, j] * f[j]
            lim = sc[S_MU] * (z[k * i] + z[k * i + 1])
            new = min(max((-b[i] * vt[i] - rest) / A[t, t], -lim), lim)
            same = same and new == f[t]
            f[t] = new
        if same:  # a sweep that changed no force: every later sweep is the same arithmetic on the same numbers
            return


@njit(**_INLINE)
def _settled(x, v, on, geo, sc, ws):
    """CompliantPlant.settled: no enabled foot in the floor moves along its normal faster than sc[S_QUIET]."""
    jx, jz, dphi = ws[1][12], ws[1][13], ws[1][14]
    for leg in range(2):
        if not on[leg]:
            continue
        _, cz = _sphere(x, leg, geo[6], sc[S_L], jx, jz, dphi, len(ws[4]), ws, False)
        if cz - sc[S_RHO] < 0.0:
            vn = 0.0
            for i in range(x.size):
                vn += jz[i] * v[i]
            if abs(vn) > sc[S_QUIET]:
                return False
    return True


@njit(**_NO_NRT)
def advance(x, v, tbuf, qfrc, on, n, geo, sc, warm, forces, ws):
    """``n`` physics steps of CompliantPlant.step in place (:func:`_steps`); returns (code, steps taken)."""
    return _steps(x, v, tbuf, qfrc, on, n, geo, sc, warm, forces, ws)


@njit(**_INLINE)
def _steps(x, v, tbuf, qfrc, on, n, geo, sc, warm, forces, ws):
    """:func:`advance`, inlined into the ticks (a call passing the workspace's tuples cost about a physics step).
    One call site of :func:`accel` (inlined) serves every stage: semi-implicit Euler's one, classical RK4's four per
    fine step.  RK4 (the continuous mode) spans the ``n`` timesteps with ``rk4_steps(n)`` equal steps (torques held)
    where the feet are settled (:func:`_settled`), else takes ``rk4_steps(1)`` per timestep."""
    nv = len(ws[4])
    dt = sc[S_DT]
    K, V, xs, scratch = ws[2]  # scratch: the first three RK4 stages' forces (not kept)
    euler = sc[S_EULER] > 0
    span = n > 1 and sc[S_RATE] > 0 and _settled(x, v, on, geo, sc, ws)  # the continuous mode only
    outer = 1 if span else n
    fine = max(1, math.ceil(n * dt * sc[S_RATE])) if span else (1 if euler else int(sc[S_FINE]))  # rk4_steps
    stages = 1 if euler else 4
    h = n * dt / fine if span else dt / fine
    for s in range(outer):
        for _ in range(fine):
            for stage in range(stages):
                if stage == 0:
                    for i in range(nv):
                        xs[i], V[0, i] = x[i], v[i]
                else:
                    c = h if stage == 3 else 0.5 * h
                    for i in range(nv):
                        xs[i], V[stage, i] = x[i] + c * V[stage - 1, i], v[i] + c * K[stage - 1, i]
                last = stage == stages - 1
                if not accel(xs, V[stage], qfrc, on, geo, sc, warm, K[stage], forces if last else scratch, ws):
                    return NO_LCP, s
            if euler:
                for i in range(nv):
                    v[i] = v[i] + dt * K[0, i]
                for i in range(nv):
                    x[i] = x[i] + dt * v[i]
            else:
                for i in range(nv):
                    x[i] = x[i] + h / 6.0 * (V[0, i] + 2 * V[1, i] + 2 * V[2, i] + V[3, i])
                    v[i] = v[i] + h / 6.0 * (K[0, i] + 2 * K[1, i] + 2 * K[2, i] + K[3, i])
        for _ in range(n if span else 1):
            tbuf[0] += dt
        for i in range(nv):
            if not (np.isfinite(x[i]) and np.isfinite(v[i])):
                return NOT_FINITE, n if span else s + 1
    return OK, n


@njit(**_INLINE)
def _bottom(x, leg, geo, sc, ws):
    """CompliantFeet.bottom: the lowest point of ``leg``'s sphere above the floor (:func:`_sphere`'s height, the
    same arithmetic, without its Jacobians)."""
    centre, N = geo[6], (len(ws[4]) - 3) // 2
    cz, phi, o = x[1] + sc[S_L], x[2], 3 + leg * N
    for j in range(N):
        phi += x[o + j]
        cz = cz - centre[j] * math.cos(phi)
    return cz - sc[S_RHO]


@njit(**_INLINE)
def _tick_stance_force(st, op, forces, x, geo, sc, ws, t, dt):
    """The loop's ``_stance_force`` on the compliant feet."""
    leg = int(st[mk.ST_STANCE])
    f = forces[leg, 1]
    mk.foot_bookkeeping(st, op, f, not (f <= 0.0 and _bottom(x, leg, geo, sc, ws) > op[mk.OP_LIFT]), t, dt)


@njit(**_INLINE)
def _copy1(a, b):
    """b[:] = a, in a loop (no reference counting)."""
    for i in range(a.size):
        b[i] = a[i]


@njit(**_INLINE)
def _copy2(a, b):
    """b[:, :] = a, in loops (no reference counting)."""
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            b[i, j] = a[i, j]


@njit(**_INLINE)
def _save(x, v, tbuf, forces, warm, snap, snap_f, snap_w):
    n = x.size
    for i in range(n):
        snap[i], snap[n + i] = x[i], v[i]
    snap[2 * n] = tbuf[0]
    _copy2(forces, snap_f)
    _copy2(warm, snap_w)


@njit(**_INLINE)
def _restore(x, v, tbuf, forces, warm, snap, snap_f, snap_w):
    n = x.size
    for i in range(n):
        x[i], v[i] = snap[i], snap[n + i]
    tbuf[0] = snap[2 * n]
    _copy2(snap_f, forces)
    _copy2(snap_w, warm)


@njit(**_INLINE)
def _save_td(td):
    for i in range(TD_SIZE):
        td[TD_SIZE + i] = td[i]


@njit(**_INLINE)
def _restore_td(td):
    for i in range(TD_SIZE):
        td[i] = td[TD_SIZE + i]


@njit(**_INLINE)
def _normal_velocity(x, v, leg, geo, sc):
    """PlanarLayout's ``foot_normal_velocity`` (the sphere centre's vertical velocity: a sum over the leg's links)."""
    centre = geo[6]
    N = centre.size
    phi, w, acc = x[2], v[2], 0.0
    for k in range(N):
        phi += x[3 + leg * N + k]
        w += v[3 + leg * N + k]
        acc += centre[k] * math.sin(phi) * w
    return v[1] + acc


@njit(**_INLINE)
def _impact_update(td, forces, x, v, geo, sc, ws, t, dt):
    """Touchdown.update after one physics step of an impact in progress; True the step the impact ends."""
    leg = int(td[TD_LEG])
    f = forces[leg, 1]
    on = f > 0.0
    if (t - dt) - td[TD_T_FIRST] < td[TD_WINDOW]:
        td[TD_IMPULSE] += forces[leg, 0] * dt
        td[TD_IMPULSE_Z] += f * dt
    td[TD_PEAK_PEN] = max(td[TD_PEAK_PEN], -_bottom(x, leg, geo, sc, ws))
    if td[TD_IN_CONTACT] != 0.0 and not on:
        td[TD_BOUNCES] += 1.0
    td[TD_IN_CONTACT] = 1.0 if on else 0.0
    td[TD_PEAK_F] = max(td[TD_PEAK_F], f)
    vz = _normal_velocity(x, v, leg, geo, sc)
    if on and (
        vz >= 0.0
        or (
            vz >= -td[TD_END_FRACTION] * abs(td[TD_V_APPROACH])
            and f <= max(td[TD_SETTLE_FORCE], td[TD_FORCE_FRACTION] * td[TD_PEAK_F])
        )
    ):
        return True
    return t - td[TD_T_FIRST] >= td[TD_T_MAX]


@njit(**_INLINE)
def _tick_physics(x, v, tbuf, qfrc, on, geo, sc, warm, forces, ws, st, op, nsub, dt, fine, swing, td):
    """The tick's physics and its bookkeeping (the loop's coarse or fine period; in an impact Touchdown.update, in
    the impulse window the stance foot's and the impulse's, the window's close); False where a physics step failed,
    or where the tick holds an event for the loop (a first contact, the switch, the last step's window closing): the
    tick is then the loop's.  One call site of :func:`_steps`: a coarse period's steps in one, else one by one."""
    mode = td[TD_MODE]
    whole, watch, euler = mode == QUIET and not fine, mode == QUIET and fine, sc[S_EULER] > 0
    for _ in range(1 if whole else nsub):
        code, _ = _steps(x, v, tbuf, qfrc, on, nsub if whole else 1, geo, sc, warm, forces, ws)
        if code != OK:
            return False
        if watch and (forces[swing, 1] > 0.0 or (not euler and _bottom(x, swing, geo, sc, ws) < 0.0)):
            return False  # the first contact: the loop's, from this tick's start
        st[mk.ST_PHYSICS] += nsub if whole else 1
        t = tbuf[0]
        if mode == IMPACT:
            if _impact_update(td, forces, x, v, geo, sc, ws, t, dt):
                return False
            continue
        _tick_stance_force(st, op, forces, x, geo, sc, ws, t, nsub * dt if whole else dt)
        if mode != WINDOW:
            continue
        if (t - dt) - td[TD_T_FIRST] < td[TD_WINDOW]:
            td[TD_IMPULSE] += forces[int(td[TD_LEG]), 0] * dt
            td[TD_IMPULSE_Z] += forces[int(td[TD_LEG]), 1] * dt
        if not t - td[TD_T_FIRST] < td[TD_WINDOW]:  # the window closes: the rest of the tick is quiet
            if td[TD_LAST] != 0.0:
                return False  # the walk's last step: it ends here, in the loop's tick
            mode = td[TD_MODE] = QUIET
    return True


@njit(**_INLINE)
def _record(rows, st, op, lay, t, q, dq, un, stance, pos, phase):
    """mujoco_kernel.tick_record in loops (its slice copies take numba's runtime, which these ticks go without)."""
    n, row = q.size, rows[int(st[mk.ST_ROWS])]
    row[0] = t
    for i in range(n):
        row[1 + i], row[1 + n + i] = q[i], dq[i]
    for i in range(n - 1):
        row[1 + 2 * n + i] = un[i]
    hx, hz = planar_compiled.point_xz(lay[4], lay[6], q)
    row[3 * n], row[3 * n + 1], row[3 * n + 2], row[3 * n + 3] = stance, pos[0] - hx, pos[1] + op[mk.OP_R] - hz, phase
    for i in range(pos.size):
        row[3 * n + 4 + i] = pos[i]
    st[mk.ST_ROWS] += 1.0


@njit(**_INLINE)
def _arm(x, v, on, geo, sc, st, op, lay, q, swing, b_swing, b_stance):
    """The loop's ``_arm`` of an unarmed swing foot past its guard (point feet): armed (its floor collision on) once
    above the floor or descending; False where the loop takes the tick (a ground strike: its status and message)."""
    if st[mk.ST_ARMED] != 0.0 or not (
        st[mk.ST_PAST] != 0.0 or planar_compiled.point_xz(lay[5], lay[6], q)[0] >= op[mk.OP_ARM]
    ):
        return True
    if math.isfinite(op[mk.OP_SCUFF]) and min(0.0, b_stance) - b_swing > op[mk.OP_LIFT]:
        return False
    st[mk.ST_PAST] = 1.0
    if b_swing > 0.0 or _normal_velocity(x, v, swing, geo, sc) < 0.0:
        st[mk.ST_ARMED], on[swing] = 1.0, True
    return True


@njit(**_NO_NRT)
def planar_quiet_ticks(x, v, tbuf, qfrc, on, geo, sc, warm, forces, ws, snaps, td, tick):
    """The compiled quiet ticks of a described robot (:class:`~walker_mj.walk.layout.PlanarLayout`), the swing foot's
    arming included (:func:`_arm`): the tick of
    mujoco_kernel.planar_quiet_ticks (the layout's compiled maps, the controller's own flat law ``law = (lp, li,
    ws)``, :func:`~walker_mj.sim.planar_compiled.law_at` and ``flat_phase`` on it, its motor maps ``sat``, the last input
    ``u``, the layout's arrays ``lay``) on the compliant physics.  ``spare``: copies of ``st`` and ``stats``, the tick's
    vectors q, dq, the input, ddq and the motor torques (nothing allocated: compiled without reference counting, as
    the law and the layout's maps it calls), then the plant's motor limit (nan: none), clipped after the law's own
    (op's OP_LIMIT), as the plant's ``set_motors``."""
    law, lay, sat, u, stats, st, op, rows, spare = tick
    lp, li, lws = law
    n = u.size + 1
    nsub, dt, kp, kd = int(op[mk.OP_NSUB]), op[mk.OP_DT], op[mk.OP_KP], op[mk.OP_KD]
    nm = x.size - 3
    o = mk.ST_SIZE + 3
    st0, stats0, plant_limit = spare[: mk.ST_SIZE], spare[mk.ST_SIZE : o], spare[spare.size - 1]
    q, dq, un = spare[o : o + n], spare[o + n : o + 2 * n], spare[o + 2 * n : o + 3 * n - 1]
    ddq, tau = spare[o + 3 * n - 1 : o + 4 * n - 1], spare[o + 4 * n - 1 : o + 4 * n - 1 + nm]
    snap, snap_f, snap_w = snaps
    s_at = planar_compiled.work_layout(n, li[planar_compiled.LI_DEG])[4] + 1
    while int(st[mk.ST_ROWS]) < rows.shape[0]:
        t = tbuf[0]
        stance = int(st[mk.ST_STANCE])
        swing = 1 - stance
        if not mk.tick_state(x, v, lay, stance, st, op, t, q, dq):
            return mk.NEED_PYTHON
        b_swing = _bottom(x, swing, geo, sc, ws)  # the stance foot's height: read only while the swing is unarmed
        b_stance = _bottom(x, stance, geo, sc, ws) if st[mk.ST_ARMED] == 0.0 else 0.0
        if not _arm(x, v, on, geo, sc, st, op, lay, q, swing, b_swing, b_stance):
            return mk.NEED_PYTHON
        guard = mk.tick_guard(st, op, lay, q, b_swing, b_stance)
        if guard < 0:
            return mk.NEED_PYTHON
        fine = guard == 1
        impact = td[TD_MODE] == IMPACT
        if impact:
            for k in range(n - 1):
                un[k] = 0.0
        else:
            planar_compiled.law_at(q, dq, lp, li, lws, kp, kd, un, ddq)
        _copy1(st, st0)
        _copy1(stats, stats0)
        _save(x, v, tbuf, forces, warm, snap, snap_f, snap_w)
        _save_td(td)
        if not mk.tick_motors(un, sat, math.nan if impact else op[mk.OP_LIMIT], lay, stance, stats, u, st, tau):
            return mk.NEED_PYTHON
        for k in range(nm):
            qfrc[3 + k] = min(max(tau[k], -plant_limit), plant_limit) if math.isfinite(plant_limit) else tau[k]
        if op[mk.OP_RECORD] != 0.0:  # the phase: the law's own s (its s^1 in the work buffer) where it ran
            phase = planar_compiled.flat_phase(q, lp, li, lws) if impact else lws[s_at]
            _record(rows, st, op, lay, t, q, dq, un, stance, x, phase)
        if not _tick_physics(x, v, tbuf, qfrc, on, geo, sc, warm, forces, ws, st, op, nsub, dt, fine, swing, td):
            _restore(x, v, tbuf, forces, warm, snap, snap_f, snap_w)
            _restore_td(td)
            _copy1(st0, st)
            _copy1(stats0, stats)
            return mk.NEED_PYTHON
        st[mk.ST_T_LAST] = tbuf[0]
        st[mk.ST_TICKS] += 1.0
    return mk.FULL
