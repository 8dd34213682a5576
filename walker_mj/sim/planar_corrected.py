"""The robot-generic HZD law with the impact-aware correction armed, compiled with numba for any n.

The correction (:mod:`walker_mj.control.correction`) shifts the virtual constraints to b_c(s) = b(s) + p(s), so the
corrected outputs y_c = y - p(s) have, with s' = ds/dt, r = d theta/dq and k = dq^T theta'' dq,

    dy_c = dy - p' s',   ddy_c = ddy - p'' s'^2 - p' (r ddq + k) / dtheta,

and with ddq = D^-1 B u - D^-1 H (:func:`walker_mj.sim.planar_compiled._io_map`, whose LgLf u0 = J D^-1 H +
b'' s'^2 + b' k / dtheta) the law ddy_c = -kp y_c - kd dy_c is

    (LgLf - p' (r D^-1 B) / dtheta) u = LgLf u0 - p' (r D^-1 H) / dtheta + p'' s'^2 + p' k / dtheta - kp y_c - kd dy_c.

:func:`corrected_io_map` is that output map and :func:`corrected_closed_loop` that law on the unpacked arrays of
:attr:`CompiledHZD.law <walker_mj.sim.planar_compiled.CompiledHZD.law>` and a correction packed by
:meth:`~walker_mj.control.correction.Correction.packed`.  The Python controller, the compiled MuJoCo ticks and the
MJWarp batch law run the one flat law instead (:func:`walker_mj.sim.planar_compiled.law_at`, the correction armed in
its arrays); this module is kept for the compliant plant's ticks (:mod:`walker_mj.sim.compliant_kernel`) until they
call that law too, and goes then.  Written as loops on flat arrays (numba: ``walker_mj[fast]``).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numpy as np

from walker_mj.control.correction import hermite_basis
from walker_mj.sim import planar_compiled


def corrected_io_map(q, dq, law, corr, y, dy, LgLf, u0, DiB, DiH):
    """:func:`~walker_mj.sim.planar_compiled._io_map` of the corrected outputs y_c = y - p(s) into the arrays (y_c,
    dy_c, their LgLf, the u0 giving ddy_c = 0, D^-1 B, D^-1 H); past s_c the plain map itself, bit for bit.

    ``law``: :attr:`CompiledHZD.law <walker_mj.sim.planar_compiled.CompiledHZD.law>`'s arrays; ``corr``: [s0, 1/L,
    e (n - 1), v L (n - 1)] (:meth:`~walker_mj.control.correction.Correction.packed`)."""
    W, P, p, Drot, g, c, L, tp, dth, a0, a1, a2 = law
    n = q.size
    k = n - 1
    planar_compiled._io_map(q, dq, W, P, p, Drot, g, c, L, tp, dth, a0, a1, a2, y, dy, LgLf, u0, DiB, DiH)
    row = np.empty(n)
    th, rate, curv = planar_compiled._phase(q, dq, c, L, row)
    s, ds = (th - tp) / dth, rate / dth
    if (s - corr[0]) * corr[1] >= 1.0:  # past s_c the correction is zero: the plain map
        return
    h00, h10, d00, d10, e00, e10 = hermite_basis(s, corr[0], corr[1])
    rH = 0.0
    for j in range(n):
        rH += row[j] * DiH[j]
    rB = np.zeros(k)
    for j in range(k):
        for i in range(n):
            rB[j] += row[i] * DiB[i, j]
    R = np.empty((k, 1))
    for i in range(k):
        e, w = corr[2 + i], corr[2 + k + i]
        pc, dp, ddp = e * h00 + w * h10, e * d00 + w * d10, e * e00 + w * e10
        r = 0.0
        for j in range(k):
            r += LgLf[i, j] * u0[j]
        R[i, 0] = r - dp * rH / dth + ddp * ds * ds + dp * curv / dth
        for j in range(k):
            LgLf[i, j] -= dp * rB[j] / dth
        y[i] -= pc
        dy[i] -= dp * ds
    A = LgLf.copy()
    planar_compiled._solve_in_place(A, R)
    for i in range(k):
        u0[i] = R[i, 0]


def corrected_closed_loop(q, dq, law, corr, kp, kd, u, ddq):
    """The corrected feedback-linearising u (on q[1:]) into ``u`` and the ddq it yields into ``ddq`` (past s_c:
    the plain law's, :func:`~walker_mj.sim.planar_compiled._closed_loop`, bit for bit); arguments as
    :func:`corrected_io_map`'s."""
    W, P, p, Drot, g, c, L, tp, dth, a0, a1, a2 = law
    n = q.size
    k = n - 1
    if (planar_compiled.phase_at(q, c, L, tp, dth) - corr[0]) * corr[1] >= 1.0:
        planar_compiled._closed_loop(q, dq, W, P, p, Drot, g, c, L, tp, dth, a0, a1, a2, kp, kd, u, ddq)
        return
    y, dy, u0, DiH = np.empty(k), np.empty(k), np.empty(k), np.empty(n)
    LgLf, DiB = np.empty((k, k)), np.empty((n, k))
    corrected_io_map(q, dq, law, corr, y, dy, LgLf, u0, DiB, DiH)
    v = np.empty((k, 1))
    for i in range(k):
        v[i, 0] = -kp * y[i] - kd * dy[i]
    planar_compiled._solve_in_place(LgLf, v)
    for i in range(k):
        u[i] = u0[i] + v[i, 0]
    for i in range(n):
        acc = -DiH[i]
        for j in range(k):
            acc += DiB[i, j] * u[j]
        ddq[i] = acc


SOURCES = ("sim/planar_corrected.py", "sim/planar_compiled.py", "control/correction.py")
"""The files whose functions this module's compiled law holds (numba checks only each function's own file)."""


def cache_dir(root: Path | None = None) -> Path:
    """numba's cache folder for this module: named by a hash of :data:`SOURCES` (an edit of the plain law or of
    the Hermite weights must not leave a stale corrected law; ``root``: the package folder), under
    ``NUMBA_CACHE_DIR`` when set, else ``sim/__pycache__``."""
    root = Path(__file__).resolve().parents[1] if root is None else Path(root)
    digest = hashlib.sha256()
    for rel in SOURCES:
        digest.update((root / rel).read_bytes())
    base = Path(os.environ["NUMBA_CACHE_DIR"]) if os.environ.get("NUMBA_CACHE_DIR") else root / "sim" / "__pycache__"
    return base / f"walker_mj-corrected-{digest.hexdigest()[:16]}"


if planar_compiled.available():
    import numba  # numba is installed here (planar_compiled.available)

    _before = numba.config.CACHE_DIR
    numba.config.CACHE_DIR = str(cache_dir())  # read when the functions are decorated
    try:
        hermite_basis = planar_compiled._jit(hermite_basis, inline="always")
        corrected_io_map = planar_compiled._jit(corrected_io_map)
        corrected_closed_loop = planar_compiled._jit(corrected_closed_loop)
    finally:
        numba.config.CACHE_DIR = _before


def available() -> bool:
    """Whether the compiled corrected law can run (numba importable)."""
    return planar_compiled.available()
