"""Closed-form hybrid zero dynamics of the three-link biped (no ODE integration).

On the zero-dynamics manifold of the virtual constraints q_b = b(s(q1)) the state
is (q1, dq1) with

    q = (q1, b(s(q1))),   dq = lam(q1) dq1,   lam = (1, db/dq1).

q1 is the absolute stance-leg angle and is cyclic in the kinetic energy (D depends
on q2, q3 only), so its conjugate momentum -- the angular momentum about the
stance foot -- is

    sigma = D[0, :](q) lam(q1) dq1 = I(q1) dq1,    d sigma / dt = -G1(q),

and zeta = sigma^2 / 2 obeys d zeta / dq1 = -G1(q) I(q1) (Westervelt et al.,
*Feedback Control of Dynamic Bipedal Robot Locomotion*, ch. 5-6).  Over a step
zeta- = zeta+ + Phi with the quadrature Phi = int_{q1+}^{q1-} -G1 I dq1, and the
impact gives sigma+ = delta sigma- (delta from the impact map applied to
lam(q1-), linear in dq1-).  The restricted Poincare map

    zeta-_{k+1} = delta^2 zeta-_k + Phi

has the fixed point zeta* = Phi / (1 - delta^2), exponentially stable iff
0 < delta^2 < 1, and it exists iff zeta > 0 along the whole step.  Arc feet (``model.rho > 0``): D depends on q1, so sigma -- still the angular
momentum about the contact point, the rolling leg's instantaneous centre --
obeys d sigma / dt = dT/dq1 - G1 with dT/dq1 = 1/2 dq^T (dD/dq1) dq, quadratic in
dq1 on the manifold.  With a(q1) = lam^T (dD/dq1) lam / I,

    d zeta / dq1 = a(q1) zeta - G1(q) I(q1),

still linear in zeta: zeta(q1) = E(q1) (zeta+ + int_{q1+}^{q1} -G1 I / E dq1) with
E = exp(int_{q1+}^{q1} a dq1).  So zeta- = E(q1-) zeta+ + Phi, the map is
zeta-_{k+1} = E(q1-) delta^2 zeta-_k + Phi and zeta* = Phi / (1 - E(q1-) delta^2);
:attr:`ZeroDynamics.delta2` is that map's eigenvalue E(q1-) delta^2.  For a point
foot a = 0 and E = 1 exactly (the arithmetic is today's).  Everything else
on the periodic orbit -- dq1(s), the step period, the torques, the stance ground
reaction force and the impact impulse -- follows algebraically on a fine phase
grid (cumulative Simpson quadrature), vectorised over the grid.
"""

from __future__ import annotations

import dataclasses
from math import comb

import numpy as np
from scipy.integrate import cumulative_simpson

from walker_mj.gait.bezier import bernstein
from walker_mj.gait.virtual_constraints import VirtualConstraints
from walker_mj.model.three_link import RELABEL, ThreeLinkModel

DEFAULT_GRID = 101
"""Default number of phase-grid points (odd, for Simpson's rule)."""

ZETA_FLOOR = 1e-9
"""Floor on zeta [kg^2 m^4/s^2] when computing dq1 at an infeasible iterate."""


@dataclasses.dataclass(frozen=True)
class PhaseGrid:
    """Uniform phase grid with Bernstein matrices for b, db/ds and d2b/ds2.

    Attributes:
        degree: Bezier degree M.
        s: Phase values, shape (N,).
        B0, B1, B2: Matrices (N, M+1) with b = B0 @ alpha.T, db/ds = B1 @ alpha.T,
            d2b/ds2 = B2 @ alpha.T.
        simpson: Simpson weights (N,) for int_0^1 f(s) ds.
        cumulative: Matrix (N, N): cumulative @ f = int_0^s_i f ds (cumulative Simpson,
            scipy's ``cumulative_simpson`` as a precomputed linear operator).
    """

    degree: int
    s: np.ndarray
    B0: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    simpson: np.ndarray
    cumulative: np.ndarray

    @classmethod
    def make(cls, degree: int, n: int = DEFAULT_GRID) -> "PhaseGrid":
        """Build the grid of ``n`` points (made odd) for Bezier degree ``degree``."""
        n = int(n) | 1
        s = np.linspace(0.0, 1.0, n)
        M = int(degree)
        B0 = bernstein(M, s)
        d1 = np.zeros((M, M + 1))
        d1[np.arange(M), np.arange(M)] = -M
        d1[np.arange(M), np.arange(1, M + 1)] = M
        B1 = bernstein(M - 1, s) @ d1
        d2 = np.zeros((M - 1, M))
        d2[np.arange(M - 1), np.arange(M - 1)] = -(M - 1)
        d2[np.arange(M - 1), np.arange(1, M)] = M - 1
        B2 = bernstein(M - 2, s) @ d2 @ d1
        h = 1.0 / (n - 1)
        w = np.full(n, 2.0)
        w[1:-1:2] = 4.0
        w[0] = w[-1] = 1.0
        cum = cumulative_simpson(np.eye(n), x=s, axis=0, initial=0.0)
        return cls(M, s, B0, B1, B2, w * h / 3.0, cum)


