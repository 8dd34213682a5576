"""A plain PD joint-tracking controller: the second controller behind the seam.

It tracks the gait's joint references q_b* = b(s(q1)) for q_b = (q2, q3) with
independent PD loops and no model (no feedback linearisation, no gravity
compensation)::

    u = Kp (b(s) - q_b) + Kd (db/dq1 dq1 - dq_b)

so the outputs are only approximately zeroed and the walk is not the HZD gait's
periodic orbit; it shows that every engine drives any :class:`Controller`.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from walker_mj.control.base import Controller, ScalarLaw
from walker_mj.exceptions import WalkerError

if TYPE_CHECKING:  # annotations only: control does not import gait (gait builds controllers)
    from walker_mj.gait.virtual_constraints import VirtualConstraints


class PDController(Controller):
    """Joint-space PD tracking of the three-link ``reference`` (virtual constraints: q2*, q3* of q1) at gains ``kp``
    [N m / rad] and ``kd`` [N m s / rad] (one value for both joints or a pair), saturated at |u_i| <= ``torque_limit``
    [N m] if given."""

    def __init__(self, reference: VirtualConstraints, kp=400.0, kd=40.0, torque_limit: float | None = None) -> None:
        self.reference = reference
        self.kp = _pair(kp, "kp")
        self.kd = _pair(kd, "kd")
        if torque_limit is not None and not (torque_limit > 0 and math.isfinite(torque_limit)):
            raise WalkerError(f"torque_limit must be positive, got {torque_limit!r}")
        self.torque_limit = None if torque_limit is None else float(torque_limit)

    def torque(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """u = (u2, u3) [N m] at state (q [rad], dq [rad/s])."""
        q = np.asarray(q, dtype=float)
        dq = np.asarray(dq, dtype=float)
        b, db, _ = self.reference.eval_q1(q[0])
        u = self.kp * (b - q[1:]) + self.kd * (db * dq[0] - dq[1:])
        if self.torque_limit is not None:
            u = np.clip(u, -self.torque_limit, self.torque_limit)
        return u

    def scalar(self) -> ScalarLaw:
        """Pure-float law: Bernstein sums of the reference and its q1-derivative."""
        vc = self.reference
        M = vc.degree
        wa = [[math.comb(M, k) * float(a) for k, a in enumerate(row)] for row in vc.alpha]
        wd = [[M * math.comb(M - 1, k) * float(row[k + 1] - row[k]) for k in range(M)] for row in vc.alpha]
        q1p, k_s = vc.q1_plus, 1.0 / vc.dtheta
        (kp2, kp3), (kd2, kd3) = (float(v) for v in self.kp), (float(v) for v in self.kd)
        lim = self.torque_limit

        def bern(w, s, n):
            t = 1.0 - s
            return sum(c * s**k * t ** (n - k) for k, c in enumerate(w))

        def law(q1, q2, q3, d1, d2, d3):
            s = (q1 - q1p) * k_s
            b2, b3 = bern(wa[0], s, M), bern(wa[1], s, M)
            r2, r3 = bern(wd[0], s, M - 1) * k_s * d1, bern(wd[1], s, M - 1) * k_s * d1
            u2 = kp2 * (b2 - q2) + kd2 * (r2 - d2)
            u3 = kp3 * (b3 - q3) + kd3 * (r3 - d3)
            if lim is not None:
                u2, u3 = max(-lim, min(lim, u2)), max(-lim, min(lim, u3))
            return u2, u3

        return law

    def __repr__(self) -> str:
        lim = "none" if self.torque_limit is None else f"{self.torque_limit:g} N m"
        return (
            f"PDController(kp={self.kp.tolist()} N m/rad, kd={self.kd.tolist()} N m s/rad, "
            f"torque_limit={lim}, reference degree {self.reference.degree})"
        )


def _pair(value, name: str, n: int = 2) -> np.ndarray:
    arr = np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy()
    if not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise WalkerError(f"PD gain '{name}' must be finite and >= 0, got {value!r}")
    return arr


class OutputPDController(PDController):
    """The same PD law on a robot-generic HZD's outputs y = q[1:] - b(s(q)) (any number of joints, any phase):
    u = -Kp y - Kd dy/dt, clipped per joint at the limit.  For the seed's walker as a description (phase q1)
    it is :class:`PDController`'s law."""

    def __init__(self, hzd, kp=400.0, kd=40.0, torque_limit: float | None = None) -> None:
        super().__init__(hzd, 0.0, 0.0, torque_limit)
        self.kp, self.kd = _pair(kp, "kp", hzd.model.n - 1), _pair(kd, "kd", hzd.model.n - 1)

    def torque(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        y, dy = self.reference.outputs(q, dq)
        u = -self.kp * y - self.kd * dy
        return u if self.torque_limit is None else np.clip(u, -self.torque_limit, self.torque_limit)

    scalar = Controller.scalar  # the seam's default, not PDController's three-link Bernstein sums
