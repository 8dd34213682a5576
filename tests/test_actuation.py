"""The actuation map between the seed's generalised forces and the two hip motors."""

import numpy as np
import pytest

from walker_mj.model.actuation import (
    MOTOR_TO_SEED,
    SEED_TO_MOTOR,
    check_basis,
    in_basis,
    motor_rates,
    peak,
    to_motor,
    to_seed,
)


def test_maps_are_inverse(rng):
    """to_seed(to_motor(u)) = u and to_motor(to_seed(tau)) = tau to 1e-12, and the matrices are inverse."""
    u = rng.normal(scale=30.0, size=(50, 2))
    np.testing.assert_allclose(to_seed(to_motor(u)), u, atol=1e-12)
    np.testing.assert_allclose(to_motor(to_seed(u)), u, atol=1e-12)
    np.testing.assert_allclose(SEED_TO_MOTOR @ MOTOR_TO_SEED, np.eye(2), atol=0)
    np.testing.assert_allclose(to_motor(u), u @ SEED_TO_MOTOR.T, atol=1e-12)


def test_power_is_the_same_in_both_bases(rng):
    """u . (dq2, dq3) equals tau . w (each motor's torque times its own joint rate) to 1e-10 W."""
    u = rng.normal(scale=30.0, size=(50, 2))
    dq = rng.normal(scale=2.0, size=(50, 3))
    p_seed = np.einsum("ni,ni->n", u, dq[:, 1:])
    p_motor = np.einsum("ni,ni->n", to_motor(u), motor_rates(dq))
    np.testing.assert_allclose(p_motor, p_seed, atol=1e-10)


def test_motor_map_matches_the_mujoco_actuators(model, rng):
    """B u equals the generalised force of the motor torques through the motor joints' Jacobian (virtual work)."""
    # motor joint angles (stance - torso, swing - torso) = (-q3, q2 - q3): Jacobian W (2 x 3)
    W = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, -1.0]])
    for u in rng.normal(scale=20.0, size=(10, 2)):
        np.testing.assert_allclose(W.T @ to_motor(u), model.B @ u, atol=1e-12)


def test_peak_and_basis_names():
    """peak() reads the largest motor or seed component; an unknown basis is refused."""
    u = np.array([[10.0, 5.0], [-3.0, 1.0]])
    assert peak(u, "seed") == 10.0
    assert peak(u, "motor") == 15.0  # tau_stance = -(10 + 5)
    np.testing.assert_allclose(in_basis(u, "seed"), u)
    with pytest.raises(ValueError):
        check_basis("joint")
