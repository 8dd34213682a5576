"""The general planar model: the three-link closed form reproduced, and the physics of any described biped."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from conftest import chain_robot
from walker_mj.model.planar import PlanarModel
from oracle.three_link import RELABEL, ThreeLinkModel
from walker_mj.params import WalkerParams
from walker_mj.robot import load_robot, three_link_description

TOL = 1e-12


def _close(a, b, tol=TOL):
    """|a - b| <= tol times the quantity's scale (at least 1)."""
    a, b = np.asarray(a), np.asarray(b)
    return np.abs(a - b).max() <= tol * max(1.0, np.abs(a).max())


@pytest.fixture(params=[0.0, 0.15], ids=["point", "arc"])
def pair(request):
    """The three-link closed form and the general model of its description (point and arc feet)."""
    p = WalkerParams(foot_radius=request.param)
    return ThreeLinkModel(p), PlanarModel(three_link_description(p))


def _states(rng, n, count=40):
    return (rng.uniform(-1.5, 1.5, (count, n)) + np.r_[0.0, np.zeros(n - 2), np.pi], rng.uniform(-3.0, 3.0, (count, n)))


def test_three_link_dynamics_unchanged(pair, rng):
    """D, C dq, G, H, B, De, He and dD/dq1 equal the three-link closed form to 1e-12 at random states."""
    old, new = pair
    q, dq = _states(rng, 3)
    assert _close(old.D(q), new.D(q)) and _close(old.G(q), new.G(q)) and _close(old.De(q), new.De(q))
    assert _close(np.einsum("...ab,...b->...a", old.C(q, dq), dq), np.einsum("...ab,...b->...a", new.C(q, dq), dq))
    assert _close(old.H(q, dq), new.H(q, dq)) and _close(old.He(q, dq), new.He(q, dq))
    assert _close(old.dD_dq1(q), new.dD_dq1(q))
    assert np.array_equal(old.B, new.B) and np.array_equal(RELABEL, new.RELABEL)


def test_three_link_impact_and_kinematics_unchanged(pair, rng):
    """The impact map (q+, dq+, impulse), swing-foot position and Jacobians, step advance equal the closed form to 1e-12."""
    old, new = pair
    q, dq = _states(rng, 3)
    for a, b in zip(old.impact(q, dq), new.impact(q, dq)):
        assert _close(a, b)
    assert _close(old.impact_matrix(q), new.impact_matrix(q))
    assert _close(old.swing_foot(q), new.swing_foot(q)) and _close(old.E2(q), new.E2(q))
    assert _close(old.point_jacobian("swing_foot", q), new.point_jacobian("swing_foot", q))
    assert _close(old.step_advance(q), new.step_advance(q)) and _close(old.com(q), new.com(q))
    assert _close(old.energy(q, dq), new.energy(q, dq)) and _close(
        old.angular_momentum(q, dq), new.angular_momentum(q, dq)
    )


MODELS = {
    "rabbit": lambda: PlanarModel(load_robot("rabbit")),
    "chain3_arc": lambda: PlanarModel(chain_robot(3, 0.05)),
    "chain2": lambda: PlanarModel(chain_robot(2)),
}


@pytest.fixture(params=sorted(MODELS))
def planar(request):
    """RABBIT and two made-up bipeds (legs of 2 and 3 links, one with arc feet)."""
    return MODELS[request.param]()


def test_relabel_is_an_involution_that_swaps_the_legs(planar, rng):
    """Relabelling twice is the identity; once swaps the legs' absolute angles and keeps the torso's."""
    R, t = planar.RELABEL, planar.tree
    assert np.array_equal(R @ R, np.eye(planar.n))
    q = rng.normal(size=planar.n)
    phi, phi_plus = planar.phi(q), planar.phi(R @ q)
    assert np.allclose(phi_plus[t.stance], phi[t.swing], atol=1e-14) and np.isclose(phi_plus[t.torso], phi[t.torso])


def test_inertia_symmetric_positive_and_skew_property(planar, rng):
    """D is symmetric positive definite and dD/dt - 2C is skew-symmetric (central differences, 1e-6)."""
    q, dq = _states(rng, planar.n, 5)
    D = planar.D(q)
    assert np.allclose(D, np.swapaxes(D, -1, -2), atol=1e-14) and np.all(np.linalg.eigvalsh(D) > 0)
    h = 1e-6
    Ddot = (planar.D(q + h * dq) - planar.D(q - h * dq)) / (2 * h)
    N = Ddot - 2 * planar.C(q, dq)
    assert np.abs(N + np.swapaxes(N, -1, -2)).max() < 1e-6


def test_jacobians_match_finite_differences(planar, rng):
    """Point Jacobians and the gravity vector are the derivatives of positions and potential (central differences)."""
    q = _states(rng, planar.n, 1)[0][0]
    h = 1e-6
    for name in ("hip", "swing_foot", f"{planar.robot.torso.name}_com"):
        fd = np.stack(
            [(planar.point(name, q + h * e) - planar.point(name, q - h * e)) / (2 * h) for e in np.eye(planar.n)],
            axis=-1,
        )
        assert np.abs(fd - planar.point_jacobian(name, q)).max() < 1e-8
    fd = np.array([(planar.potential(q + h * e) - planar.potential(q - h * e)) / (2 * h) for e in np.eye(planar.n)])
    assert np.abs(fd - planar.G(q)).max() < 1e-6 * max(1.0, np.abs(fd).max())


