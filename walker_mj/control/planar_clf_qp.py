"""The RES-CLF QP with the motor box and the stance foot's contact rows for any described planar biped: n - 1
outputs of a :class:`PlanarHZD` (two for the seed's walker, four for RABBIT; docs/clf_qp.md).

In the output accelerations mu = ddy, with
u = u0 + (LgLf)^-1 mu (:meth:`~walker_mj.gait.planar_hzd.PlanarHZD.io_map`) and the motor torques
tau = T u (:meth:`PlanarHZD.motor_torque`):

    minimise   |mu - mu_ref|^2 + p delta^2                       over (mu, delta)
    subject to LfV + LgV mu + (gamma / eps) V <= delta            relaxed RES-CLF condition
               |tau_j| <= L for every motor j                     motor box
               F_y >= F_min,  |F_x| <= mu_f F_y                  stance foot: normal force, friction cone

with V = sum_i eta_i^T P_eps eta_i, eta_i = (y_i, dy_i), P the CARE solution of the double integrator
(:func:`care_double_integrator`), P_eps = diag(1/eps, 1) P diag(1/eps, 1), gamma = 1 / lambda_max(P);
mu_ref = -kp y - kd dy (``reference="pd"``) or 0 (``"min-norm"``).  At eps = 0.05 feedback linearisation at
(kp, kd) = (400, 40) meets the RES-CLF condition at every state (A_cl^T P_eps + P_eps A_cl + (gamma/eps) P_eps is
negative definite for eps in about [0.03, 0.105]), so where no row binds the QP returns feedback linearisation's u.
The stance force F (:meth:`~walker_mj.model.planar.PlanarModel.stance_force`) is affine in ddq = D^-1 (B u - H),
which is affine in mu, so its rows are linear in mu (Galloway et al. 2015); ``friction`` (mu_f, default
:data:`DEFAULT_FRICTION`) and ``min_normal_force`` (F_min, default 0), None switching a row off.  Where the contact
rows exclude the whole box the QP is solved on the box alone (counted as infeasible).  The outputs may carry the
impact-aware correction (``correction_phase``, :mod:`walker_mj.control.correction`).  quadprog solves the QP
(Goldfarb-Idnani, exact active set) on the output dynamics of the compiled flat law
(:meth:`walker_mj.control.flat_law.CompiledHZD.io_map`) where numba is installed, else of :meth:`PlanarHZD.io_map`.

:class:`PlanarCLFQPController` puts the QP behind the controller seam, walked by every engine as the robot's
feedback-linearising law (:class:`~walker_mj.control.planar.PlanarHZDController`) is: the same coordinates and phase,
and the counts the walking loop reads (``n_saturated``: evaluations with a motor bound active, a ``saturated``
status; ``demand_peak``: the largest motor torque of the QP's unconstrained optimum, the reference's [N m]).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import solve_continuous_are

from walker_mj.control.base import Controller
from walker_mj.control.planar import PlanarHZDController
from walker_mj.gait.planar_hzd import PlanarHZD

DEFAULT_EPS = 0.05
"""The RES-CLF's rate parameter eps [s]: V decays at least at gamma / eps = 7.3 1/s (gamma = 0.366).  At the
``pd`` reference's gains the output acceleration of feedback linearisation meets the RES-CLF condition at every
state for eps in a band around it (the module docstring), so where no motor or contact row binds the QP applies
feedback linearisation's torque."""

DEFAULT_PENALTY = 1.0
"""Weight p of the relaxation delta^2 in the cost, against |mu - mu_ref|^2 (mu in rad/s^2, delta in the units
of dV/dt).  Not tuned: in a trial of four pushes at 1.5x the design peak (eps 0.1) p = 1 and p = 1e4 ended
alike in three and p = 1 better in the fourth."""

DEFAULT_FRICTION = 0.8
"""Friction coefficient the controller assumes for the stance foot's cone [-] (the seed's default gait needs
0.38; the MJCF's foot has 2)."""

REFERENCES = ("pd", "min-norm")
"""The preferred output acceleration mu_ref of the cost (see the module docstring)."""


