"""Gait optimisation on the robot-generic HZD (:mod:`walker_mj.gait.planar_hzd`), FROST's RABBIT problem.

Decision vector ``x = (q-, alpha_2 .. alpha_{M-1} (row-major), zeta-)``: the pre-impact
configuration, the free Bezier coefficients and the zero dynamics' pre-impact energy.  The
impact-invariant constraints follow from q- (:func:`~walker_mj.gait.planar_hzd.impact_invariant`).

Equalities: the swing foot on the ground at q-, the zero dynamics' fixed point
``zeta- = delta^2 zeta- - V(theta-)`` (so the orbit is exactly periodic), the mean speed.
Inequalities on the phase grid: zeta > 0 and kappa1 of one sign (the step crosses), motor
torques within the bound, the stance force in the friction cone, the knees within their
limits (no hyperextension), the swing foot above the ground and at least ``clearance`` high at
mid-stance, the step time in its range, the swing foot descending at touchdown, the impact
impulse in the friction cone and the new swing foot lifting off.  Cost: the integral of
|tau|^2 over the step (tau the joint torques of the motors, model.B_motor).  scipy's SLSQP
with finite differences.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
from scipy.optimize import minimize

from walker_mj.gait.planar_hzd import PlanarHZD, PlanarZeroDynamics, impact_invariant
from walker_mj.model.planar import PlanarModel


@dataclasses.dataclass(frozen=True)
class GaitProblem:
    """FROST's RABBIT problem (ayonga/frost-dev example/rabbit) and the design's resolution."""

    speed: float = 0.75
    """Mean forward speed [m/s]."""
    clearance: float = 0.1
    """Swing foot height at mid-stance (s = 1/2), at least [m]."""
    torque_max: float = 100.0
    """|tau| bound on each motor's joint torque [N m]."""
    step_time: tuple[float, float] = (0.25, 0.75)
    """Step duration range [s]."""
    mu: float = 0.6
    """Friction coefficient (stance force and impact impulse)."""
    degree: int = 5
    """Bezier degree M."""
    n_grid: int = 41
    """Phase-grid points (odd)."""
    margin: float = 1e-3
    """Margin kept at the design grid's nodes on the knee limits [rad] and the friction cone [in m g], so that
    the constraints also hold between the nodes (checked on a 201-point grid)."""


def unpack(model: PlanarModel, problem: GaitProblem, x: np.ndarray) -> tuple[PlanarHZD, float]:
    """(hzd, zeta-) from a decision vector."""
    n, M = model.n, problem.degree
    x = np.asarray(x, dtype=float)
    if x.shape != (n + (n - 1) * (M - 2) + 1,):
        raise ValueError(f"x must have {n + (n - 1) * (M - 2) + 1} entries, got shape {x.shape}")
    interior = x[n:-1].reshape(n - 1, M - 2)
    return impact_invariant(model, x[:n], interior), float(x[-1])


def pack(hzd: PlanarHZD, zeta_minus: float) -> np.ndarray:
    """The decision vector of an impact-invariant HZD (inverse of :func:`unpack`)."""
    q_minus = hzd.surface(np.array(hzd.theta_minus))[0]
    return np.concatenate([q_minus, hzd.alpha[:, 2:-1].ravel(), [zeta_minus]])


def evaluate(model: PlanarModel, problem: GaitProblem, x: np.ndarray) -> dict:
    """Cost, equality and inequality vectors (>= 0) and the gait's metrics at x."""
    hzd, zm = unpack(model, problem, x)
    zd = PlanarZeroDynamics.build(hzd, problem.n_grid)
    orb = zd.orbit(zm, floor=1e-6)
    q_minus, q = zd.q[-1], zd.q
    step = float(model.step_advance(q_minus))
    T = orb["period"]
    foot = model.swing_foot(q)
    knees = model.motor_angles(q)[:, 1::2]  # (stance knee, swing knee) for legs of two links
    knee = [j for j in model.robot.joints if j.name == "knee"][0]
    F, tmax, mu = orb["force"], problem.torque_max, problem.mu
    dqe, F2 = model.impact_extended(q_minus, orb["dq"][-1])
    lift = model.point_velocity("swing_foot", model.RELABEL @ q_minus, dqe[: model.n] @ model.RELABEL.T)[1]
    descend = model.point_velocity("swing_foot", q_minus, orb["dq"][-1])[1]
    mid = problem.n_grid // 2
    eq = np.array([foot[-1, 1], (zm * (1.0 - zd.delta2) + zd.V[-1]), (step - problem.speed * T)])
    ineq = np.concatenate([
        zd.zeta(zm) - 1e-3, np.sign(zd.kappa1[-1]) * zd.kappa1 - 0.05,
        (tmax - orb["tau"].ravel()) / tmax, (tmax + orb["tau"].ravel()) / tmax,
        (mu * F[:, 1] - np.abs(F[:, 0])) / (model.m_total * model.g) - problem.margin,
        knees.ravel() - knee.lower - problem.margin, knee.upper - knees.ravel() - problem.margin,
        foot[1:-1, 1], [foot[mid, 1] - problem.clearance],
        [T - problem.step_time[0], problem.step_time[1] - T, step - 0.05],
        [-descend, lift, F2[1] / (model.m_total * 1.0), (mu * F2[1] - abs(F2[0])) / model.m_total],
    ])
    metrics = {"cost_per_step": orb["cost"], "cost_per_distance": orb["cost"] / step if step > 0 else np.inf,
               "period": T, "step_length": step, "speed": step / T, "peak_torque": float(np.abs(orb["tau"]).max()),
               "clearance_mid": float(foot[mid, 1]), "delta2": zd.delta2, "zeta_minus": zm,
               "min_friction_margin": float(np.min(mu * F[:, 1] - np.abs(F[:, 0]))),
               "max_knee": float(knees.max()), "min_knee": float(knees.min())}
    return {"cost": orb["cost"], "eq": eq, "ineq": ineq, "metrics": metrics, "hzd": hzd}


