"""Bezier polynomials on s in [0, 1] with derivatives (vectorised).

    b(s) = sum_k alpha_k C(M, k) s^k (1 - s)^(M - k)        (seed eq. 30)

with the derivative (seed eq. 31, written correctly with the factor M):

    b'(s) = M sum_k (alpha_{k+1} - alpha_k) C(M-1, k) s^k (1 - s)^(M-1-k).
"""

from __future__ import annotations

from math import comb

import numpy as np


def bernstein(degree: int, s: np.ndarray) -> np.ndarray:
    """Bernstein basis of the given degree at s, shape (..., degree + 1)."""
    s = np.asarray(s, dtype=float)[..., None]
    k = np.arange(degree + 1)
    binom = np.array([comb(degree, int(i)) for i in k], dtype=float)
    return binom * s**k * (1.0 - s) ** (degree - k)


def bezier(alpha: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Evaluate Bezier curves.

    Args:
        alpha: Coefficients, shape (n_outputs, M + 1).
        s: Phase values, any shape.

    Returns:
        Values of shape s.shape + (n_outputs,).
    """
    alpha = np.atleast_2d(np.asarray(alpha, dtype=float))
    return bernstein(alpha.shape[1] - 1, s) @ alpha.T


def bezier_derivative_coefficients(alpha: np.ndarray) -> np.ndarray:
    """Coefficients of db/ds, a Bezier curve of degree M - 1."""
    alpha = np.atleast_2d(np.asarray(alpha, dtype=float))
    M = alpha.shape[1] - 1
    return M * np.diff(alpha, axis=1)


def bezier_derivs(alpha: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return b(s), db/ds and d2b/ds2, each of shape s.shape + (n_outputs,)."""
    alpha = np.atleast_2d(np.asarray(alpha, dtype=float))
    d1 = bezier_derivative_coefficients(alpha)
    b = bezier(alpha, s)
    db = bezier(d1, s) if d1.shape[1] > 0 else np.zeros_like(b)
    if d1.shape[1] > 1:
        ddb = bezier(bezier_derivative_coefficients(d1), s)
    else:
        ddb = np.zeros_like(b)
    return b, db, ddb