_GRIDS: dict[tuple[int, int], PhaseGrid] = {}


def phase_grid(degree: int, n: int = DEFAULT_GRID) -> PhaseGrid:
    """Cached :class:`PhaseGrid`."""
    key = (int(degree), int(n) | 1)
    if key not in _GRIDS:
        _GRIDS[key] = PhaseGrid.make(*key)
    return _GRIDS[key]


@dataclasses.dataclass
class ZeroDynamics:
    """The periodic orbit of the hybrid zero dynamics on a phase grid.

    Per-grid-point arrays (length N, or (N, k)):
        s: phase; q (N, 3) [rad]; lam (N, 3) = dq/dq1; ddb (N, 2) = d2 q_b / dq1^2;
        I (N,) = D[0,:] lam [kg m^2]; G1 (N,) [N m]; phi (N,) = zeta reached from
        zeta+ = 0 (int_{q1+}^{q1} -G1 I dq1 for a point foot) [kg^2 m^4/s^2];
        growth (N,) = E(q1) = exp(int_{q1+}^{q1} lam^T dD/dq1 lam / I dq1), the factor
        by which the continuous phase scales zeta+ (1 for a point foot);
        zeta (N,) = sigma^2/2 on the orbit (= growth * zeta+ + phi); dq1 (N,) [rad/s];
        dq (N, 3) [rad/s]; ddq (N, 3) [rad/s^2]; t (N,) [s]; u (N, 2) [N m];
        grf (N, 2) stance-foot ground force [N]; foot (N, 2) swing-foot position [m].

    Scalars:
        delta: sigma+ / sigma- (impact momentum ratio); delta2: eigenvalue of the
            restricted Poincare map, growth[-1] * delta^2 (delta^2 for a point foot).
        phi_end: Phi over the step; zeta_minus: fixed point zeta*.
        exists: True when 0 < delta^2 < 1, phi_end > 0, zeta > 0 and I > 0 on the grid.
        dq1_minus, dq1_plus [rad/s]; q_minus, dq_minus, q_plus, dq_plus (3,).
        impulse (2,): impact impulse on the touching-down foot [N s].
        v_touchdown (2,): swing-foot velocity just before impact [m/s].
        v_liftoff (2,): velocity of the new swing foot just after impact [m/s].
        step_length [m], step_period [s], speed [m/s], cost = int u.u dt / step_length
        [N^2 m s].
    """

    s: np.ndarray
    q: np.ndarray
    lam: np.ndarray
    ddb: np.ndarray
    I: np.ndarray
    G1: np.ndarray
    phi: np.ndarray
    growth: np.ndarray
    zeta: np.ndarray
    dq1: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    t: np.ndarray
    u: np.ndarray
    grf: np.ndarray
    foot: np.ndarray
    delta: float
    delta2: float
    phi_end: float
    zeta_minus: float
    exists: bool
    dq1_minus: float
    dq1_plus: float
    q_minus: np.ndarray
    dq_minus: np.ndarray
    q_plus: np.ndarray
    dq_plus: np.ndarray
    impulse: np.ndarray
    v_touchdown: np.ndarray
    v_liftoff: np.ndarray
    step_length: float
    step_period: float
    speed: float
    cost: float

    @property
    def max_torque(self) -> float:
        """Largest |u_i| along the step [N m]."""
        return float(np.max(np.abs(self.u)))

    @property
    def impulse_ratio(self) -> float:
        """|Fx / Fy| of the impact impulse."""
        return float(abs(self.impulse[0]) / max(self.impulse[1], 1e-12))


