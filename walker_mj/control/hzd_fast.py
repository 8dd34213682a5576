"""Scalar (pure-Python) evaluation of :meth:`HZDController.torque` for hot loops."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from walker_mj.model.scalar_form import closed_form_constants, cofactors, correction_terms, mass_bias

if TYPE_CHECKING:  # annotations only: hzd imports this module (HZDController.scalar)
    from walker_mj.control.hzd import HZDController


def hzd_torque(
    q1, q2, q3, d1, d2, d3, b0, b1, db0, db1, dd0, dd1, A00, A01, A02, A11, A12, A22, inv, H0, H1, H2, kp, kd
):
    """Seed-basis torques (u2, u3) [N m] of the feedback-linearising output law.

    Outputs y = (q2, q3) - b(q1) with b, db/dq1, d2b/dq1^2 = (b0, b1), (db0, db1), (dd0, dd1)
    [rad, rad/rad, rad/rad^2]; D^-1 as the adjugate and 1/det of the controller model's D
    (:func:`~walker_mj.model.scalar_form.cofactors`) and its H [N m]; u solves
    L_g L_f y u = -kp y - kd dy/dt - L_f^2 y.  The compiled kernel compiles this same function
    (so it calls no other Python function).
    """
    # free acceleration -D^-1 H
    f0 = -(A00 * H0 + A01 * H1 + A02 * H2) * inv
    f1 = -(A01 * H0 + A11 * H1 + A12 * H2) * inv
    f2 = -(A02 * H0 + A12 * H1 + A22 * H2) * inv
    d1s = d1 * d1
    lf0 = -db0 * f0 + f1 - dd0 * d1s
    lf1 = -db1 * f0 + f2 - dd1 * d1s
    # L_g L_f y = [-db 1 0; -db 0 1] D^-1 B, with D^-1 B the columns 1 and 2 of D^-1
    L00 = (-db0 * A01 + A11) * inv
    L01 = (-db0 * A02 + A12) * inv
    L10 = (-db1 * A01 + A12) * inv
    L11 = (-db1 * A02 + A22) * inv
    r0 = -kp * (q2 - b0) - kd * (d2 - db0 * d1) - lf0
    r1 = -kp * (q3 - b1) - kd * (d3 - db1 * d1) - lf1
    ldet = L00 * L11 - L01 * L10
    return (L11 * r0 - L01 * r1) / ldet, (L00 * r1 - L10 * r0) / ldet


def motor_clip(u2, u3, limit):
    """(u2, u3, demand): seed-basis torques [N m] with both motor torques (tau_stance = -(u2 + u3),
    tau_swing = u2) clipped to [-limit, limit], and the larger motor demand before clipping."""
    ts, tw = -(u2 + u3), u2
    demand = max(abs(ts), abs(tw))
    if demand <= limit:
        return u2, u3, demand
    ts = min(max(ts, -limit), limit)
    tw = min(max(tw, -limit), limit)
    return tw, -(ts + tw), demand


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
        self.consts = closed_form_constants(model)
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
        corr = self.controller.correction
        if corr is None:
            return b[0], b[1], b[2], b[3], b[4], b[5]
        if corr is not self._corr_src:
            self._corr_src, self._corr = corr, corr.scalar_terms()
        c = correction_terms(s, *self._corr)
        return b[0] + c[0], b[1] + c[1], b[2] + c[2], b[3] + c[3], b[4] + c[4], b[5] + c[5]

    def torque(self, q1: float, q2: float, q3: float, d1: float, d2: float, d3: float) -> tuple[float, float]:
        """u = (u2, u3) [N m] (seed basis) at seed state (q [rad], dq [rad/s])."""
        b0, b1, db0, db1, ddb0, ddb1 = self._constraint((q1 - self.q1p) * self.inv_dth)
        k = self.inv_dth
        D00, D01, D02, D11, D12, D22, H0, H1, H2 = mass_bias(q1, q2, q3, d1, d2, d3, *self.consts)
        u2, u3 = hzd_torque(
            q1,
            q2,
            q3,
            d1,
            d2,
            d3,
            b0,
            b1,
            db0 * k,
            db1 * k,
            ddb0 * k * k,
            ddb1 * k * k,
            *cofactors(D00, D01, D02, D11, D12, D22),
            H0,
            H1,
            H2,
            self.kp,
            self.kd,
        )
        if not (math.isfinite(u2) and math.isfinite(u3)):
            # FloatingPointError: every engine turns it into a 'diverged' status
            raise FloatingPointError(f"non-finite torque at q=({q1}, {q2}, {q3}), dq=({d1}, {d2}, {d3})")
        if self.limit is not None:
            return self._saturate(u2, u3)
        return u2, u3

    def _saturate(self, u2: float, u3: float) -> tuple[float, float]:
        """Clip both motor torques to the limit (same rule and statistics as HZDController.saturate)."""
        u2, u3, demand = motor_clip(u2, u3, self.limit)
        ctrl = self.controller
        if demand > ctrl.demand_peak:
            ctrl.demand_peak = demand
        if demand > self.limit:
            ctrl.n_saturated += 1
        return u2, u3

    __call__ = torque
