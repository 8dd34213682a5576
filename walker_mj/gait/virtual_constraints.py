"""Virtual constraints q_b = b(s(q1)) and impact invariance.

The outputs are the body angles q_b = (q2, q3) as Bezier polynomials of the phase

    s = (q1 - q1_plus) / (q1_minus - q1_plus)                (seed eq. 29)

A gait is impact invariant when a state on the zero-dynamics manifold just
before impact lands on the manifold right after impact (with relabelling).  With
the relabelling q+ = R q- (the model's ``RELABEL``) that fixes the
first two coefficients of each output from the last two:

* positions: alpha_0 = (R q-)_b with q- = (q1_minus, alpha_M) -- *not* the seed's
  "alpha_0 = alpha_M", which ignores relabelling (q2+ = -q2-, q3+ = q3- - q2-);
* velocities: alpha_1 = alpha_0 + (q1_minus - q1_plus)/M * dq_b+/dq1+, with
  dq+ = Delta(q-) dq- the impact map applied to dq- = (1, db/dq1(1)) dq1-
  (the ratio is independent of dq1- because the impact map is linear in dq-).
"""

from __future__ import annotations

import dataclasses
from typing import Sequence
from math import comb

import numpy as np

from walker_mj.exceptions import GaitError
from walker_mj.gait.bezier import bezier_derivs
from walker_mj.model.planar import PlanarModel

SEED_F0_DEG = (-20.0, -210.0, 25.0, 40.0, 45.0, 180.0, 195.0, 200.0)
"""The seed's initial guess f0 (section IV.A.4.d) in degrees and degrees/s."""

SEED_F_PUBLISHED = (-0.2996, -2.2689, 0.5571, 1.2217, 0.5992, 2.9883, 2.8947, 2.9671)
"""The seed's published optimum f (eq. 36): [q1-, dq1-, alpha_2..4, gamma_2..4]."""


