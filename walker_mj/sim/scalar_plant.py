"""Scalar (pure-float) closed form of the single-support plant, for the ideal engine's hot loop.

The same equations as :class:`~walker_mj.model.three_link.ThreeLinkModel` (seed
coordinates: q1 absolute stance angle, q2 swing and q3 torso relative to the stance
leg), written on Python floats: on 3x3 problems numpy's per-call overhead is about
10x the arithmetic.  With absolute angles phi = (q1, q1+q2, q1+q3) and rates
w = (d1, d1+d2, d1+d3):

* D = W^T (P_kl cos(phi_k - phi_l)) W and H = W^T (sum_l P_kl sin(phi_k - phi_l) w_l^2
  - g p_k sin phi_k), solved by cofactors (D is symmetric positive definite);
* the stance-foot ground force F = sum_k p_k (de(phi_k) ddphi_k - e(phi_k) w_k^2)
  + m_tot g e_y with e(phi) = (-sin phi, cos phi), de = (-cos phi, -sin phi).

A test checks every function against the numpy model to rounding.
"""

from __future__ import annotations

import math

from walker_mj.model.three_link import ThreeLinkModel


class ScalarPlant:
    """Float-only forward dynamics, ground force and guard geometry of a :class:`ThreeLinkModel`.

    Args:
        model: The plant (its parameters are copied; the plant is immutable).
    """

    def __init__(self, model: ThreeLinkModel) -> None:
        P = model._P
        self.P01, self.P02, self.P12 = float(P[0, 1]), float(P[0, 2]), float(P[1, 2])
        self.P00, self.P11, self.P22 = float(P[0, 0]), float(P[1, 1]), float(P[2, 2])
        g = float(model.params.g)
        self.p = tuple(float(x) for x in model._p1)
        self.gp = tuple(g * x for x in self.p)
        self.weight = float(model.m_total) * g
        self.r = float(model.params.r)
        # arc feet (rho > 0): the rolling offset o(q1) = (-rho q1, rho) of every point adds
        # rho (e1 w^T + w e1^T) + m_tot rho^2 e1 e1^T to D and -rho sum_k p_k sin(phi_k) w_k^2
        # to H's first row (model/three_link.py); the legs' own coefficients use r - rho
        self.rho = float(model.rho)
        self.rc = self.r - self.rho
        self.prho = tuple(self.rho * x for x in self.p)
        self.mrho = float(model.m_total) * self.rho

    def accel(self, q1: float, q2: float, q3: float, d1: float, d2: float, d3: float,
              u2: float, u3: float) -> tuple[float, float, float]:
        """ddq = D^-1 (B u - H) [rad/s^2] for hip torques (u2, u3) [N m]."""
        cos, sin = math.cos, math.sin
        p0, p1, p2 = q1, q1 + q2, q1 + q3
        w0, w1, w2 = d1, d1 + d2, d1 + d3
        s01, s02, s12 = sin(p0 - p1), sin(p0 - p2), sin(p1 - p2)
        X01, X02, X12 = self.P01 * cos(p0 - p1), self.P02 * cos(p0 - p2), self.P12 * cos(p1 - p2)
        P01, P02, P12 = self.P01, self.P02, self.P12
        gp0, gp1, gp2 = self.gp
        w0s, w1s, w2s = w0 * w0, w1 * w1, w2 * w2
        h0 = P01 * s01 * w1s + P02 * s02 * w2s - gp0 * sin(p0)
        h1 = -P01 * s01 * w0s + P12 * s12 * w2s - gp1 * sin(p1)
        h2 = -P02 * s02 * w0s - P12 * s12 * w1s - gp2 * sin(p2)
        D11, D22 = self.P11, self.P22
        D00 = self.P00 + D11 + D22 + 2.0 * (X01 + X02 + X12)
        D01 = X01 + D11 + X12
        D02 = X02 + X12 + D22
        D12 = X12
        b0, b1, b2 = -(h0 + h1 + h2), u2 - h1, u3 - h2
        if self.rho:
            pr0, pr1, pr2 = self.prho
            v0, v1, v2 = pr0 * cos(p0), pr1 * cos(p1), pr2 * cos(p2)
            D00 += 2.0 * (v0 + v1 + v2) + self.mrho * self.rho
            D01 += v1
            D02 += v2
            b0 += pr0 * sin(p0) * w0s + pr1 * sin(p1) * w1s + pr2 * sin(p2) * w2s
        A00 = D11 * D22 - D12 * D12
        A01 = D02 * D12 - D01 * D22
        A02 = D01 * D12 - D02 * D11
        A11 = D00 * D22 - D02 * D02
        A12 = D01 * D02 - D00 * D12
        A22 = D00 * D11 - D01 * D01
        inv = 1.0 / (D00 * A00 + D01 * A01 + D02 * A02)
        return ((A00 * b0 + A01 * b1 + A02 * b2) * inv, (A01 * b0 + A11 * b1 + A12 * b2) * inv,
                (A02 * b0 + A12 * b1 + A22 * b2) * inv)

    def stance_force(self, q1: float, q2: float, q3: float, d1: float, d2: float, d3: float,
                     a1: float, a2: float, a3: float) -> tuple[float, float]:
        """Ground force (Fx, Fy) [N] the pinned stance foot needs at state (q, dq) and accelerations ddq."""
        cos, sin = math.cos, math.sin
        p = self.p
        fx = 0.0
        fy = self.weight
        for pk, ph, w, a in ((p[0], q1, d1, a1), (p[1], q1 + q2, d1 + d2, a1 + a2), (p[2], q1 + q3, d1 + d3, a1 + a3)):
            c, s = cos(ph), sin(ph)
            ww = w * w
            fx += pk * (-c * a + s * ww)
            fy += pk * (-s * a - c * ww)
        return fx - self.mrho * a1, fy  # the rolling offset's acceleration (-rho ddq1, 0)

    def foot_height(self, q1: float, q2: float) -> float:
        """Height of the swing foot's lowest point above the floor [m]."""
        return self.rc * (math.cos(q1) - math.cos(q1 + q2))

    def foot_height_rate(self, q1: float, q2: float, d1: float, d2: float) -> float:
        """Time derivative of :meth:`foot_height` [m/s]."""
        return self.rc * (-math.sin(q1) * d1 + math.sin(q1 + q2) * (d1 + d2))

    def foot_ahead(self, q1: float, q2: float) -> float:
        """Horizontal swing-foot position in the stance frame [m] (``model.swing_foot(q)[0]``)."""
        return self.rc * (math.sin(q1 + q2) - math.sin(q1)) - self.rho * q1

    def hip_height(self, q1: float) -> float:
        """Hip height above the floor [m]."""
        return self.rho + self.rc * math.cos(q1)
