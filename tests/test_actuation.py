"""The actuation map between the seed's generalised forces and the two hip motors."""

import numpy as np

from walker_mj.model.actuation import to_motor


def test_power_is_the_same_in_both_bases(rng):
    """u . (dq2, dq3) equals tau . w (each motor's torque times its own joint rate) to 1e-10 W."""
    u = rng.normal(scale=30.0, size=(50, 2))
    dq = rng.normal(scale=2.0, size=(50, 3))
    w = np.stack([-dq[:, 2], dq[:, 1] - dq[:, 2]], axis=-1)  # (stance - torso, swing - torso) rates
    p_seed = np.einsum("ni,ni->n", u, dq[:, 1:])
    p_motor = np.einsum("ni,ni->n", to_motor(u), w)
    np.testing.assert_allclose(p_motor, p_seed, atol=1e-10)


def test_motor_map_matches_the_mujoco_actuators(model, rng):
    """B u equals the generalised force of the motor torques through the motor joints' Jacobian (virtual work)."""
    # motor joint angles (stance - torso, swing - torso) = (-q3, q2 - q3): Jacobian W (2 x 3)
    W = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, -1.0]])
    for u in rng.normal(scale=20.0, size=(10, 2)):
        np.testing.assert_allclose(W.T @ to_motor(u), model.B @ u, atol=1e-12)