def test_motor_inputs_are_virtual_work(planar, rng):
    """B_motor^T dq is the motor joints' rates (virtual work), and the armature term is T^T diag(a) T."""
    q, dq = _states(rng, planar.n, 1)
    h = 1e-6
    rates = (planar.motor_angles(q[0] + h * dq[0]) - planar.motor_angles(q[0] - h * dq[0])) / (2 * h)
    assert np.allclose(planar.B_motor.T @ dq[0], rates, atol=1e-8)
    bare = PlanarModel(
        dataclasses.replace(
            planar.robot, joints=tuple(dataclasses.replace(j, rotor_inertia=0.0) for j in planar.robot.joints)
        )
    )
    extra = planar.D(q[0]) - bare.D(q[0])
    assert np.allclose(extra, planar.T.T @ np.diag(planar.armature) @ planar.T, atol=1e-13)


def test_unactuated_flow_conserves_energy(planar):
    """Integrating the unactuated single-support flow for 0.5 s keeps the energy to 1e-8 of its scale."""
    from scipy.integrate import solve_ivp

    n = planar.n
    q0 = np.r_[0.1, np.full(n - 2, -0.2), np.pi + 0.1]
    dq0 = np.linspace(-1.0, 1.0, n)

    def f(_t, x):
        return np.r_[x[n:], planar.accel(x[:n], x[n:])]

    sol = solve_ivp(f, (0.0, 0.5), np.r_[q0, dq0], rtol=1e-12, atol=1e-12, method="DOP853")
    E = planar.energy(sol.y[:n].T, sol.y[n:].T)
    assert np.abs(E - E[0]).max() < 1e-8 * np.abs(E).max()


def test_accel_rejects_wrong_input_size(planar):
    """u or tau of the wrong length is a ValueError naming it."""
    with pytest.raises(ValueError, match="^u must have"):
        planar.accel(np.zeros(planar.n), np.zeros(planar.n), np.zeros(planar.n))
    with pytest.raises(ValueError, match="^tau must have"):
        planar.accel(np.zeros(planar.n), np.zeros(planar.n), tau=np.zeros(planar.n))


def test_motor_torques_and_relative_inputs_agree(planar, rng):
    """Motor torques tau act as the relative-coordinate inputs u = T'^T tau (B_motor = B T'^T), batched too."""
    q, dq = _states(rng, planar.n, 4)
    tau = rng.uniform(-50.0, 50.0, (4, planar.n - 1))
    u = tau @ planar.T[:, 1:]
    assert np.allclose(planar.accel(q, dq, tau=tau), planar.accel(q, dq, u=u), atol=1e-10)
    assert np.allclose(planar.input_force(tau=tau)[..., 0], 0.0, atol=1e-12)  # no motor acts on q[0]


def test_model_needs_a_description():
    """PlanarModel of something else is a TypeError naming robot."""
    with pytest.raises(TypeError, match="robot must be"):
        PlanarModel(WalkerParams())


def test_point_acceleration_is_the_derivative_of_velocity(planar, rng):
    """point_acceleration equals the time derivative of point_velocity along (dq, ddq) (central differences)."""
    q, dq = _states(rng, planar.n, 1)
    q, dq, ddq = q[0], dq[0], rng.uniform(-3.0, 3.0, planar.n)
    h = 1e-6
    for name in ("hip", "swing_foot"):
        fd = (
            planar.point_velocity(name, q + h * dq, dq + h * ddq)
            - planar.point_velocity(name, q - h * dq, dq - h * ddq)
        ) / (2 * h)
        assert np.abs(fd - planar.point_acceleration(name, q, dq, ddq)).max() < 1e-7


def test_stance_force_is_the_extended_models_constraint_force(planar, rng):
    """The stance ground reaction equals the extended model's base rows De[n:, :n] ddq + He[n:] (foot pinned)."""
    q, dq = _states(rng, planar.n, 6)
    ddq = rng.uniform(-3.0, 3.0, q.shape)
    n = planar.n
    expected = np.einsum("...ij,...j->...i", planar.De(q)[..., n:, :n], ddq) + planar.He(q, dq)[..., n:]
    assert _close(planar.stance_force(q, dq, ddq), expected)


def test_impact_matrix_is_the_impact_map(planar, rng):
    """impact_matrix (one Schur-complement solve) times dq- is impact()'s dq+ to 1e-12, one state and a batch."""
    q, dq = _states(rng, planar.n, count=8)
    batch = np.einsum("...ij,...j->...i", planar.impact_matrix(q), dq)
    assert _close(batch, planar.impact(q, dq)[1])
    assert _close(planar.impact_matrix(q[0]) @ dq[0], planar.impact(q[0], dq[0])[1])


def test_complex_arguments_continue_the_real_model(planar, rng):
    """Complex-step derivatives of D, H and the impact map equal their central differences (1e-6 relative)."""
    q, dq = _states(rng, planar.n, count=1)
    q, dq, e, h = q[0], dq[0], rng.standard_normal(planar.n), 1e-30
    for fn in (lambda x: planar.D(x), lambda x: planar.H(x, dq), lambda x: planar.impact(x, dq)[1]):
        cs = np.imag(fn(q + 1j * h * e)) / h
        fd = (fn(q + 1e-6 * e) - fn(q - 1e-6 * e)) / 2e-6
        assert np.abs(cs - fd).max() <= 1e-6 * max(1.0, np.abs(fd).max())
