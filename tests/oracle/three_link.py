"""Closed-form Euler-Lagrange model of the planar three-link biped: the test oracle of the generic stack.

No registered engine (:mod:`walker_mj.engines`) walks this model (issue 30): the seed's walker is the description ``walker_mj/data/robots/three_link.json``
walked through the generic model (:class:`~walker_mj.model.planar.PlanarModel`), its gait, law and engines.  This
independent derivation stays as the oracle the tests compare the generic stack against (dynamics, impact map,
zero dynamics, and ``tests/oracle/closed_form.py``'s numpy HZD law, ideal walk and CLF-QP); the package's own
closed-form engine and laws are gone.

Coordinates (the seed report's, everywhere on the analytic side):

* ``q1``: absolute angle of the stance leg from the vertical, counter-clockwise
  positive [rad]; the robot walks towards +x with ``dq1 < 0``.
* ``q2``: swing leg relative to the stance leg [rad].
* ``q3``: torso relative to the stance leg [rad] (``q3 = pi`` with ``q1 = 0`` is an
  upright torso).

The stance foot is at the origin (pinned) in the single-support model.  With the
unit vector ``e(phi) = (-sin phi, cos phi)`` and the absolute angles
``phi = (q1, q1 + q2, q1 + q3)`` every point of the robot is ``sum_k c_k e(phi_k)``:

=============  ===========================  ==============================
point           position                    coefficients ``c`` on ``e(phi)``
=============  ===========================  ==============================
stance mass     (r/2) e(q1)                  (r/2, 0, 0)
hip             r e(q1)                      (r, 0, 0)
swing mass      hip - (r/2) e(q1+q2)         (r, -r/2, 0)
swing foot      hip - r e(q1+q2)             (r, -r, 0)
torso mass      hip - l e(q1+q3)             (r, 0, -l)
=============  ===========================  ==============================

which is exactly the seed's forward kinematics (its section II.A).

Arc feet (``params.foot_radius = rho > 0``): each leg ends in a circular arc of
radius rho centred on the leg axis at r - rho from the hip; the stance arc rolls
without slip on flat ground.  The origin is then the stance contact point at
q1 = 0: rolling puts the contact point at ``(-rho q1, 0)`` (it advances rho per
radian the leg turns) and the stance arc's centre at ``(-rho q1, rho)``, so every
material point is ``o(q1) + sum_k c_k e(phi_k)`` with ``o(q1) = (-rho q1, rho)`` and
r replaced by r - rho in the coefficient on ``e(q1)`` (the stance mass: r/2 - rho).
The swing foot's lowest point, the guard, is the swing arc's centre minus
``(0, rho)``: coefficients ``(r - rho, -(r - rho), 0)`` and offset ``(-rho q1, 0)``;
its height ``(r - rho)(cos q1 - cos(q1 + q2))`` vanishes at the same
configurations as the point foot's.  The offset's velocity ``(-rho, 0) dq1`` adds,
in closed form (``p_k = sum_n m_n c_nk``, ``w = W^T (p * cos phi)``):

* to D: ``rho (e1 w^T + w e1^T) + m_tot rho^2 e1 e1^T`` -- D now depends on q1;
* to C dq: ``-rho sum_l p_l sin(phi_l) dphi_l^2`` in the first row (the offset's
  velocity is constant along q1, so dJ/dt keeps its form); G keeps its form.

The generalised momentum of q1 is still the angular momentum about the (moving)
contact point, the instantaneous centre of rotation of the rolling stance leg.  All masses are
point masses, so ``D = sum m_i J_i^T J_i``, ``C = sum m_i J_i^T dJ_i/dt`` (a valid
Christoffel-consistent factorisation: ``dD/dt - 2 C`` is skew-symmetric) and
``G = dV/dq``.  Every function accepts batches: ``q`` of shape ``(..., 3)``.

The impact map uses the full five-coordinate extended model ``qe = (q, x_st, y_st)``
(``(x_st, y_st)``: the stance frame's origin, which moves with the stance foot's
contact point when the foot is free) whose inertia matrix is

    De = [[D, A], [A^T, m_tot I2]],   A = sum_i m_i J_i^T,

not the block-diagonal approximation ``[[D, 0], [0, m_tot I]]`` printed as the
seed's eq. 13 (that drops the coupling ``A`` between joint rates and the motion of
the whole body, and gives a wrong impact map).
"""

