"""The full-order Poincare map of the ideal hybrid model (:mod:`walker_mj.sim.planar_ideal`), by finite differences.

The map takes the state right after an impact to the state right after the next one.  Its Jacobian
at the fixed point is taken by central differences on each of the 2 n coordinates; with
feedback linearisation the transverse eigenvalues are small and the largest one is the zero
dynamics' delta^2 (Westervelt et al. 2007, ch. 6).
"""

from __future__ import annotations

import numpy as np

from walker_mj.gait.planar_hzd import PlanarHZD
from walker_mj.sim.planar_ideal import simulate_planar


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
    x_star = np.asarray(x_star, dtype=float)
    if not eps > 0:
        raise ValueError(f"eps must be positive, got {eps!r}")
    cols = []
    for i in range(x_star.size):
        e = np.zeros_like(x_star)
        e[i] = eps
        cols.append((step_map(hzd, x_star + e, kp, kd) - step_map(hzd, x_star - e, kp, kd)) / (2 * eps))
    return np.column_stack(cols)