def evaluate_alpha(
    model: ThreeLinkModel,
    alpha: np.ndarray,
    q1_plus: float,
    q1_minus: float,
    grid: PhaseGrid | None = None,
    dq1_floor: float = 0.0,
    impact: tuple[np.ndarray, np.ndarray] | None = None,
) -> ZeroDynamics:
    """Evaluate the hybrid zero dynamics of impact-invariant virtual constraints.

    Args:
        model: Analytic model.
        alpha: Bezier coefficients (2, M+1) [rad], impact invariant.
        q1_plus, q1_minus: Stance angle at s = 0 and s = 1 [rad].
        grid: Phase grid (default: :data:`DEFAULT_GRID` points).
        dq1_floor: Smallest |dq1| used for the time, torque and cost figures
            [rad/s]; only matters at iterates without an orbit (an optimizer's
            constraint keeps |dq1| above it at a solution), where it keeps the
            cost bounded.
        impact: ``model.impact_extended(q-, lam(q1-))`` when the caller already has it
            (unit dq1-: extended post-impact velocities and impulse).

    Returns:
        The orbit's :class:`ZeroDynamics`.  When no periodic orbit exists
        (``exists`` False) the arrays are still finite (zeta is floored) so that
        constraint functions stay defined for an optimizer.
    """
    alpha = np.asarray(alpha, dtype=float)
    M = alpha.shape[1] - 1
    if grid is None or grid.degree != M:
        grid = phase_grid(M, DEFAULT_GRID if grid is None else grid.s.size)
    s = grid.s
    dth = q1_minus - q1_plus
    b = grid.B0 @ alpha.T
    db = grid.B1 @ alpha.T / dth
    ddb = grid.B2 @ alpha.T / dth**2
    n = s.size
    q = np.empty((n, 3))
    q[:, 0] = q1_plus + s * dth
    q[:, 1:] = b
    lam = np.empty((n, 3))
    lam[:, 0] = 1.0
    lam[:, 1:] = db
    D = model.D(q)
    D0 = D[:, 0, :]
    I = np.einsum("ni,ni->n", D0, lam)
    G1 = model.G(q)[:, 0]
    growth, phi = _zeta_quadrature(model, grid, q, lam, I, G1, dth)
    phi_end = float(phi[-1])
    # impact with unit dq1- (everything is linear in dq1-)
    q_minus = q[-1].copy()
    lam_m = lam[-1]
    dqe_u, F2_u = impact if impact is not None else model.impact_extended(q_minus, lam_m)
    q_plus = RELABEL @ q_minus
    dq_plus_u = RELABEL @ dqe_u[:3]
    sigma_plus_u = float(model.D(q_plus)[0] @ dq_plus_u)
    delta = sigma_plus_u / float(I[-1])
    delta2 = delta * delta if growth is None else float(growth[-1]) * delta * delta
    denom = 1.0 - delta2
    zeta_minus = phi_end / denom if abs(denom) > 1e-12 else np.inf * np.sign(phi_end)
    if growth is None:
        zeta = delta2 * zeta_minus + phi
        growth = np.ones(n)
    else:
        zeta = growth * (delta * delta * zeta_minus) + phi
    exists = bool(0.0 < delta2 < 1.0 and phi_end > 0.0 and np.all(zeta > 0.0) and np.all(I > 0.0))
    Ipos = np.where(np.abs(I) > 1e-9, I, 1e-9)
    zf = np.maximum(zeta, ZETA_FLOOR) if np.all(np.isfinite(zeta)) else np.full(n, ZETA_FLOOR)
    # walking forward: sigma < 0 and dq1 < 0 (I > 0)
    dq1 = -np.maximum(np.sqrt(2.0 * zf) / np.abs(Ipos), dq1_floor)
    dq = lam * dq1[:, None]
    Hv = model.H(q, dq)
    dq1sq = dq1 * dq1
    qdd1 = -(Hv[:, 0] + np.einsum("ni,ni->n", D0[:, 1:], ddb) * dq1sq) / Ipos
    ddq = lam * qdd1[:, None]
    ddq[:, 1:] += ddb * dq1sq[:, None]
    tau = np.einsum("nij,nj->ni", D, ddq) + Hv
    u = tau[:, 1:]
    grf = model.stance_force(q, dq, ddq)
    foot = model.swing_foot(q)
    # time along the step: dt/ds = dtheta / dq1 (> 0)
    dtds = dth / dq1
    t = grid.cumulative @ dtds
    period = float(t[-1])
    dq1_minus = float(dq1[-1])
    dq_minus = lam_m * dq1_minus
    dq_plus = dq_plus_u * dq1_minus
    impulse = F2_u * dq1_minus
    v_liftoff = dqe_u[3:] * dq1_minus
    # the foot's material point that lands (for arc feet: its centre's velocity + rho * leg rate in x)
    v_touchdown = np.einsum("ij,j->i", model.swing_contact_jacobian(q_minus), dq_minus)
    # the stance frame's shift over a step (the swing foot's x for a point foot)
    step_length = float(model.step_advance(q_minus)) if getattr(model, "rho", 0.0) else float(foot[-1, 0])
    speed = step_length / period if period > 0 else 0.0
    work = float(grid.simpson @ (np.einsum("ni,ni->n", u, u) * dtds))
    cost = work / step_length if step_length > 0 else np.inf
    return ZeroDynamics(
        s=s,
        q=q,
        lam=lam,
        ddb=ddb,
        I=I,
        G1=G1,
        phi=phi,
        growth=growth,
        zeta=zeta,
        dq1=dq1,
        dq=dq,
        ddq=ddq,
        t=t,
        u=u,
        grf=grf,
        foot=foot,
        delta=delta,
        delta2=delta2,
        phi_end=phi_end,
        zeta_minus=float(zeta_minus),
        exists=exists,
        dq1_minus=dq1_minus,
        dq1_plus=float(dq_plus[0]),
        q_minus=q_minus,
        dq_minus=dq_minus,
        q_plus=q_plus,
        dq_plus=dq_plus,
        impulse=impulse,
        v_touchdown=v_touchdown,
        v_liftoff=v_liftoff,
        step_length=step_length,
        step_period=period,
        speed=speed,
        cost=cost,
    )


