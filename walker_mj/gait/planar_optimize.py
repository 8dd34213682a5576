"""Gait optimisation on the robot-generic HZD (:mod:`walker_mj.gait.planar_hzd`), FROST's RABBIT problem, for
any robot of the family with legs of one or more links (point or arc feet).

Decision vector ``x = (q-, alpha_2 .. alpha_{M-1} (row-major), zeta-)``; alpha_0, alpha_1 and theta+- follow by
impact invariance (:func:`~walker_mj.gait.planar_hzd.impact_invariant`).  Equalities: the swing foot on the
ground at q-, the zero dynamics' fixed point ``zeta- = delta^2 zeta- - V(theta-)`` (exactly periodic), the mean
speed.  Inequalities on the phase grid (:func:`evaluate`'s ``ineq_names``): the step crosses, motor torques,
friction, joint limits, swing-foot height and clearance at ``clearance_phase`` (s, not time: docs/gait_design.md),
step time, touchdown and lift-off, the impact impulse.  Cost: int |tau|^2 dt over the step (tau: the motors'
torques, model.B_motor).  scipy's SLSQP with the exact complex-step Jacobians of :func:`jacobians`.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
from scipy.integrate import simpson
from scipy.optimize import minimize

from walker_mj.gait import planar_phase
from walker_mj.gait.planar_hzd import PlanarHZD, PlanarZeroDynamics, _cabs, impact_invariant
from walker_mj.model.planar import PlanarModel


CONSTRAINT_SETS = ("frost", "seed")
"""The constraint sets of :class:`GaitProblem` (``constraints``)."""

TORQUE_BASES = ("motor", "seed")
"""The bases of :class:`GaitProblem`'s torque bound and cost (``torque_basis``)."""


@dataclasses.dataclass(frozen=True)
class SeedBounds:
    """The fixed bounds of the seed's constraint set (``constraints="seed"``)."""

    delta2_min: float = 0.01
    """Least delta^2 (the restricted Poincare map's eigenvalue)."""
    delta2_max: float = 0.9
    """Largest delta^2 (the orbit attracts with margin)."""
    fy_min: float = 0.05
    """Least stance normal force, in m g."""
    dq1_min: float = 0.2
    """Least |dq[0]| along the step [rad/s] (the orbit exists with margin)."""
    q1_minus_bounds: tuple[float, float] = (-0.6, -0.08)
    """Bounds on q-[0] [rad]."""
    touchdown_vy_min: float = 0.05
    """Least downward swing-foot speed at touchdown [m/s] (it really lands)."""
    liftoff_vy_min: float = 0.02
    """Least upward speed of the new swing foot right after the impact [m/s]."""


SEED_BOUNDS = SeedBounds()


def clearance_profile(s: np.ndarray, peak: float) -> np.ndarray:
    """The seed's clearance profile [m]: 0 before mid-stance, then peak * 16 x^2 (1 - x)^2 (x = 2 s - 1), zero with
    a quadratic onset at s = 1/2 and s = 1 (the foot may come down gently), its peak at s = 3/4."""
    x = np.clip(2.0 * np.asarray(s, dtype=float) - 1.0, 0.0, 1.0)
    return peak * 16.0 * (x * (1.0 - x)) ** 2


