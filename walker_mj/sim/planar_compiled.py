"""The robot-generic HZD law and plant compiled with numba: one function for the ideal engine's right-hand side.

:meth:`walker_mj.gait.planar_hzd.PlanarHZD.closed_loop` (feedback linearisation, ddy = -kp y - kd dy)
on :class:`~walker_mj.model.planar.PlanarModel`'s closed form (point feet), written as loops on
flat float arrays so that numba compiles it for any n = 2 N + 1:

    phi = W q,  D = W^T (P cos(phi_k - phi_l)) W + D_rot,  H = W^T (P sin(phi_k - phi_l) w^2 - g p sin phi),
    y = q[1:] - b(s),  J = H0 - b'(s) c / dtheta,  u = (J D^-1 B)^-1 (v + J D^-1 H + b''(s) ds^2).

The same equations as the reference, so the two agree to rounding (tests/test_planar_fast.py).  numba
is the optional extra ``walker_mj[fast]``: :func:`available` says whether this path can run.
"""

from __future__ import annotations

import math

import numpy as np

from walker_mj.gait.bezier import bezier_derivative_coefficients

try:  # numba is optional (walker_mj[fast])
    from numba import njit
except ImportError:  # pragma: no cover - exercised where numba is missing
    njit = None


def available() -> bool:
    """Whether numba is importable (the compiled law can run)."""
    return njit is not None


def _bernstein_sum(coef: np.ndarray, s: float, out: np.ndarray) -> None:
    """out[i] = sum_k coef[i, k] C(M, k) s^k (1 - s)^(M - k), M = coef.shape[1] - 1."""
    M = coef.shape[1] - 1
    for i in range(coef.shape[0]):
        out[i] = 0.0
    binom = 1.0
    for k in range(M + 1):
        basis = binom * s**k * (1.0 - s) ** (M - k)
        for i in range(coef.shape[0]):
            out[i] += coef[i, k] * basis
        binom = binom * (M - k) / (k + 1)


def _io_map(q, dq, W, P, p, Drot, g, c, theta_plus, dtheta, a0, a1, a2, y, dy, LgLf, u0, DiB, DiH):
    """PlanarHZD.io_map into the arrays y, dy, LgLf, u0, DiB, DiH."""
    n = q.size
    ph, w = W @ q, W @ dq
    Pc = np.empty((n, n))
    sw = np.zeros(n)
    for k in range(n):
        for l in range(n):
            d = ph[k] - ph[l]
            Pc[k, l] = P[k, l] * math.cos(d)
            sw[k] += P[k, l] * math.sin(d) * w[l] * w[l]
        sw[k] -= g * p[k] * math.sin(ph[k])
    Dinv = np.linalg.inv(W.T @ Pc @ W + Drot)
    DiB[:, :] = Dinv[:, 1:]
    DiH[:] = Dinv @ (W.T @ sw)
    b, db, ddb = np.empty(n - 1), np.empty(n - 1), np.empty(n - 1)
    s = (np.dot(c, q) - theta_plus) / dtheta
    ds = np.dot(c, dq) / dtheta
    _bernstein_sum(a0, s, b)
    _bernstein_sum(a1, s, db)
    _bernstein_sum(a2, s, ddb)
    J = np.empty((n - 1, n))
    for i in range(n - 1):
        y[i] = q[i + 1] - b[i]
        dy[i] = dq[i + 1] - db[i] * ds
        for j in range(n):
            J[i, j] = (1.0 if j == i + 1 else 0.0) - db[i] * c[j] / dtheta
    LgLf[:, :] = J @ DiB
    u0[:] = np.linalg.solve(LgLf, J @ DiH + ddb * ds * ds)


def _closed_loop(q, dq, W, P, p, Drot, g, c, theta_plus, dtheta, a0, a1, a2, kp, kd, u, ddq):
    """Feedback-linearising u (on q[1:]) into ``u`` and the resulting ddq into ``ddq``."""
    n = q.size
    y, dy, u0, DiH = np.empty(n - 1), np.empty(n - 1), np.empty(n - 1), np.empty(n)
    LgLf, DiB = np.empty((n - 1, n - 1)), np.empty((n, n - 1))
    _io_map(q, dq, W, P, p, Drot, g, c, theta_plus, dtheta, a0, a1, a2, y, dy, LgLf, u0, DiB, DiH)
    u[:] = u0 + np.linalg.solve(LgLf, -kp * y - kd * dy)
    ddq[:] = DiB @ u - DiH


if njit is not None:
    _bernstein_sum = njit(cache=True, nogil=True)(_bernstein_sum)
    _io_map = njit(cache=True, nogil=True)(_io_map)
    _closed_loop = njit(cache=True, nogil=True)(_closed_loop)


class CompiledHZD:
    """The compiled law of one :class:`~walker_mj.gait.planar_hzd.PlanarHZD`: its :meth:`closed_loop` and
    :meth:`io_map` with the same signatures and results (to rounding)."""

    def __init__(self, hzd) -> None:
        if njit is None:
            raise RuntimeError("numba is not installed; install walker_mj[fast]")
        m = hzd.model
        if m.rho:
            raise ValueError("hzd: the compiled law needs point feet")
        alpha = np.ascontiguousarray(hzd.alpha, dtype=float)
        d1 = bezier_derivative_coefficients(alpha)
        d2 = bezier_derivative_coefficients(d1) if d1.shape[1] > 1 else np.zeros((alpha.shape[0], 1))
        self._args = (np.ascontiguousarray(m.W), np.ascontiguousarray(m._P), np.ascontiguousarray(m._p),
                      np.ascontiguousarray(m._Drot), float(m.g), np.ascontiguousarray(hzd.c, dtype=float),
                      float(hzd.theta_plus), float(hzd.dtheta), alpha, np.ascontiguousarray(d1),
                      np.ascontiguousarray(d2))
        self.n = m.n

    def closed_loop(self, q: np.ndarray, dq: np.ndarray, kp: float, kd: float) -> tuple[np.ndarray, np.ndarray]:
        """(u, ddq) of feedback linearisation at gains (kp, kd)."""
        u, ddq = np.empty(self.n - 1), np.empty(self.n)
        _closed_loop(np.ascontiguousarray(q, dtype=float), np.ascontiguousarray(dq, dtype=float), *self._args,
                     float(kp), float(kd), u, ddq)
        return u, ddq

    def io_map(self, q: np.ndarray, dq: np.ndarray) -> dict[str, np.ndarray]:
        """{"y", "dy", "LgLf", "u0", "DiB", "DiH"} as :meth:`PlanarHZD.io_map`."""
        k = self.n - 1
        out = {"y": np.empty(k), "dy": np.empty(k), "LgLf": np.empty((k, k)), "u0": np.empty(k),
               "DiB": np.empty((self.n, k)), "DiH": np.empty(self.n)}
        _io_map(np.ascontiguousarray(q, dtype=float), np.ascontiguousarray(dq, dtype=float), *self._args,
                *out.values())
        return out
