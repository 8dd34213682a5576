"""Scalar (pure-Python) evaluation of :meth:`HZDController.torque` for hot loops."""

from __future__ import annotations

import math

from walker_mj.control.hzd import HZDController


class FastHZD:
    """The law of an :class:`HZDController` in pure floats (about 5x faster than numpy on 3x3).

    Same analytic model, gains, motor limit and impact-aware correction: it reads
    the controller's correction at every call, so the engine's
    ``controller.on_impact`` arms both paths, and it updates the controller's
    saturation statistics.  A test checks it against :meth:`HZDController.torque`.
    Calling the object is the same as :meth:`torque` (it is the controller's
    :meth:`~walker_mj.control.base.Controller.scalar` law).
    """

    def __init__(self, controller: HZDController) -> None:
        model, vc = controller.model, controller.vc
        self.controller = controller
        self.P = [[float(x) for x in row] for row in model._P]
        self.gp = [float(model.params.g * x) for x in model._p1]
        # arc feet: the rolling terms of ThreeLinkModel.D and .H (zero for a point foot)
        self.rho = float(getattr(model, "rho", 0.0))
        self.prho = [self.rho * float(x) for x in model._p1]
        self.mrho2 = float(model.m_total) * self.rho**2
        c0, c1, c2 = vc._poly
        self.c0 = [[float(x) for x in row[::-1]] for row in c0]  # highest power first (Horner)
        self.c1 = [[float(x) for x in row[::-1]] for row in c1]
        self.c2 = [[float(x) for x in row[::-1]] for row in c2]
        self.q1p = vc.q1_plus
        self.inv_dth = 1.0 / vc.dtheta
        self.kp, self.kd = controller.kp, controller.kd
        self.limit = controller.torque_limit
        self._corr_src = None
        self._corr = None

    def phase(self, q1: float) -> float:
        """Gait phase s(q1)."""
        return (q1 - self.q1p) * self.inv_dth

    def _constraint(self, s: float) -> tuple[float, float, float, float, float, float]:
        """b, db/ds, d2b/ds2 of both outputs at phase s, corrected when armed."""
        b = []
        for coeffs in (self.c0, self.c1, self.c2):
            for row in coeffs:
                acc = 0.0
                for c in row:
                    acc = acc * s + c
                b.append(acc)
        b0, b1, db0, db1, ddb0, ddb1 = b
        corr = self.controller.correction
        if corr is not None:
            if corr is not self._corr_src:
                self._corr_src, self._corr = corr, corr.scalar_terms()
            s0, invL, e0, e1, w0, w1 = self._corr
            x = (s - s0) * invL
            if x <= 0.0:
                # linear continuation before s0: p = e + v (s - s0), with v = w / L
                b0 += e0 + w0 * x
                b1 += e1 + w1 * x
                db0 += w0 * invL
                db1 += w1 * invL
            elif x < 1.0:
                x2 = x * x
                h00, h10 = 2.0 * x2 * x - 3.0 * x2 + 1.0, x2 * x - 2.0 * x2 + x
                d00, d10 = (6.0 * x2 - 6.0 * x) * invL, (3.0 * x2 - 4.0 * x + 1.0) * invL
                i2 = invL * invL
                dd00, dd10 = (12.0 * x - 6.0) * i2, (6.0 * x - 4.0) * i2
                b0 += e0 * h00 + w0 * h10
                b1 += e1 * h00 + w1 * h10
                db0 += e0 * d00 + w0 * d10
                db1 += e1 * d00 + w1 * d10
                ddb0 += e0 * dd00 + w0 * dd10
                ddb1 += e1 * dd00 + w1 * dd10
        return b0, b1, db0, db1, ddb0, ddb1

    def torque(self, q1: float, q2: float, q3: float, d1: float, d2: float, d3: float) -> tuple[float, float]:
        """u = (u2, u3) [N m] (seed basis) at seed state (q [rad], dq [rad/s])."""
        cos, sin = math.cos, math.sin
        b0, b1, db0, db1, ddb0, ddb1 = self._constraint((q1 - self.q1p) * self.inv_dth)
        k = self.inv_dth
        db0, db1 = db0 * k, db1 * k
        ddb0, ddb1 = ddb0 * k * k, ddb1 * k * k
        # absolute angles and rates
        p0, p1, p2 = q1, q1 + q2, q1 + q3
        w0, w1, w2 = d1, d1 + d2, d1 + d3
        P = self.P
        c01, c02, c12 = cos(p0 - p1), cos(p0 - p2), cos(p1 - p2)
        s01, s02, s12 = sin(p0 - p1), sin(p0 - p2), sin(p1 - p2)
        X00, X11, X22 = P[0][0], P[1][1], P[2][2]
        X01, X02, X12 = P[0][1] * c01, P[0][2] * c02, P[1][2] * c12
        # H in absolute angles: sum_l P_kl sin(p_k - p_l) w_l^2 - g p1_k sin p_k
        w0s, w1s, w2s = w0 * w0, w1 * w1, w2 * w2
        gp = self.gp
        h0 = P[0][1] * s01 * w1s + P[0][2] * s02 * w2s - gp[0] * sin(p0)
        h1 = -P[0][1] * s01 * w0s + P[1][2] * s12 * w2s - gp[1] * sin(p1)
        h2 = -P[0][2] * s02 * w0s - P[1][2] * s12 * w1s - gp[2] * sin(p2)
        # D = W^T X W, H = W^T h
        D00 = X00 + X11 + X22 + 2.0 * (X01 + X02 + X12)
        D01 = X01 + X11 + X12
        D02 = X02 + X12 + X22
        D11, D12, D22 = X11, X12, X22
        H0, H1, H2 = h0 + h1 + h2, h1, h2
        if self.rho:
            pr = self.prho
            v0, v1, v2 = pr[0] * cos(p0), pr[1] * cos(p1), pr[2] * cos(p2)
            D00 += 2.0 * (v0 + v1 + v2) + self.mrho2
            D01 += v1
            D02 += v2
            H0 -= pr[0] * sin(p0) * w0s + pr[1] * sin(p1) * w1s + pr[2] * sin(p2) * w2s
        # inverse of the symmetric D by cofactors
        A00 = D11 * D22 - D12 * D12
        A01 = D02 * D12 - D01 * D22
        A02 = D01 * D12 - D02 * D11
        A11 = D00 * D22 - D02 * D02
        A12 = D01 * D02 - D00 * D12
        A22 = D00 * D11 - D01 * D01
        det = D00 * A00 + D01 * A01 + D02 * A02
        inv = 1.0 / det
        # free acceleration -D^-1 H
        f0 = -(A00 * H0 + A01 * H1 + A02 * H2) * inv
        f1 = -(A01 * H0 + A11 * H1 + A12 * H2) * inv
        f2 = -(A02 * H0 + A12 * H1 + A22 * H2) * inv
        # D^-1 B: columns 1 and 2 of D^-1
        g01, g11, g21 = A01 * inv, A11 * inv, A12 * inv
        g02, g12, g22 = A02 * inv, A12 * inv, A22 * inv
        d1s = d1 * d1
        lf2h0 = -db0 * f0 + f1 - ddb0 * d1s
        lf2h1 = -db1 * f0 + f2 - ddb1 * d1s
        L00 = -db0 * g01 + g11
        L01 = -db0 * g02 + g12
        L10 = -db1 * g01 + g21
        L11 = -db1 * g02 + g22
        r0 = -self.kp * (q2 - b0) - self.kd * (d2 - db0 * d1) - lf2h0
        r1 = -self.kp * (q3 - b1) - self.kd * (d3 - db1 * d1) - lf2h1
        ldet = L00 * L11 - L01 * L10
        u2 = (L11 * r0 - L01 * r1) / ldet
        u3 = (L00 * r1 - L10 * r0) / ldet
        if not (math.isfinite(u2) and math.isfinite(u3)):
            # FloatingPointError: every engine turns it into a 'diverged' status
            raise FloatingPointError(f"non-finite torque at q=({q1}, {q2}, {q3}), dq=({d1}, {d2}, {d3})")
        if self.limit is not None:
            return self._saturate(u2, u3)
        return u2, u3

    def _saturate(self, u2: float, u3: float) -> tuple[float, float]:
        """Clip both motor torques to the limit (same rule and statistics as HZDController.saturate)."""
        lim = self.limit
        ts, tw = -(u2 + u3), u2
        demand = max(abs(ts), abs(tw))
        ctrl = self.controller
        if demand > ctrl.demand_peak:
            ctrl.demand_peak = demand
        if demand <= lim:
            return u2, u3
        ctrl.n_saturated += 1
        ts = -lim if ts < -lim else (lim if ts > lim else ts)
        tw = -lim if tw < -lim else (lim if tw > lim else tw)
        return tw, -(ts + tw)

    __call__ = torque