@dataclasses.dataclass(frozen=True)
class GaitProblem:
    """FROST's RABBIT problem (ayonga/frost-dev example/rabbit) and the design's resolution."""

    speed: float = 0.75
    """Mean forward speed [m/s]."""
    clearance: float = 0.1
    """Swing foot height at the phase ``clearance_phase``, at least [m]."""
    clearance_phase: float = 0.5
    """Phase s in (0, 1) of the clearance constraint (FROST: mid-step in time; here in the phase variable)."""
    torque_max: float = 100.0
    """|tau| bound on each motor's joint torque [N m] (in ``torque_basis``)."""
    torque_basis: str = "motor"
    """Basis of the torque bound and of the cost: ``motor`` (each motor's torque, model.B_motor) or ``seed`` (the
    torques u on the actuated coordinates q[1:], model.B: the seed's (u2, u3) for its walker)."""
    step_time: tuple[float, float] = (0.25, 0.75)
    """Step duration range [s]."""
    mu: float = 0.6
    """Friction coefficient (stance force and impact impulse)."""
    touchdown_vx_max: float | None = None
    """Bound on the swing foot's |horizontal velocity| at touchdown [m/s] (the seed's set; None: none)."""
    touchdown_vy_max: float | None = None
    """Bound on the swing foot's downward velocity at touchdown [m/s] (None: none)."""
    torso_lean: float = 0.785
    """Largest |torso angle from upright| along the step [rad] (about 45 degrees; without it SLSQP can find gaits
    with the torso hanging below the hip)."""
    degree: int = 5
    """Bezier degree M."""
    n_grid: int = 41
    """Phase-grid points (odd)."""
    constraints: str = "frost"
    """The constraint set: ``frost`` (FROST's RABBIT problem, the cost int |tau|^2 dt per step) or ``seed`` (the
    seed's three-link set on top, with :data:`SEED_BOUNDS`: the clearance
    profile after mid-stance instead of one phase's clearance, for legs of one link the swing leg passing the stance
    leg at mid-step, the bounds on delta^2, the normal force, |dq[0]|, q-[0], the touchdown and lift-off speeds,
    and the seed's cost, eq. 34: int |tau|^2 dt per step length)."""
    margin: float = 1e-3
    """Margin kept at the design grid's nodes on the knee limits [rad] and the friction cone [in m g], so that
    the constraints also hold between the nodes (checked on a 201-point grid)."""

    def __post_init__(self) -> None:
        if not 0.0 < self.clearance_phase < 1.0:
            raise ValueError(f"clearance_phase must be in (0, 1), got {self.clearance_phase!r}")
        if self.n_grid < 3 or self.n_grid % 2 == 0:
            raise ValueError(f"n_grid must be odd and >= 3, got {self.n_grid!r}")
        if self.degree < 3:
            raise ValueError(f"degree must be >= 3, got {self.degree!r}")
        if self.torque_basis not in TORQUE_BASES:
            raise ValueError(f"torque_basis must be one of {', '.join(TORQUE_BASES)}, got {self.torque_basis!r}")
        if self.constraints not in CONSTRAINT_SETS:
            raise ValueError(f"constraints must be one of {', '.join(CONSTRAINT_SETS)}, got {self.constraints!r}")
        lo, hi = self.step_time
        if not 0.0 < lo < hi:
            raise ValueError(f"step_time must be (lower, upper) with 0 < lower < upper [s], got {self.step_time!r}")


