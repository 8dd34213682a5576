"""The single-support closed form on plain floats: one source for the hot loops.

:class:`~walker_mj.control.hzd_fast.FastHZD` (the law), :class:`~walker_mj.sim.scalar_plant.ScalarPlant`
(the plant) and the compiled kernel (:mod:`walker_mj.sim.kernel`, which compiles these same
functions with numba) all evaluate D and H through :func:`mass_bias`, invert D through
:func:`cofactors`, and bend the outputs through :func:`correction_terms`.  The equations
are :class:`~walker_mj.model.three_link.ThreeLinkModel`'s, in the seed's coordinates (q1
absolute stance angle, q2 swing and q3 torso relative to the stance leg).  With absolute
angles phi = (q1, q1+q2, q1+q3) and rates w = (d1, d1+d2, d1+d3):

* D = W^T (P_kl cos(phi_k - phi_l)) W and H = W^T (sum_l P_kl sin(phi_k - phi_l) w_l^2
  - g p_k sin phi_k);
* for arc feet of radius rho, with v = (rho p_k cos phi_k): D gains e1 (W^T v)^T + (W^T v) e1^T
  + m rho^2 e1 e1^T and H's first row -rho sum_k p_k sin(phi_k) w_k^2 (the rolling offset).

Arguments are floats: P_kl [kg m^2], g p_k [N m], rho p_k [kg m^2], m rho^2 [kg m^2].
The functions call no other Python function, so that numba can compile them as they are.
"""

from __future__ import annotations

import math


def closed_form_constants(model) -> tuple[float, ...]:
    """(P00, P11, P22, P01, P02, P12, g p0, g p1, g p2, rho p0, rho p1, rho p2, m rho^2) of a
    :class:`~walker_mj.model.three_link.ThreeLinkModel`: the constant arguments of :func:`mass_bias`."""
    P, p = model._P, [float(x) for x in model._p1]
    g, rho = float(model.params.g), float(model.rho)
    return (
        float(P[0, 0]),
        float(P[1, 1]),
        float(P[2, 2]),
        float(P[0, 1]),
        float(P[0, 2]),
        float(P[1, 2]),
        g * p[0],
        g * p[1],
        g * p[2],
        rho * p[0],
        rho * p[1],
        rho * p[2],
        float(model.m_total) * rho**2,
    )


def mass_bias(q1, q2, q3, d1, d2, d3, P00, P11, P22, P01, P02, P12, gp0, gp1, gp2, pr0, pr1, pr2, mrho2):
    """(D00, D01, D02, D11, D12, D22, H0, H1, H2): D [kg m^2] and H = C dq + G [N m] at (q [rad], dq [rad/s])."""
    p0, p1, p2 = q1, q1 + q2, q1 + q3
    w0s, w1s, w2s = d1 * d1, (d1 + d2) * (d1 + d2), (d1 + d3) * (d1 + d3)
    s01, s02, s12 = math.sin(p0 - p1), math.sin(p0 - p2), math.sin(p1 - p2)
    X01, X02, X12 = P01 * math.cos(p0 - p1), P02 * math.cos(p0 - p2), P12 * math.cos(p1 - p2)
    sp0, sp1, sp2 = math.sin(p0), math.sin(p1), math.sin(p2)
    h0 = P01 * s01 * w1s + P02 * s02 * w2s - gp0 * sp0
    h1 = -P01 * s01 * w0s + P12 * s12 * w2s - gp1 * sp1
    h2 = -P02 * s02 * w0s - P12 * s12 * w1s - gp2 * sp2
    D00 = P00 + P11 + P22 + 2.0 * (X01 + X02 + X12)
    D01 = X01 + P11 + X12
    D02 = X02 + X12 + P22
    H0 = h0 + h1 + h2
    if mrho2 != 0.0:
        v0, v1, v2 = pr0 * math.cos(p0), pr1 * math.cos(p1), pr2 * math.cos(p2)
        D00 += 2.0 * (v0 + v1 + v2) + mrho2
        D01 += v1
        D02 += v2
        H0 -= pr0 * sp0 * w0s + pr1 * sp1 * w1s + pr2 * sp2 * w2s
    return D00, D01, D02, P11, X12, P22, H0, h1, h2


def cofactors(D00, D01, D02, D11, D12, D22):
    """(A00, A01, A02, A11, A12, A22, 1/det): the adjugate of the symmetric 3x3 D and its inverse determinant."""
    A00 = D11 * D22 - D12 * D12
    A01 = D02 * D12 - D01 * D22
    A02 = D01 * D12 - D02 * D11
    A11 = D00 * D22 - D02 * D02
    A12 = D01 * D02 - D00 * D12
    A22 = D00 * D11 - D01 * D01
    return A00, A01, A02, A11, A12, A22, 1.0 / (D00 * A00 + D01 * A01 + D02 * A02)