def _zeta_quadrature(
    model: ThreeLinkModel, grid: PhaseGrid, q: np.ndarray, lam: np.ndarray, I: np.ndarray, G1: np.ndarray, dth: float
) -> tuple[np.ndarray | None, np.ndarray]:
    """(growth E(s) or None for a point foot, phi(s)) of d zeta/dq1 = a zeta - G1 I.

    phi is zeta(s) reached from zeta+ = 0: for a point foot (a = 0) the quadrature
    int -G1 I dq1; otherwise E(s) int_0^s (-G1 I dth / E) ds with E = exp(int_0^s a dth ds).
    """
    if not getattr(model, "rho", 0.0):
        return None, grid.cumulative @ (-G1 * I * dth)
    a = np.einsum("ni,nij,nj->n", lam, model.dD_dq1(q), lam) / np.where(np.abs(I) > 1e-9, I, 1e-9)
    growth = np.exp(grid.cumulative @ (a * dth))
    return growth, growth * (grid.cumulative @ (-G1 * I * dth / growth))


def evaluate(model: ThreeLinkModel, vc: VirtualConstraints, grid: PhaseGrid | None = None) -> ZeroDynamics:
    """Evaluate the hybrid zero dynamics of a :class:`VirtualConstraints` (see :func:`evaluate_alpha`)."""
    return evaluate_alpha(model, vc.alpha, vc.q1_plus, vc.q1_minus, grid)


def zero_dynamics_rhs(model: ThreeLinkModel, vc: VirtualConstraints, q1: float, dq1: float) -> float:
    """ddq1 on the zero-dynamics manifold (the first row of D ddq + H = B u) [rad/s^2].

    Used to cross-check the closed-form map by direct ODE integration.
    """
    b, db, ddb = vc.eval_q1(np.asarray(q1, dtype=float))
    q = np.concatenate([[q1], b])
    lam = np.concatenate([[1.0], db])
    D0 = model.D(q)[0]
    Hv = model.H(q, lam * dq1)
    return float(-(Hv[0] + D0[1:] @ ddb * dq1**2) / (D0 @ lam))


def restricted_map(
    model: ThreeLinkModel, vc: VirtualConstraints, dq1_minus: float, grid: PhaseGrid | None = None
) -> float:
    """One step of the restricted Poincare map in dq1- [rad/s] (nan if the step does not complete).

    zeta-_{k+1} = delta2 zeta-_k + Phi with zeta- = (I(q1-) dq1-)^2 / 2 (delta2: the
    map's eigenvalue, growth(q1-) delta^2).
    """
    zd = evaluate(model, vc, grid)
    I_m = float(zd.I[-1])
    zeta_k = 0.5 * (I_m * dq1_minus) ** 2
    zeta_plus = zd.delta * zd.delta * zeta_k
    zeta = zd.growth * zeta_plus + zd.phi
    if np.any(zeta <= 0.0):
        return float("nan")
    return -float(np.sqrt(2.0 * zeta[-1])) / I_m


def mid_stance_coefficient(alpha: np.ndarray, index: int = 2) -> float:
    """Value of alpha[0, index] that puts b_q2(1/2) = 0 (both legs vertical at mid-stance).

    b(1/2) = 2^-M sum_k C(M, k) alpha_k, so one coefficient follows linearly.
    """
    alpha = np.asarray(alpha, dtype=float)
    M = alpha.shape[1] - 1
    w = np.array([comb(M, k) for k in range(M + 1)], dtype=float)
    rest = w @ alpha[0] - w[index] * alpha[0, index]
    return float(-rest / w[index])
