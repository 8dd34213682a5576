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
with the exact (complex-step) Jacobians of :func:`jacobians`, or finite differences.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
from scipy.optimize import minimize

from walker_mj.gait.planar_hzd import PlanarHZD, PlanarZeroDynamics, _cabs, impact_invariant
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
    """(hzd, zeta-) from a decision vector (or a batch of them, (..., size), real or complex)."""
    n, M = model.n, problem.degree
    x = np.asarray(x)
    x = x if np.iscomplexobj(x) else x.astype(float)
    if x.ndim < 1 or x.shape[-1] != n + (n - 1) * (M - 2) + 1:
        raise ValueError(f"x must have {n + (n - 1) * (M - 2) + 1} entries, got shape {x.shape}")
    interior = x[..., n:-1].reshape(x.shape[:-1] + (n - 1, M - 2))
    zm = x[..., -1]
    return impact_invariant(model, x[..., :n], interior), (float(zm) if x.ndim == 1 and zm.dtype == float else zm)


def pack(hzd: PlanarHZD, zeta_minus: float) -> np.ndarray:
    """The decision vector of an impact-invariant HZD (inverse of :func:`unpack`)."""
    q_minus = hzd.surface(np.array(hzd.theta_minus))[0]
    return np.concatenate([q_minus, hzd.alpha[:, 2:-1].ravel(), [zeta_minus]])


def evaluate(model: PlanarModel, problem: GaitProblem, x: np.ndarray) -> dict:
    """Cost, equality and inequality vectors (>= 0) and, for one real x, the gait's metrics at x.

    ``x`` may be a batch (..., size), real or complex; the vectors are then (..., k)."""
    hzd, zm = unpack(model, problem, x)
    zd = PlanarZeroDynamics.build(hzd, problem.n_grid)
    orb = zd.orbit(zm, floor=1e-6)
    q, n = zd.q, model.n
    q_minus, dq_minus = q[..., -1, :], orb["dq"][..., -1, :]
    step = model.step_advance(q_minus)
    T = orb["period"]
    foot = model.swing_foot(q)
    knees = model.motor_angles(q)[..., 1::2]  # (stance knee, swing knee) for legs of two links
    knee = [j for j in model.robot.joints if j.name == "knee"][0]
    F, tau, tmax, mu = orb["force"], orb["tau"], problem.torque_max, problem.mu
    flat = tau.shape[:-2] + (-1,)
    dqe, F2 = model.impact_extended(q_minus, dq_minus)
    lift = model.point_velocity("swing_foot", q_minus @ model.RELABEL.T, dqe[..., :n] @ model.RELABEL.T)[..., 1]
    descend = model.point_velocity("swing_foot", q_minus, dq_minus)[..., 1]
    mid = problem.n_grid // 2
    col = [
        np.asarray(v)[..., None]
        for v in (
            T - problem.step_time[0],
            problem.step_time[1] - T,
            step - 0.05,
            -descend,
            lift,
            F2[..., 1] / model.m_total,
            (mu * F2[..., 1] - _cabs(F2[..., 0])) / model.m_total,
        )
    ]
    eq = np.stack([foot[..., -1, 1], (zm * (1.0 - zd.delta2) + zd.V[..., -1]), (step - problem.speed * T)], axis=-1)
    ineq = np.concatenate(
        [
            zd.zeta(zm) - 1e-3,
            np.sign(np.real(zd.kappa1[..., -1:])) * zd.kappa1 - 0.05,
            (tmax - tau.reshape(flat)) / tmax,
            (tmax + tau.reshape(flat)) / tmax,
            (mu * F[..., 1] - _cabs(F[..., 0])) / (model.m_total * model.g) - problem.margin,
            knees.reshape(flat) - knee.lower - problem.margin,
            knee.upper - knees.reshape(flat) - problem.margin,
            foot[..., 1:-1, 1],
            foot[..., mid : mid + 1, 1] - problem.clearance,
            *col,
        ],
        axis=-1,
    )
    out = {"cost": orb["cost"], "eq": eq, "ineq": ineq, "hzd": hzd}
    if np.ndim(x) == 1 and not np.iscomplexobj(x):
        step = float(step)
        out["metrics"] = {
            "cost_per_step": orb["cost"],
            "cost_per_distance": orb["cost"] / step if step > 0 else np.inf,
            "period": T,
            "step_length": step,
            "speed": step / T,
            "peak_torque": float(np.abs(tau).max()),
            "clearance_mid": float(foot[mid, 1]),
            "delta2": zd.delta2,
            "zeta_minus": zm,
            "min_friction_margin": float(np.min(mu * F[:, 1] - np.abs(F[:, 0]))),
            "max_knee": float(knees.max()),
            "min_knee": float(knees.min()),
        }
    return out


