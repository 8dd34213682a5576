"""The seed's three-link walker in closed form, written for the tests only: the HZD law in numpy and its ideal walk.

An independent reference for the generic stack (description -> PlanarModel -> PlanarHZD -> PlanarHZDController ->
the compiled ideal engine): it shares only the closed-form model (:class:`~oracle.three_link.ThreeLinkModel`,
itself checked against sympy, MuJoCo and Pinocchio) and scipy.  Coordinates are the seed's: q1 the absolute stance
angle, q2 and q3 relative to it, u = (u2, u3) on (q2, q3), motor torques tau = (-(u2 + u3), u2).

* :class:`HZDLaw`: outputs h = (q2, q3) - b(s) - p(s), s = (q1 - q1+) / (q1- - q1+), b a Bezier polynomial, p the
  impact-aware correction (a cubic Hermite in s from the post-impact output error and rate to zero at s_c, linear
  before s0, zero after), u = (LgLf h)^-1 (-kp h - kd Lf h - Lf^2 h), motors clipped to [-L, L].
* :func:`walk`: solve_ivp (DOP853) of the closed loop from a post-impact state: each step to the swing foot's guard
  (the foot ``ARM`` ahead of the stance foot), then to its touchdown (height 0, falling), then the model's impact map.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar

from oracle.three_link import ThreeLinkModel
from walker_mj.exceptions import GaitError
from walker_mj.gait.gaitfile import Gait
from walker_mj.gait.planar_gaitfile import GAIT_DIR
from walker_mj.gait.virtual_constraints import VirtualConstraints

ARM = 0.1
"""How far ahead of the stance foot [m] the swing foot's guard arms (the engines' ``ARM_DISTANCE``)."""


def seed_gait() -> Gait:
    """The seed report's published gait (eq. 36) with its stated pre-impact rate, as shipped (``seed.json``: its
    virtual constraints by the seed's f, :func:`from_seed_f`, tests/test_seed_design.py).
    As published it is *not* periodic (see the gait-design results)."""
    return Gait.load(GAIT_DIR.parent / "seed.json")


def q_of_s(vc: VirtualConstraints, s) -> np.ndarray:
    """The configuration on ``vc``'s constraint surface at phase s, (..., 3) [rad]."""
    s = np.asarray(s, dtype=float)
    b = vc.eval_s(s)[0]
    q1 = vc.q1_plus + s * vc.dtheta
    return np.concatenate([q1[..., None], b], axis=-1)


def lam(vc: VirtualConstraints, s) -> np.ndarray:
    """The tangent dq/dq1 = (1, db/dq1) of ``vc``'s constraint surface at phase s, (..., 3)."""
    s = np.asarray(s, dtype=float)
    db = vc.eval_s(s)[1] / vc.dtheta
    return np.concatenate([np.ones(s.shape + (1,)), db], axis=-1)


