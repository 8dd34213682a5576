"""The full-order Poincare map of the ideal hybrid model (:mod:`walker_mj.sim.planar_ideal`), by finite differences.

The map takes the state right after an impact to the state right after the next one.  Its Jacobian at the fixed point
is taken by central differences on each of the 2 n coordinates; with feedback linearisation the transverse
eigenvalues are small and the largest one is the zero dynamics' delta^2 (Westervelt et al. 2007, ch. 6).
:func:`gait_fixed_point` finds the fixed point under any controller of a gait (its impact-aware correction included)
in the generic ideal engine: ``walker-mj evaluate``'s full-order orbit, for any robot.
"""

from __future__ import annotations

import math

import numpy as np

from walker_mj.exceptions import SimulationError
from walker_mj.gait.planar_hzd import PlanarHZD
from walker_mj.sim.planar_ideal import simulate_planar
from walker_mj.sim.robot_engines import run_ideal


def step_map(hzd: PlanarHZD, x: np.ndarray, kp: float, kd: float) -> np.ndarray:
    """Post-impact state (q+, dq+) after one step from the post-impact state x."""
    n = hzd.model.n
    walk = simulate_planar(hzd, x[:n], x[n:], steps=1, kp=kp, kd=kd)
    if walk.status != "ok":
        raise ValueError(f"x: the step from this state ends with status {walk.status!r}")
    q, dq, _ = hzd.model.impact(walk.q_minus[0], walk.dq_minus[0])
    return np.concatenate([q, dq])


def poincare_jacobian(
    hzd: PlanarHZD, x_star: np.ndarray, kp: float = 400.0, kd: float = 40.0, eps: float = 1e-6
) -> np.ndarray:
    """d P / d x at x_star (central differences, step eps), (2 n, 2 n)."""
    if not eps > 0:
        raise ValueError(f"eps must be positive, got {eps!r}")
    return _central(lambda x: step_map(hzd, x, kp, kd), np.asarray(x_star, dtype=float), eps)


def _central(f, x: np.ndarray, eps: float) -> np.ndarray:
    """d f / d x at x by central differences of step eps on each coordinate, (f.size, x.size)."""
    return np.column_stack([(f(x + e) - f(x - e)) / (2 * eps) for e in eps * np.eye(x.size)])


POINCARE_SETTINGS = {"rtol": 1e-11, "atol": 1e-11, "mu": math.inf}
"""The ideal engine's settings for the full-order map's steps: tolerances tighter than a walk's (the map is
differenced), and no friction limit (the map is the hybrid model's; whether its orbit slips is judged apart)."""


def gait_step(gait, ctrl, x: np.ndarray, settings: dict | None = None) -> tuple[np.ndarray, object]:
    """One step of the full-order closed-loop map under ``ctrl`` (any controller of the gait, its impact-aware
    correction included) in the generic ideal engine (:func:`~walker_mj.sim.robot_engines.run_ideal`) from the
    post-impact state x = (q+, dq+): (the next post-impact state, the step's record).

    Raises:
        SimulationError: the step does not end in a touchdown (its status and message).
    """
    n = gait.hzd.model.n
    run = run_ideal(gait, 1, ctrl, start=(x[:n], x[n:]), settings=POINCARE_SETTINGS | (settings or {}))
    if run.status != "ok" or not run.steps:
        raise SimulationError(f"Poincare map: the step did not complete ({run.status}: {run.message})")
    st = run.steps[0]
    q, dq, _ = gait.hzd.model.impact(np.array(st.q_minus), np.array(st.dq_minus))
    return np.concatenate([q, dq]), st


def gait_jacobian(gait, ctrl, x: np.ndarray, eps: float = 1e-6) -> np.ndarray:
    """d P / d x of :func:`gait_step`'s map at x (central differences), (2 n, 2 n)."""
    return _central(lambda z: gait_step(gait, ctrl, z)[0], x, eps)


def gait_fixed_point(gait, ctrl, x0: np.ndarray, tol: float = 1e-10, max_iter: int = 20, eps: float = 1e-6) -> dict:
    """The fixed point of the full-order map under ``ctrl`` by Newton's method (chord variant: the Jacobian refreshed
    when the iteration contracts slowly, and at the fixed point), from the post-impact state x0: {"x": (q+, dq+),
    "record": the step from it, "jacobian", "eigenvalues" (by modulus, largest first), "residual", "iterations"}; one
    eigenvalue is ~0 (the map's image lies on the impact surface).

    Raises:
        SimulationError: a step fails, or Newton does not converge to ``tol`` in ``max_iter`` iterations.
    """
    x = np.asarray(x0, dtype=float).copy()
    J, x_at_J, last = gait_jacobian(gait, ctrl, x, eps), x.copy(), np.inf
    for it in range(1, max_iter + 1):
        F = gait_step(gait, ctrl, x)[0] - x
        if float(np.linalg.norm(F)) < tol:
            break
        if np.linalg.norm(F) > 0.5 * last:  # slow contraction: refresh the Jacobian
            J, x_at_J = gait_jacobian(gait, ctrl, x, eps), x.copy()
        last = float(np.linalg.norm(F))
        x = x - np.linalg.solve(J - np.eye(x.size), F)
    else:
        raise SimulationError("Poincare map: Newton iteration did not converge")
    if np.linalg.norm(x - x_at_J) > 1e-5:
        J = gait_jacobian(gait, ctrl, x, eps)
    Px, record = gait_step(gait, ctrl, x)
    eig = np.linalg.eigvals(J)
    return {
        "x": x,
        "record": record,
        "jacobian": J,
        "eigenvalues": eig[np.argsort(-np.abs(eig))],
        "residual": float(np.linalg.norm(Px - x)),
        "iterations": it,
    }