def correction_terms(s, s0, invL, e0, e1, w0, w1):
    """What the impact-aware correction adds to (b2, b3, db2/ds, db3/ds, d2b2/ds2, d2b3/ds2) at phase s.

    A cubic Hermite from the post-impact error (e, slope w / L at s0) to zero with zero slope at
    s0 + L; before s0 its linear continuation; past s0 + L nothing.
    """
    x = (s - s0) * invL
    if x <= 0.0:
        return e0 + w0 * x, e1 + w1 * x, w0 * invL, w1 * invL, 0.0, 0.0
    if x >= 1.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    x2 = x * x
    h00, h10 = 2.0 * x2 * x - 3.0 * x2 + 1.0, x2 * x - 2.0 * x2 + x
    d00, d10 = (6.0 * x2 - 6.0 * x) * invL, (3.0 * x2 - 4.0 * x + 1.0) * invL
    i2 = invL * invL
    e00, e10 = (12.0 * x - 6.0) * i2, (6.0 * x - 4.0) * i2
    return (
        e0 * h00 + w0 * h10,
        e1 * h00 + w1 * h10,
        e0 * d00 + w0 * d10,
        e1 * d00 + w1 * d10,
        e0 * e00 + w0 * e10,
        e1 * e00 + w1 * e10,
    )


def stance_force(q1, q2, q3, d1, d2, d3, a1, a2, a3, p0, p1, p2, weight, mrho):
    """(Fx, Fy) [N]: the ground force the stance foot needs at (q, dq) with accelerations ddq [rad/s^2].

    F = sum_k p_k (de(phi_k) ddphi_k - e(phi_k) w_k^2) + m g e_y - m rho ddq1 e_x, with
    e(phi) = (-sin phi, cos phi), p_k [kg m], weight = m g [N], mrho = m rho [kg m] (the
    rolling offset's acceleration (-rho ddq1, 0)).
    """
    fx, fy = 0.0, weight
    for pk, ph, w, a in ((p0, q1, d1, a1), (p1, q1 + q2, d1 + d2, a1 + a2), (p2, q1 + q3, d1 + d3, a1 + a3)):
        c, s = math.cos(ph), math.sin(ph)
        fx += pk * (-c * a + s * w * w)
        fy += pk * (-s * a - c * w * w)
    return fx - mrho * a1, fy


def foot_height(q1, q2, rc):
    """Height of the swing foot's lowest point above the floor [m]; rc = r - rho [m]."""
    return rc * (math.cos(q1) - math.cos(q1 + q2))


def foot_height_rate(q1, q2, d1, d2, rc):
    """Time derivative of :func:`foot_height` [m/s]."""
    return rc * (-math.sin(q1) * d1 + math.sin(q1 + q2) * (d1 + d2))


def foot_ahead(q1, q2, rc, rho):
    """Horizontal swing-foot position in the stance frame [m] (``ThreeLinkModel.swing_foot(q)[0]``)."""
    return rc * (math.sin(q1 + q2) - math.sin(q1)) - rho * q1


def foot_ahead_rate(q1, q2, d1, d2, rc, rho):
    """Time derivative of :func:`foot_ahead` [m/s]."""
    return rc * (math.cos(q1 + q2) * (d1 + d2) - math.cos(q1) * d1) - rho * d1


ARMS_CLEAR, ARMS_AT_FLOOR, ARMS_UNDER_FLOOR = 0, 1, 2


def arming_verdict(height, height_rate, tol):
    """What it means that the swing foot's guard arms with the foot ``height`` [m] above the floor,
    moving at ``height_rate`` [m/s]: :data:`ARMS_CLEAR` (above, or rising out of the top ``tol`` [m]
    of the floor: the touchdown is still to come), :data:`ARMS_AT_FLOOR` (within ``tol`` under the
    surface and moving down: the touchdown is now) or :data:`ARMS_UNDER_FLOOR` (more than ``tol``
    under the floor: the foot went through the ground before the guard armed, a ground strike)."""
    if height < -tol:
        return ARMS_UNDER_FLOOR
    if height <= 0.0 and height_rate < 0.0:
        return ARMS_AT_FLOOR
    return ARMS_CLEAR


def hip_height(q1, rc, rho):
    """Hip height above the floor [m]."""
    return rho + rc * math.cos(q1)
