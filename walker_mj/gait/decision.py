"""The design's decision vector and the Bezier coefficients it completes (impact invariance, mid-stance).

For Bezier degree M the decision vector has 2M - 3 entries,
``x = [q1-, alpha_2 .. alpha_{M-1} except alpha_{M//2} (q2), gamma_2 .. gamma_M (q3)]``; the rest
follows (see :mod:`walker_mj.gait.optimize`).  Shared by the optimiser and its tangent gradients
(:mod:`walker_mj.gait.gradients`).
"""

from __future__ import annotations

import numpy as np

from walker_mj.exceptions import GaitError
from walker_mj.gait.zero_dynamics import mid_stance_coefficient
from walker_mj.model.three_link import RELABEL, ThreeLinkModel


def n_free(degree: int) -> int:
    """Number of decision variables for Bezier degree ``degree``: 2M - 3."""
    return 2 * degree - 3


def alpha_from_x(model: ThreeLinkModel, x: np.ndarray, degree: int) -> tuple[np.ndarray, float, float]:
    """Complete Bezier coefficients from the decision vector.

    Args:
        model: Analytic model (impact map).
        x: Decision vector [q1-, alpha_2..alpha_{M-1} without alpha_{M//2}, gamma_2..gamma_M] [rad].
        degree: Bezier degree M >= 4.

    Returns:
        (alpha (2, M+1), q1_plus, q1_minus).
    """
    alpha, q1p, q1m, _ = complete(model, x, degree)
    return alpha, q1p, q1m


def complete(model: ThreeLinkModel, x: np.ndarray, degree: int):
    """alpha_from_x plus the unit-rate impact (dqe, F2) at q-, computed once.

    Same arithmetic as :func:`impact_invariant_alpha` (tested to agree), but the
    impact solve is returned for reuse by the zero-dynamics evaluation.
    """
    x = np.asarray(x, dtype=float)
    M = int(degree)
    if M < 4 or x.shape != (n_free(M),):
        raise GaitError(f"decision vector for degree {M} needs {n_free(M)} entries, got {x.shape}")
    q1m = float(x[0])
    tail = np.zeros((2, M - 1))
    tail[0, -1] = -2.0 * q1m
    free_q2 = [k - 2 for k in range(2, M) if k != M // 2]  # alpha_2..alpha_{M-1} except the central one
    tail[0, free_q2] = x[1 : M - 2]
    tail[1, :] = x[M - 2 :]
    q_minus = np.array([q1m, tail[0, -1], tail[1, -1]])
    q1p = q1m + q_minus[1]
    dtheta = q1m - q1p
    if abs(dtheta) < 1e-9:
        raise GaitError("degenerate gait: q1_plus equals q1_minus")
    lam_m = np.array([1.0, *(M * (tail[:, -1] - tail[:, -2]) / dtheta)])
    dqe, F2 = model.impact_extended(q_minus, lam_m)
    dq_plus = RELABEL @ dqe[:3]
    if abs(dq_plus[0]) < 1e-12:
        raise GaitError("impact gives zero stance rate: gait cannot be impact invariant")
    alpha0 = (RELABEL @ q_minus)[1:]
    alpha = np.concatenate([alpha0[:, None], (alpha0 + dtheta / M * dq_plus[1:] / dq_plus[0])[:, None], tail], axis=1)
    alpha[0, M // 2] = mid_stance_coefficient(alpha, M // 2)
    return alpha, q1p, q1m, (dqe, F2)


def x_from_alpha(alpha: np.ndarray, q1_minus: float) -> np.ndarray:
    """The free part of complete coefficients (inverse of :func:`alpha_from_x` on its image)."""
    alpha = np.asarray(alpha, dtype=float)
    M = alpha.shape[1] - 1
    free_q2 = [k for k in range(2, M) if k != M // 2]
    return np.concatenate([[q1_minus], alpha[0, free_q2], alpha[1, 2:]])
