"""The seed's walker's actuation map: its generalised forces against the two hip motors.

In the seed's coordinates (q1 stance angle, q2 swing leg and q3 torso relative to the stance leg) the input matrix is
B = [[0, 0], [1, 0], [0, 1]] and the controller's output the *seed basis* u = (u2, u3) [N m].  The *motor basis* is
what the two hip motors (between the torso and each leg) apply [N m]:

    tau_stance = -(u2 + u3)     (on the stance leg, relative to the torso)
    tau_swing  =  u2            (on the swing leg, relative to the torso)

and back u2 = tau_swing, u3 = -(tau_stance + tau_swing); with the motor rates w = (-dq3, dq2 - dq3) [rad/s] the power
is the same in both bases.  Torque figures compared with a real motor (bounds, costs, peaks) are in the motor basis.
"""

from __future__ import annotations

import numpy as np


def to_motor(u: np.ndarray) -> np.ndarray:
    """Motor torques (tau_stance, tau_swing) [N m] from seed-basis u = (u2, u3), shape (..., 2)."""
    u = np.asarray(u, dtype=float)
    return np.stack([-(u[..., 0] + u[..., 1]), u[..., 0]], axis=-1)
