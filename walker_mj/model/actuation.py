"""The robot's actuation map: the seed's generalised forces against the two hip motors.

The two motors sit at the hip, between the torso and each leg.  In the seed's
coordinates (q1 stance angle, q2 swing leg and q3 torso relative to the stance leg)
the input matrix is B = [[0, 0], [1, 0], [0, 1]] and the controller's output is the
*seed basis* u = (u2, u3) [N m] on (q2, q3).  The *motor basis* is what the motors
apply [N m]:

    tau_stance = -(u2 + u3)     (on the stance leg, relative to the torso)
    tau_swing  =  u2            (on the swing leg, relative to the torso)

and back: u2 = tau_swing, u3 = -(tau_stance + tau_swing).  The motor joint rates
are w = (d(stance - torso), d(swing - torso)) = (-dq3, dq2 - dq3) [rad/s]; power is
the same in both bases, u . (dq2, dq3) = tau . w.

Torque figures a person compares with a real motor (bounds, costs, peaks,
saturation) are in the motor basis by default; :data:`BASES` names both.
"""

from __future__ import annotations

import numpy as np

BASES = ("motor", "seed")
"""Torque bases: ``motor`` (tau_stance, tau_swing) and ``seed`` (u2, u3)."""

DEFAULT_BASIS = "motor"

SEED_TO_MOTOR = np.array([[-1.0, -1.0], [1.0, 0.0]])
"""tau = SEED_TO_MOTOR @ u."""

MOTOR_TO_SEED = np.array([[0.0, 1.0], [-1.0, -1.0]])
"""u = MOTOR_TO_SEED @ tau (the inverse of :data:`SEED_TO_MOTOR`)."""


def check_basis(basis: str) -> str:
    """``basis`` if it is one of :data:`BASES`, else ValueError naming the choices."""
    if basis not in BASES:
        raise ValueError(f"torque basis must be one of {', '.join(BASES)}, got {basis!r}")
    return basis


def to_motor(u: np.ndarray) -> np.ndarray:
    """Motor torques (tau_stance, tau_swing) [N m] from seed-basis u = (u2, u3), shape (..., 2)."""
    u = np.asarray(u, dtype=float)
    return np.stack([-(u[..., 0] + u[..., 1]), u[..., 0]], axis=-1)


def to_seed(tau: np.ndarray) -> np.ndarray:
    """Seed-basis u = (u2, u3) [N m] from motor torques (tau_stance, tau_swing), shape (..., 2)."""
    tau = np.asarray(tau, dtype=float)
    return np.stack([tau[..., 1], -(tau[..., 0] + tau[..., 1])], axis=-1)


def motor_rates(dq: np.ndarray) -> np.ndarray:
    """Motor joint rates (stance leg - torso, swing leg - torso) [rad/s] from seed rates dq (..., 3)."""
    dq = np.asarray(dq, dtype=float)
    return np.stack([-dq[..., 2], dq[..., 1] - dq[..., 2]], axis=-1)


def in_basis(u: np.ndarray, basis: str = DEFAULT_BASIS) -> np.ndarray:
    """Seed-basis torques ``u`` (..., 2) expressed in ``basis`` [N m]."""
    return to_motor(u) if check_basis(basis) == "motor" else np.asarray(u, dtype=float)


def peak(u: np.ndarray, basis: str = DEFAULT_BASIS) -> float:
    """Largest |component| of seed-basis torques ``u`` (..., 2) in ``basis`` [N m] (0 if empty)."""
    a = np.abs(in_basis(u, basis))
    return float(np.max(a)) if a.size else 0.0
