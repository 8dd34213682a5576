"""Gait optimisation on the closed-form hybrid zero dynamics (SLSQP).

Decision variables (2M - 3 of them for Bezier degree M, 5 for M = 4):

    x = [q1-, alpha_2 .. alpha_{M-1} except alpha_{M//2} (q2), gamma_2 .. gamma_M (q3)]

and the rest follows exactly:

* q2- = alpha_M = -2 q1-   (swing foot on the ground at s = 1);
* alpha_0, alpha_1 and gamma_0, gamma_1 from impact invariance with relabelling
  (:func:`walker_mj.gait.virtual_constraints.impact_invariant_alpha`);
* the central alpha_{M//2} from b_q2(1/2) = 0 (linear; both legs vertical together, see
  :mod:`walker_mj.gait.constraints`);
* dq1- from the fixed point of the restricted Poincare map, so the gait is
  periodic by construction (no periodicity constraint, no tolerance).

Cost: the seed's eq. 34, int tau^T tau dt over a step / step length [N^2 m s], with
tau the torques in the design's basis (``DesignSettings.torque_basis``: the two hip
motors by default, or the seed's (u2, u3); :mod:`walker_mj.model.actuation`).  All
constraints are evaluated on the phase grid by the closed-form zero dynamics; the
gradients are forward differences of the whole (cost, constraints) vector at once.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Callable, Sequence

import numpy as np
from scipy.optimize import least_squares, minimize

from walker_mj.exceptions import GaitError
from walker_mj.gait.constraints import CHECK_GRID, DesignSettings, check_design, equality_parts, inequality_parts
from walker_mj.gait.decision import alpha_from_x, complete, n_free, x_from_alpha
from walker_mj.gait.gaitfile import Gait
from walker_mj.gait.gradients import tangent_jacobians
from walker_mj.gait.virtual_constraints import SEED_F0_DEG, VirtualConstraints
from walker_mj.gait.zero_dynamics import ZeroDynamics, evaluate_alpha, phase_grid
from walker_mj.model.actuation import BASES, check_basis, in_basis, motor_rates, to_motor
from walker_mj.model.three_link import ThreeLinkModel
from walker_mj.params import WalkerParams
from walker_mj.gait.constraints import clearance_profile

METRICS_GRID = 401
"""Phase-grid points for the reported metrics (the design grid has DesignSettings.grid points)."""

COST_SCALE = 100.0
"""The optimiser minimises cost / COST_SCALE."""


def elevate(alpha: np.ndarray, degree: int) -> np.ndarray:
    """Degree elevation of Bezier coefficients (same curve, higher degree)."""
    a = np.atleast_2d(np.asarray(alpha, dtype=float))
    while a.shape[1] - 1 < degree:
        M = a.shape[1] - 1
        k = np.arange(M + 2)
        w = k / (M + 1)
        left = np.concatenate([np.zeros((a.shape[0], 1)), a], axis=1)
        right = np.concatenate([a, np.zeros((a.shape[0], 1))], axis=1)
        a = w * left + (1 - w) * right
    return a


def seed_start(model: ThreeLinkModel, degree: int = 4, f: Sequence[float] | None = None) -> np.ndarray:
    """Decision vector from the seed's 8-vector (default its initial guess f0, section IV.A.4.d).

    Its dq1- is dropped (the fixed point gives it); its q2 coefficients are
    adjusted by the exact eliminations (q2- = -2 q1-, b_q2(1/2) = 0).
    """
    f = np.deg2rad(SEED_F0_DEG) if f is None else np.asarray(f, dtype=float)
    a4 = np.zeros((2, 5))
    a4[0, 2:] = f[2:5]
    a4[1, 2:] = f[5:8]
    a4[0, 4] = -2.0 * f[0]
    # first two coefficients: any reasonable values, they are recomputed exactly
    a4[:, 0] = a4[:, 2]
    a4[:, 1] = a4[:, 2]
    a = elevate(a4, degree)
    x = x_from_alpha(a, float(f[0]))
    alpha, _, _ = alpha_from_x(model, x, degree)
    return x_from_alpha(alpha, float(f[0]))


class GaitProblem:
    """Cost and constraints of a gait design as functions of the decision vector.

    Args:
        params: Physical parameters.
        settings: Design settings.

    Attributes:
        gradients: "tangent" (default: Jacobians in one forward-mode pass, :mod:`walker_mj.gait.gradients`)
            or "fd" (forward differences, n + 1 evaluations).
    """

    gradients = "tangent"

    def __init__(self, params: WalkerParams | None = None, settings: DesignSettings | None = None) -> None:
        self.params = params or WalkerParams()
        self.settings = settings or DesignSettings()
        self.model = ThreeLinkModel(self.params)
        self.grid = phase_grid(self.settings.degree, self.settings.grid)
        self.weight = self.params.m_total * self.params.g
        self.n_eval = 0
        self.n_tangent = 0
        self._cache_x: bytes | None = None
        self._cache: tuple | None = None
        self._jcache_x: bytes | None = None
        self._jcache: tuple | None = None

    def zero_dynamics(self, x: np.ndarray, dq1_floor: float | None = None) -> ZeroDynamics:
        """Closed-form zero dynamics of the candidate ``x``."""
        alpha, q1p, q1m, imp = complete(self.model, x, self.settings.degree)
        floor = 0.5 * self.settings.dq1_min if dq1_floor is None else dq1_floor
        return evaluate_alpha(self.model, alpha, q1p, q1m, self.grid, dq1_floor=floor, impact=imp)

    def vector(self, x: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        """(scaled cost, inequalities g >= 0, equalities h = 0) of ``x`` (cached)."""
        x = np.asarray(x, dtype=float)
        key = x.tobytes()
        if key == self._cache_x and self._cache is not None:
            return self._cache
        self.n_eval += 1
        try:
            cost, ineq, eqv = self.from_zero_dynamics(self.zero_dynamics(x))
        except (GaitError, np.linalg.LinAlgError, FloatingPointError):
            cost, ineq, eqv = np.nan, None, None
        if ineq is None or not (np.isfinite(cost) and np.all(np.isfinite(ineq)) and np.all(np.isfinite(eqv))):
            # a hopeless candidate: large cost, every constraint violated
            m_ineq, m_eq = self._sizes()
            cost, ineq, eqv = 1e6, -np.ones(m_ineq), np.ones(m_eq)
        self._cache_x, self._cache = key, (float(cost), ineq, eqv)
        return self._cache

    def from_zero_dynamics(self, zd: ZeroDynamics) -> tuple[float, np.ndarray, np.ndarray]:
        """(scaled cost, inequalities, equalities) of an orbit (what :meth:`vector` returns, uncached)."""
        ineq = np.concatenate(list(inequality_parts(zd, self.settings, self.weight).values()))
        eq = equality_parts(zd, self.settings)
        eqv = np.concatenate(list(eq.values())) if eq else np.zeros(0)
        return torque_cost(zd, self.settings.torque_basis, self.grid.simpson) / COST_SCALE, ineq, eqv

    def _sizes(self) -> tuple[int, int]:
        if not hasattr(self, "_size_cache"):
            x0 = seed_start(self.model, self.settings.degree)
            zd = self.zero_dynamics(x0)
            ineq = inequality_parts(zd, self.settings, self.weight)
            eq = equality_parts(zd, self.settings)
            self._size_cache = (sum(v.size for v in ineq.values()), sum(v.size for v in eq.values()))
        return self._size_cache

    def jacobians(self, x: np.ndarray, h: float = 1e-6) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Forward-difference gradients of the cost, inequalities and equalities (cached)."""
        x = np.asarray(x, dtype=float)
        key = x.tobytes()
        if key == self._jcache_x and self._jcache is not None:
            return self._jcache
        if self.gradients == "tangent":  # one forward-mode pass (walker_mj.gait.gradients)
            out = tangent_jacobians(self, x)
            if out is not None:
                self.n_tangent += 1
                self._jcache_x, self._jcache = key, out
                return out
        f0, g0, e0 = self.vector(x)
        n = x.size
        gf = np.empty(n)
        Jg = np.empty((g0.size, n))
        Je = np.empty((e0.size, n))
        for i in range(n):
            xp = x.copy()
            xp[i] += h
            f1, g1, e1 = self.vector(xp)
            gf[i] = (f1 - f0) / h
            Jg[:, i] = (g1 - g0) / h
            Je[:, i] = (e1 - e0) / h
        self.vector(x)  # restore the cache at x
        self._jcache_x, self._jcache = key, (gf, Jg, Je)
        return self._jcache

    def bounds(self) -> list[tuple[float, float]]:
        """Box bounds on the decision vector."""
        lo, hi = self.settings.q1_minus_bounds
        rest = [(-np.pi, np.pi)] * (self.settings.degree - 3) + [(np.pi / 3, 5 * np.pi / 3)] * (
            self.settings.degree - 1
        )
        return [(lo, hi)] + rest


