"""The RES-CLF QP of a described robot (:class:`~walker_mj.control.planar_clf_qp.PlanarCLFQP`) behind the
controller seam, so that every engine walks it as it walks the robot's feedback-linearising law
(:class:`~walker_mj.control.planar.PlanarHZDController`): the same coordinates (q, dq of n entries, u on q[1:]),
the same phase, and the counts the walking loop reads (``n_saturated``: control evaluations with a motor bound
active, a ``saturated`` status as for the three-link CLF-QP; ``demand_peak``: the largest motor torque of the QP's
unconstrained optimum, the reference's, [N m]).
"""

from __future__ import annotations

import numpy as np

from walker_mj.control.base import Controller
from walker_mj.control.planar_clf_qp import PlanarCLFQP


class _RecordingQP(PlanarCLFQP):
    """The QP, keeping the last problem it solved (its unconstrained optimum gives the demand)."""

    last: dict | None = None

    def problem(self, q, dq):
        self.last = super().problem(q, dq)
        return self.last


class PlanarCLFQPController(Controller):
    """u = the RES-CLF QP's input with the motor box (see the module docstring).

    Args:
        hzd: The virtual constraints on their analytic model.
        kp, kd: Gains of the QP's ``pd`` reference [1/s^2, 1/s].
        torque_limit: Motor torque bound [N m] on every motor (None: no box).
        **options: :class:`~walker_mj.control.planar_clf_qp.PlanarCLFQP`'s ``eps``, ``penalty``, ``reference``,
            ``friction``, ``min_normal_force`` (the stance foot's rows) and ``correction_phase`` (the outputs'
            impact-aware correction, armed by :meth:`on_impact`).
    """

    def __init__(self, hzd, kp: float, kd: float, torque_limit: float | None = None, **options) -> None:
        self.qp = _RecordingQP(hzd, torque_limit=torque_limit, kp=kp, kd=kd, **options)
        self.hzd, self.kp, self.kd, self.torque_limit = hzd, self.qp.kp, self.qp.kd, self.qp.torque_limit
        self.n = hzd.model.n
        self.demand_peak = 0.0
        self._phase = self.qp.outputs

    def on_impact(self, q_plus: np.ndarray, dq_plus: np.ndarray) -> None:
        """Arm the outputs' impact-aware correction (with a ``correction_phase``; the loop calls it at each switch)."""
        self.qp.on_impact(q_plus, dq_plus)

    @property
    def n_saturated(self) -> int:
        return self.qp.saturated_ticks

    def torque(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        u = self.qp(np.asarray(q, dtype=float), np.asarray(dq, dtype=float))
        pr = self.qp.last
        self.demand_peak = max(self.demand_peak, float(np.abs(pr["tau0"] + pr["K"] @ pr["mu_ref"]).max()))
        return u

    def phase(self, q) -> float:
        return self._phase.phase(q)

    def stats(self) -> dict:
        """The QP's counts since construction (JSON-ready)."""
        qp = self.qp
        return {
            "ticks": qp.ticks,
            "saturated_ticks": qp.saturated_ticks,
            "relaxed_ticks": qp.relaxed_ticks,
            "contact_active_ticks": qp.contact_ticks,
            "infeasible_ticks": qp.infeasible_ticks,
            "delta_max": qp.delta_max,
            "tau_peak": qp.tau_peak,
            "demand_peak_motor_torque": self.demand_peak,
        }