def joint_limits(model: PlanarModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(columns of :meth:`~walker_mj.model.planar.PlanarModel.motor_angles` with limits, their lower and upper
    bounds [rad]; -inf / inf where one side is free), both legs."""
    joints = model.robot.joints * 2
    cols = [k for k, j in enumerate(joints) if (j.lower, j.upper) != (None, None)]
    lims = [joints[k] for k in cols]
    lower = np.array([-np.inf if j.lower is None else j.lower for j in lims])
    upper = np.array([np.inf if j.upper is None else j.upper for j in lims])
    return np.array(cols, dtype=int), lower, upper


def _clearance_height(model: PlanarModel, problem: GaitProblem, hzd: PlanarHZD, foot: np.ndarray) -> np.ndarray:
    """The swing foot's height at ``clearance_phase``, (..., 1): the grid's node where the phase is one, else the
    surface evaluated there."""
    node = problem.clearance_phase * (problem.n_grid - 1)
    if abs(node - round(node)) < 1e-12:
        k = int(round(node))
        return foot[..., k : k + 1, 1]
    q = hzd.surface_at_phase(np.array([problem.clearance_phase]))[0]
    return model.swing_foot(q)[..., 1]


def _touchdown_rows(model: PlanarModel, problem: GaitProblem, q_minus, dq_minus) -> list:
    """The optional bounds on the swing foot's velocity at touchdown, as (name, (..., 1) rows) [m/s] (none when
    unset)."""
    v = model.point_velocity("swing_foot", q_minus, dq_minus)
    rows = []
    if problem.touchdown_vx_max is not None:
        rows.append(("touchdown_vx", problem.touchdown_vx_max - _cabs(v[..., 0:1])))
    if problem.touchdown_vy_max is not None:
        rows.append(("touchdown_vy", problem.touchdown_vy_max + v[..., 1:2]))
    return rows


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
    """Cost, equality and inequality vectors (>= 0), ``ineq_names`` (the constraint each inequality row belongs
    to) and, for one real x, the gait's metrics at x.

    ``x`` may be a batch (..., size), real or complex; the vectors are then (..., k)."""
    hzd, zm = unpack(model, problem, x)
    zd = PlanarZeroDynamics.build(hzd, problem.n_grid)
    orb = zd.orbit(zm, floor=1e-6)
    q, n = zd.q, model.n
    q_minus, dq_minus = q[..., -1, :], orb["dq"][..., -1, :]
    step = model.step_advance(q_minus)
    T = orb["period"]
    foot = model.swing_foot(q)
    cols, lower, upper = joint_limits(model)
    angles = model.motor_angles(q)[..., cols]  # the limited joints, both legs (RABBIT: the two knees)
    lo, hi = np.isfinite(lower), np.isfinite(upper)
    F, tmax, mu = orb["force"], problem.torque_max, problem.mu
    tau, cost = _torques_and_cost(hzd, zd, orb, problem.torque_basis)
    flat = tau.shape[:-2] + (-1,)
    dqe, F2 = model.impact_extended(q_minus, dq_minus)
    lift = model.point_velocity("swing_foot", q_minus @ model.RELABEL.T, dqe[..., :n] @ model.RELABEL.T)[..., 1]
    descend = model.point_velocity("swing_foot", q_minus, dq_minus)[..., 1]
    mid = problem.n_grid // 2
    col = [
        (name, np.asarray(v)[..., None])
        for name, v in (
            ("step_time", T - problem.step_time[0]),
            ("step_time", problem.step_time[1] - T),
            ("step_length", step - 0.05),
            ("touchdown_descends", -descend),
            ("liftoff", lift),
            ("impulse_normal", F2[..., 1] / model.m_total),
            ("impulse_friction", (mu * F2[..., 1] - _cabs(F2[..., 0])) / model.m_total),
        )
    ]
    eq = np.stack([foot[..., -1, 1], (zm * (1.0 - zd.delta2) + zd.V[..., -1]), (step - problem.speed * T)], axis=-1)
    seed = problem.constraints == "seed"
    if seed:
        eq, seed_rows = _seed_rows(model, problem, zd, orb, eq, lift, descend)
    frost = [
        ("height", foot[..., 1:-1, 1]),
        ("clearance_at_phase", _clearance_height(model, problem, hzd, foot) - problem.clearance),
    ]
    parts = [
        ("zeta", zd.zeta(zm) - 1e-3),
        ("crossing", np.sign(np.real(zd.kappa1[..., -1:])) * zd.kappa1 - 0.05),
        ("torque", (tmax - tau.reshape(flat)) / tmax),
        ("torque", (tmax + tau.reshape(flat)) / tmax),
        ("friction", (mu * F[..., 1] - _cabs(F[..., 0])) / (model.m_total * model.g) - problem.margin),
        ("joint_limit", (angles[..., lo] - lower[lo]).reshape(flat) - problem.margin),
        ("joint_limit", (upper[hi] - angles[..., hi]).reshape(flat) - problem.margin),
        *([] if seed else frost),
        *col,
        *(seed_rows if seed else []),
        ("torso_lean", problem.torso_lean - _cabs(model.phi(q)[..., model.tree.torso] - np.pi)),
        *_touchdown_rows(model, problem, q_minus, dq_minus),
    ]
    ineq = np.concatenate([rows for _, rows in parts], axis=-1)
    out = {"cost": cost / step if seed else cost, "eq": eq, "ineq": ineq, "hzd": hzd}
    out["ineq_names"] = [name for name, rows in parts for _ in range(np.shape(rows)[-1])]
    if np.ndim(x) == 1 and not np.iscomplexobj(x):
        step = float(step)
        out["metrics"] = {
            "cost_per_step": cost,
            "cost_per_distance": cost / step if step > 0 else np.inf,
            "period": T,
            "step_length": step,
            "speed": step / T,
            "peak_torque": float(np.abs(tau).max()),
            "clearance_mid": float(foot[mid, 1]),
            "clearance_at_phase": float(_clearance_height(model, problem, hzd, foot)[0]),
            "delta2": zd.delta2,
            "zeta_minus": zm,
            "min_friction_margin": float(np.min(mu * F[:, 1] - np.abs(F[:, 0]))),
        }
        knees = model.motor_angles(q)[..., 1::2] if len(model.robot.joints) == 2 else None
        if knees is not None:  # legs of two links: the knees' range (the RABBIT files' metrics)
            out["metrics"].update(max_knee=float(knees.max()), min_knee=float(knees.min()))
    return out


def _torques_and_cost(hzd: PlanarHZD, zd: PlanarZeroDynamics, orb: dict, basis: str):
    """(the torques the bound holds, (..., G, n - 1); int |torque|^2 dt over the step) in ``basis``."""
    if basis == "motor":
        return orb["tau"], orb["cost"]
    u = orb["u"]
    return u, np.asarray(hzd.dtheta) * simpson(np.sum(u**2, axis=-1) / orb["w"], x=zd.s)


def _seed_rows(model: PlanarModel, problem: GaitProblem, zd: PlanarZeroDynamics, orb: dict, eq, lift, descend):
    """The seed's constraint set (its fixed bounds :data:`SEED_BOUNDS`): (eq with, for legs of one link, the swing
    leg's relative angle zero at mid-step; the inequality rows, each (name, (..., k)))."""
    st, n_grid = SEED_BOUNDS, problem.n_grid
    mid, s = n_grid // 2, np.linspace(0.0, 1.0, n_grid)
    before, after = np.arange(1, mid), np.arange(mid + 1, n_grid - 1)
    h = model.swing_foot(zd.q)[..., 1]
    if model.robot.n_links == 1:  # both legs vertical together at s = 1/2 (the seed's elimination b_q2(1/2) = 0)
        eq = np.concatenate([eq, zd.q[..., mid, 1:2]], axis=-1)
    weight = model.m_total * model.g
    delta2 = np.asarray(zd.delta2)[..., None]
    rows = [
        ("height_before_mid", h[..., before] / 0.01),
        ("clearance_after_mid", (h[..., after] - clearance_profile(s[after], problem.clearance)) / 0.01),
        ("delta2_min", delta2 - st.delta2_min),
        ("delta2_max", st.delta2_max - delta2),
        ("normal_force", orb["force"][..., 1] / weight - st.fy_min),
        ("dq1_margin", orb["dq"][..., 0] ** 2 - st.dq1_min**2),
        ("q1_minus_bounds", (zd.q[..., -1, 0] - st.q1_minus_bounds[0])[..., None]),
        ("q1_minus_bounds", (st.q1_minus_bounds[1] - zd.q[..., -1, 0])[..., None]),
        ("touchdown_vy_min", np.asarray(-descend - st.touchdown_vy_min)[..., None]),
        ("liftoff_vy_min", np.asarray(lift - st.liftoff_vy_min)[..., None]),
    ]
    return eq, rows