class _Feasible(Exception):
    """Raised inside the phase-1 residual to stop as soon as a feasible point is found."""

    def __init__(self, x: np.ndarray) -> None:
        super().__init__("feasible")
        self.x = x


def _restore_feasibility(
    prob: GaitProblem, x0: np.ndarray, lo: np.ndarray, hi: np.ndarray, margin: float = 0.02, eq_tol: float = 1e-3
) -> np.ndarray:
    """Phase 1: least squares on the constraint violations (aiming at a small margin) from ``x0``.

    Stops at the first point where every inequality holds and the equalities hold
    to ``eq_tol``; SLSQP then takes over.
    """

    def resid(x: np.ndarray) -> np.ndarray:
        _, g, e = prob.vector(x)
        if (not g.size or np.min(g) >= 0.0) and (not e.size or np.max(np.abs(e)) <= eq_tol):
            raise _Feasible(np.array(x, dtype=float))
        return np.concatenate([np.minimum(g - margin, 0.0), e])

    def jac(x: np.ndarray) -> np.ndarray:
        _, g, e = prob.vector(x)
        _, Jg, Je = prob.jacobians(x)
        active = (g - margin < 0.0)[:, None]
        return np.concatenate([np.where(active, Jg, 0.0), Je], axis=0)

    x0 = np.clip(x0, lo + 1e-9, hi - 1e-9)
    try:
        sol = least_squares(resid, x0, jac=jac, bounds=(lo, hi), method="trf", x_scale=1.0, max_nfev=200)
    except _Feasible as done:
        return done.x
    return np.asarray(sol.x, dtype=float)


