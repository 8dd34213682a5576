"""The floating-base coordinates of the generated MJCF and URDF, from the model's own coordinates.

The MJCF (:mod:`walker_mj.robot.mjcf`) and the URDF (:mod:`walker_mj.robot.urdf`) share one set of coordinates
(``nq = nv = 3 + 2 N``)::

    (root_x, root_z, root_pitch, hip_0, knee_0, ..., hip_1, knee_1, ...)

``root_x, root_z``: the hip's position, ``root_z`` from the straight-legged height (zero: standing upright);
``root_pitch``: the torso's angle, counter-clockwise seen from -y, 0 = upright (``phi_torso - pi``); then each leg's
joint angles psi (:meth:`PlanarModel.motor_angles`), leg 0 first.  The model's extended coordinates
``qe = (q, x_st, y_st)`` map to them by ``qpos = f(qe)``, nonlinear only in the hip's position, so that with
``J = df/dqe`` the two descriptions satisfy ``De = J^T M J`` and ``He = J^T (M dJ/dt dqe + bias)`` (M, bias: the
engine's mass matrix and bias forces).
"""

from __future__ import annotations

import numpy as np

from walker_mj.model.planar import PlanarModel


def _leg_rows(model: PlanarModel, stance: int) -> np.ndarray:
    """Order of the motor rows so that leg 0's joints come first."""
    if stance not in (0, 1):
        raise ValueError(f"stance must be leg 0 or 1, got {stance!r}")
    N = model.robot.n_links
    rows = np.arange(2 * N)
    return rows if stance == 0 else np.r_[rows[N:], rows[:N]]


def floating_qpos(model: PlanarModel, q: np.ndarray, base: np.ndarray = (0.0, 0.0), stance: int = 0) -> np.ndarray:
    """The engines' generalised positions of the state (q, stance frame at ``base``), (nq,)."""
    q = np.asarray(q, dtype=float)
    hip = np.asarray(base, dtype=float) + model.hip(q)
    pitch = model.phi(q)[model.tree.torso] - np.pi
    psi = model.motor_angles(q)[_leg_rows(model, stance)]
    return np.r_[hip[0], hip[1] - model.robot.leg_length, pitch, psi]


def floating_jacobian(model: PlanarModel, q: np.ndarray, stance: int = 0) -> np.ndarray:
    """J = d qpos / d qe, shape (nv, n + 2)."""
    n = model.n
    J = np.zeros((n + 2, n + 2))
    J[:2, :n] = model.point_jacobian("hip", q)
    J[:2, n:] = np.eye(2)
    J[2, :n] = model.W[model.tree.torso]
    J[3:, :n] = model.T[_leg_rows(model, stance)]
    return J


def floating_qvel(
    model: PlanarModel, q: np.ndarray, dq: np.ndarray, base_velocity: np.ndarray = (0.0, 0.0), stance: int = 0
) -> np.ndarray:
    """The engines' generalised velocities J dqe, (nv,)."""
    return floating_jacobian(model, q, stance) @ np.r_[np.asarray(dq, dtype=float), base_velocity]


def floating_bias(model: PlanarModel, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """dJ/dt dqe, (nv,): the hip's centripetal acceleration, zero in the linear rows."""
    out = np.zeros(model.n + 2)
    out[:2] = model.point_acceleration("hip", q, dq, np.zeros(model.n))
    return out