def jacobians(model: PlanarModel, problem: GaitProblem, x: np.ndarray, h: float = 1e-30) -> dict:
    """:func:`evaluate`'s cost, eq and ineq at x ({"cost", "eq", "ineq"}) and their exact derivatives ("d_cost"
    (size,), "d_eq", "d_ineq" (k, size)) by the complex step, all directions as one complex batch.

    f'(x) e_k = Im f(x + i h e_k) / h (Squire and Trapp, SIAM Review 40(1), 1998): every function of
    :func:`evaluate` is real-analytic where it is differentiable (|a| continued as a sign(Re a)), so with
    h = 1e-30 the truncation error (h^2 f^(3) / 6) is far below rounding: exact to rounding."""
    x = np.asarray(x, dtype=float)
    out = evaluate(model, problem, x + 1j * h * np.eye(x.size))
    res = {}
    for key in ("cost", "eq", "ineq"):
        v = np.asarray(out[key])
        res[key] = np.real(v[0])
        res["d_" + key] = np.imag(v).T / h
    return res


def _leg_line(lengths: list[float], q_rel: np.ndarray) -> float:
    """Angle of a leg's foot-to-hip line relative to its end link (lengths from that link on, q_rel the leg's
    coordinates from it): exactly q_rel / 2 for two equal links (the RABBIT files' guess, bit for bit)."""
    if len(lengths) == 2 and abs(lengths[0] - lengths[1]) <= 1e-12:
        return 0.5 * float(q_rel[0])
    return float(planar_phase.angle(tuple(lengths), np.asarray(q_rel))) if len(lengths) > 1 else 0.0


