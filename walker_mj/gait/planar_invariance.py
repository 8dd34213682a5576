"""Impact invariance of a generic HZD's virtual constraints: does the impact map the constraint surface into itself?

At the end of the step the state on the surface is ``q- = q(theta-)`` with the rate direction ``q'(theta-)``; the
impact (with relabelling) gives ``q+`` and ``dq+`` (:meth:`~walker_mj.model.planar.PlanarModel.impact`).  The
hybrid zero dynamics (and every figure computed from them, :class:`~walker_mj.gait.planar_hzd.PlanarZeroDynamics`)
hold only when the outputs vanish there: ``y(q+) = 0`` (position, alpha_0 of the Bezier form) and
``dy/dtheta(q+, dq+) = 0`` (velocity, alpha_1), at the phase ``s(q+) = 0``.  A gait designed by
:mod:`walker_mj.gait.planar_optimize` is invariant by construction (alpha_0, alpha_1 follow from q-,
:func:`~walker_mj.gait.planar_hzd.impact_invariant`); a gait file that states its own coefficients (the three-link
format) may not be.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from walker_mj.gait.planar_hzd import PlanarHZD, impact_invariant

INVARIANCE_TOL = 1e-6
"""Largest defect [rad, rad/rad] for which the zero dynamics' orbit figures are reported as holding."""


@dataclasses.dataclass(frozen=True)
class InvarianceDefect:
    """How far the impact maps the constraint surface off itself, each output in the order of q[1:]: ``position``
    |y(q+)| [rad], ``slope`` |dy/dtheta(q+, dq+)| [rad/rad], ``phase_plus`` s(q+) (0 when consistent), and ``alpha0``,
    ``alpha1``: the same defects as the first two Bezier coefficients' differences from their invariant values [rad]."""

    position: np.ndarray
    slope: np.ndarray
    phase_plus: float
    alpha0: np.ndarray
    alpha1: np.ndarray

    @property
    def worst(self) -> float:
        """Largest of all the defects."""
        parts = (self.position, self.slope, self.alpha0, self.alpha1, [self.phase_plus])
        return float(max(np.max(np.abs(p)) for p in parts))

    def holds(self, tol: float = INVARIANCE_TOL) -> bool:
        """True when every defect is within ``tol``."""
        return self.worst <= tol

    def to_dict(self) -> dict:
        """JSON-ready dict."""
        return {
            "position_rad": self.position.tolist(),
            "slope": self.slope.tolist(),
            "phase_plus": self.phase_plus,
            "alpha0_rad": self.alpha0.tolist(),
            "alpha1_rad": self.alpha1.tolist(),
            "worst": self.worst,
        }


def invariance_defect(hzd: PlanarHZD) -> InvarianceDefect:
    """The impact-invariance defect of ``hzd``'s virtual constraints under its model's impact map."""
    model = hzd.model
    q_minus, lam_minus, _ = hzd.surface(np.array(hzd.theta_minus))
    q_plus, dq_plus, _ = model.impact(q_minus, lam_minus)
    y, dy = hzd.outputs(q_plus, dq_plus)
    rate = float(hzd.theta_row(q_plus) @ dq_plus)
    invariant = impact_invariant(model, q_minus, hzd.alpha[:, 2:-1], None if hzd.leg is not None else hzd.c)
    return InvarianceDefect(
        position=np.abs(y),
        slope=np.abs(dy / rate) if rate else np.full(y.shape, np.inf),
        phase_plus=float(hzd.phase(q_plus)),
        alpha0=hzd.alpha[:, 0] - invariant.alpha[:, 0],
        alpha1=hzd.alpha[:, 1] - invariant.alpha[:, 1],
    )
