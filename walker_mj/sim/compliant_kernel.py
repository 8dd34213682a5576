"""The compliant plant's physics steps compiled with numba: the same equations as the numpy path, in loops.

Only :mod:`walker_mj.sim.compliant_plant` imports this module, through :func:`walker_mj.sim.compiled.load`
(numba's import takes about a second: only when the compiled path runs).  One call takes ``n`` physics steps
of MuJoCo's semi-implicit Euler (or classical RK4 on ``fine`` sub-steps) under held motor torques, without
returning to Python.  Each dynamics evaluation is :class:`~walker_mj.sim.compliant_plant.CompliantPlant`'s
``accel`` written out for a point-foot analytic model in the closed form both models share::

    phi = W q,  De = [[W^T (P cos(phi_k - phi_l)) W + D_rot, A^T], [A, m I]],  A = sum_k p_k de(phi_k) W_k,
    He = [W^T (P sin(phi_k - phi_l) w^2 - g p sin phi), sum_k p_k (sin phi_k, -cos phi_k) w_k^2 + (0, m g)],

mapped to MuJoCo's coordinates by ``qpos = (foot + hip(q) - (0, L), A_q q + offset)`` (``M = J^-T De J^-1``,
``bias = J^-T He - M dJ/dt dqe``, J^-1 written out), then the contact law of :mod:`walker_mj.sim.compliant_law`:
impedance, reference, the edge problem solved by the same least-index principal pivoting with the same warm
start per problem size, and NoSlip's sweeps.  Linear solves are Gaussian elimination with partial pivoting
(numpy's LAPACK differs in rounding only), so records agree with the numpy path to rounding
(tests/test_compliant_kernel.py).

Parameters travel in flat arrays: ``geo`` (the model's ``W, P, p, D_rot``, the hip's coefficients ``hipc``, the
angle map ``Ainv, c0`` with ``q = Ainv qpos[2:] + c0``, the legs' sphere-centre lengths ``centre``) and ``sc``
(the scalars at the ``S_*`` indices).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_JIT = dict(cache=True, nogil=True, error_model="numpy")

S_G, S_MASS, S_L, S_RHO, S_MU, S_IMPRATIO, S_NOSLIP, S_ELLIPTIC = 0, 1, 2, 3, 4, 5, 6, 7
S_SOLREF, S_SOLIMP, S_TRAN, S_DT, S_FINE, S_EULER, S_N = 8, 10, 15, 17, 18, 19, 20
S_SIZE = 21
OK, NOT_FINITE, NO_LCP = 0, 1, 2
MIN_IMP, MAX_IMP = 1e-4, 0.9999


@njit(**_JIT)
def _solve(A, X, n, m):
    """X[:n, :m] <- A[:n, :n]^-1 X[:n, :m], Gaussian elimination with partial pivoting (A overwritten)."""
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


@njit(**_JIT)
def _extended(q, dq, W, P, p, Drot, g, mass, De, He):
    """De, He of the extended coordinates (q, x_st, z_st), point feet."""
    n = q.size
    ph, w = W @ q, W @ dq
    for i in range(n + 2):
        He[i] = 0.0
        for j in range(n + 2):
            De[i, j] = 0.0
    for k in range(n):
        s = -g * p[k] * math.sin(ph[k])
        for m in range(n):
            s += P[k, m] * math.sin(ph[k] - ph[m]) * w[m] * w[m]
        for j in range(n):
            He[j] += W[k, j] * s
            De[n, j] -= p[k] * math.cos(ph[k]) * W[k, j]
            De[n + 1, j] -= p[k] * math.sin(ph[k]) * W[k, j]
        He[n] += p[k] * math.sin(ph[k]) * w[k] * w[k]
        He[n + 1] -= p[k] * math.cos(ph[k]) * w[k] * w[k]
    He[n + 1] += mass * g
    PW = np.zeros((n, n))
    for k in range(n):
        for m in range(n):
            c = P[k, m] * math.cos(ph[k] - ph[m])
            for j in range(n):
                PW[k, j] += c * W[m, j]
    for i in range(n):
        for j in range(n):
            acc = Drot[i, j]
            for k in range(n):
                acc += W[k, i] * PW[k, j]
            De[i, j] = acc
        De[i, n], De[i, n + 1] = De[n, i], De[n + 1, i]
    De[n, n] = De[n + 1, n + 1] = mass
    return ph, w


@njit(**_JIT)
def mass_bias(x, v, W, P, p, Drot, hipc, Ainv, c0, g, mass, M, bias):
    """MuJoCo-coordinate M and bias at (x, v) into ``M``, ``bias``."""
    n, nv = c0.size, c0.size + 2
    q, dq = Ainv @ x[2:] + c0, Ainv @ v[2:]
    De, He = np.empty((nv, nv)), np.empty(nv)
    ph, w = _extended(q, dq, W, P, p, Drot, g, mass, De, He)
    Jh = np.zeros((2, n))  # the hip's Jacobian on q; jd: its dJ/dt dq
    jd = np.zeros(nv)
    for k in range(n):
        for j in range(n):
            Jh[0, j] -= hipc[k] * math.cos(ph[k]) * W[k, j]
            Jh[1, j] -= hipc[k] * math.sin(ph[k]) * W[k, j]
        jd[0] += hipc[k] * math.sin(ph[k]) * w[k] * w[k]
        jd[1] -= hipc[k] * math.cos(ph[k]) * w[k] * w[k]
    Ji = np.zeros((nv, nv))  # J^-1: dq = Ainv v[2:], foot velocity = v[:2] - Jh dq
    JhA = Jh @ Ainv
    for i in range(n):
        for j in range(n):
            Ji[i, 2 + j] = Ainv[i, j]
    for r in range(2):
        Ji[n + r, r] = 1.0
        for j in range(n):
            Ji[n + r, 2 + j] = -JhA[r, j]
    T = De @ Ji
    for i in range(nv):
        acc = 0.0
        for k in range(nv):
            acc += Ji[k, i] * He[k]
        bias[i] = acc
        for j in range(nv):
            acc = 0.0
            for k in range(nv):
                acc += Ji[k, i] * T[k, j]
            M[i, j] = acc
    for i in range(nv):
        for j in range(nv):
            bias[i] -= M[i, j] * jd[j]


@njit(**_JIT)
def impedance(r, solimp):
    """compliant_law.impedance."""
    d0, dw, width, mid, power = solimp[0], solimp[1], solimp[2], solimp[3], solimp[4]
    x = abs(r) / width if width > 0 else 1.0
    if x >= 1.0:
        d = dw
    else:
        if power == 1:
            y = x
        elif x <= mid:
            y = x**power / mid ** (power - 1)
        else:
            y = 1.0 - (1.0 - x) ** power / (1.0 - mid) ** (power - 1)
        d = d0 + y * (dw - d0)
    return min(max(d, MIN_IMP), MAX_IMP)


@njit(**_JIT)
def _gains(sc, d):
    """compliant_law.reference_gains: (k, b)."""
    a, c, dmax = sc[S_SOLREF], sc[S_SOLREF + 1], sc[S_SOLIMP + 1]
    if a > 0:
        return d / (dmax * dmax * a * a * c * c), 2.0 / (dmax * a)
    return -a * d / (dmax * dmax), -c / dmax


@njit(**_JIT)
def lcp(Mq, qv, nz, basis, z):
    """compliant_law.lcp on the leading ``nz`` rows: z from the start ``basis`` (updated); False: no convergence."""
    big = 0.0
    for i in range(nz):
        big = max(big, abs(qv[i]))
    scale = 1e-12 * (1.0 + big)
    idx = np.empty(nz, dtype=np.int64)
    for _ in range(2**nz + 1):
        nb = 0
        for i in range(nz):
            z[i] = 0.0
            if basis[i]:
                idx[nb] = i
                nb += 1
        if nb:
            A, X = np.empty((nb, nb)), np.empty((nb, 1))
            for a in range(nb):
                X[a, 0] = -qv[idx[a]]
                for b in range(nb):
                    A[a, b] = Mq[idx[a], idx[b]]
            _solve(A, X, nb, 1)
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


@njit(**_JIT)
def _sphere(x, leg, centre, L, jx, jz, dphi):
    """Legs.sphere: (x_c, z_c) into the return, the Jacobians into jx, jz, dphi (d foot angle / dqpos)."""
    N = centre.size
    for i in range(x.size):
        jx[i], jz[i], dphi[i] = 0.0, 0.0, 0.0
    jx[0], jz[1], dphi[2] = 1.0, 1.0, 1.0
    cx, cz, phi = x[0], x[1] + L, x[2]
    for j in range(N):
        phi += x[3 + leg * N + j]
        dphi[3 + leg * N + j] = 1.0
        sp, cp = math.sin(phi), math.cos(phi)
        cx, cz = cx + centre[j] * sp, cz - centre[j] * cp
        for i in range(x.size):
            jx[i] += centre[j] * cp * dphi[i]
            jz[i] += centre[j] * sp * dphi[i]
    return cx, cz


@njit(**_JIT)
def _edges(sc, E):
    """The edge matrix of one contact into E (2, k); returns k."""
    mu = sc[S_MU]
    E[0, 0], E[0, 1], E[1, 0], E[1, 1] = 1.0, 1.0, mu, -mu
    if sc[S_ELLIPTIC] > 0:
        return 2
    E[0, 2], E[1, 2] = 1.0, 0.0
    return 3


@njit(**_JIT)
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


@njit(**_JIT)
def accel(x, v, qfrc, on, geo, sc, warm, acc, forces):
    """CompliantPlant.accel: qacc into ``acc``, the per-leg world (x, z) floor force into ``forces``;
    False where the edge problem did not converge."""
    W, P, p, Drot, hipc, Ainv, c0, centre = geo
    nv = x.size
    M, bias = np.empty((nv, nv)), np.empty(nv)
    mass_bias(x, v, W, P, p, Drot, hipc, Ainv, c0, sc[S_G], sc[S_MASS], M, bias)
    Minv = np.eye(nv)
    _solve(M, Minv, nv, nv)
    a_u = Minv @ (qfrc - bias)
    for leg in range(2):
        forces[leg, 0], forces[leg, 1] = 0.0, 0.0
    J, legs = np.zeros((4, nv)), np.empty(2, dtype=np.int64)
    dist, vn, vt, tran = np.empty(2), np.empty(2), np.empty(2), np.empty(2)
    jx, jz, dphi = np.empty(nv), np.empty(nv), np.empty(nv)
    rho, nc = sc[S_RHO], 0
    for leg in range(2):
        if not on[leg]:
            continue
        _, cz = _sphere(x, leg, centre, sc[S_L], jx, jz, dphi)
        dd = cz - rho
        if dd >= 0.0:
            continue
        lever = rho + 0.5 * dd
        for i in range(nv):
            J[2 * nc, i], J[2 * nc + 1, i] = jz[i], jx[i] + lever * dphi[i]
        dist[nc], tran[nc], legs[nc] = dd, sc[S_TRAN + leg], leg
        vn[nc], vt[nc] = J[2 * nc] @ v, J[2 * nc + 1] @ v
        nc += 1
    if nc == 0:
        acc[:] = a_u
        return True
    ok = _contact(J, nc, Minv, a_u, sc, dist, vn, vt, tran, warm, acc, forces, legs)
    return ok


@njit(**_JIT)
def _contact(J, nc, Minv, a_u, sc, dist, vn, vt, tran, warm, acc, forces, legs):
    """compliant_law.solve for ``nc`` contacts and the resulting qacc (see :func:`accel`)."""
    Ei = np.zeros((2, 3))
    k = _edges(sc, Ei)
    nf, ne = 2 * nc, k * nc
    Jc = J[:nf]
    E, Re, aref = np.zeros((nf, ne)), np.zeros((ne, ne)), np.zeros(ne)
    Rf, bs = np.zeros((nf, nf)), np.empty(nc)
    for i in range(nc):
        for r in range(2):
            for e in range(k):
                E[2 * i + r, k * i + e] = Ei[r, e]
        b, rf0, rf1 = _rows(sc, dist[i], vn[i], vt[i], tran[i], Ei, k, Re, Rf, aref, k * i)
        Rf[2 * i, 2 * i], Rf[2 * i + 1, 2 * i + 1], bs[i] = rf0, rf1, b
    A = Jc @ Minv @ Jc.T
    base = Jc @ a_u
    Mq = E.T @ (A + Rf) @ E + Re
    qv = E.T @ base - aref
    z = np.empty(ne)
    if not lcp(Mq, qv, ne, warm[ne], z):
        return False
    f = E @ z  # (normal, tangent) per contact
    if sc[S_NOSLIP] > 0:
        _noslip(sc, f, A, base, vt, bs, z, k, nc)
    acc[:] = a_u + Minv @ (Jc.T @ f)
    for i in range(nc):
        forces[legs[i], 0], forces[legs[i], 1] = f[2 * i + 1], f[2 * i]
    return True


@njit(**_JIT)
def _noslip(sc, f, A, base, vt, b, z, k, nc):
    """compliant_law.noslip on the flat frame forces f."""
    for _ in range(int(sc[S_NOSLIP])):
        for i in range(nc):
            t = 2 * i + 1
            rest = base[t] - A[t, t] * f[t]
            for j in range(2 * nc):
                rest += A[t, j] * f[j]
            lim = sc[S_MU] * (z[k * i] + z[k * i + 1])
            f[t] = min(max((-b[i] * vt[i] - rest) / A[t, t], -lim), lim)


@njit(**_JIT)
def advance(x, v, tbuf, qfrc, on, n, geo, sc, warm, forces):
    """``n`` physics steps of CompliantPlant._one in place; returns (code, steps taken)."""
    nv = x.size
    dt = sc[S_DT]
    a, k1, k2, k3, k4 = np.empty(nv), np.empty(nv), np.empty(nv), np.empty(nv), np.empty(nv)
    scratch = np.zeros((2, 2))
    for s in range(n):
        if sc[S_EULER] > 0:
            if not accel(x, v, qfrc, on, geo, sc, warm, a, forces):
                return NO_LCP, s
            for i in range(nv):
                v[i] = v[i] + dt * a[i]
            for i in range(nv):
                x[i] = x[i] + dt * v[i]
        else:
            fine = int(sc[S_FINE])
            h = dt / fine
            for _ in range(fine):
                ok = accel(x, v, qfrc, on, geo, sc, warm, k1, scratch)
                v2 = v + 0.5 * h * k1
                ok = ok and accel(x + 0.5 * h * v, v2, qfrc, on, geo, sc, warm, k2, scratch)
                v3 = v + 0.5 * h * k2
                ok = ok and accel(x + 0.5 * h * v2, v3, qfrc, on, geo, sc, warm, k3, scratch)
                v4 = v + h * k3
                ok = ok and accel(x + h * v3, v4, qfrc, on, geo, sc, warm, k4, forces)
                if not ok:
                    return NO_LCP, s
                xn = x + h / 6.0 * (v + 2 * v2 + 2 * v3 + v4)
                vn = v + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
                x[:], v[:] = xn, vn
        tbuf[0] += dt
        for i in range(nv):
            if not (np.isfinite(x[i]) and np.isfinite(v[i])):
                return NOT_FINITE, s + 1
    return OK, n