def initial_guess(
    model: PlanarModel,
    problem: GaitProblem,
    half_angle: float = 0.2,
    knee: float = 0.3,
    lean: float = 0.1,
    lift_knee: float = 1.2,
) -> np.ndarray:
    """A symmetric starting point: legs at +-half_angle, knees bent, torso leaning, swing knee bent mid-step.

    Every knee of the stance leg flexes by ``knee`` [rad] and the swing leg has the same shape, so with the two
    foot-to-hip lines at -half_angle and +half_angle both feet are on the ground; the swing leg's knees fold by
    ``lift_knee`` mid-step (legs of one link: no knee, the legs at +-half_angle).
    """
    n, M, N = model.n, problem.degree, model.robot.n_links
    lengths = list(planar_phase.pivot_lengths(model))[::-1]  # thigh first; arc feet: the shin to its arc's centre
    q_minus = np.zeros(n)
    q_minus[2 * N] = np.pi
    q_minus[1:N] = knee
    if model.motor_angles(q_minus)[1] > 0:  # the knee flexes to negative motor angles
        q_minus[1:N] = -knee
    q_minus[N + 1 : 2 * N] = -q_minus[1:N][::-1]  # the swing leg's coordinates run down the leg: the same shape
    q_minus[0] = -half_angle - _leg_line(lengths[::-1], q_minus[1:N])  # stance line at -half_angle
    phi_st_thigh = float(np.sum(q_minus[:N]))
    phi_sw_thigh = half_angle - _leg_line(lengths, q_minus[N + 1 : 2 * N])  # swing line at +half_angle
    q_minus[N] = phi_sw_thigh - phi_st_thigh
    q_minus[2 * N] = np.pi - lean - phi_st_thigh
    q_plus = model.RELABEL @ q_minus
    s = np.arange(2, M) / M
    interior = (1 - s) * q_plus[1:, None] + s * q_minus[1:, None]
    rows = np.arange(N, 2 * N - 1)  # the swing leg's knees (rows of q[1:])
    interior[rows] += lift_knee * np.sign(q_minus[rows + 1])[:, None] * np.sin(np.pi * s)  # swing knee folds mid-step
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


CHECK_GRID = 201
"""Phase-grid points on which a design's constraints are checked without the margins (and its metrics measured)."""


def derivative_timing(model: PlanarModel, problem: GaitProblem, x: np.ndarray, repeat: int = 3) -> dict:
    """Wall time [s] of one evaluation and of one exact (complex-step) Jacobian at x, best of ``repeat``."""
    times = {}
    for key, fn in (("evaluate_s", evaluate), ("jacobian_s", jacobians)):
        best = np.inf
        for _ in range(repeat):
            t0 = time.perf_counter()
            fn(model, problem, x)
            best = min(best, time.perf_counter() - t0)
        times[key] = best
    return times