@dataclasses.dataclass(frozen=True)
class VirtualConstraints:
    """Bezier virtual constraints q_b = b(s(q1)) for the outputs (q2, q3).

    Attributes:
        alpha: Bezier coefficients, shape (2, M + 1); row 0 for q2, row 1 for q3 [rad].
        q1_plus: Stance-leg angle at the start of the step (s = 0) [rad].
        q1_minus: Stance-leg angle at the end of the step (s = 1) [rad].
    """

    alpha: np.ndarray
    q1_plus: float
    q1_minus: float

    def __post_init__(self) -> None:
        a = np.array(self.alpha, dtype=float)
        if a.ndim != 2 or a.shape[0] != 2 or a.shape[1] < 3:
            raise GaitError(f"alpha must have shape (2, M+1) with M >= 2, got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise GaitError("alpha must be finite")
        if not (np.isfinite(self.q1_plus) and np.isfinite(self.q1_minus)):
            raise GaitError("q1_plus and q1_minus must be finite")
        if abs(self.q1_minus - self.q1_plus) < 1e-9:
            raise GaitError("q1_plus and q1_minus must differ")
        a.setflags(write=False)
        object.__setattr__(self, "alpha", a)
        # monomial (power-basis) coefficients of b, b', b'' for fast scalar evaluation
        M = a.shape[1] - 1
        T = np.zeros((M + 1, M + 1))  # b(s) = sum_j c_j s^j, c = alpha @ T
        for k in range(M + 1):
            for j in range(k, M + 1):
                T[k, j] = comb(M, k) * comb(M - k, j - k) * (-1) ** (j - k)
        c0 = a @ T
        c1 = c0[:, 1:] * np.arange(1, M + 1)
        c2 = c1[:, 1:] * np.arange(1, M)
        object.__setattr__(self, "_poly", (c0, c1, c2))
        object.__setattr__(self, "q1_plus", float(self.q1_plus))
        object.__setattr__(self, "q1_minus", float(self.q1_minus))

    @property
    def degree(self) -> int:
        """Bezier degree M."""
        return self.alpha.shape[1] - 1

    @property
    def dtheta(self) -> float:
        """q1_minus - q1_plus [rad] (negative for forward walking)."""
        return self.q1_minus - self.q1_plus

    def phase(self, q1: np.ndarray) -> np.ndarray:
        """Phase s(q1) (not clipped)."""
        return (np.asarray(q1, dtype=float) - self.q1_plus) / self.dtheta

    def eval_s(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """b, db/ds, d2b/ds2 at phase s, each (..., 2)."""
        s = np.asarray(s, dtype=float)
        if s.ndim == 0:
            c0, c1, c2 = self._poly
            p0 = np.power(float(s), np.arange(c0.shape[1]))
            return c0 @ p0, c1 @ p0[: c1.shape[1]], c2 @ p0[: c2.shape[1]]
        return bezier_derivs(self.alpha, s)

    def eval_q1(self, q1: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """b, db/dq1, d2b/dq1^2 as functions of q1, each (..., 2)."""
        b, db, ddb = self.eval_s(self.phase(q1))
        return b, db / self.dtheta, ddb / self.dtheta**2

    def q_of_s(self, s: np.ndarray) -> np.ndarray:
        """Configuration on the constraint surface at phase s, (..., 3)."""
        s = np.asarray(s, dtype=float)
        b = self.eval_s(s)[0]
        q1 = self.q1_plus + s * self.dtheta
        return np.concatenate([q1[..., None], b], axis=-1)

    def lam(self, s: np.ndarray) -> np.ndarray:
        """Tangent dq/dq1 = (1, db/dq1) of the constraint surface at phase s, (..., 3)."""
        s = np.asarray(s, dtype=float)
        db = self.eval_s(s)[1] / self.dtheta
        return np.concatenate([np.ones(s.shape + (1,)), db], axis=-1)

    @property
    def q_minus(self) -> np.ndarray:
        """Pre-impact configuration (s = 1) [rad]."""
        return self.q_of_s(np.array(1.0))

    def to_dict(self) -> dict:
        """JSON-ready dict (alpha as nested lists)."""
        return {"alpha": self.alpha.tolist(), "q1_plus": self.q1_plus, "q1_minus": self.q1_minus, "degree": self.degree}


def impact_invariant_alpha(model: PlanarModel, q1_minus: float, tail: np.ndarray) -> tuple[np.ndarray, float]:
    """Complete the Bezier coefficients from their free part by impact invariance.

    Args:
        model: Analytic model (the impact map depends on it).
        q1_minus: Pre-impact stance angle [rad].
        tail: Coefficients alpha_2..alpha_M of both outputs, shape (2, M - 1) [rad].

    Returns:
        (alpha, q1_plus): the full coefficients (2, M + 1) and q1_plus = q1- + q2-
        (the new stance leg's angle right after impact).
    """
    tail = np.asarray(tail, dtype=float)
    if tail.ndim != 2 or tail.shape[0] != 2 or tail.shape[1] < 2:
        raise GaitError(f"free coefficients must have shape (2, M-1) with M >= 3, got {tail.shape}")
    M = tail.shape[1] + 1
    q_minus = np.array([q1_minus, tail[0, -1], tail[1, -1]])
    q_plus = model.RELABEL @ q_minus
    q1_plus = float(q_plus[0])
    dtheta = q1_minus - q1_plus
    if abs(dtheta) < 1e-9:
        raise GaitError("degenerate gait: q1_plus equals q1_minus")
    # pre-impact tangent: db/dq1 at s = 1
    db_minus = M * (tail[:, -1] - tail[:, -2]) / dtheta
    dq_minus = np.array([1.0, db_minus[0], db_minus[1]])
    _, dq_plus, _ = model.impact(q_minus, dq_minus)
    if abs(dq_plus[0]) < 1e-12:
        raise GaitError("impact gives zero stance rate: gait cannot be impact invariant")
    slope_plus = dq_plus[1:] / dq_plus[0]
    alpha0 = q_plus[1:]
    alpha1 = alpha0 + dtheta / M * slope_plus
    alpha = np.concatenate([alpha0[:, None], alpha1[:, None], tail], axis=1)
    return alpha, q1_plus


def from_seed_f(model: PlanarModel, f: Sequence[float]) -> tuple[VirtualConstraints, float]:
    """Build impact-invariant virtual constraints from the seed's 8-vector (eq. 35).

    Args:
        model: Analytic model.
        f: [q1-, dq1-, alpha_2, alpha_3, alpha_4, gamma_2, gamma_3, gamma_4] [rad, rad/s].

    Returns:
        (constraints, dq1_minus) with the seed's stated pre-impact rate.
    """
    f = np.asarray(f, dtype=float)
    if f.shape != (8,) or not np.all(np.isfinite(f)):
        raise GaitError("the seed's parameter vector f needs 8 finite numbers")
    tail = np.array([f[2:5], f[5:8]])
    alpha, q1_plus = impact_invariant_alpha(model, float(f[0]), tail)
    return VirtualConstraints(alpha, q1_plus, float(f[0])), float(f[1])