def care_double_integrator() -> tuple[float, float, float, float]:
    """(p11, p12, p22, gamma): the CARE solution of one output channel's double integrator (Q = I,
    R = 1) and gamma = lambda_min(Q) / lambda_max(P)."""
    P = solve_continuous_are(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]), np.eye(2), np.eye(1))
    return float(P[0, 0]), float(P[0, 1]), float(P[1, 1]), float(1.0 / np.linalg.eigvalsh(P).max())


def _positive(name: str, value, allow_none: bool = False):
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value) or value <= 0:
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    return float(value)


class PlanarCLFQP:
    """The relaxed RES-CLF QP with a motor box on a :class:`PlanarHZD` (the module docstring); ``ctrl(q, dq)`` is
    u on q[1:] (model.B), as :meth:`PlanarHZD.closed_loop`'s first output.

    Args:
        hzd: The virtual constraints and their model.
        torque_limit: Motor torque bound L [N m] on every motor (None: no box).
        eps, penalty: RES-CLF rate parameter [s] and the relaxation's weight p.
        kp, kd: Gains of the ``pd`` reference [1/s^2, 1/s].
        reference: ``"pd"`` or ``"min-norm"``.
        friction: Friction coefficient of the stance foot's cone (> 0), None for no cone.
        min_normal_force: Smallest stance normal force allowed [N] (>= 0), None for no row.
        correction_phase: The outputs' impact-aware correction (as :class:`PlanarHZDController`'s; None: plain).

    Attributes (since construction): ``ticks``, ``saturated_ticks`` (a motor bound active),
    ``contact_ticks`` (a contact row active), ``infeasible_ticks`` (the contact rows excluded the box),
    ``relaxed_ticks`` (delta > 1e-9), ``delta_max``, ``tau_peak`` (largest |tau| applied [N m]).
    """

    last: dict | None = None
    """The last problem :meth:`__call__` solved (its unconstrained optimum gives the controller's demand)."""

    def __init__(
        self,
        hzd: PlanarHZD,
        torque_limit: float | None = None,
        eps: float = DEFAULT_EPS,
        penalty: float = DEFAULT_PENALTY,
        kp: float = 400.0,
        kd: float = 40.0,
        reference: str = "pd",
        friction: float | None = DEFAULT_FRICTION,
        min_normal_force: float | None = 0.0,
        correction_phase: float | None = None,
    ) -> None:
        try:
            import quadprog  # the test extra's (and the qp extra's) QP solver
        except ImportError as exc:
            raise ImportError(f"PlanarCLFQP needs quadprog ({exc}); install walker_mj[qp]") from exc

        if not isinstance(hzd, PlanarHZD):
            raise TypeError(f"hzd must be a PlanarHZD, got {type(hzd).__name__}")
        if reference not in REFERENCES:
            raise ValueError(f"reference must be one of {REFERENCES}, got {reference!r}")
        self._solve_qp = quadprog.solve_qp
        self.hzd, self.reference = hzd, reference
        self.torque_limit = _positive("torque_limit", torque_limit, allow_none=True)
        self.friction = _positive("friction", friction, allow_none=True)
        if min_normal_force is not None and not (
            isinstance(min_normal_force, (int, float)) and np.isfinite(min_normal_force) and min_normal_force >= 0
        ):
            raise ValueError(f"min_normal_force must be >= 0 and finite, or None, got {min_normal_force!r}")
        self.min_normal_force = None if min_normal_force is None else float(min_normal_force)
        self.eps, self.penalty = _positive("eps", eps), _positive("penalty", penalty)
        self.kp, self.kd = _positive("kp", kp), _positive("kd", kd)
        self.outputs = PlanarHZDController(hzd, self.kp, self.kd, correction_phase=correction_phase)
        """The outputs (and their correction) whose dynamics the QP shapes."""
        p11, p12, p22, gamma = care_double_integrator()
        self._clf = (p11 / self.eps**2, p12 / self.eps, p22, gamma / self.eps)
        self._T = np.linalg.inv(hzd.model.B_motor[1:])  # tau = T u
        k = hzd.model.n - 1
        self._G = 2.0 * np.diag(np.r_[np.ones(k), self.penalty])
        self.ticks = self.saturated_ticks = self.relaxed_ticks = self.contact_ticks = self.infeasible_ticks = 0
        self.delta_max = self.tau_peak = 0.0

    def on_impact(self, q_plus: np.ndarray, dq_plus: np.ndarray) -> None:
        """Arm the outputs' impact-aware correction for the step starting at (q+, dq+) (with a correction phase)."""
        self.outputs.on_impact(q_plus, dq_plus)

    def stance_rows(self, q: np.ndarray, dq: np.ndarray, io: dict, Ainv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The stance force F = f + G mu [N] over the output accelerations: (f (2,), G (2, n - 1)), F = (F_x, F_y).

        :meth:`~walker_mj.model.planar.PlanarModel.stance_force` is F = J ddq + b with, for phi = W q and
        e(phi) = (-sin phi, cos phi), J = sum_k p_k e'(phi_k) W_k (- m rho on F_x's q[0]) and b = -sum_k p_k
        e(phi_k) (W dq)_k^2 + m g e_y; ddq = D^-1 B (u0 + Ainv mu) - D^-1 H, so f = J ddq(0) + b, G = J D^-1 B Ainv
        (tests/test_planar_clf_rows.py checks f + G mu against stance_force)."""
        m = self.hzd.model
        ph, w = m.W @ q, m.W @ dq
        pc, ps = m._p * np.cos(ph), m._p * np.sin(ph)
        J = -np.vstack([pc @ m.W, ps @ m.W])
        if m.rho:
            J[0, 0] -= m.m_total * m.rho
        b = np.array([ps @ w**2, m.m_total * m.g - pc @ w**2])
        return J @ (io["DiB"] @ io["u0"] - io["DiH"]) + b, J @ (io["DiB"] @ Ainv)

    def problem(self, q: np.ndarray, dq: np.ndarray) -> dict[str, np.ndarray]:
        """The QP at a state: u = u0 + Ainv mu, tau = tau0 + K mu, the CLF row g . mu <= h + delta, mu_ref, and the
        stance force f + G mu (``force``, ``force_map``; None without a contact row)."""
        q, dq = np.asarray(q, dtype=float), np.asarray(dq, dtype=float)
        io = self.outputs.io_map(q, dq)
        y, dy = io["y"], io["dy"]
        ca, cb, cc, rate = self._clf
        V = float(ca * y @ y + 2.0 * cb * y @ dy + cc * dy @ dy)
        Ainv = np.linalg.inv(io["LgLf"])
        ref = -self.kp * y - self.kd * dy if self.reference == "pd" else np.zeros_like(y)
        contact = self.friction is not None or self.min_normal_force is not None
        f, G = self.stance_rows(q, dq, io, Ainv) if contact else (None, None)
        return {
            "force": f,
            "force_map": G,
            "u0": io["u0"],
            "Ainv": Ainv,
            "tau0": self._T @ io["u0"],
            "K": self._T @ Ainv,
            "g": 2.0 * (cb * y + cc * dy),
            "h": float(-2.0 * (ca * y @ dy + cb * dy @ dy) - rate * V),
            "mu_ref": ref,
        }

    def contact_columns(self, pr: dict) -> tuple[np.ndarray, np.ndarray]:
        """The contact rows in quadprog's form C^T mu >= b: (C (n - 1, rows), b): the normal force, friction forward,
        friction backward (those switched on)."""
        f, G = pr["force"], pr["force_map"]
        cols, rhs = [], []
        if self.min_normal_force is not None:  # F_y = f_y + G_y mu >= F_min
            cols.append(G[1])
            rhs.append(self.min_normal_force - f[1])
        if self.friction is not None:  # mu_f F_y -+ F_x >= 0
            m = self.friction
            cols += [m * G[1] - G[0], m * G[1] + G[0]]
            rhs += [f[0] - m * f[1], -f[0] - m * f[1]]
        k = pr["mu_ref"].size
        return np.array(cols).reshape(-1, k).T, np.array(rhs)

    def __call__(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        pr = self.last = self.problem(q, dq)
        k = pr["mu_ref"].size
        # quadprog: min 1/2 z^T G z - a^T z subject to C^T z >= b, z = (mu, delta); columns: CLF, box, contact
        box = self.torque_limit is not None
        C, rhs = np.zeros((k + 1, 1 + 2 * k * box)), np.empty(1 + 2 * k * box)
        C[:k, 0], C[k, 0], rhs[0] = -pr["g"], 1.0, -pr["h"]
        if box:
            L, K, t0 = self.torque_limit, pr["K"], pr["tau0"]
            C[:k, 1 : k + 1], C[:k, k + 1 :] = -K.T, K.T
            rhs[1 : k + 1], rhs[k + 1 :] = t0 - L, -L - t0
        a = np.zeros(k + 1)
        a[:k] = 2.0 * pr["mu_ref"]
        n_base = C.shape[1]
        if pr["force"] is not None:
            Cc, bc = self.contact_columns(pr)
            C = np.hstack([C, np.vstack([Cc, np.zeros((1, Cc.shape[1]))])])
            rhs = np.concatenate([rhs, bc])
        try:
            z, _, _, _, _, active = self._solve_qp(self._G, a, C, rhs)
        except ValueError:  # the contact rows exclude the whole box: solved on the box alone
            self.infeasible_ticks += 1
            z, _, _, _, _, active = self._solve_qp(self._G, a, C[:, :n_base], rhs[:n_base])
        mu, delta = z[:k], float(z[k])
        u = pr["u0"] + pr["Ainv"] @ mu
        self.ticks += 1
        active = np.asarray(active)  # quadprog's active rows are 1-based, 0 padded
        self.saturated_ticks += int(np.any((active > 1) & (active <= n_base)))
        self.contact_ticks += int(np.any(active > n_base))
        if delta > 1e-9:
            self.relaxed_ticks += 1
            self.delta_max = max(self.delta_max, delta)
        self.tau_peak = max(self.tau_peak, float(np.abs(self._T @ u).max()))
        return u


class PlanarCLFQPController(Controller):
    """u = the RES-CLF QP's input with the motor box: :class:`PlanarCLFQP` on ``hzd`` with the gains (kp, kd) of
    its ``pd`` reference [1/s^2, 1/s], ``torque_limit`` [N m] (None: no box) and ``options`` (its ``eps``,
    ``penalty``, ``reference``, ``friction``, ``min_normal_force`` and ``correction_phase``)."""

    def __init__(self, hzd, kp: float, kd: float, torque_limit: float | None = None, **options) -> None:
        self.qp = PlanarCLFQP(hzd, torque_limit=torque_limit, kp=kp, kd=kd, **options)
        self.hzd, self.kp, self.kd, self.torque_limit = hzd, self.qp.kp, self.qp.kd, self.qp.torque_limit
        self.n = hzd.model.n
        self.demand_peak = 0.0

    def on_impact(self, q_plus: np.ndarray, dq_plus: np.ndarray) -> None:
        """Arm the outputs' impact-aware correction (with a ``correction_phase``; the loop calls it at each switch)."""
        self.qp.on_impact(q_plus, dq_plus)

    @property
    def n_saturated(self) -> int:
        return self.qp.saturated_ticks

    def torque(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        u = self.qp(np.asarray(q, dtype=float), np.asarray(dq, dtype=float))
        pr = self.qp.last
        self.demand_peak = max(self.demand_peak, float(np.abs(pr["tau0"] + pr["K"] @ pr["mu_ref"]).max()))
        return u

    def phase(self, q) -> float:
        return self.qp.outputs.phase(q)

    def stats(self) -> dict:
        """The QP's counts since construction (JSON-ready)."""
        qp = self.qp
        return {
            "ticks": qp.ticks,
            "saturated_ticks": qp.saturated_ticks,
            "relaxed_ticks": qp.relaxed_ticks,
            "contact_active_ticks": qp.contact_ticks,
            "infeasible_ticks": qp.infeasible_ticks,
            "delta_max": qp.delta_max,
            "tau_peak": qp.tau_peak,
            "demand_peak_motor_torque": self.demand_peak,
        }