@dataclasses.dataclass
class OptimizeResult:
    """Outcome of :func:`optimize_gait`.

    Attributes:
        gait: The designed gait (metrics filled in).
        x: Final decision vector.
        success: SLSQP converged and every constraint holds.
        message: SLSQP's message, plus the violated constraints if any.
        n_iter: SLSQP iterations.
        n_eval: Zero-dynamics evaluations.
        seconds: Wall time [s].
    """

    gait: Gait
    x: np.ndarray
    success: bool
    message: str
    n_iter: int
    n_eval: int
    seconds: float


def optimize_gait(
    params: WalkerParams | None = None,
    settings: DesignSettings | None = None,
    x0: np.ndarray | None = None,
    maxiter: int = 200,
    ftol: float = 1e-9,
    progress: Callable[[str], None] | None = None,
) -> OptimizeResult:
    """Design a gait: minimise the seed's cost subject to every constraint.

    Args:
        params: Physical parameters (defaults).
        settings: Design settings (defaults: degree 4, mu 0.6, 5 cm clearance).
        x0: Start (default: the seed's f0 through :func:`seed_start`).
        maxiter: SLSQP iteration limit.
        ftol: SLSQP tolerance on the scaled cost.
        progress: Optional callback receiving one line per iteration.

    Returns:
        An :class:`OptimizeResult`; ``success`` False when no feasible gait was found
        (the result is still returned, for diagnosis).
    """
    t0 = time.perf_counter()
    res = _optimize_once(params, settings, x0, maxiter, ftol, progress)
    st = res.gait.extra["design"]["settings"]
    for low_degree in (8, 6):
        if res.success or x0 is not None or st["degree"] <= low_degree:
            continue
        # homotopy in the degree: solve at a lower degree from f0, elevate (same curve, still exactly feasible)
        if progress is not None:
            progress(f"degree {st['degree']} from f0 failed; restarting from the degree-{low_degree} optimum")
        low = _optimize_once(
            params, dataclasses.replace(res_settings(settings), degree=low_degree), None, maxiter, ftol, progress
        )
        if low.success:
            a = elevate(low.gait.vc.alpha, st["degree"])
            x_start = x_from_alpha(a, low.gait.vc.q1_minus)
            res2 = _optimize_once(params, settings, x_start, maxiter, ftol, progress)
            if res2.success or not res.success:
                res = res2
    res.seconds = time.perf_counter() - t0
    if progress is not None:
        st = res_settings(settings)
        progress(result_line(res.gait.metrics, st.torque_basis, st.grid))
    return res