def bezier(alpha: np.ndarray, s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """b(s), db/ds, d2b/ds2 of Bezier coefficients ``alpha`` (k, M + 1), each (k,)."""
    M = alpha.shape[1] - 1

    def basis(deg):
        return np.array([math.comb(deg, i) * s**i * (1 - s) ** (deg - i) for i in range(deg + 1)])

    d1 = M * np.diff(alpha, axis=1)
    d2 = (M - 1) * np.diff(d1, axis=1)
    return alpha @ basis(M), d1 @ basis(M - 1), d2 @ basis(M - 2)


def hermite(s: float, s0: float, sc: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The correction's weights on (e, v) at s: p = H[0] @ (e, v), dp/ds = H[1] @ (e, v), d2p/ds2 = H[2] @ (e, v),
    for p(s0) = e, p'(s0) = v, p(sc) = p'(sc) = 0 (cubic Hermite, linear before s0, zero after sc)."""
    L = sc - s0
    x = (s - s0) / L
    if x <= 0.0:
        return np.array([1.0, s - s0]), np.array([0.0, 1.0]), np.zeros(2)
    if x >= 1.0:
        return np.zeros(2), np.zeros(2), np.zeros(2)
    p = np.array([2 * x**3 - 3 * x**2 + 1, L * (x**3 - 2 * x**2 + x)])
    dp = np.array([(6 * x**2 - 6 * x) / L, 3 * x**2 - 4 * x + 1])
    ddp = np.array([(12 * x - 6) / L**2, (6 * x - 4) / L])
    return p, dp, ddp


class HZDLaw:
    """The seed's feedback-linearising HZD law on ``model`` (a ThreeLinkModel), its outputs the Bezier polynomials
    ``alpha`` (2, M + 1) of the phase from q1+ to q1-; ``torque_limit`` clips the motors; ``correction_phase``
    (s_c) arms the impact-aware correction at :meth:`on_impact` (None: plain outputs)."""

    def __init__(self, model, alpha, q1_plus, q1_minus, kp, kd, torque_limit=None, correction_phase=None):
        self.model, self.alpha = model, np.asarray(alpha, dtype=float)
        self.q1_plus, self.dtheta = float(q1_plus), float(q1_minus) - float(q1_plus)
        self.kp, self.kd, self.torque_limit, self.sc = kp, kd, torque_limit, correction_phase
        self.corr = None  # (s0, e, v) of the armed correction

    @classmethod
    def of_gait(cls, gait, kp=3200.0, kd=320.0, **options) -> HZDLaw:
        """The law of a three-link gait file (its params, Bezier coefficients and q1 range)."""
        vc = gait.vc
        return cls(ThreeLinkModel(gait.params), vc.alpha, vc.q1_plus, vc.q1_minus, kp, kd, **options)

    def constraint(self, q1: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The (corrected) constraint b, db/dq1, d2b/dq1^2 at q1, each (2,)."""
        s = (q1 - self.q1_plus) / self.dtheta
        b, db, ddb = bezier(self.alpha, s)
        if self.corr is not None:
            s0, e, v = self.corr
            p, dp, ddp = (np.column_stack([e, v]) @ w for w in hermite(s, s0, self.sc))
            b, db, ddb = b + p, db + dp, ddb + ddp
        return b, db / self.dtheta, ddb / self.dtheta**2

    def on_impact(self, q, dq) -> None:
        """Arm the correction for the step from (q+, dq+): e = h(q+), v = dh/ds there (None past s_c)."""
        self.corr = None
        if self.sc is None:
            return
        s0, sdot = (q[0] - self.q1_plus) / self.dtheta, dq[0] / self.dtheta
        if s0 >= self.sc or abs(sdot) < 1e-3:
            return
        b, db, _ = self.constraint(q[0])
        self.corr = (s0, q[1:] - b, (dq[1:] - db * dq[0]) / sdot)

    def lie(self, q, dq):
        """h, Lf h, Lf^2 h, LgLf h of the outputs and (D^-1 (-H), D^-1 B) at (q, dq)."""
        m = self.model
        b, db, ddb = self.constraint(q[0])
        dh = np.array([[-db[0], 1.0, 0.0], [-db[1], 0.0, 1.0]])
        sol = np.linalg.solve(m.D(q), np.column_stack([-m.H(q, dq), m.B]))
        drift, gain = sol[:, 0], sol[:, 1:]
        return q[1:] - b, dh @ dq, dh @ drift - ddb * dq[0] ** 2, dh @ gain, drift, gain

    def _torque(self, h, lfh, lf2h, lglfh) -> np.ndarray:
        u = np.linalg.solve(lglfh, -self.kp * h - self.kd * lfh - lf2h)
        if self.torque_limit is not None:
            tau = np.clip([-(u[0] + u[1]), u[0]], -self.torque_limit, self.torque_limit)
            u = np.array([tau[1], -(tau[0] + tau[1])])
        return u

    def __call__(self, q, dq) -> np.ndarray:
        """u = (u2, u3) [N m], the motors clipped to the limit."""
        return self._torque(*self.lie(q, dq)[:4])

    def accel(self, q, dq) -> tuple[np.ndarray, np.ndarray]:
        """(u, ddq) of the closed loop on the law's model."""
        h, lfh, lf2h, lglfh, drift, gain = self.lie(q, dq)
        u = self._torque(h, lfh, lf2h, lglfh)
        return u, drift + gain @ u


def motor_peak(law: HZDLaw, sol, t0: float, t1: float, n: int = 400) -> float:
    """The largest |motor torque| over [t0, t1] of a dense solution: the finest of ``n`` samples, refined by a
    bounded scalar search around it (the controller's correction as armed)."""

    def peak(t):
        x = sol(t)
        u = law(x[:3], x[3:])
        return max(abs(u[0] + u[1]), abs(u[0]))

    ts = np.linspace(t0, t1, n)
    k = int(np.argmax([peak(t) for t in ts]))
    lo, hi = ts[max(k - 1, 0)], ts[min(k + 1, n - 1)]
    best = minimize_scalar(lambda t: -peak(t), bounds=(lo, hi), method="bounded", options={"xatol": 1e-12})
    return max(peak(ts[k]), -float(best.fun))


def walk(law: HZDLaw, q, dq, steps: int, rtol: float = 1e-10, atol: float = 1e-10, t_max: float = 2.0) -> list:
    """``steps`` steps of the ideal walk from (q+, dq+) under ``law`` on its model: per step a dict of ``period`` [s],
    ``dq1_minus``, ``q_minus``, ``dq_minus``, ``step_length`` [m] and ``peak_torque`` [N m]; fewer where a step ends
    in no touchdown within ``t_max``."""
    m = law.model
    if m.rho:
        raise ValueError("the oracle's guard is the point foot's")

    def rhs(_t, x):
        return np.concatenate([x[3:], law.accel(x[:3], x[3:])[1]])

    def armed(_t, x):
        return m.swing_foot(x[:3])[0] - ARM

    def touch(_t, x):
        return m.swing_foot(x[:3])[1]

    armed.terminal, armed.direction = True, 1.0
    touch.terminal, touch.direction = True, -1.0
    out, x = [], np.concatenate([q, dq]).astype(float)
    for _ in range(steps):
        law.on_impact(x[:3], x[3:])
        a = solve_ivp(rhs, (0.0, t_max), x, "DOP853", rtol=rtol, atol=atol, events=armed, dense_output=True)
        if not a.t_events[0].size:
            return out
        ta = float(a.t_events[0][0])
        b = solve_ivp(
            rhs, (ta, t_max), a.y_events[0][0], "DOP853", rtol=rtol, atol=atol, events=touch, dense_output=True
        )
        if not b.t_events[0].size:
            return out
        tb, xm = float(b.t_events[0][0]), b.y_events[0][0]
        peak = max(motor_peak(law, a.sol, 0.0, ta), motor_peak(law, b.sol, ta, tb))
        qm, dqm = xm[:3], xm[3:]
        out.append(
            dict(
                period=tb,
                dq1_minus=float(dqm[0]),
                q_minus=qm,
                dq_minus=dqm,
                step_length=float(m.step_advance(qm)),
                peak_torque=peak,
            )
        )
        qp, dqp, _ = m.impact(qm, dqm)
        x = np.concatenate([qp, dqp])
    return out


def qp_by_enumeration(G: np.ndarray, a: np.ndarray, C: np.ndarray, b: np.ndarray) -> np.ndarray:
    """argmin 1/2 z^T G z - a^T z subject to C z >= b (G positive definite), by trying every active set: the one
    point that meets every row and whose multipliers are all >= 0 (the KKT conditions, exact for a convex QP)."""
    n = G.shape[0]
    for k in range(min(n, len(b)) + 1):
        for rows in itertools.combinations(range(len(b)), k):
            A = C[list(rows)]
            K = np.block([[G, -A.T], [A, np.zeros((k, k))]])
            try:
                sol = np.linalg.solve(K, np.concatenate([a, b[list(rows)]]))
            except np.linalg.LinAlgError:
                continue
            z, lam = sol[:n], sol[n:]
            scale = 1e-9 * max(1.0, float(np.abs(b).max()))
            if np.all(C @ z >= b - scale) and np.all(lam >= -1e-9 * max(1.0, float(np.abs(lam).max(initial=0)))):
                return z
    raise ValueError("no KKT point: the rows exclude every point")


def clf_qp(law: HZDLaw, q, dq, eps=0.05, penalty=1.0, torque_limit=None, friction=0.8, min_normal_force=0.0):
    """u = (u2, u3) of the RES-CLF QP (Ames et al. 2014; Galloway et al. 2015) on the law's outputs y with mu = ddy:
    minimise |mu - mu_ref|^2 + p delta^2 subject to dV/dt + (gamma / eps) V <= delta, |tau_j| <= L (the motor box)
    and the stance force F_y >= F_min, |F_x| <= mu_f F_y (the model's own stance force at ddq(mu)), with
    V = sum_i (y_i, dy_i) P_eps (y_i, dy_i)^T, P = [[sqrt 3, 1], [1, sqrt 3]] the double integrator's CARE solution
    (Q = I, R = 1), P_eps = diag(1/eps, 1) P diag(1/eps, 1), gamma = 1 / lambda_max(P), mu_ref = -kp y - kd dy."""
    m = law.model
    y, dy, lf2h, A, drift, gain = law.lie(q, dq)
    Ainv = np.linalg.inv(A)
    u_of = lambda mu: Ainv @ (mu - lf2h)  # noqa: E731
    r3 = math.sqrt(3.0)
    p11, p12, p22, gamma = r3 / eps**2, 1.0 / eps, r3, 1.0 / (1.0 + r3)
    V = p11 * y @ y + 2 * p12 * y @ dy + p22 * dy @ dy
    # dV/dt = 2 (p11 y + p12 dy) . dy + 2 (p12 y + p22 dy) . mu: the CLF row -g . mu + delta >= h0
    g = 2 * (p12 * y + p22 * dy)
    rows, rhs = [np.r_[-g, 1.0]], [2 * (p11 * y + p12 * dy) @ dy + gamma / eps * V]
    T = np.array([[-1.0, -1.0], [1.0, 0.0]])  # tau = T u
    if torque_limit is not None:
        K, t0 = T @ Ainv, T @ u_of(np.zeros(2))
        for j in range(2):
            rows += [np.r_[-K[j], 0.0], np.r_[K[j], 0.0]]
            rhs += [t0[j] - torque_limit, -torque_limit - t0[j]]
    force = lambda mu: m.stance_force(q, dq, drift + gain @ u_of(mu))  # noqa: E731  (affine in mu)
    f0 = force(np.zeros(2))
    Fm = np.column_stack([force(e) - f0 for e in np.eye(2)])
    if min_normal_force is not None:
        rows.append(np.r_[Fm[1], 0.0])
        rhs.append(min_normal_force - f0[1])
    if friction is not None:
        for sign in (1.0, -1.0):  # mu_f F_y - sign F_x >= 0
            rows.append(np.r_[friction * Fm[1] - sign * Fm[0], 0.0])
            rhs.append(sign * f0[0] - friction * f0[1])
    ref = -law.kp * y - law.kd * dy
    z = qp_by_enumeration(2 * np.diag([1.0, 1.0, penalty]), np.r_[2 * ref, 0.0], np.array(rows), np.array(rhs))
    return u_of(z[:2])


def impact_invariant_alpha(model, q1_minus: float, tail: np.ndarray) -> tuple[np.ndarray, float]:
    """Complete the Bezier coefficients from their free part by impact invariance (the closed form of
    :func:`walker_mj.gait.planar_hzd.impact_invariant` for the three-link walker).

    With the relabelling q+ = R q- (the model's ``RELABEL``): alpha_0 = (R q-)_b with q- = (q1_minus, alpha_M) --
    *not* the seed's "alpha_0 = alpha_M", which ignores relabelling (q2+ = -q2-, q3+ = q3- - q2-); alpha_1 =
    alpha_0 + (q1_minus - q1_plus)/M * dq_b+/dq1+ with dq+ = Delta(q-) dq-, dq- = (1, db/dq1(1)) dq1- (the ratio is
    independent of dq1-: the impact map is linear in dq-).

    Args:
        model: Analytic model (the impact map depends on it).
        q1_minus: Pre-impact stance angle [rad].
        tail: Coefficients alpha_2..alpha_M of both outputs, shape (2, M - 1) [rad].

    Returns:
        (alpha, q1_plus): the full coefficients (2, M + 1) and q1_plus = q1- + q2-
        (the new stance leg's angle right after impact).
    """
    tail = np.asarray(tail, dtype=float)
    if tail.ndim != 2 or tail.shape[0] != 2 or tail.shape[1] < 2:
        raise GaitError(f"free coefficients must have shape (2, M-1) with M >= 3, got {tail.shape}")
    M = tail.shape[1] + 1
    q_minus = np.array([q1_minus, tail[0, -1], tail[1, -1]])
    q_plus = model.RELABEL @ q_minus
    q1_plus = float(q_plus[0])
    dtheta = q1_minus - q1_plus
    if abs(dtheta) < 1e-9:
        raise GaitError("degenerate gait: q1_plus equals q1_minus")
    # pre-impact tangent: db/dq1 at s = 1
    db_minus = M * (tail[:, -1] - tail[:, -2]) / dtheta
    dq_minus = np.array([1.0, db_minus[0], db_minus[1]])
    _, dq_plus, _ = model.impact(q_minus, dq_minus)
    if abs(dq_plus[0]) < 1e-12:
        raise GaitError("impact gives zero stance rate: gait cannot be impact invariant")
    slope_plus = dq_plus[1:] / dq_plus[0]
    alpha0 = q_plus[1:]
    alpha1 = alpha0 + dtheta / M * slope_plus
    alpha = np.concatenate([alpha0[:, None], alpha1[:, None], tail], axis=1)
    return alpha, q1_plus


def from_seed_f(model, f) -> tuple[VirtualConstraints, float]:
    """Build impact-invariant virtual constraints from the seed's 8-vector (eq. 35).

    Args:
        model: Analytic model.
        f: [q1-, dq1-, alpha_2, alpha_3, alpha_4, gamma_2, gamma_3, gamma_4] [rad, rad/s].

    Returns:
        (constraints, dq1_minus) with the seed's stated pre-impact rate.
    """
    f = np.asarray(f, dtype=float)
    if f.shape != (8,) or not np.all(np.isfinite(f)):
        raise GaitError("the seed's parameter vector f needs 8 finite numbers")
    tail = np.array([f[2:5], f[5:8]])
    alpha, q1_plus = impact_invariant_alpha(model, float(f[0]), tail)
    return VirtualConstraints(alpha, q1_plus, float(f[0])), float(f[1])
