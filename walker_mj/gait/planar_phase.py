"""The phase variable of a robot-generic HZD gait: the absolute angle of the line from the stance foot to the hip.

For legs of N links (point feet) the hip, seen from the stance foot, is ``v = sum_j L_j e(psi_j)`` rotated by
q[0], with ``e(a) = (-sin a, cos a)``, L_j the stance leg's link lengths from the foot up (L_0 the shin) and
``psi_j = q[1] + .. + q[j]`` the links' angles relative to the shin (psi_0 = 0).  So the line's angle is

    theta(q) = q[0] + g(q[1 .. N-1]),   g = atan(X / Y),   X = sum_j L_j sin psi_j,   Y = sum_j L_j cos psi_j,

exact for any leg of 1-3 (or more) links of any lengths, and affine in q[0]: on the constraint surface
(q[1:] = b(s) given) ``q[0] = theta - g(b)`` in closed form.  g = 0 for one link, ``q[1] / 2`` for two
equal links (the linear phase the RABBIT gaits were designed with, kept linear there so that their files
reproduce bit for bit).  Y > 0 (the hip above the foot in the shin's frame: every knee bent less than about
90 degrees) keeps atan on its principal branch; every formula is complex-analytic, so the complex-step
derivatives of gait design go through it.  The first and second time derivatives follow from
``g' = (Y X' - X Y') / r2`` and ``g'' = (Y X'' - X Y'') / r2 - 2 (Y X' - X Y') (X X' + Y Y') / r2^2``,
``r2 = X^2 + Y^2``.

Arc feet (radius rho, :mod:`walker_mj.model.planar`): the line runs from the stance arc's centre to the hip.  The
centre is fixed on the shin's axis, L_0 - rho from the knee (or the hip, for one link), so the same formula holds
with L_0 replaced by the pivot length L_0 - rho (:func:`pivot_lengths`): still exact and affine in q[0], and for one
link theta = q[0], the closed form's q1 (the leg's axis runs through the arc's centre).  The centre rolls
forward by rho per radian of the shin (x_c = -rho q[0]), and the hip, at ``x_c - R sin theta`` with
``R = sqrt(X^2 + Y^2)``, advances while theta decreases: a gait whose theta falls monotonically along the step
(the design's ``kappa1`` of one sign) has its hip moving forward, as for point feet.
"""

from __future__ import annotations

import numpy as np


def pivot_lengths(model) -> tuple[float, ...]:
    """The stance leg's pivot lengths from the foot up: the shin's from its arc's centre (L_0 - rho; L_0 for a
    point foot), then the other links' lengths."""
    leg = model.robot.leg
    return (float(leg[-1].length) - model.rho,) + tuple(float(link.length) for link in reversed(leg[:-1]))


def leg_lengths(model) -> tuple[float, ...] | None:
    """The stance leg's pivot lengths (:func:`pivot_lengths`) when the hip line's angle is nonlinear in q, else
    None (one link, or two equal pivot lengths: theta is then the linear ``c q`` of :func:`linear_row`)."""
    L = pivot_lengths(model)
    if len(L) == 1 or (len(L) == 2 and abs(L[0] - L[1]) <= 1e-12):
        return None
    return L


def linear_row(model) -> np.ndarray:
    """Row c of the phase's linear part: q[0] + q[1] / 2 for two equal pivot lengths (the mean of the shin's and
    thigh's absolute angles), q[0] otherwise."""
    t, leg = model.tree, model.robot.leg
    if leg_lengths(model) is None and len(leg) == 2:
        return 0.5 * (model.W[t.stance[1]] + model.W[t.stance[0]])
    return np.eye(model.n)[0]


def _sums(L: np.ndarray, psi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """X, Y of the hip in the shin's frame, (...)."""
    return np.einsum("j,...j->...", L, np.sin(psi)), np.einsum("j,...j->...", L, np.cos(psi))


def _angles(q_rel: np.ndarray) -> np.ndarray:
    """psi_j = q[1] + .. + q[j] (psi_0 = 0) from the stance leg's relative coordinates q[1 .. N-1], (..., N)."""
    zero = np.zeros(q_rel.shape[:-1] + (1,), dtype=q_rel.dtype)
    return np.concatenate([zero, np.cumsum(q_rel, axis=-1)], axis=-1)


def angle(L: tuple[float, ...], q_rel: np.ndarray) -> np.ndarray:
    """g(q[1 .. N-1]): the hip line's angle relative to the shin [rad], (...)."""
    X, Y = _sums(np.asarray(L), _angles(np.asarray(q_rel)))
    return np.arctan(X / Y)


def gradient(L: tuple[float, ...], q_rel: np.ndarray) -> np.ndarray:
    """dg / d q[1 .. N-1], (..., N - 1)."""
    L = np.asarray(L)
    psi = _angles(np.asarray(q_rel))
    X, Y = _sums(L, psi)
    d_psi = L * (Y[..., None] * np.cos(psi) + X[..., None] * np.sin(psi)) / (X * X + Y * Y)[..., None]
    return np.flip(np.cumsum(np.flip(d_psi[..., 1:], -1), -1), -1)  # psi_j depends on q_i for i <= j


def along(
    L: tuple[float, ...], q_rel: np.ndarray, d_rel: np.ndarray, dd_rel: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """(g', g'') along a curve q_rel(t) with rates d_rel and accelerations dd_rel (None: zero), each (...)."""
    L = np.asarray(L)
    psi, dpsi = _angles(np.asarray(q_rel)), _angles(np.asarray(d_rel))
    ddpsi = 0.0 * dpsi if dd_rel is None else _angles(np.asarray(dd_rel))
    X, Y = _sums(L, psi)
    c, s = np.cos(psi), np.sin(psi)
    dX = np.einsum("j,...j->...", L, c * dpsi)
    dY = -np.einsum("j,...j->...", L, s * dpsi)
    ddX = np.einsum("j,...j->...", L, c * ddpsi - s * dpsi**2)
    ddY = -np.einsum("j,...j->...", L, s * ddpsi + c * dpsi**2)
    r2 = X * X + Y * Y
    cross = Y * dX - X * dY
    return cross / r2, (Y * ddX - X * ddY) / r2 - 2.0 * cross * (X * dX + Y * dY) / r2**2
