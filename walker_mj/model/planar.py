"""The general planar biped model, generated from a :class:`~walker_mj.robot.RobotDescription`.

Bodies and coordinates.  For legs of N links the single-support model has n = 2N + 1 coordinates, the robot's own
relative coordinates, rooted at the stance foot::

    q[0]          absolute angle of the stance leg's last link (the shin)
    q[1 .. N-1]   stance leg, going up: link k relative to link k+1 below it
    q[N]          swing leg's first link relative to the stance leg's first link
    q[N+1 .. 2N-1] swing leg, going down: link k+1 relative to link k
    q[2N]         torso relative to the stance leg's first link

Angles are counter-clockwise seen from -y; a link's absolute angle ``phi`` is 0 when it hangs straight down from its
proximal joint (the hip side), and the torso is upright at ``phi = pi``.  For N = 1 these are exactly the seed's
(q1, q2, q3) of the tests' closed-form oracle (``tests/oracle/three_link.py``).  The bodies are ordered
``(stance_N, ..., stance_1, swing_1, ..., swing_N, torso)`` and ``phi = W q`` with W the integer matrix of the
stance-rooted tree (a body's row is its parent's plus its own unit vector).

Kinematics.  With ``e(phi) = (-sin phi, cos phi)`` the vector from a link's proximal joint to a point at distance s
along it is ``-s e(phi)``, so every point of the robot is ``sum_k c_k e(phi_k)`` (stance foot at the origin) with a
constant coefficient vector c.  Arc feet of radius rho roll without slip: every point gets the offset
``(-rho q[0], rho)`` and the stance shin's coefficient shrinks by rho (its arc's centre is the pivot); the swing
foot's lowest point has no lift.

Dynamics, closed form and vectorised over batches ``q`` of shape (..., n).  With ``P = sum_b m_b c_b c_b^T``,
``p = sum_b m_b c_b`` and the link inertias ``I_b``:

* ``D = W^T (P * cos(phi_k - phi_l) + diag(I)) W + T^T diag(a) T`` (``T``: the motor joint angles' rows, ``a``: the
  reflected rotor inertias, MuJoCo's armature);
* ``C dq = W^T (P * sin(phi_k - phi_l)) (W dq)^2``, ``G = -g W^T (p * sin phi)``;
* extended model ``qe = (q, x_st, y_st)``: ``De = [[D, A], [A^T, m_tot I2]]`` with ``A^T = de(phi)^T diag(p) W``;
* the impact map by the Schur complement of De on the impacting foot's Jacobian, then the relabelling
  ``R = W^-1 S W`` (S swaps the two legs' bodies).

Every method also takes complex arguments (the same formulas), for the complex-step derivatives of gait design.
"""

from __future__ import annotations

import numpy as np

from walker_mj.robot.description import RobotDescription


def _num(a) -> np.ndarray:
    """a as a float array, or as a complex one where it is complex (the complex-step derivatives of
    :mod:`walker_mj.gait.planar_optimize`)."""
    a = np.asarray(a)
    return a if np.iscomplexobj(a) else a.astype(float, copy=False)


def _e(phi: np.ndarray) -> np.ndarray:
    """Unit vectors e(phi) = (-sin phi, cos phi), shape (..., 2)."""
    return np.stack([-np.sin(phi), np.cos(phi)], axis=-1)


def _de(phi: np.ndarray) -> np.ndarray:
    """de/dphi = (-cos phi, -sin phi), shape (..., 2)."""
    return np.stack([-np.cos(phi), -np.sin(phi)], axis=-1)