from __future__ import annotations

import numpy as np

from walker_mj.params import WalkerParams

# Relabelling at impact (new stance leg = old swing leg), q+ = RELABEL @ q-:
#   q1+ = q1- + q2- (absolute angle of the old swing leg)
#   q2+ = -q2-      (old stance leg relative to the new one)
#   q3+ = q3- - q2- (torso relative to the new stance leg)
# RELABEL @ RELABEL = I: relabelling twice gives back the original labels.
RELABEL = np.array([[1.0, 1.0, 0.0], [0.0, -1.0, 0.0], [0.0, -1.0, 1.0]])

# phi = W @ q : absolute angles of stance leg, swing leg and torso direction.
_W = np.array([[1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [1.0, 0.0, 1.0]])


def _e(phi: np.ndarray) -> np.ndarray:
    """Unit vector e(phi) = (-sin phi, cos phi), shape (..., 2)."""
    return np.stack([-np.sin(phi), np.cos(phi)], axis=-1)


def _de(phi: np.ndarray) -> np.ndarray:
    """Derivative de/dphi = (-cos phi, -sin phi), shape (..., 2)."""
    return np.stack([-np.cos(phi), -np.sin(phi)], axis=-1)


class ThreeLinkModel:
    """Closed-form dynamics of the planar three-link biped (seed coordinates).

    Args:
        params: Physical parameters; defaults to :class:`WalkerParams` defaults.
    """

    B = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    """Input matrix (seed eq. 16): u = (u2, u3) act on q2 and q3 [N m]."""
    RELABEL = RELABEL
    """The relabelling q+ = R q- (PlanarModel's attribute of the same name)."""

    def __init__(self, params: WalkerParams | None = None) -> None:
        self.params = params if params is not None else WalkerParams()
        p = self.params
        r, l = p.r, p.l
        self.rho = p.foot_radius
        """Foot arc radius rho [m] (0: point foot)."""
        rho, rc = self.rho, p.r - p.foot_radius  # rc: hip to the arc's centre along the leg
        # coefficient rows c_k on e(phi_k) for each point (see module docstring)
        self.coef = {
            "stance_mass": np.array([r / 2 - rho, 0.0, 0.0]),
            "hip": np.array([rc, 0.0, 0.0]),
            "swing_mass": np.array([rc, -r / 2, 0.0]),
            "swing_foot": np.array([rc, -rc, 0.0]),
            "torso": np.array([rc, 0.0, -l]),
        }
        # height of each point's rolling offset o(q1) = (-rho q1, lift): the arc's centre
        # is rho above the contact; the swing foot's lowest point is rho below its centre
        self._lift = {name: (0.0 if name == "swing_foot" else rho) for name in self.coef}
        self.masses = {
            "stance_mass": p.m,
            "hip": p.m_hip,
            "swing_mass": p.m,
            "torso": p.m_torso,
        }
        self._mass_names = tuple(self.masses)
        self._mass_vec = np.array([self.masses[n] for n in self._mass_names])
        self._coef_mat = np.stack([self.coef[n] for n in self._mass_names])  # (4, 3)
        self.m_total = p.m_total
        # P_kl = sum_n m_n c_nk c_nl and p_k = sum_n m_n c_nk (closed-form D, C, G)
        self._P = np.einsum("n,nk,nl->kl", self._mass_vec, self._coef_mat, self._coef_mat)
        self._p1 = self._mass_vec @ self._coef_mat

    def __repr__(self) -> str:
        return f"ThreeLinkModel({self.params!r})"

    # ------------------------------------------------------------------ kinematics
    def phi(self, q: np.ndarray) -> np.ndarray:
        """Absolute angles (stance leg, swing leg, torso direction) [rad], (..., 3)."""
        return np.asarray(q, dtype=float) @ _W.T

    def point(self, name: str, q: np.ndarray) -> np.ndarray:
        """Position of a named point, stance foot at the origin [m], shape (..., 2)."""
        c = self.coef[name]
        out = np.einsum("k,...kj->...j", c, _e(self.phi(q)))
        if self.rho:
            out = out + self._offset(q, self._lift[name])
        return out

    def _offset(self, q: np.ndarray, lift: float) -> np.ndarray:
        """Rolling offset (-rho q1, lift) [m], shape (..., 2)."""
        q1 = np.asarray(q, dtype=float)[..., 0]
        return np.stack([-self.rho * q1, np.full(q1.shape, float(lift))], axis=-1)

    def contact_point(self, q: np.ndarray) -> np.ndarray:
        """Stance foot's contact point (-rho q1, 0) [m], (..., 2); the origin for a point foot."""
        return self._offset(q, 0.0)

    def point_jacobian(self, name: str, q: np.ndarray) -> np.ndarray:
        """Jacobian d point / d q, shape (..., 2, 3)."""
        c = self.coef[name]
        de = _de(self.phi(q))  # (..., 3, 2)
        J = np.einsum("k,...ki,kj->...ij", c, de, _W)
        if self.rho:
            J[..., 0, 0] -= self.rho
        return J

    def point_velocity(self, name: str, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Velocity of a named point [m/s], shape (..., 2)."""
        return np.einsum("...ij,...j->...i", self.point_jacobian(name, q), dq)

    def point_acceleration(self, name: str, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """Acceleration J ddq + dJ/dt dq of a named point [m/s^2], shape (..., 2)."""
        c = self.coef[name]
        ph = self.phi(q)
        dphi = np.asarray(dq, dtype=float) @ _W.T
        ddphi = np.asarray(ddq, dtype=float) @ _W.T
        e, de = _e(ph), _de(ph)
        # d/dt (de(phi) dphi) = de ddphi + de' dphi^2, with de' = -e
        out = np.einsum("k,...kj->...j", c, de * ddphi[..., None] - e * (dphi**2)[..., None])
        if self.rho:
            out[..., 0] -= self.rho * ddphi[..., 0]
        return out

    def hip(self, q: np.ndarray) -> np.ndarray:
        """Hip position [m], (..., 2)."""
        return self.point("hip", q)

    def swing_foot(self, q: np.ndarray) -> np.ndarray:
        """Swing-foot position (x, y) relative to the stance foot [m], (..., 2)."""
        return self.point("swing_foot", q)

    def swing_contact_jacobian(self, q: np.ndarray) -> np.ndarray:
        """Jacobian of the swing foot's material contact point, shape (..., 2, 3).

        The arc's point now lowest moves with its centre plus rho (dq1 + dq2) in x (the
        swing leg's rotation); for a point foot it is :meth:`point_jacobian` of the foot.
        """
        J = self.point_jacobian("swing_foot", q)
        if self.rho:
            J[..., 0, :2] += self.rho
        return J

    def step_advance(self, q_minus: np.ndarray) -> np.ndarray:
        """Step length: how far the stance frame's origin moves at an impact at q- [m], (...,).

        The new frame's origin is the new contact point shifted back by -rho q1+, with
        q1+ = q1- + q2-; for a point foot it is the swing foot's x.
        """
        q = np.asarray(q_minus, dtype=float)
        x = self.swing_foot(q)[..., 0]
        if self.rho:
            x = x + self.rho * (q[..., 0] + q[..., 1])
        return x

    def _points(self, q: np.ndarray) -> np.ndarray:
        """Positions of the four point masses [m], shape (..., 4, 2)."""
        pts = np.einsum("nk,...kj->...nj", self._coef_mat, _e(self.phi(q)))
        if self.rho:
            pts = pts + self._offset(q, self.rho)[..., None, :]
        return pts

    def com(self, q: np.ndarray) -> np.ndarray:
        """Centre of mass [m], (..., 2)."""
        return np.einsum("n,...nj->...j", self._mass_vec, self._points(q)) / self.m_total

    def _jacobians(self, q: np.ndarray) -> np.ndarray:
        """Jacobians of the four point masses, shape (..., 4, 2, 3)."""
        de = _de(self.phi(q))  # (..., 3, 2)
        J = np.einsum("nk,...ki,kj->...nij", self._coef_mat, de, _W)
        if self.rho:
            J[..., 0, 0] -= self.rho
        return J

    def _jacobian_dots(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Time derivatives dJ/dt of the point-mass Jacobians, shape (..., 4, 2, 3)."""
        ph = self.phi(q)
        dphi = np.asarray(dq, dtype=float) @ _W.T
        e = _e(ph)  # (..., 3, 2)
        return -np.einsum("nk,...ki,...k,kj->...nij", self._coef_mat, e, dphi, _W)

    # ------------------------------------------------------------------ dynamics
    def D(self, q: np.ndarray) -> np.ndarray:
        """Inertia matrix D(q) [kg m^2], shape (..., 3, 3).

        With P_kl = sum_n m_n c_nk c_nl and de(a).de(b) = cos(a - b):
        D = W^T (P * cos(phi_k - phi_l)) W.
        """
        ph = self.phi(q)
        dphi = ph[..., :, None] - ph[..., None, :]
        out = _W.T @ (self._P * np.cos(dphi)) @ _W
        if self.rho:
            w = (self._p1 * np.cos(ph)) @ _W
            out[..., 0, :] += self.rho * w
            out[..., :, 0] += self.rho * w
            out[..., 0, 0] += self.m_total * self.rho**2
        return out

    def dD_dq1(self, q: np.ndarray) -> np.ndarray:
        """Partial derivative of D with respect to q1 [kg m^2/rad], shape (..., 3, 3).

        Zero for a point foot (q1 cyclic); with arc feet rho (e1 w'^T + w' e1^T) with
        w' = -W^T (p * sin phi).
        """
        ph = self.phi(q)
        out = np.zeros(ph.shape[:-1] + (3, 3))
        if self.rho:
            w = -(self._p1 * np.sin(ph)) @ _W
            out[..., 0, :] += self.rho * w
            out[..., :, 0] += self.rho * w
        return out

    def C(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Coriolis/centrifugal matrix C(q, dq) = sum m_i J_i^T dJ_i/dt, (..., 3, 3).

        In absolute angles C_phi,kl = P_kl sin(phi_k - phi_l) dphi_l; C = W^T C_phi W.
        """
        ph = self.phi(q)
        w = np.asarray(dq, dtype=float) @ _W.T
        dphi = ph[..., :, None] - ph[..., None, :]
        out = _W.T @ (self._P * np.sin(dphi) * w[..., None, :]) @ _W
        if self.rho:
            out[..., 0, :] -= self.rho * (self._p1 * np.sin(ph) * w) @ _W
        return out

    def G(self, q: np.ndarray) -> np.ndarray:
        """Gravity vector G(q) = dV/dq [N m], shape (..., 3)."""
        ph = self.phi(q)
        return (-self.params.g * self._p1 * np.sin(ph)) @ _W

    def H(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Bias vector C(q, dq) dq + G(q) [N m], shape (..., 3)."""
        ph = self.phi(q)
        w = np.asarray(dq, dtype=float) @ _W.T
        dphi = ph[..., :, None] - ph[..., None, :]
        cw = np.einsum("...kl,...l->...k", self._P * np.sin(dphi), w * w)
        out = (cw - self.params.g * self._p1 * np.sin(ph)) @ _W
        if self.rho:
            out[..., 0] -= self.rho * np.sum(self._p1 * np.sin(ph) * w * w, axis=-1)
        return out

    def potential(self, q: np.ndarray) -> np.ndarray:
        """Potential energy V(q), ground at height zero [J]."""
        return self.params.g * np.einsum("n,...n->...", self._mass_vec, self._points(q)[..., 1])

    def kinetic(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Kinetic energy 0.5 dq^T D dq [J]."""
        return 0.5 * np.einsum("...a,...ab,...b->...", dq, self.D(q), dq)

    def energy(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Total mechanical energy K + V [J]."""
        return self.kinetic(q, dq) + self.potential(q)

    def accel(self, q: np.ndarray, dq: np.ndarray, u: np.ndarray | None = None) -> np.ndarray:
        """Single-support forward dynamics ddq = D^-1 (B u - C dq - G) [rad/s^2]."""
        rhs = -self.H(q, dq)
        if u is not None:
            u = np.asarray(u, dtype=float)
            if u.shape[-1:] != (self.B.shape[1],):
                raise ValueError(
                    f"u must have {self.B.shape[1]} entries (u2, u3) in its last axis, got shape {u.shape}"
                )
            rhs = rhs + np.einsum("ab,...b->...a", self.B, u)
        return np.linalg.solve(self.D(q), rhs[..., None])[..., 0]

    def angular_momentum(
        self, q: np.ndarray, dq: np.ndarray, about: np.ndarray | None = None, base_velocity: np.ndarray | None = None
    ) -> np.ndarray:
        """Angular momentum of the whole robot about a point (z component) [kg m^2/s].

        Args:
            q, dq: Joint state.
            about: Point (x, y) in the stance frame; default the origin (for arc feet the
                contact point at q1 = 0, not the current one: see :meth:`contact_point`).
            base_velocity: Velocity of the stance frame's origin (extended model), default zero.
        """
        q = np.asarray(q, dtype=float)
        dq = np.asarray(dq, dtype=float)
        about = np.zeros(2) if about is None else np.asarray(about, dtype=float)
        vb = np.zeros(2) if base_velocity is None else np.asarray(base_velocity, dtype=float)
        pts = self._points(q)
        vel = np.einsum("...nij,...j->...ni", self._jacobians(q), dq) + vb[..., None, :]
        rel = pts - about[..., None, :]
        cross = rel[..., 0] * vel[..., 1] - rel[..., 1] * vel[..., 0]
        return np.einsum("n,...n->...", self._mass_vec, cross)

    # ------------------------------------------------------------------ extended model
    def De(self, q: np.ndarray) -> np.ndarray:
        """Inertia matrix of the five-coordinate model qe = (q, x_st, y_st), (..., 5, 5).

        The stance-foot position enters every point mass additively, so
        De = [[D, A], [A^T, m_tot I2]] with A = sum_i m_i J_i^T; the seed's eq. 13
        drops A.
        """
        q = np.asarray(q, dtype=float)
        A = np.einsum("n,...nia->...ai", self._mass_vec, self._jacobians(q))  # (..., 3, 2)
        out = np.zeros(q.shape[:-1] + (5, 5))
        out[..., :3, :3] = self.D(q)
        out[..., :3, 3:] = A
        out[..., 3:, :3] = np.swapaxes(A, -1, -2)
        out[..., 3:, 3:] = self.m_total * np.eye(2)
        return out

    def He(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Bias vector (Coriolis + gravity) of the extended model with the foot free, (..., 5).

        Valid for any stance-foot velocity: the extended kinetic energy's bias terms
        do not depend on the foot's velocity (the foot coordinates are cyclic and enter
        the point velocities additively).
        """
        q = np.asarray(q, dtype=float)
        fdq = np.einsum("n,...nib,...b->...i", self._mass_vec, self._jacobian_dots(q, dq), dq)
        out = np.zeros(q.shape[:-1] + (5,))
        out[..., :3] = self.H(q, dq)
        out[..., 3:] = fdq
        out[..., 4] += self.m_total * self.params.g
        return out

    def E2(self, q: np.ndarray) -> np.ndarray:
        """Jacobian of the swing foot's contact point in the extended coordinates, (..., 2, 5).

        The material point of the foot that touches the ground (for arc feet the
        arc's lowest point: :meth:`swing_contact_jacobian`), where the impulse acts.
        """
        q = np.asarray(q, dtype=float)
        out = np.zeros(q.shape[:-1] + (2, 5))
        out[..., :, :3] = self.swing_contact_jacobian(q)
        out[..., :, 3:] = np.eye(2)
        return out

    def impact_extended(self, q_minus: np.ndarray, dq_minus: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Solve the seed's eq. 27 with the exact De.

        Returns:
            (dqe_plus, F2): the five extended velocities right after impact in the
            *old* labelling (last two: the velocity of the old stance foot's contact
            point [m/s]) and the impulse on the swing foot (horizontal, vertical) [N s].
        """
        q = np.asarray(q_minus, dtype=float)
        dq = np.asarray(dq_minus, dtype=float)
        De = self.De(q)
        E2 = self.E2(q)
        n = q.shape[:-1]
        Kmat = np.zeros(n + (7, 7))
        Kmat[..., :5, :5] = De
        Kmat[..., :5, 5:] = -np.swapaxes(E2, -1, -2)
        Kmat[..., 5:, :5] = E2
        dqe = np.zeros(n + (5,))
        dqe[..., :3] = dq
        rhs = np.zeros(n + (7,))
        rhs[..., :5] = np.einsum("...ab,...b->...a", De, dqe)
        sol = np.linalg.solve(Kmat, rhs[..., None])[..., 0]
        return sol[..., :5], sol[..., 5:]

    def impact(self, q_minus: np.ndarray, dq_minus: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Rigid, perfectly inelastic impact of the swing foot, with relabelling.

        Args:
            q_minus: Configuration just before impact [rad], (..., 3).
            dq_minus: Joint rates just before impact [rad/s], (..., 3).

        Returns:
            (q_plus, dq_plus, F2): post-impact state already relabelled (new stance
            leg = old swing leg) and the impulse on the impacting foot
            (horizontal, vertical) [N s].
        """
        dqe_plus, F2 = self.impact_extended(q_minus, dq_minus)
        q_plus = np.asarray(q_minus, dtype=float) @ RELABEL.T
        dq_plus = dqe_plus[..., :3] @ RELABEL.T
        return q_plus, dq_plus, F2

    def impact_matrix(self, q_minus: np.ndarray) -> np.ndarray:
        """Linear map dq+ = Delta(q-) dq- of the impact (relabelled), shape (..., 3, 3)."""
        q = np.asarray(q_minus, dtype=float)
        cols = []
        for j in range(3):
            e = np.zeros(q.shape)
            e[..., j] = 1.0
            cols.append(self.impact(q, e)[1])
        return np.stack(cols, axis=-1)

    def stance_force(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """Ground reaction force on the stance foot F = sum m_i a_i + m_tot g e_y [N], (..., 2).

        It acts at :meth:`contact_point` (the origin for a point foot).
        """
        J = self._jacobians(q)
        Jd = self._jacobian_dots(q, dq)
        acc = np.einsum("...nij,...j->...ni", J, ddq) + np.einsum("...nij,...j->...ni", Jd, dq)
        F = np.einsum("n,...ni->...i", self._mass_vec, acc)
        F[..., 1] += self.m_total * self.params.g
        return F