def upright(model: PlanarModel, problem: GaitProblem, x: np.ndarray) -> np.ndarray:
    """x with the torso's coordinate (and its Bezier row) shifted by whole turns so that the torso's absolute angle
    at q- is within pi of upright: the same gait (every function of it is 2 pi periodic in the angle), but one the
    walks' torso rule reads as upright.  SLSQP may end a whole turn away."""
    N, n = model.robot.n_links, model.n
    x = np.array(x, dtype=float)
    turns = np.round((model.phi(x[:n])[model.tree.torso] - np.pi) / (2.0 * np.pi))
    if turns:
        M = problem.degree
        x[2 * N] -= 2.0 * np.pi * turns
        interior = x[n:-1].reshape(n - 1, M - 2)
        interior[2 * N - 1] -= 2.0 * np.pi * turns
    return x


STARTS = (
    {},
    {"half_angle": 0.15},
    {"half_angle": 0.25},
    {"knee": 0.2},
    {"half_angle": 0.15, "knee": 0.4},
)
"""The starts :func:`design` tries in turn (changes to :func:`initial_guess`'s defaults) until the first stage
converges."""


def design(model: PlanarModel, problem: GaitProblem = GaitProblem(), maxiter: int = 300) -> dict:
    """The two-stage design of the RABBIT gait files, for any robot of the family: SLSQP from :func:`initial_guess`
    without the margins (the next of :data:`STARTS` while it does not converge), then with them from that optimum.

    Returns :func:`optimize_gait`'s dict (wall time and iterations of every run, ``start``: the start that
    converged) plus ``fine`` (:func:`evaluate` on :data:`CHECK_GRID` points without margins), ``fine_min_ineq`` (its
    smallest inequality: an active bound without a margin can be exceeded slightly between the design nodes), ``ok``
    (:func:`_converged`) and ``timing`` (:func:`derivative_timing` at the start)."""
    timing = derivative_timing(model, problem, initial_guess(model, problem))
    wall, nit = 0.0, 0
    for start in STARTS:  # the first start is RABBIT's; SLSQP can diverge from one start and converge from another
        x0 = initial_guess(model, problem, **start)
        r0 = optimize_gait(model, dataclasses.replace(problem, margin=0.0), x0=x0, maxiter=maxiter)
        wall, nit = wall + r0["wall_s"], nit + int(r0["result"].nit)
        if _converged(r0):
            break
    r = optimize_gait(model, problem, x0=upright(model, problem, r0["x"]), maxiter=maxiter)
    r["x"] = upright(model, problem, r["x"])
    r["wall_s"] += wall
    r["iterations"] = nit + int(r["result"].nit)
    r["start"] = start
    fine = evaluate(model, dataclasses.replace(problem, n_grid=CHECK_GRID, margin=0.0), r["x"])
    r["fine"], r["timing"] = fine, timing
    r["ok"] = _converged(r)
    r["fine_min_ineq"] = float(fine["ineq"].min())
    return r


def summary(r: dict, robot: str) -> str:
    """:func:`design`'s result ``r`` for ``robot`` in two lines: convergence, iterations, wall time and the check
    grid's figures; the exact derivatives' cost."""
    m, t = r["fine"]["metrics"], r["timing"]
    return (
        f"[optimize] {robot}: {'converged' if r['ok'] else 'FAILED'} in {r['iterations']} SLSQP iterations "
        f"(start {r['start'] or 'default'}), "
        f"{r['wall_s']:.2f} s: cost {m['cost_per_step']:.4f} N^2 m^2 s per step ({m['cost_per_distance']:.3f} per m), "
        f"speed {m['speed']:.4f} m/s, period {m['period']:.4f} s, step {m['step_length']:.4f} m, peak motor torque "
        f"{m['peak_torque']:.2f} N m, clearance {m['clearance_at_phase']:.4f} m, delta2 {m['delta2']:.4f} "
        f"({CHECK_GRID}-point check grid; its smallest inequality {r['fine_min_ineq']:.1e})\n"
        f"[optimize] exact complex-step derivatives: one evaluation {1e3 * t['evaluate_s']:.1f} ms, one Jacobian "
        f"({r['x'].size} directions) {1e3 * t['jacobian_s']:.1f} ms"
    )


def _converged(r: dict) -> bool:
    """SLSQP's success with every equality within 1e-8 and every inequality >= -1e-8."""
    return bool(r["result"].success and r["max_eq"] < 1e-8 and r["min_ineq"] > -1e-8)
