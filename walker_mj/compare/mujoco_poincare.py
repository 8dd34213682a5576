"""MuJoCo's own Poincare map of any robot's gait, by finite differences, against the ideal hybrid model's.

The map takes a pre-impact state z (the swing foot on the floor) to the pre-impact state of the next step in
MuJoCo: its own finite impact (the isolated transient of :func:`walker_mj.compare.robot_impact.transient`, motors
at zero for its fraction of a millisecond), then one step of the closed loop through the registry's MuJoCo engine
started at the state after it (``start``).  Its Jacobian is taken by central differences on the switching
surface's 2 n - 1 coordinates (its tangent configurations and every rate) at the designed pre-impact state, with a
step ``h`` large against the roughness of MuJoCo's step map (the contact starts at a random fraction of a time
step).  Its eigenvalues are compared with those of the ideal map
(:func:`walker_mj.sim.planar_poincare.poincare_jacobian`) at the same gains: the largest modulus, below 1 in both,
says the orbit is stable in each (the zero dynamics' delta^2 in the ideal model under feedback linearisation); the
others are small under feedback linearisation."""

from __future__ import annotations

import numpy as np

from walker_mj.control import controller_for
from walker_mj import engines
from walker_mj.compare import robot_impact
from walker_mj.exceptions import SimulationError

STEP = 1e-2
"""Finite-difference step [rad, rad/s] (MuJoCo's map is not smooth below ~1e-3)."""


def to_surface(model, ctrl, z: np.ndarray) -> np.ndarray:
    """The pre-impact state ``z`` (recorded at MuJoCo's first contact, up to a time step off the floor) carried along
    the ideal closed loop's flow to the swing foot's height zero (first order), as the map's surface needs."""
    n = z.size // 2
    q, dq = z[:n], z[n:]
    vy = float(model.point_jacobian("swing_foot", q)[1] @ dq)
    dt = -float(model.swing_foot(q)[1]) / vy if vy < 0 else 0.0
    return np.concatenate([q + dq * dt, dq + model.accel(q, dq, ctrl.torque(q, dq)) * dt])


def step_map(gait, z: np.ndarray, gains, settings=None) -> np.ndarray:
    """MuJoCo's pre-impact state after one step from the pre-impact state ``z``: its impact transient
    (:func:`walker_mj.compare.robot_impact.transient`), then one step of the walk from the state after it, the next
    touchdown's record carried onto the surface (:func:`to_surface`)."""
    n = z.size // 2
    end = robot_impact.transient(gait, settings, z[:n], z[n:]).end
    run = engines.get("mujoco").run(gait, 1, settings=settings, gains=gains, start=(end["q"], end["dq"]))
    if run.n_steps < 1:
        raise SimulationError(f"MuJoCo step map: the walk from a perturbed state ended {run.status} ({run.message})")
    s = run.steps[0]
    ctrl = controller_for(gait, gains, correction_phase=None)
    return to_surface(gait.model(), ctrl, np.r_[s.q_minus, s.dq_minus].astype(float))


def eigen(jac: np.ndarray) -> list[list[float]]:
    """Eigenvalues [re, im] by decreasing modulus."""
    ev = np.linalg.eigvals(jac)
    ev = ev[np.argsort(-np.abs(ev))]
    return [[float(e.real), float(e.imag)] for e in ev]


def section_basis(model, q: np.ndarray) -> np.ndarray:
    """(2 n, 2 n - 1): the switching surface's tangent directions at ``q`` (the configurations that keep the swing
    foot on the floor, to first order) and every rate direction."""
    n = q.size
    row = model.point_jacobian("swing_foot", q)[1].reshape(1, n)
    tangent = np.linalg.svd(row)[2][1:].T  # the null space of d(swing foot height)/dq
    basis = np.zeros((2 * n, 2 * n - 1))
    basis[:n, : n - 1] = tangent
    basis[n:, n - 1 :] = np.eye(n)
    return basis


def on_section(model, x: np.ndarray, joint: int) -> np.ndarray:
    """``x`` with its configuration moved back onto the switching surface (Newton on coordinate ``joint``)."""
    n = x.size // 2
    q = x[:n].copy()
    for _ in range(20):
        height = model.swing_foot(q)[1]
        if abs(height) < 1e-13:
            break
        q[joint] -= height / model.point_jacobian("swing_foot", q)[1, joint]
    return np.concatenate([q, x[n:]])


def mujoco_poincare(gait, gains, settings=None, h: float = STEP) -> dict:
    """Eigenvalues of MuJoCo's step map of ``gait`` (a :class:`~walker_mj.gait.robot_gait.RobotGait`) at its
    designed pre-impact state z*, on the switching surface's 2 n - 1 coordinates (:func:`section_basis`; central
    differences, step ``h``, each perturbed state moved back onto the surface), the largest modulus and the
    fixed-point residual |P(z*) - z*| / |z*|."""
    model = gait.model()
    z = np.r_[gait.q_minus, gait.dq_minus].astype(float)
    n = z.size // 2
    basis = section_basis(model, z[:n])
    onto = np.linalg.pinv(basis)  # the surface's coordinates at z*
    joint = model.robot.n_links  # the swing leg's first joint (:func:`walker_mj.compare.dynamics.touchdown_states`)
    cols = []
    for b in basis.T:
        plus, minus = (step_map(gait, on_section(model, z + sign * h * b, joint), gains, settings) for sign in (1, -1))
        cols.append(onto @ (plus - minus) / (2 * h))
    ev = eigen(np.column_stack(cols))
    residual = float(np.linalg.norm(step_map(gait, z, gains, settings) - z) / np.linalg.norm(z))
    return {"eigenvalues": ev, "dominant": float(np.hypot(*ev[0])), "fixed_point_residual": residual, "h": h}
