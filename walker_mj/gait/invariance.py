"""Impact invariance of virtual constraints: does the impact map the zero-dynamics surface into itself?

For constraints b(s) with pre-impact configuration q- = (q1-, b(1)) and tangent
lam- = (1, db/dq1(1)), the impact (with relabelling) gives q+ = R q- and a
post-impact rate direction dq+ = Delta(q-) lam-.  The closed-form hybrid zero
dynamics (and every figure computed from it) holds only when

    q+_b = b(s(q1+))                       (position: alpha_0 of the Bezier form)
    dq+_b / dq+_1 = db/dq1 (s(q1+))        (velocity: alpha_1)

The defects are the violations of these two [rad] and [rad/rad].
"""

from __future__ import annotations

import dataclasses

import numpy as np

from walker_mj.gait.virtual_constraints import VirtualConstraints
from walker_mj.model.three_link import ThreeLinkModel

INVARIANCE_TOL = 1e-6
"""Largest defect [rad, rad/rad] for which closed-form orbit figures are reported as holding."""


@dataclasses.dataclass(frozen=True)
class InvarianceDefect:
    """How far the impact maps the constraint surface off itself.

    Attributes:
        position: |q+_b - b(s(q1+))| per output (q2, q3) [rad].
        slope: |dq+_b / dq+_1 - db/dq1(s(q1+))| per output [rad/rad].
        phase_plus: s(q1+) of the post-impact configuration (0 when consistent).
        alpha0, alpha1: The same defects as differences of the first two Bezier
            coefficients from their impact-invariant values [rad].
    """

    position: np.ndarray
    slope: np.ndarray
    phase_plus: float
    alpha0: np.ndarray
    alpha1: np.ndarray

    @property
    def worst(self) -> float:
        """Largest of all the defects."""
        return float(
            max(
                np.max(np.abs(self.position)),
                np.max(np.abs(self.slope)),
                np.max(np.abs(self.alpha0)),
                np.max(np.abs(self.alpha1)),
                abs(self.phase_plus),
            )
        )

    def holds(self, tol: float = INVARIANCE_TOL) -> bool:
        """True when every defect is within ``tol``."""
        return self.worst <= tol

    def to_dict(self) -> dict:
        """JSON-ready dict (outputs in the order q2 swing, q3 torso)."""
        return {
            "position_rad": self.position.tolist(),
            "slope": self.slope.tolist(),
            "phase_plus": self.phase_plus,
            "alpha0_rad": self.alpha0.tolist(),
            "alpha1_rad": self.alpha1.tolist(),
            "worst": self.worst,
        }


def invariance_defect(model: ThreeLinkModel, vc: VirtualConstraints) -> InvarianceDefect:
    """The impact-invariance defect of ``vc`` under ``model``'s impact map."""
    q_minus = vc.q_minus
    lam_minus = vc.lam(np.array(1.0))
    q_plus, dq_plus, _ = model.impact(q_minus, lam_minus)
    s_plus = float(vc.phase(q_plus[0]))
    b, db, _ = vc.eval_q1(q_plus[0])
    slope = dq_plus[1:] / dq_plus[0]
    M = vc.degree
    a0 = q_plus[1:]
    # alpha_1 of invariant constraints with this alpha_0: a0 + dtheta / M * slope
    a1 = a0 + vc.dtheta / M * slope
    return InvarianceDefect(
        position=np.abs(q_plus[1:] - b),
        slope=np.abs(slope - db),
        phase_plus=s_plus,
        alpha0=vc.alpha[:, 0] - a0,
        alpha1=vc.alpha[:, 1] - a1,
    )
