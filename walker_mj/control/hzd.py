"""Feedback-linearising HZD output controller.

Outputs h(q) = q_b - b(s(q1)) with q_b = (q2, q3) (seed eq. 40).  Input-output
linearisation gives d2h/dt2 = Lf^2 h + LgLf h u, so the law

    u = (LgLf h)^-1 (-Kp h - Kd Lf h - Lf^2 h)

yields d2h/dt2 + Kd dh/dt + Kp h = 0.  The seed's eq. 37-38,
u = -(LgLf h)^-1 (nu - Lf^2 h) with nu = Kd Lf h + Kp h, has a sign slip in
front of Lf^2 h (it gives d2h/dt2 = 2 Lf^2 h - Kd dh - Kp h, which does not
cancel the drift); the law above is the correct one.

Two actuator-side options: a motor torque limit (both hip motors clipped to
[-L, L], :mod:`walker_mj.model.actuation`), and the impact-aware correction of
the outputs (:mod:`walker_mj.control.correction`), armed by :meth:`on_impact`.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from walker_mj.control.base import Controller, ScalarLaw
from walker_mj.control.correction import Correction, make_correction
from walker_mj.control.gains import DEFAULT_CORRECTION_PHASE, DEFAULT_GAINS
from walker_mj.control.hzd_fast import FastHZD
from walker_mj.exceptions import SimulationError

if TYPE_CHECKING:  # annotations only: control does not import gait (gait builds controllers)
    from walker_mj.gait.virtual_constraints import VirtualConstraints
    from walker_mj.model.three_link import ThreeLinkModel


def _check_positive(name: str, value, allow_none: bool = False):
    if value is None and allow_none:
        return None
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float, np.floating, np.integer))
        or not math.isfinite(value)
        or value <= 0
    ):
        raise SimulationError(f"controller '{name}' must be a positive finite number, got {value!r}")
    return float(value)


class HZDController(Controller):
    """Computes hip torques u = (u2, u3) [N m] from the analytic model.

    Args:
        model: Analytic model used by the controller (may differ from the plant).
        constraints: Virtual constraints of the gait.
        kp: Proportional gain [1/s^2] (seed: 3200).
        kd: Derivative gain [1/s] (seed: 320).
        torque_limit: Motor torque limit [N m]: both motor torques (tau_stance,
            tau_swing) are clipped to [-limit, limit] (None: no limit).
        correction_phase: Phase s_c by which the impact-aware correction vanishes
            (0 < s_c <= 1; default :data:`DEFAULT_CORRECTION_PHASE`), or None for the
            plain outputs.  It is armed by :meth:`on_impact`; until the first call the
            outputs are the plain ones.

    Attributes:
        n_saturated: Control evaluations at which a motor was clipped (since
            construction or :meth:`reset_stats`).
        demand_peak: Largest motor torque demanded before clipping [N m] (tracked
            only with a limit).
    """

    def __init__(
        self,
        model: ThreeLinkModel,
        constraints: VirtualConstraints,
        kp: float = DEFAULT_GAINS.kp,
        kd: float = DEFAULT_GAINS.kd,
        torque_limit: float | None = None,
        correction_phase: float | None = DEFAULT_CORRECTION_PHASE,
    ) -> None:
        self.model = model
        self.vc = constraints
        self.kp = _check_positive("kp", kp)
        self.kd = _check_positive("kd", kd)
        self.torque_limit = _check_positive("torque_limit", torque_limit, allow_none=True)
        if correction_phase is not None:
            c = _check_positive("correction_phase", correction_phase)
            if c > 1.0:
                raise SimulationError(f"controller 'correction_phase' must be in (0, 1], got {c}")
            correction_phase = c
        self.correction_phase = correction_phase
        self.correction: Correction | None = None
        self.reset_stats()
        self._fast = FastHZD(self)

    def reset_stats(self) -> None:
        """Zero :attr:`n_saturated` and :attr:`demand_peak`."""
        self.n_saturated = 0
        self.demand_peak = 0.0

    def on_impact(self, q_plus: np.ndarray, dq_plus: np.ndarray) -> None:
        """Arm the impact-aware correction for the step starting at (q+ [rad], dq+ [rad/s])."""
        if self.correction_phase is None:
            self.correction = None
            return
        self.correction = make_correction(self.vc, self.correction_phase, q_plus, dq_plus)

    def constraint(self, q1: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """b, db/dq1, d2b/dq1^2 of the (corrected) virtual constraints at q1 [rad], each (2,)."""
        b, db, ddb = self.vc.eval_q1(q1)
        if self.correction is not None:
            k = 1.0 / self.vc.dtheta
            p, dp, ddp = self.correction.eval_s(float(self.vc.phase(q1)))
            b, db, ddb = b + p, db + dp * k, ddb + ddp * k * k
        return b, db, ddb

    def outputs(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return h [rad] and Lf h = dh/dt [rad/s] (each (..., 2)) of the designed constraints."""
        q = np.asarray(q, dtype=float)
        dq = np.asarray(dq, dtype=float)
        b, db, _ = self.vc.eval_q1(q[..., 0])
        h = q[..., 1:] - b
        dh = dq[..., 1:] - db * dq[..., :1]
        return h, dh

    def _lie(self, q: np.ndarray, dq: np.ndarray, D: np.ndarray | None, Hv: np.ndarray | None):
        q = np.asarray(q, dtype=float)
        dq = np.asarray(dq, dtype=float)
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(dq))):
            # FloatingPointError: every engine turns it into a 'diverged' status
            raise FloatingPointError(f"non-finite state given to the controller: q={q.tolist()}, dq={dq.tolist()}")
        b, db, ddb = self.constraint(float(q[0]))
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

    def lie_derivatives(
        self, q: np.ndarray, dq: np.ndarray, D: np.ndarray | None = None, Hv: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Return h, Lf h, Lf^2 h and LgLf h (shapes (2,), (2,), (2,), (2, 2)) of the (corrected) outputs.

        ``D`` and ``Hv`` (inertia matrix and bias vector at (q, dq)) may be passed
        in when the caller has them already.
        """
        return self._lie(q, dq, D, Hv)[:4]

    def torque(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Hip torques u = (u2, u3) [N m] in the seed basis (motor-saturated if a limit is set).

        The law is the packed one every engine runs (:func:`walker_mj.control.hzd_fast.law`, the same torques
        as :meth:`scalar` to the bit); :meth:`lie_derivatives` is its independent numpy form.
        """
        q = np.asarray(q, dtype=float)
        dq = np.asarray(dq, dtype=float)
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(dq))):
            # FloatingPointError: every engine turns it into a 'diverged' status
            raise FloatingPointError(f"non-finite state given to the controller: q={q.tolist()}, dq={dq.tolist()}")
        return np.array(self._fast(*(float(v) for v in q), *(float(v) for v in dq)))

    def closed_loop(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Torques and the resulting accelerations when the plant is ``self.model``.

        Returns:
            (u [N m], ddq [rad/s^2]).
        """
        sol = self._lie(q, dq, None, None)[4]
        u = self.torque(q, dq)
        return u, sol[:, 0] + sol[:, 1:] @ u

    def phase(self, q1: float) -> float:
        """Gait phase s(q1) of the virtual constraints."""
        return (float(q1) - self.vc.q1_plus) / self.vc.dtheta

    def scalar(self) -> ScalarLaw:
        """The pure-float law of :class:`~walker_mj.control.hzd_fast.FastHZD` (same torques, same state)."""
        return FastHZD(self).torque

    def __call__(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Same as :meth:`torque`."""
        return self.torque(q, dq)

    def __repr__(self) -> str:
        lim = "none" if self.torque_limit is None else f"{self.torque_limit:g} N m"
        return (
            f"HZDController(kp={self.kp:g}, kd={self.kd:g}, torque_limit={lim}, degree={self.vc.degree}, "
            f"q1 {self.vc.q1_plus:.4f} -> {self.vc.q1_minus:.4f} rad, {self.model!r})"
        )