def res_settings(settings: DesignSettings | None) -> DesignSettings:
    """The settings actually used (defaults when None)."""
    return settings if settings is not None else DesignSettings()


def _optimize_once(
    params: WalkerParams | None,
    settings: DesignSettings | None,
    x0: np.ndarray | None,
    maxiter: int,
    ftol: float,
    progress: Callable[[str], None] | None,
) -> OptimizeResult:
    """One SLSQP run (with the feasibility phase when the start is infeasible)."""
    t0 = time.perf_counter()
    prob = GaitProblem(params, settings)
    x0 = seed_start(prob.model, prob.settings.degree) if x0 is None else np.asarray(x0, dtype=float)
    if x0.shape != (n_free(prob.settings.degree),):
        raise GaitError(
            f"start vector needs {n_free(prob.settings.degree)} entries for degree "
            f"{prob.settings.degree}, got {x0.shape}"
        )
    lo = np.array([b[0] for b in prob.bounds()])
    hi = np.array([b[1] for b in prob.bounds()])
    x0 = np.clip(x0, lo, hi)
    f_start, g_start, e_start = prob.vector(x0)
    if (g_start.size and np.min(g_start) < 0) or (e_start.size and np.max(np.abs(e_start)) > 1e-6):
        x0 = _restore_feasibility(prob, x0, lo, hi)
        if progress is not None:
            f, g, e = prob.vector(x0)
            progress(f"feasibility phase: cost {f * COST_SCALE:.3f}, worst inequality {np.min(g):.2e}")
    cons = [{"type": "ineq", "fun": lambda x: prob.vector(x)[1], "jac": lambda x: prob.jacobians(x)[1]}]
    if prob._sizes()[1]:
        cons.append({"type": "eq", "fun": lambda x: prob.vector(x)[2], "jac": lambda x: prob.jacobians(x)[2]})
    it = [0]

    def callback(xk: np.ndarray) -> None:
        it[0] += 1
        if progress is not None:
            f, g, e = prob.vector(xk)
            worst = min(0.0, float(np.min(g)) if g.size else 0.0) - (float(np.max(np.abs(e))) if e.size else 0.0)
            progress(f"iter {it[0]:3d}  cost {f * COST_SCALE:10.3f}  worst violation {worst:.2e}")

    res = minimize(
        lambda x: prob.vector(x)[0],
        x0,
        jac=lambda x: prob.jacobians(x)[0],
        method="SLSQP",
        bounds=prob.bounds(),
        constraints=cons,
        callback=callback,
        options={"maxiter": maxiter, "ftol": ftol},
    )
    x = np.asarray(res.x, dtype=float)
    gait = make_gait(prob, x)
    bad = gait.extra["design"]["violations"]
    ok = bool(res.success) and not bad
    msg = str(res.message) + ("" if not bad else f"; {gait.extra['design']['constraint_check']['text']}")
    return OptimizeResult(
        gait=gait,
        x=x,
        success=ok,
        message=msg,
        n_iter=int(res.nit),
        n_eval=prob.n_eval,
        seconds=time.perf_counter() - t0,
    )


def result_line(m: dict, basis: str, grid: int) -> str:
    """The log's last line: the designed gait's cost as its file states it (the figure and rounding
    the command's summary repeats); the iterations before it are on the coarser design grid."""
    return (
        f"result    cost {m[f'cost_{basis}']:10.3f}  ({basis} basis, on the {METRICS_GRID}-point metrics grid; "
        f"the iterations' cost is on the {grid}-point design grid)"
    )