def jacobians(model: PlanarModel, problem: GaitProblem, x: np.ndarray, h: float = 1e-30) -> dict:
    """:func:`evaluate`'s cost, eq and ineq at x with their exact derivatives d/dx, by the complex step.

    f'(x) e_k = Im f(x + i h e_k) / h (Squire and Trapp, SIAM Review 40(1), 1998): every function of
    :func:`evaluate` is real-analytic where it is differentiable (|a| continued as a sign(Re a)), so
    with h = 1e-30 the truncation error (h^2 f^(3) / 6) is far below rounding and no difference is
    taken: the derivatives are exact to rounding.  All size(x) directions run as one complex batch.

    Returns:
        {"cost", "eq", "ineq": values at x; "d_cost" (size,), "d_eq", "d_ineq" (k, size)}.
    """
    x = np.asarray(x, dtype=float)
    out = evaluate(model, problem, x + 1j * h * np.eye(x.size))
    res = {}
    for key in ("cost", "eq", "ineq"):
        v = np.asarray(out[key])
        res[key] = np.real(v[0])
        res["d_" + key] = np.imag(v).T / h
    return res


def initial_guess(
    model: PlanarModel,
    problem: GaitProblem,
    half_angle: float = 0.2,
    knee: float = 0.3,
    lean: float = 0.1,
    lift_knee: float = 1.2,
) -> np.ndarray:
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


GRADIENTS = ("complex-step", "finite-difference")
"""How :func:`optimize_gait` differentiates: exact complex-step Jacobians (:func:`jacobians`, the default) or
scipy's forward differences (the original design's, kept for the side-by-side timing)."""


def optimize_gait(
    model: PlanarModel,
    problem: GaitProblem = GaitProblem(),
    x0: np.ndarray | None = None,
    maxiter: int = 300,
    gradients: str = "complex-step",
) -> dict:
    """SLSQP on :func:`evaluate`; returns x, metrics, scipy's result and the wall time."""
    if gradients not in GRADIENTS:
        raise ValueError(f"gradients must be one of {GRADIENTS}, got {gradients!r}")
    x0 = initial_guess(model, problem) if x0 is None else np.asarray(x0, dtype=float)
    cache: dict[tuple, dict] = {}

    def ev(x: np.ndarray, jac: bool = False) -> dict:
        key = (x.tobytes(), jac)
        if key not in cache:
            cache.clear()
            cache[key] = jacobians(model, problem, x) if jac else evaluate(model, problem, x)
        return cache[key]

    scale = 1e-3  # cost [N^2 m^2 s] to order one
    exact = gradients == "complex-step"
    cons = [{"type": kind, "fun": (lambda x, k=kind: ev(x, exact)[k])} for kind in ("eq", "ineq")]
    kwargs = {}
    if exact:
        kwargs["jac"] = lambda x: scale * ev(x, True)["d_cost"]
        for con in cons:
            con["jac"] = lambda x, k=con["type"]: ev(x, True)["d_" + k]
    t0 = time.perf_counter()
    res = minimize(
        lambda x: scale * ev(x, exact)["cost"],
        x0,
        method="SLSQP",
        constraints=cons,
        options={"maxiter": maxiter, "ftol": 1e-9},
        **kwargs,
    )
    wall = time.perf_counter() - t0
    out = evaluate(model, problem, res.x)
    return {
        "x": res.x,
        "result": res,
        "wall_s": wall,
        "metrics": out["metrics"],
        "hzd": out["hzd"],
        "max_eq": float(np.abs(out["eq"]).max()),
        "min_ineq": float(out["ineq"].min()),
    }
