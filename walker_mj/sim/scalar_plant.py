"""Scalar (pure-float) closed form of the single-support plant, for the ideal engine's hot loop.

The same equations as :class:`~walker_mj.model.three_link.ThreeLinkModel` (seed
coordinates: q1 absolute stance angle, q2 swing and q3 torso relative to the stance
leg), written on Python floats: on 3x3 problems numpy's per-call overhead is about
10x the arithmetic.  With absolute angles phi = (q1, q1+q2, q1+q3) and rates
w = (d1, d1+d2, d1+d3):

* D and H from :func:`walker_mj.model.scalar_form.mass_bias`, D solved by cofactors
  (it is symmetric positive definite);
* the stance-foot ground force and the guard geometry from the same module's
  ``stance_force``, ``foot_height`` ... ``hip_height``.

A test checks every function against the numpy model to rounding.
"""

from __future__ import annotations

from walker_mj.model import scalar_form
from walker_mj.model.scalar_form import ARMS_UNDER_FLOOR, arming_verdict, closed_form_constants, cofactors, mass_bias
from walker_mj.model.three_link import ThreeLinkModel


FLOOR_TOLERANCE = 1e-6
"""How far under the floor [m] the ideal engine's swing foot may be when its guard arms (the
integration's rounding): deeper, the foot went through the ground during the mid-stance pass
and is still in it, a ground strike that ends the run ``scuffed``."""


FALL_HIP = 0.5
"""The robot has fallen when the hip is below this fraction of the leg length."""


def arming_outcome(height: float, height_rate: float, t: float) -> tuple[str, str]:
    """("impact", "") or ("scuffed", why) for a guard that arms at time t [s] with the swing foot
    ``height`` [m] above the floor moving at ``height_rate`` [m/s] (it arms under the floor or at it:
    see :func:`~walker_mj.model.scalar_form.arming_verdict`)."""
    if arming_verdict(height, height_rate, FLOOR_TOLERANCE) == ARMS_UNDER_FLOOR:
        return "scuffed", (
            f"swing foot {-1e3 * height:.2f} mm below the floor when its guard armed at t={t:.4f} s "
            "(it went through the ground during the mid-stance pass: a ground strike)"
        )
    return "impact", ""


class ScalarPlant:
    """Float-only forward dynamics, ground force and guard geometry of a :class:`ThreeLinkModel`.

    Args:
        model: The plant (its parameters are copied; the plant is immutable).
    """

    def __init__(self, model: ThreeLinkModel) -> None:
        self.consts = closed_form_constants(model)
        g = float(model.params.g)
        self.p = tuple(float(x) for x in model._p1)
        self.weight = float(model.m_total) * g
        self.r = float(model.params.r)
        # arc feet (rho > 0): every point rides on the rolling offset o(q1) = (-rho q1, rho);
        # the legs' own coefficients use r - rho
        self.rho = float(model.rho)
        self.rc = self.r - self.rho
        self.mrho = float(model.m_total) * self.rho

    def accel(
        self, q1: float, q2: float, q3: float, d1: float, d2: float, d3: float, u2: float, u3: float
    ) -> tuple[float, float, float]:
        """ddq = D^-1 (B u - H) [rad/s^2] for hip torques (u2, u3) [N m]."""
        D00, D01, D02, D11, D12, D22, H0, H1, H2 = mass_bias(q1, q2, q3, d1, d2, d3, *self.consts)
        A00, A01, A02, A11, A12, A22, inv = cofactors(D00, D01, D02, D11, D12, D22)
        b0, b1, b2 = -H0, u2 - H1, u3 - H2
        return (
            (A00 * b0 + A01 * b1 + A02 * b2) * inv,
            (A01 * b0 + A11 * b1 + A12 * b2) * inv,
            (A02 * b0 + A12 * b1 + A22 * b2) * inv,
        )

    def stance_force(
        self, q1: float, q2: float, q3: float, d1: float, d2: float, d3: float, a1: float, a2: float, a3: float
    ) -> tuple[float, float]:
        """Ground force (Fx, Fy) [N] the pinned stance foot needs at state (q, dq) and accelerations ddq."""
        return scalar_form.stance_force(q1, q2, q3, d1, d2, d3, a1, a2, a3, *self.p, self.weight, self.mrho)

    def foot_height(self, q1: float, q2: float) -> float:
        """Height of the swing foot's lowest point above the floor [m]."""
        return scalar_form.foot_height(q1, q2, self.rc)

    def foot_height_rate(self, q1: float, q2: float, d1: float, d2: float) -> float:
        """Time derivative of :meth:`foot_height` [m/s]."""
        return scalar_form.foot_height_rate(q1, q2, d1, d2, self.rc)

    def foot_ahead(self, q1: float, q2: float) -> float:
        """Horizontal swing-foot position in the stance frame [m] (``model.swing_foot(q)[0]``)."""
        return scalar_form.foot_ahead(q1, q2, self.rc, self.rho)

    def foot_ahead_rate(self, q1: float, q2: float, d1: float, d2: float) -> float:
        """Time derivative of :meth:`foot_ahead` [m/s]."""
        return scalar_form.foot_ahead_rate(q1, q2, d1, d2, self.rc, self.rho)

    def hip_height(self, q1: float) -> float:
        """Hip height above the floor [m]."""
        return scalar_form.hip_height(q1, self.rc, self.rho)
