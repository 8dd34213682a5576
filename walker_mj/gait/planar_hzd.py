"""Robot-generic hybrid zero dynamics on a :class:`~walker_mj.model.planar.PlanarModel`.

Outputs and phase (Westervelt, Grizzle, Chevallereau, Choi, Morris, *Feedback Control of Dynamic Bipedal Robot
Locomotion*, 2007, ch. 5-6).  The actuated coordinates are the relative ones, ``q_a = H0 q = q[1:]``; the phase
variable is the absolute angle of the line from the stance foot to the hip, ``theta = c q + g(q[1 .. N-1])``
(:mod:`walker_mj.gait.planar_phase`): exact for legs of any number of links of any lengths, linear (g = 0) for one
link or two equal links (RABBIT's 0.4 m + 0.4 m leg: the mean of the stance shin's and thigh's absolute angles).
With ``s = (theta - theta+) / (theta- - theta+)`` the virtual constraints are

    y = H0 q - b(s),   b: Bezier curves of degree M, coefficients alpha (n-1, M+1).

``H = [H0; c]`` is invertible and g depends on q[1:] only, so on the surface
``q(theta) = H^-1 (b(s), theta) - e_0 g(b(s))`` (c = e_0 where g is not zero).

Impact invariance.  The gait is fixed by its pre-impact configuration q- (the swing foot on the ground) and
alpha_2 .. alpha_{M-1}: alpha_M = H0 q-, theta- = c q-, q+ = R q-, alpha_0 = H0 q+, theta+ = theta(q+), and alpha_1
puts b'(0) along the post-impact velocity Delta(q-) q'(theta-), so that y = dy = 0 after the impact
(:func:`impact_invariant`).

Zero dynamics (point feet: q[0] is cyclic).  sigma = D[0, :] dq, the angular momentum about the stance foot, obeys
d sigma/dt = -G[0]; on the surface sigma = kappa1(theta) dtheta with kappa1 = D[0, :] q'(theta), so zeta = sigma^2/2
obeys d zeta / d theta = kappa1 kappa2 with kappa2 = -G[0] (closed form up to one quadrature; Westervelt et al.
2007, ch. 5).  The impact gives sigma+ = delta sigma- and the restricted Poincare map
zeta-_{k+1} = delta^2 zeta-_k - V(theta-) has the fixed point zeta* = -V(theta-) / (1 - delta^2).

Arc feet (``model.rho > 0``): D depends on q[0], so d sigma/dt = dq^T (dD/dq0) dq / 2 - G[0] and
d zeta / d theta = a zeta + kappa1 kappa2 with a = q'^T (dD/dq0) q' / kappa1, still linear in zeta:
zeta(theta) = E(theta) zeta+ - V(theta) with the growth E = exp(int a dtheta) and V = -E int kappa1 kappa2 / E dtheta.
The map is zeta-_{k+1} = E(theta-) delta^2 zeta-_k - V(theta-); :attr:`PlanarZeroDynamics.delta2` is its eigenvalue
E(theta-) delta^2 (point feet: E = 1, not evaluated).

Batches.  :func:`impact_invariant`, :meth:`PlanarZeroDynamics.build` and :meth:`PlanarZeroDynamics.orbit` also take a
batch of gaits (q- (..., n), alpha (..., n - 1, M + 1), theta+- and delta (...)), real or complex: gait design
evaluates its complex-step derivatives as one batch (:mod:`walker_mj.gait.planar_optimize`).
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
from scipy.integrate import cumulative_simpson, simpson

from walker_mj.gait import planar_phase
from walker_mj.gait.bezier import bernstein, bezier_derivs
from walker_mj.model.planar import PlanarModel


def _scalar(a: np.ndarray) -> float | np.ndarray:
    """A 0-d real array as a float (the single gait's theta+-, delta), anything else as it is."""
    a = np.asarray(a)
    return float(a) if a.ndim == 0 and not np.iscomplexobj(a) else a


def _cabs(a: np.ndarray) -> np.ndarray:
    """|a| for real a, continued analytically (a sign(Re a)) for complex a."""
    return a * np.sign(np.real(a)) if np.iscomplexobj(a) else np.abs(a)


def phase_misfit(robot) -> str:
    """Why the hip-line phase (:mod:`walker_mj.gait.planar_phase`) does not fit ``robot`` (a
    :class:`~walker_mj.robot.RobotDescription`): '' if it fits (point or arc feet, legs of one or more links of any
    lengths; one link: the seed's walker as a description, ``three_link.json``, whose phase is q[0] as in the seed)."""
    return "" if robot.foot.kind in ("point", "arc") else f"{robot.foot.kind} feet"


@dataclasses.dataclass(frozen=True)
class PlanarHZD:
    """Virtual constraints y = H0 q - b(s(c q)) on the planar ``model`` (point or arc feet): Bezier coefficients
    ``alpha`` (n - 1, M + 1), the phase at the start and the end of the step ``theta_plus``, ``theta_minus`` [rad]
    (arrays for a batch), the phase row ``c`` (theta = c q (+ g)) and ``leg``: the stance leg's link lengths from the
    foot up where theta has the nonlinear part g (:mod:`walker_mj.gait.planar_phase`; c = e_0), None where theta = c q."""

    model: PlanarModel
    alpha: np.ndarray
    theta_plus: float
    theta_minus: float
    c: np.ndarray
    leg: tuple[float, ...] | None = None

    @property
    def H0(self) -> np.ndarray:
        """Rows of the actuated (relative) coordinates, (n - 1, n)."""
        return np.eye(self.model.n)[1:]

    @functools.cached_property
    def Hinv(self) -> np.ndarray:
        """Inverse of [H0; c]."""
        return np.linalg.inv(np.vstack([self.H0, self.c]))

    @property
    def dtheta(self) -> float:
        """theta- - theta+ [rad]."""
        return self.theta_minus - self.theta_plus

    def theta_of(self, q: np.ndarray) -> np.ndarray:
        """theta(q) [rad], (...)."""
        q = np.asarray(q)
        th = q @ self.c
        return th if self.leg is None else th + planar_phase.angle(self.leg, q[..., 1 : len(self.leg)])

    def theta_row(self, q: np.ndarray) -> np.ndarray:
        """d theta / d q, (..., n)."""
        q = np.asarray(q)
        row = np.broadcast_to(self.c, q.shape).astype(q.dtype)
        if self.leg is None:
            return row
        row = row.copy()
        row[..., 1 : len(self.leg)] += planar_phase.gradient(self.leg, q[..., 1 : len(self.leg)])
        return row

    def theta_curvature(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """dq^T (d^2 theta / dq^2) dq, (...) (zero for the linear phase)."""
        if self.leg is None:
            return np.zeros(np.shape(q)[:-1])
        k = len(self.leg)
        return planar_phase.along(self.leg, np.asarray(q)[..., 1:k], np.asarray(dq)[..., 1:k])[1]

    def phase(self, q: np.ndarray) -> np.ndarray:
        """s(q) (unclipped), (...,)."""
        return (self.theta_of(np.asarray(q, dtype=float)) - self.theta_plus) / self.dtheta

    def outputs(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """y and dy/dt, each (..., n - 1)."""
        q, dq = np.asarray(q, dtype=float), np.asarray(dq, dtype=float)
        b, db, _ = bezier_derivs(self.alpha, self.phase(q))
        ds = (np.einsum("...j,...j->...", self.theta_row(q), dq) / self.dtheta)[..., None]
        return q[..., 1:] - b, dq[..., 1:] - db * ds

    def surface(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q(theta), q'(theta), q''(theta) on the constraint surface, each (..., n)."""
        theta = np.asarray(theta, dtype=float)
        return self.surface_at_phase((theta - self.theta_plus) / self.dtheta, theta)

    def surface_at_phase(
        self, s: np.ndarray, theta: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, q'(theta), q''(theta) on the surface at real phases s: (G,) for a batch of gaits
        (results (..., G, n)), any shape for one gait (``theta``: the phases' theta, if known)."""
        s = np.asarray(s, dtype=float)
        if self.alpha.ndim == 2:
            b, db, ddb = bezier_derivs(self.alpha, s)
            dth = self.dtheta
            theta = self.theta_plus + s * dth if theta is None else theta
        else:  # a batch: alpha (..., n-1, M+1), one grid s (G,)
            M = self.alpha.shape[-1] - 1
            d1 = M * np.diff(self.alpha, axis=-1)
            d2 = (M - 1) * np.diff(d1, axis=-1)
            b, db, ddb = (np.einsum("gk,...ik->...gi", bernstein(a.shape[-1] - 1, s), a) for a in (self.alpha, d1, d2))
            dth = np.asarray(self.dtheta)[..., None, None]
            theta = np.asarray(self.theta_plus)[..., None] + s * dth[..., 0]
        one = np.ones(b.shape[:-1] + (1,))
        Hi = self.Hinv
        q = np.concatenate([b, theta[..., None]], axis=-1) @ Hi.T
        dq = np.concatenate([db / dth, one], axis=-1) @ Hi.T
        ddq = np.concatenate([ddb / dth**2, 0.0 * one], axis=-1) @ Hi.T
        if self.leg is not None:  # q[0] = theta - g(b): c = e_0, g of the stance leg's relative coordinates
            k, d = len(self.leg), np.asarray(dth)
            d = d[..., 0] if d.ndim else d
            g1, g2 = planar_phase.along(self.leg, b[..., : k - 1], db[..., : k - 1], ddb[..., : k - 1])
            q[..., 0] -= planar_phase.angle(self.leg, b[..., : k - 1])
            dq[..., 0] -= g1 / d
            ddq[..., 0] -= g2 / d**2
        return q, dq, ddq

    def io_map(self, q: np.ndarray, dq: np.ndarray) -> dict[str, np.ndarray]:
        """The outputs' dynamics at one state: ddy = LgLf (u - u0), ddq = DiB u - DiH.

        Returns {"y", "dy", "LgLf" (n-1, n-1), "u0" (the u giving ddy = 0), "DiB", "DiH"}."""
        m = self.model
        q, dq = np.asarray(q, dtype=float), np.asarray(dq, dtype=float)
        s = self.phase(q)
        b, db, ddb = bezier_derivs(self.alpha, s)
        row = self.theta_row(q)
        ds = float(row @ dq) / self.dtheta
        J = self.H0 - np.outer(db, row) / self.dtheta
        DiBH = np.linalg.solve(m.D(q), np.column_stack([m.B, m.H(q, dq)]))
        DiB, DiH = DiBH[:, :-1], DiBH[:, -1]
        LgLf = J @ DiB
        return {
            "y": q[1:] - b,
            "dy": dq[1:] - db * ds,
            "LgLf": LgLf,
            "u0": np.linalg.solve(LgLf, J @ DiH + ddb * ds**2 + db * self.theta_curvature(q, dq) / self.dtheta),
            "DiB": DiB,
            "DiH": DiH,
        }

    def closed_loop(self, q: np.ndarray, dq: np.ndarray, kp: float, kd: float) -> tuple[np.ndarray, np.ndarray]:
        """Feedback-linearising input u on q[1:] (model.B) giving ddy = -kp y - kd dy, and the ddq it yields."""
        io = self.io_map(q, dq)
        u = io["u0"] + np.linalg.solve(io["LgLf"], -kp * io["y"] - kd * io["dy"])
        return u, io["DiB"] @ u - io["DiH"]

    def motor_torque(self, u: np.ndarray) -> np.ndarray:
        """Motor torques tau with B_motor tau = B u [N m], (..., n - 1)."""
        return np.asarray(u) @ np.linalg.inv(self.model.B_motor[1:]).T


def impact_invariant(
    model: PlanarModel, q_minus: np.ndarray, interior: np.ndarray, c: np.ndarray | None = None
) -> PlanarHZD:
    """The impact-invariant HZD through q- with alpha_2 .. alpha_{M-1} = ``interior`` ((n-1, M-2)),
    or a batch of them (q- (..., n), interior (..., n-1, M-2))."""
    q_minus, interior = np.asarray(q_minus), np.asarray(interior)
    q_minus = q_minus if np.iscomplexobj(q_minus) else q_minus.astype(float)
    interior = interior if np.iscomplexobj(interior) else interior.astype(float)
    interior = np.atleast_2d(interior)
    n = model.n
    if q_minus.shape[-1:] != (n,):
        raise ValueError(f"q_minus must have shape ({n},), got {q_minus.shape}")
    if interior.shape[:-2] != q_minus.shape[:-1] or interior.shape[-2] != n - 1 or interior.shape[-1] < 1:
        raise ValueError(f"interior must have shape ({n - 1}, M - 2) with M >= 3, got {interior.shape}")
    leg = planar_phase.leg_lengths(model) if c is None else None
    c = planar_phase.linear_row(model) if c is None else np.asarray(c, dtype=float)
    M = interior.shape[-1] + 2
    probe = PlanarHZD(model, np.zeros((n - 1, M + 1)), 0.0, 1.0, c, leg)  # theta and its row only
    q_plus = q_minus @ model.RELABEL.T
    th_m, th_p = probe.theta_of(q_minus), probe.theta_of(q_plus)
    dth = (th_m - th_p)[..., None]
    a_M, a_Mm1 = q_minus[..., 1:], interior[..., -1]
    Hi = np.linalg.inv(np.vstack([np.eye(n)[1:], c]))
    tangent = np.concatenate([M * (a_M - a_Mm1) / dth, np.ones_like(dth)], axis=-1) @ Hi.T
    if leg is not None:  # dq[0]/dtheta = 1 - g'(q-) dq_a/dtheta
        k = len(leg)
        tangent[..., 0] -= np.einsum("...j,...j->...", probe.theta_row(q_minus)[..., 1:k], tangent[..., 1:k])
    dq_plus = np.einsum("...ij,...j->...i", model.impact_matrix(q_minus), tangent)
    a_0 = q_plus[..., 1:]
    rate = np.einsum("...j,...j->...", probe.theta_row(q_plus), dq_plus)
    a_1 = a_0 + dth / M * dq_plus[..., 1:] / rate[..., None]
    alpha = np.concatenate([a_0[..., None], a_1[..., None], interior, a_M[..., None]], axis=-1)
    return PlanarHZD(model, alpha, _scalar(th_p), _scalar(th_m), c, leg)


@dataclasses.dataclass(frozen=True)
class PlanarZeroDynamics:
    """The zero dynamics of a :class:`PlanarHZD` on a phase grid of an odd number of points, ``theta`` and ``s``
    (theta+ to theta-): the surface ``q``, ``dq_dtheta``, ``ddq_dtheta`` on it, ``kappa1`` and ``kappa2`` (sigma =
    kappa1 dtheta/dt, d sigma/dt = kappa2), ``V`` (-int_{theta+}^{theta} kappa1 kappa2) and ``delta`` (sigma+ = delta
    sigma-)."""

    hzd: PlanarHZD
    theta: np.ndarray
    s: np.ndarray
    q: np.ndarray
    dq_dtheta: np.ndarray
    ddq_dtheta: np.ndarray
    kappa1: np.ndarray
    kappa2: np.ndarray
    V: np.ndarray
    delta: float
    D: np.ndarray | None = None
    """The inertia matrix on the grid, (..., G, n, n) (None: the orbit evaluates it)."""
    growth: np.ndarray | None = None
    """Arc feet: E(theta) on the grid, (..., G) (zeta = E zeta+ - V); None for point feet (E = 1)."""

    @classmethod
    def build(cls, hzd: PlanarHZD, n_grid: int = 201) -> PlanarZeroDynamics:
        """Evaluate the zero dynamics on ``n_grid`` phase points."""
        if n_grid < 3 or n_grid % 2 == 0:
            raise ValueError(f"n_grid must be odd and >= 3, got {n_grid}")
        m = hzd.model
        s = np.linspace(0.0, 1.0, n_grid)
        dth = np.asarray(hzd.dtheta)[..., None]
        theta = np.asarray(hzd.theta_plus)[..., None] + s * dth
        q, dq, ddq = hzd.surface_at_phase(s)
        D = m.D(q)
        k1 = np.einsum("...j,...j->...", D[..., 0, :], dq)
        k2 = -m.G(q)[..., 0]
        growth = None
        if m.rho:  # d zeta / d theta = a zeta + kappa1 kappa2 (module docstring)
            a = np.einsum("...i,...ij,...j->...", dq, m.dD_dq1(q), dq) / k1
            growth = np.exp(dth * cumulative_simpson(a, x=s, initial=0.0))
            V = -dth * growth * cumulative_simpson(k1 * k2 / growth, x=s, initial=0.0)
        else:
            V = -dth * cumulative_simpson(k1 * k2, x=s, initial=0.0)
        dq_plus = np.einsum("...ij,...j->...i", m.impact_matrix(q[..., -1, :]), dq[..., -1, :])
        delta = np.einsum("...j,...j->...", D[..., 0, 0, :], dq_plus) / k1[..., -1]
        return cls(hzd, theta, s, q, dq, ddq, k1, k2, V, _scalar(delta), D, growth)

    @property
    def delta2(self) -> float:
        """Eigenvalue of the restricted Poincare map zeta-_{k+1} = delta^2 zeta-_k - V(theta-) (arc feet:
        E(theta-) delta^2)."""
        if self.growth is None:
            return self.delta**2
        return _scalar(self.growth[..., -1] * np.asarray(self.delta) ** 2)

    @property
    def zeta_star(self) -> float:
        """Fixed point zeta- (nan where delta^2 >= 1; one gait only)."""
        return -self.V[-1] / (1.0 - self.delta2) if self.delta2 < 1.0 else float("nan")

    def zeta(self, zeta_minus: float | np.ndarray | None = None) -> np.ndarray:
        """zeta(theta) on the grid for a step ending at zeta- (default: the fixed point), (..., G)."""
        zm = self.zeta_star if zeta_minus is None else zeta_minus
        if self.growth is not None:
            return self.growth * (np.asarray(self.delta) ** 2 * zm)[..., None] - self.V
        return (np.asarray(self.delta2) * zm)[..., None] - self.V

    def orbit(self, zeta_minus: float | None = None, floor: float | None = None) -> dict[str, np.ndarray | float]:
        """The step from zeta- on the grid: dtheta/dt, dq, ddq, u, motor tau, stance force, period, cost.

        ``floor``: clip zeta and |kappa1| from below instead of refusing a step that does not
        cross (for an optimiser's infeasible iterates; the constraints then reject them).
        """
        m, hzd = self.hzd.model, self.hzd
        zeta, k1 = self.zeta(zeta_minus), _cabs(self.kappa1)
        if floor is not None:
            zeta, k1 = (np.where(np.real(a) > floor, a, floor) for a in (zeta, k1))
        elif np.any(np.real(zeta) <= 0.0) or np.any(np.real(self.kappa1 * self.kappa1[..., -1:]) <= 0.0):
            raise ValueError("zeta_minus: the zero dynamics do not cross the step (zeta <= 0 or kappa1 = 0)")
        dth = np.asarray(hzd.dtheta)[..., None]
        w = np.sign(np.real(dth)) * np.sqrt(2.0 * zeta) / k1  # dtheta/dt
        qp, qpp = self.dq_dtheta, self.ddq_dtheta
        dq = qp * w[..., None]
        D, Hb = (m.D(self.q) if self.D is None else self.D), m.H(self.q, dq)
        D0 = D[..., 0, :]
        wdot = -(np.einsum("...j,...j->...", D0, qpp) * w**2 + Hb[..., 0]) / np.einsum("...j,...j->...", D0, qp)
        ddq = qp * wdot[..., None] + qpp * (w**2)[..., None]
        u = (np.einsum("...ij,...j->...i", D, ddq) + Hb)[..., 1:]
        tau = hzd.motor_torque(u)
        period = dth[..., 0] * simpson(1.0 / w, x=self.s)
        cost = dth[..., 0] * simpson(np.sum(tau**2, axis=-1) / w, x=self.s)
        return {
            "w": w,
            "dq": dq,
            "ddq": ddq,
            "u": u,
            "tau": tau,
            "force": m.stance_force(self.q, dq, ddq),
            "period": _scalar(period),
            "cost": _scalar(cost),
        }