def _simpson(n: int) -> np.ndarray:
    """Simpson weights of int_0^1 f(s) ds on the uniform n-point phase grid (n odd)."""
    w = np.full(n, 2.0)
    w[1:-1:2] = 4.0
    w[0] = w[-1] = 1.0
    return w / (3.0 * (n - 1))


def torque_cost(zd: ZeroDynamics, basis: str = "motor", weights: np.ndarray | None = None) -> float:
    """The seed's eq. 34 in ``basis``: int tau^T tau dt / step_length [N^2 m s].

    ``weights``: Simpson weights of ``zd``'s phase grid (default: computed).  In the
    seed basis this is ``zd.cost``.
    """
    if basis == "seed" and weights is None:
        return zd.cost
    tau = in_basis(zd.u, basis)
    w = _simpson(zd.s.size) if weights is None else weights
    dtds = (zd.q[-1, 0] - zd.q[0, 0]) / zd.dq1
    work = float(w @ (np.einsum("ni,ni->n", tau, tau) * dtds))
    return work / zd.step_length if zd.step_length > 0 else np.inf


def metrics(
    zd: ZeroDynamics, settings: DesignSettings | None = None, weight: float | None = None, basis: str = "motor"
) -> dict[str, float | str]:
    """The gait-file metrics of an orbit (units in :class:`~walker_mj.gait.gaitfile.Gait`).

    ``cost`` and ``max_torque`` are in torque basis ``basis`` (the motors by default,
    whatever basis the design used), named by ``torque_basis``; both bases are reported as ``cost_<basis>`` and
    ``max_torque_<basis>``, and the motors one by one as ``max_torque_stance`` and
    ``max_torque_swing``.  ``weight`` is m_tot g [N] (for the mechanical cost of
    transport; default parameters if None).
    """
    settings = settings or DesignSettings()
    h = zd.foot[:, 1]
    n = h.size
    mid = (n - 1) // 2

    prof = clearance_profile(zd.s, settings.clearance)
    fr = np.abs(zd.grf[:, 0]) / np.maximum(zd.grf[:, 1], 1e-12)
    check_basis(basis)
    costs = {b: torque_cost(zd, b) for b in BASES}
    peaks = {b: float(np.max(np.abs(in_basis(zd.u, b)))) for b in BASES}
    tau = np.abs(to_motor(zd.u))
    return {
        "step_length": zd.step_length,
        "step_period": zd.step_period,
        "speed": zd.speed,
        "torque_basis": basis,
        "cost": costs[basis],
        "cost_motor": costs["motor"],
        "cost_seed": costs["seed"],
        "delta2": zd.delta2,
        "max_torque": peaks[basis],
        "max_torque_motor": peaks["motor"],
        "max_torque_seed": peaks["seed"],
        "max_torque_stance": float(np.max(tau[:, 0])),
        "max_torque_swing": float(np.max(tau[:, 1])),
        "min_clearance": float(np.min(h)),
        "min_clearance_margin_after_mid": float(np.min((h - prof)[mid + 1 : n - 1])) if n > 3 else 0.0,
        "peak_swing_height": float(np.max(h)),
        "max_friction_ratio": float(np.max(fr)),
        "impulse_friction_ratio": zd.impulse_ratio,
        "min_normal_force": float(np.min(zd.grf[:, 1])),
        "impulse_x": float(zd.impulse[0]),
        "impulse_y": float(zd.impulse[1]),
        "dq1_minus": zd.dq1_minus,
        "dq1_plus": zd.dq1_plus,
        "min_dq1": float(np.min(np.abs(zd.dq1))),
        "touchdown_vx": float(zd.v_touchdown[0]),
        "touchdown_vy": float(zd.v_touchdown[1]),
        "liftoff_vy": float(zd.v_liftoff[1]),
        "mechanical_cot": mechanical_cot(zd, weight),
        "exists": 1.0 if zd.exists else 0.0,
    }


