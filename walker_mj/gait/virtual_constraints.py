"""Virtual constraints q_b = b(s(q1)) of the three-link gait file's format.

The outputs are the body angles q_b = (q2, q3) as Bezier polynomials of the phase

    s = (q1 - q1_plus) / (q1_minus - q1_plus)                (seed eq. 29)

Their impact invariance is the generic design's (:func:`walker_mj.gait.planar_hzd.impact_invariant`; the closed
form of it, with the seed's 8-vector, is the tests' oracle, ``tests/oracle/closed_form.py``).
"""

from __future__ import annotations

import dataclasses
from math import comb

import numpy as np

from walker_mj.exceptions import GaitError
from walker_mj.gait.bezier import bezier_derivs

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