def _dot(M: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Batched matrix-vector product M v, shapes (..., a, b) and (..., b)."""
    return np.einsum("...ab,...b->...a", M, v)


class BodyTree:
    """Body indices, W and the relabelling of the stance-rooted tree for legs of N links: ``n`` bodies (and
    coordinates, 2 N + 1), ``stance[k]``, ``swing[k]`` the body of each leg's link k (0 = the thigh), ``torso`` (2 N),
    ``W`` (phi = W q, integer, unit lower triangular), ``relabel`` (q+ = relabel @ q-, the swing leg the new stance)."""

    def __init__(self, n_links: int) -> None:
        N = n_links
        self.n = n = 2 * N + 1
        self.stance = [N - 1 - k for k in range(N)]  # stance[k]: body of leg link k (0 = thigh)
        self.swing = [N + k for k in range(N)]
        self.torso = 2 * N
        parent = [-1] + list(range(2 * N - 1)) + [N - 1]  # torso hangs on the stance thigh
        W = np.zeros((n, n))
        for b in range(n):
            W[b] = (W[parent[b]] if parent[b] >= 0 else 0.0) + np.eye(n)[b]
        self.W = W
        S = np.zeros((n, n))
        for st, sw in zip(self.stance, self.swing):
            S[st, sw] = S[sw, st] = 1.0
        S[self.torso, self.torso] = 1.0
        self.relabel = np.rint(np.linalg.solve(W, S @ W))


class PlanarModel:
    """Closed-form single-support and impact dynamics of the described planar biped ``robot``: the method names and
    shapes of the closed-form oracle (``tests/oracle/three_link.py``), for n = 2 N + 1 coordinates."""

    def __init__(self, robot: RobotDescription) -> None:
        if not isinstance(robot, RobotDescription):
            raise TypeError(f"robot must be a RobotDescription, got {type(robot).__name__}")
        self.robot = robot
        tree = BodyTree(robot.n_links)
        self.n, self.W, self.RELABEL = tree.n, tree.W, tree.relabel
        self.tree = tree
        """Body indices of the legs' links and the torso (:class:`BodyTree`)."""
        self.rho = robot.foot.radius
        """Foot arc radius rho [m] (0: point foot)."""
        self.g = robot.gravity
        self.m_total = robot.mass
        self.coef, self._lift = self._points_table()
        bodies = self.body_names
        self._mass = np.array([self._body_link(b).mass for b in range(self.n)])
        self._inertia = np.array([self._body_link(b).inertia for b in range(self.n)])
        self._cm = np.stack([self.coef[f"{name}_com"] for name in bodies])  # (n bodies, n angles)
        self._P = np.einsum("b,bk,bl->kl", self._mass, self._cm, self._cm)
        self._p = self._mass @ self._cm
        self.T, self.motor_offset = self._motor_rows()
        self.armature = np.array([j.armature for j in robot.joints] * 2)
        self._Drot = self.W.T @ np.diag(self._inertia) @ self.W + self.T.T @ np.diag(self.armature) @ self.T
        self.B = np.vstack([np.zeros((1, self.n - 1)), np.eye(self.n - 1)])
        """Input matrix on the relative coordinates q[1:] (the seed's convention for N = 1)."""
        self.B_motor = self.T.T
        """Input matrix of the motor torques (stance leg's joints, then the swing leg's) [N m]."""

    def __repr__(self) -> str:
        return f"PlanarModel({self.robot.name!r}, n={self.n})"

    # ------------------------------------------------------------------ structure
    @property
    def body_names(self) -> list[str]:
        """Body names in angle order (stance leg foot to hip, swing leg hip to foot, torso)."""
        t, leg = self.tree, self.robot.leg
        names = [""] * self.n
        for k, link in enumerate(leg):
            names[t.stance[k]] = f"stance_{link.name}"
            names[t.swing[k]] = f"swing_{link.name}"
        names[t.torso] = self.robot.torso.name
        return names

    @property
    def motor_names(self) -> list[str]:
        """Motor joint names, stance leg's then swing leg's."""
        return [f"{side}_{j.name}" for side in ("stance", "swing") for j in self.robot.joints]

    def _body_link(self, b: int):
        t = self.tree
        if b == t.torso:
            return self.robot.torso
        k = t.stance.index(b) if b in t.stance else t.swing.index(b)
        return self.robot.leg[k]

    def _points_table(self) -> tuple[dict[str, np.ndarray], dict[str, float]]:
        """Coefficient vectors (on e(phi)) and lifts of the named points (see the module docstring)."""
        t, leg, rho, n = self.tree, self.robot.leg, self.rho, self.n
        eye = np.eye(n)
        length = [ln.length for ln in leg]
        pivot = length[:-1] + [length[-1] - rho]  # stance leg: the last link pivots on its arc's centre
        coef: dict[str, np.ndarray] = {}
        above = np.zeros(n)  # stance leg: sum of the links below link k, from the foot
        for k in reversed(range(len(leg))):
            coef[f"stance_{leg[k].name}_com"] = above + (pivot[k] - leg[k].com) * eye[t.stance[k]]
            coef[f"stance_{leg[k].name}_joint"] = above + pivot[k] * eye[t.stance[k]]
            above = above + pivot[k] * eye[t.stance[k]]
        hip = above
        coef["hip"] = hip
        down = hip.copy()
        for k, link in enumerate(leg):
            coef[f"swing_{link.name}_joint"] = down.copy()
            coef[f"swing_{link.name}_com"] = down - link.com * eye[t.swing[k]]
            down = down - length[k] * eye[t.swing[k]]
        coef["swing_foot"] = down + rho * eye[t.swing[-1]]
        coef[f"{self.robot.torso.name}_com"] = hip - self.robot.torso.com * eye[t.torso]
        lift = {name: (0.0 if name == "swing_foot" else rho) for name in coef}
        return coef, lift

    def _motor_rows(self) -> tuple[np.ndarray, np.ndarray]:
        """Rows T and offsets of the motor joint angles psi = T q + offset (MuJoCo's hinge angles)."""
        t, W = self.tree, self.W
        rows, offset = [], []
        for chain in (t.stance, t.swing):
            parents = [t.torso] + chain[:-1]
            for k, (body, parent) in enumerate(zip(chain, parents)):
                rows.append(W[body] - W[parent])
                offset.append(np.pi if k == 0 else 0.0)
        return np.array(rows), np.array(offset)

    # ------------------------------------------------------------------ kinematics
    def phi(self, q: np.ndarray) -> np.ndarray:
        """Absolute body angles (:attr:`body_names` order) [rad], (..., n)."""
        return _num(q) @ self.W.T

    def motor_angles(self, q: np.ndarray) -> np.ndarray:
        """Motor joint angles psi (:attr:`motor_names` order) [rad], (..., 2N)."""
        return _num(q) @ self.T.T + self.motor_offset

    def _offset(self, q: np.ndarray, lift: float) -> np.ndarray:
        q0 = _num(q)[..., 0]
        return np.stack([-self.rho * q0, np.full(q0.shape, float(lift))], axis=-1)

    def point(self, name: str, q: np.ndarray) -> np.ndarray:
        """Position of a named point (:attr:`coef`), stance foot's contact at q[0] = 0 the origin [m], (..., 2)."""
        out = np.einsum("k,...kj->...j", self.coef[name], _e(self.phi(q)))
        return out + self._offset(q, self._lift[name]) if self.rho else out

    def point_jacobian(self, name: str, q: np.ndarray) -> np.ndarray:
        """d point / d q, (..., 2, n)."""
        J = np.einsum("k,...ki,kj->...ij", self.coef[name], _de(self.phi(q)), self.W)
        if self.rho:
            J[..., 0, 0] -= self.rho
        return J

    def point_velocity(self, name: str, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Velocity of a named point [m/s], (..., 2)."""
        return _dot(self.point_jacobian(name, q), _num(dq))

    def contact_point(self, q: np.ndarray) -> np.ndarray:
        """Stance foot's contact point (-rho q[0], 0) [m], (..., 2)."""
        return self._offset(q, 0.0)

    def hip(self, q: np.ndarray) -> np.ndarray:
        """Hip position [m], (..., 2)."""
        return self.point("hip", q)

    def swing_foot(self, q: np.ndarray) -> np.ndarray:
        """Swing foot's lowest point relative to the stance frame [m], (..., 2)."""
        return self.point("swing_foot", q)

    def swing_contact_jacobian(self, q: np.ndarray) -> np.ndarray:
        """Jacobian of the swing foot's material contact point (the arc rolls with its shin), (..., 2, n)."""
        J = self.point_jacobian("swing_foot", q)
        if self.rho:
            J[..., 0, :] += self.rho * self.W[self.tree.swing[-1]]
        return J

    def step_advance(self, q_minus: np.ndarray) -> np.ndarray:
        """How far the stance frame's origin moves at an impact at q- [m], (...,)."""
        x = self.swing_foot(q_minus)[..., 0]
        if self.rho:
            x = x + self.rho * self.phi(q_minus)[..., self.tree.swing[-1]]
        return x

    def body_points(self, q: np.ndarray) -> np.ndarray:
        """Centres of mass of the bodies (:attr:`body_names` order) [m], (..., n, 2)."""
        pts = np.einsum("bk,...kj->...bj", self._cm, _e(self.phi(q)))
        return pts + self._offset(q, self.rho)[..., None, :] if self.rho else pts

    def body_jacobians(self, q: np.ndarray) -> np.ndarray:
        """Jacobians of the bodies' centres of mass, (..., n, 2, n)."""
        J = np.einsum("bk,...ki,kj->...bij", self._cm, _de(self.phi(q)), self.W)
        if self.rho:
            J[..., 0, 0] -= self.rho
        return J

    def point_acceleration(self, name: str, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """Acceleration J ddq + dJ/dt dq of a named point [m/s^2], (..., 2)."""
        ph = self.phi(q)
        w, dw = self.phi(dq), self.phi(ddq)
        terms = _de(ph) * dw[..., None] - _e(ph) * (w**2)[..., None]
        out = np.einsum("k,...kj->...j", self.coef[name], terms)
        if self.rho:
            out[..., 0] -= self.rho * _num(ddq)[..., 0]
        return out

    def com(self, q: np.ndarray) -> np.ndarray:
        """Centre of mass of the robot [m], (..., 2)."""
        return np.einsum("b,...bj->...j", self._mass, self.body_points(q)) / self.m_total

    # ------------------------------------------------------------------ dynamics
    def D(self, q: np.ndarray) -> np.ndarray:
        """Inertia matrix (links, link inertias and reflected rotors) [kg m^2], (..., n, n)."""
        ph = self.phi(q)
        out = self.W.T @ (self._P * np.cos(ph[..., :, None] - ph[..., None, :])) @ self.W + self._Drot
        if self.rho:
            w = (self._p * np.cos(ph)) @ self.W
            out[..., 0, :] += self.rho * w
            out[..., :, 0] += self.rho * w
            out[..., 0, 0] += self.m_total * self.rho**2
        return out

    def dD_dq1(self, q: np.ndarray) -> np.ndarray:
        """Partial derivative of D with respect to q[0], (..., n, n) (zero for point feet)."""
        ph = self.phi(q)
        out = np.zeros(ph.shape[:-1] + (self.n, self.n), dtype=ph.dtype)
        if self.rho:
            w = -(self._p * np.sin(ph)) @ self.W
            out[..., 0, :] += self.rho * w
            out[..., :, 0] += self.rho * w
        return out

    def C(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Coriolis matrix with C dq the velocity terms (dD/dt - 2C skew), (..., n, n)."""
        ph, w = self.phi(q), self.phi(dq)
        out = self.W.T @ (self._P * np.sin(ph[..., :, None] - ph[..., None, :]) * w[..., None, :]) @ self.W
        if self.rho:
            out[..., 0, :] -= self.rho * (self._p * np.sin(ph) * w) @ self.W
        return out

    def G(self, q: np.ndarray) -> np.ndarray:
        """Gravity vector dV/dq [N m], (..., n)."""
        return (-self.g * self._p * np.sin(self.phi(q))) @ self.W

    def H(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Bias vector C dq + G [N m], (..., n)."""
        ph, w = self.phi(q), self.phi(dq)
        sw = _dot(self._P * np.sin(ph[..., :, None] - ph[..., None, :]), w * w)
        out = (sw - self.g * self._p * np.sin(ph)) @ self.W
        if self.rho:
            out[..., 0] -= self.rho * np.sum(self._p * np.sin(ph) * w * w, axis=-1)
        return out

    def potential(self, q: np.ndarray) -> np.ndarray:
        """Potential energy, ground at height zero [J]."""
        return self.g * np.einsum("b,...b->...", self._mass, self.body_points(q)[..., 1])

    def kinetic(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Kinetic energy 0.5 dq^T D dq [J]."""
        dq = _num(dq)
        return 0.5 * np.einsum("...a,...a->...", dq, _dot(self.D(q), dq))

    def energy(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Total mechanical energy [J]."""
        return self.kinetic(q, dq) + self.potential(q)

    def input_force(self, u: np.ndarray | None = None, tau: np.ndarray | None = None) -> np.ndarray:
        """Generalised force B u + B_motor tau [N m], (..., n): u on the relative coordinates q[1:],
        tau the motor torques (:attr:`motor_names`); either may be None."""
        total = np.zeros(self.n)
        for name, value, B in (("u", u, self.B), ("tau", tau, self.B_motor)):
            if value is None:
                continue
            value = _num(value)
            if value.shape[-1:] != (B.shape[1],):
                raise ValueError(f"{name} must have {B.shape[1]} entries in its last axis, got shape {value.shape}")
            total = total + value @ B.T
        return total

    def accel(
        self, q: np.ndarray, dq: np.ndarray, u: np.ndarray | None = None, tau: np.ndarray | None = None
    ) -> np.ndarray:
        """Single-support forward dynamics D^-1 (B u + B_motor tau - C dq - G) [rad/s^2]."""
        rhs = self.input_force(u, tau) - self.H(q, dq)
        return np.linalg.solve(self.D(q), rhs[..., None])[..., 0]

    def angular_momentum(
        self, q: np.ndarray, dq: np.ndarray, about: np.ndarray | None = None, base_velocity: np.ndarray | None = None
    ) -> np.ndarray:
        """Angular momentum of the links about a point (z) [kg m^2/s] (rotors: see docs/robots.md)."""
        dq = _num(dq)
        about = np.zeros(2) if about is None else _num(about)
        vb = np.zeros(2) if base_velocity is None else _num(base_velocity)
        rel = self.body_points(q) - about[..., None, :]
        vel = np.einsum("...bij,...j->...bi", self.body_jacobians(q), dq) + vb[..., None, :]
        cross = rel[..., 0] * vel[..., 1] - rel[..., 1] * vel[..., 0]
        return np.einsum("b,...b->...", self._mass, cross) + self.phi(dq) @ self._inertia

    def stance_force(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """Ground reaction on the stance foot, sum m_b a_b + m_tot g e_y [N], (..., 2)."""
        ph, w, dw = self.phi(q), self.phi(dq), self.phi(ddq)
        F = np.einsum("k,...kj->...j", self._p, _de(ph) * dw[..., None] - _e(ph) * (w**2)[..., None])
        if self.rho:
            F[..., 0] -= self.m_total * self.rho * _num(ddq)[..., 0]
        F[..., 1] += self.m_total * self.g
        return F

    # ------------------------------------------------------------------ extended model
    def De(self, q: np.ndarray) -> np.ndarray:
        """Inertia matrix of qe = (q, x_st, y_st), the stance frame free, (..., n+2, n+2)."""
        q = _num(q)
        n = self.n
        At = np.einsum("...ki,k,kj->...ij", _de(self.phi(q)), self._p, self.W)  # (..., 2, n)
        if self.rho:
            At[..., 0, 0] -= self.m_total * self.rho
        out = np.zeros(q.shape[:-1] + (n + 2, n + 2), dtype=At.dtype)
        out[..., :n, :n] = self.D(q)
        out[..., n:, :n] = At
        out[..., :n, n:] = np.swapaxes(At, -1, -2)
        out[..., n:, n:] = self.m_total * np.eye(2)
        return out

    def He(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Bias vector of the extended model (any stance-frame velocity), (..., n+2)."""
        ph, w = self.phi(q), self.phi(dq)
        out = np.zeros(ph.shape[:-1] + (self.n + 2,), dtype=np.result_type(ph, w))
        out[..., : self.n] = self.H(q, dq)
        out[..., self.n :] = -np.einsum("k,...kj->...j", self._p, _e(ph) * (w**2)[..., None])
        out[..., -1] += self.m_total * self.g
        return out

    def E2(self, q: np.ndarray) -> np.ndarray:
        """Jacobian of the swing foot's contact point in the extended coordinates, (..., 2, n+2)."""
        q = _num(q)
        out = np.zeros(q.shape[:-1] + (2, self.n + 2), dtype=q.dtype)
        out[..., :, : self.n] = self.swing_contact_jacobian(q)
        out[..., :, self.n :] = np.eye(2)
        return out

    def impact_extended(self, q_minus: np.ndarray, dq_minus: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rigid inelastic impact of the swing foot in the old labels: (dqe_plus, F2), the extended velocities right
        after (the last two: the old stance frame's) and the impulse on the impacting foot [N s]."""
        q = _num(q_minus)
        dqe = np.zeros(q.shape[:-1] + (self.n + 2,), dtype=np.result_type(q, _num(dq_minus)))
        dqe[..., : self.n] = dq_minus
        E2 = self.E2(q)
        Dinv_Et = np.linalg.solve(self.De(q), np.swapaxes(E2, -1, -2))  # (..., n+2, 2)
        F2 = -np.linalg.solve(E2 @ Dinv_Et, _dot(E2, dqe)[..., None])[..., 0]
        return dqe + _dot(Dinv_Et, F2), F2

    def impact(self, q_minus: np.ndarray, dq_minus: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Impact with relabelling: (q+, dq+, F2), new stance leg = old swing leg."""
        dqe_plus, F2 = self.impact_extended(q_minus, dq_minus)
        return (_num(q_minus) @ self.RELABEL.T, dqe_plus[..., : self.n] @ self.RELABEL.T, F2)

    def impact_matrix(self, q_minus: np.ndarray) -> np.ndarray:
        """Linear map dq+ = Delta(q-) dq- (relabelled), (..., n, n)."""
        q, n = _num(q_minus), self.n
        E2 = self.E2(q)
        Dinv_Et = np.linalg.solve(self.De(q), np.swapaxes(E2, -1, -2))  # (..., n+2, 2)
        lam = np.linalg.solve(E2 @ Dinv_Et, E2[..., :, :n])  # F2 = -lam dq- (the old stance frame at rest)
        return self.RELABEL @ (np.eye(n) - Dinv_Et[..., :n, :] @ lam)