def initial_guess(model: PlanarModel, problem: GaitProblem, half_angle: float = 0.2, knee: float = 0.3,
                  lean: float = 0.1, lift_knee: float = 1.2) -> np.ndarray:
    """A symmetric starting point: legs at +-half_angle, knees bent, torso leaning, swing knee bent mid-step."""
    n, M = model.n, problem.degree
    c = np.array([1.0, 0.5, 0.0, 0.0, 0.0])
    # stance leg ahead of the hip, shin phi0 and thigh phi0 + q1; the knee angle q1 = +knee flexes
    q_minus = np.zeros(n)
    q_minus[1] = knee if model.motor_angles(np.r_[0.0, knee, 0.0, 0.0, np.pi])[1] < 0 else -knee
    q_minus[0] = -half_angle - 0.5 * q_minus[1]
    # swing leg: the mirror image (its line at +half_angle), same flexion
    phi_st_thigh = q_minus[0] + q_minus[1]
    q_minus[3] = -q_minus[1]  # the swing leg's knee coordinate runs down the leg: opposite sign
    phi_sw_thigh = half_angle - 0.5 * q_minus[3]
    q_minus[2] = phi_sw_thigh - phi_st_thigh
    q_minus[4] = np.pi - lean - phi_st_thigh
    assert abs(float(c @ q_minus) + half_angle) < 1e-12
    q_plus = model.RELABEL @ q_minus
    s = np.arange(2, M) / M
    interior = (1 - s) * q_plus[1:, None] + s * q_minus[1:, None]
    interior[2] += lift_knee * np.sign(q_minus[3]) * np.sin(np.pi * s)  # swing knee folds mid-step
    x = np.concatenate([q_minus, interior.ravel(), [0.0]])
    hzd, _ = unpack(model, problem, x)
    zd = PlanarZeroDynamics.build(hzd, problem.n_grid)
    x[-1] = max(-zd.V[-1] / (1.0 - zd.delta2), 1.0) if zd.delta2 < 1 else 1.0
    return x


def optimize_gait(model: PlanarModel, problem: GaitProblem = GaitProblem(), x0: np.ndarray | None = None,
                  maxiter: int = 300) -> dict:
    """SLSQP on :func:`evaluate` (finite differences); returns x, metrics, scipy's result and the wall time."""
    x0 = initial_guess(model, problem) if x0 is None else np.asarray(x0, dtype=float)
    cache: dict[bytes, dict] = {}

    def ev(x: np.ndarray) -> dict:
        key = x.tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = evaluate(model, problem, x)
        return cache[key]

    scale = 1e-3  # cost [N^2 m^2 s] to order one
    t0 = time.perf_counter()
    res = minimize(lambda x: scale * ev(x)["cost"], x0, method="SLSQP",
                   constraints=[{"type": "eq", "fun": lambda x: ev(x)["eq"]},
                                {"type": "ineq", "fun": lambda x: ev(x)["ineq"]}],
                   options={"maxiter": maxiter, "ftol": 1e-9})
    wall = time.perf_counter() - t0
    out = evaluate(model, problem, res.x)
    return {"x": res.x, "result": res, "wall_s": wall, "metrics": out["metrics"], "hzd": out["hzd"],
            "max_eq": float(np.abs(out["eq"]).max()), "min_ineq": float(out["ineq"].min())}
