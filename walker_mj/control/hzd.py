"""Feedback-linearising HZD output controller.

Outputs h(q) = q_b - b(s(q1)) with q_b = (q2, q3) (seed eq. 40).  Input-output
linearisation gives d2h/dt2 = Lf^2 h + LgLf h u, so the law

    u = (LgLf h)^-1 (-Kp h - Kd Lf h - Lf^2 h)

yields d2h/dt2 + Kd dh/dt + Kp h = 0.  The seed's eq. 37-38,
u = -(LgLf h)^-1 (nu - Lf^2 h) with nu = Kd Lf h + Kp h, has a sign slip in
front of Lf^2 h (it gives d2h/dt2 = 2 Lf^2 h - Kd dh - Kp h, which does not
cancel the drift); the law above is the correct one.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from walker_mj.control.base import Controller
from walker_mj.control.gains import DEFAULT_GAINS

if TYPE_CHECKING:  # annotations only: control does not import gait or model (gait builds controllers)
    from walker_mj.gait.virtual_constraints import VirtualConstraints
    from walker_mj.model.three_link import ThreeLinkModel


class HZDController(Controller):
    """Computes hip torques u = (u2, u3) [N m] from the analytic model.

    Args:
        model: Analytic model used by the controller (may differ from the plant).
        constraints: Virtual constraints of the gait.
        kp: Proportional gain [1/s^2] (seed: 3200).
        kd: Derivative gain [1/s] (seed: 320).
        torque_limit: Optional saturation |u_i| <= torque_limit [N m].
    """

    def __init__(self, model: ThreeLinkModel, constraints: VirtualConstraints, kp: float = DEFAULT_GAINS.kp,
                 kd: float = DEFAULT_GAINS.kd, torque_limit: float | None = None) -> None:
        self.model = model
        self.vc = constraints
        self.kp = float(kp)
        self.kd = float(kd)
        self.torque_limit = None if torque_limit is None else float(torque_limit)

    def outputs(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return h [rad] and Lf h = dh/dt [rad/s] (each (..., 2))."""
        q = np.asarray(q, dtype=float)
        dq = np.asarray(dq, dtype=float)
        b, db, _ = self.vc.eval_q1(q[..., 0])
        h = q[..., 1:] - b
        dh = dq[..., 1:] - db * dq[..., :1]
        return h, dh

    def _lie(self, q: np.ndarray, dq: np.ndarray, D: np.ndarray | None, Hv: np.ndarray | None):
        q = np.asarray(q, dtype=float)
        dq = np.asarray(dq, dtype=float)
        b, db, ddb = self.vc.eval_q1(q[0])
        dhdq = np.array([[-db[0], 1.0, 0.0], [-db[1], 0.0, 1.0]])
        h = q[1:] - b
        lfh = dhdq @ dq
        if D is None:
            D = self.model.D(q)
        if Hv is None:
            Hv = self.model.H(q, dq)
        # one solve gives the drift acceleration D^-1(-H) and D^-1 B together
        sol = np.linalg.solve(D, np.column_stack([-Hv, self.model.B]))
        lf2h = dhdq @ sol[:, 0] - ddb * dq[0] ** 2
        lglfh = dhdq @ sol[:, 1:]
        return h, lfh, lf2h, lglfh, sol

    def lie_derivatives(self, q: np.ndarray, dq: np.ndarray, D: np.ndarray | None = None,
                        Hv: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Return h, Lf h, Lf^2 h and LgLf h (shapes (2,), (2,), (2,), (2, 2)).

        ``D`` and ``Hv`` (inertia matrix and bias vector at (q, dq)) may be passed
        in when the caller has them already.
        """
        return self._lie(q, dq, D, Hv)[:4]

    def _law(self, h, lfh, lf2h, lglfh) -> np.ndarray:
        rhs = -self.kp * h - self.kd * lfh - lf2h  # correct sign: cancels Lf^2 h
        (a, b), (c, d) = lglfh
        det = a * d - b * c
        u = np.array([d * rhs[0] - b * rhs[1], a * rhs[1] - c * rhs[0]]) / det
        if self.torque_limit is not None:
            u = np.clip(u, -self.torque_limit, self.torque_limit)
        return u

    def torque(self, q: np.ndarray, dq: np.ndarray, D: np.ndarray | None = None,
               Hv: np.ndarray | None = None) -> np.ndarray:
        """Hip torques u = (u2, u3) [N m] (saturated if a torque limit is set)."""
        h, lfh, lf2h, lglfh, _ = self._lie(q, dq, D, Hv)
        return self._law(h, lfh, lf2h, lglfh)

    def closed_loop(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Torques and the resulting accelerations when the plant is ``self.model``.

        Returns:
            (u [N m], ddq [rad/s^2]).
        """
        h, lfh, lf2h, lglfh, sol = self._lie(q, dq, None, None)
        u = self._law(h, lfh, lf2h, lglfh)
        return u, sol[:, 0] + sol[:, 1:] @ u

    def __call__(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Same as :meth:`torque`."""
        return self.torque(q, dq)

    def __repr__(self) -> str:
        lim = "none" if self.torque_limit is None else f"{self.torque_limit:g} N m"
        return (f"HZDController(kp={self.kp:g}, kd={self.kd:g}, torque_limit={lim}, degree={self.vc.degree}, "
                f"q1 {self.vc.q1_plus:.4f} -> {self.vc.q1_minus:.4f} rad, {self.model!r})")