def mechanical_cot(zd: ZeroDynamics, weight: float | None = None) -> float:
    """Mechanical cost of transport: the two motors' int |tau . w| dt / (m_tot g L) [-].

    Positive and negative work of each hip motor (torque times its own joint rate,
    :func:`walker_mj.model.actuation.motor_rates`) both count.
    """
    if weight is None:
        weight = _WEIGHT_DEFAULT
    power = np.sum(np.abs(to_motor(zd.u) * motor_rates(zd.dq)), axis=1)
    dtds = (zd.q[-1, 0] - zd.q[0, 0]) / zd.dq1
    work = float(_simpson(zd.s.size) @ (power * dtds))
    if zd.step_length == 0.0:  # a degenerate gait (e.g. zero coefficients) walks nowhere: no cost of transport
        return math.nan
    return work / (weight * zd.step_length)


_WEIGHT_DEFAULT = WalkerParams().m_total * WalkerParams().g


def make_gait(prob: GaitProblem, x: np.ndarray, name: str = "") -> Gait:
    """Build the :class:`Gait` of a decision vector, with metrics and design record."""
    alpha, q1p, q1m = alpha_from_x(prob.model, x, prob.settings.degree)
    vc = VirtualConstraints(alpha, q1p, q1m)
    zd = evaluate_alpha(prob.model, alpha, q1p, q1m, prob.grid)
    # constraints: where enforced and on the fine check grid (a bound met at the nodes may be crossed between them)
    fine = evaluate_alpha(prob.model, alpha, q1p, q1m, phase_grid(prob.settings.degree, CHECK_GRID))
    check = check_design(zd, fine, prob.settings, prob.weight)
    # metrics on a fine grid (quadrature error ~1e-7)
    zd = evaluate_alpha(prob.model, alpha, q1p, q1m, phase_grid(prob.settings.degree, METRICS_GRID))
    design = {
        "settings": prob.settings.to_dict(),
        "x": np.asarray(x).tolist(),
        "violations": check["violations"],
        "constraint_check": check,
        "cost_definition": f"int tau^T tau dt / step_length (seed eq. 34) with tau the "
        f"{prob.settings.torque_basis}-basis torques [N^2 m s]",
    }
    return Gait(
        params=prob.params,
        vc=vc,
        q_minus=zd.q_minus,
        dq_minus=zd.dq_minus,
        metrics=metrics(zd, prob.settings, prob.weight),
        name=name,
        extra={"design": design},
    )


def evaluate_gait(
    gait: Gait, settings: DesignSettings | None = None, basis: str = "motor"
) -> tuple[ZeroDynamics, dict[str, float]]:
    """Closed-form zero dynamics and metrics of an existing gait (its own virtual constraints).

    The gait's stored fixed point is not used: dq1- comes from the closed-form
    fixed point.  Returns the zero dynamics on the design grid of ``settings``
    (where the constraints are checked) and the metrics from the fine
    :data:`METRICS_GRID` evaluation, with ``cost`` and ``max_torque`` in ``basis``.
    """
    settings = settings or DesignSettings(degree=max(4, gait.vc.degree))
    model = ThreeLinkModel(gait.params)
    zd = evaluate_alpha(
        model, gait.vc.alpha, gait.vc.q1_plus, gait.vc.q1_minus, phase_grid(gait.vc.degree, settings.grid)
    )
    fine = evaluate_alpha(
        model, gait.vc.alpha, gait.vc.q1_plus, gait.vc.q1_minus, phase_grid(gait.vc.degree, METRICS_GRID)
    )
    m = metrics(fine, settings, gait.params.m_total * gait.params.g, basis)
    return zd, m


def design_check(gait: Gait, settings: DesignSettings) -> dict:
    """An existing gait's design constraints under ``settings``, checked on its design grid and on the
    :data:`~walker_mj.gait.constraints.CHECK_GRID` check grid (:func:`~walker_mj.gait.constraints.check_design`)."""
    model, vc = ThreeLinkModel(gait.params), gait.vc
    zd = evaluate_alpha(model, vc.alpha, vc.q1_plus, vc.q1_minus, phase_grid(vc.degree, settings.grid))
    fine = evaluate_alpha(model, vc.alpha, vc.q1_plus, vc.q1_minus, phase_grid(vc.degree, CHECK_GRID))
    return check_design(zd, fine, settings, gait.params.m_total * gait.params.g)
