"""The RES-CLF QP with the motor box for any described planar biped: n - 1 outputs of a :class:`PlanarHZD`.

The three-link controller (:mod:`walker_mj.control.clf_qp`, docs/clf_qp.md) for n - 1 outputs
(four for RABBIT), without its contact rows.  In the output accelerations mu = ddy, with
u = u0 + (LgLf)^-1 mu (:meth:`~walker_mj.gait.planar_hzd.PlanarHZD.io_map`) and the motor torques
tau = T u (:meth:`PlanarHZD.motor_torque`):

    minimise   |mu - mu_ref|^2 + p delta^2                       over (mu, delta)
    subject to LfV + LgV mu + (gamma / eps) V <= delta            relaxed RES-CLF condition
               |tau_j| <= L for every motor j                     motor box

with V = sum_i eta_i^T P_eps eta_i, eta_i = (y_i, dy_i), P the CARE solution of the double
integrator (:func:`~walker_mj.control.clf_qp.care_double_integrator`), P_eps = diag(1/eps, 1) P
diag(1/eps, 1), gamma = 1 / lambda_max(P); mu_ref = -kp y - kd dy (``reference="pd"``) or 0
(``"min-norm"``).  At eps = 0.05 feedback linearisation at (kp, kd) = (400, 40) meets the RES-CLF
condition at every state (A_cl^T P_eps + P_eps A_cl + (gamma/eps) P_eps is negative definite for eps
in about [0.03, 0.105]), so where no motor bound binds the QP returns feedback linearisation's u.
The QP (n variables, 2 (n - 1) + 1 rows) is solved by quadprog (Goldfarb-Idnani, exact active set);
the output dynamics come from the compiled law (:mod:`walker_mj.sim.planar_compiled`) where numba is
installed, else from :meth:`PlanarHZD.io_map`.
"""

from __future__ import annotations

import numpy as np

from walker_mj.control.clf_qp import DEFAULT_EPS, DEFAULT_PENALTY, REFERENCES, care_double_integrator
from walker_mj.gait.planar_hzd import PlanarHZD


def _positive(name: str, value, allow_none: bool = False):
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value) or value <= 0:
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    return float(value)


class PlanarCLFQP:
    """The relaxed RES-CLF QP with a motor box on a :class:`PlanarHZD` (see the module docstring).

    Calls ``ctrl(q, dq)`` return u on q[1:] (model.B), as :meth:`PlanarHZD.closed_loop`'s first output.

    Args:
        hzd: The virtual constraints and their model.
        torque_limit: Motor torque bound L [N m] on every motor (None: no box).
        eps, penalty: RES-CLF rate parameter [s] and the relaxation's weight p.
        kp, kd: Gains of the ``pd`` reference [1/s^2, 1/s].
        reference: ``"pd"`` or ``"min-norm"``.

    Attributes (since construction): ``ticks``, ``saturated_ticks`` (a motor bound active),
    ``relaxed_ticks`` (delta > 1e-9), ``delta_max``, ``tau_peak`` (largest |tau| applied [N m]).
    """

    def __init__(
        self,
        hzd: PlanarHZD,
        torque_limit: float | None = None,
        eps: float = DEFAULT_EPS,
        penalty: float = DEFAULT_PENALTY,
        kp: float = 400.0,
        kd: float = 40.0,
        reference: str = "pd",
    ) -> None:
        try:
            import quadprog  # the test extra's (and the qp extra's) QP solver
        except ImportError as exc:
            raise ImportError(f"PlanarCLFQP needs quadprog ({exc}); install walker_mj[qp]") from exc

        if not isinstance(hzd, PlanarHZD):
            raise TypeError(f"hzd must be a PlanarHZD, got {type(hzd).__name__}")
        if reference not in REFERENCES:
            raise ValueError(f"reference must be one of {REFERENCES}, got {reference!r}")
        from walker_mj.sim import planar_compiled

        self._solve_qp = quadprog.solve_qp
        self.hzd, self.reference = hzd, reference
        fast = planar_compiled.available() and not hzd.model.rho  # arc feet: the numpy map (no compiled rolling)
        self._io_map = planar_compiled.CompiledHZD(hzd).io_map if fast else hzd.io_map
        self.torque_limit = _positive("torque_limit", torque_limit, allow_none=True)
        self.eps, self.penalty = _positive("eps", eps), _positive("penalty", penalty)
        self.kp, self.kd = _positive("kp", kp), _positive("kd", kd)
        p11, p12, p22, gamma = care_double_integrator()
        self._clf = (p11 / self.eps**2, p12 / self.eps, p22, gamma / self.eps)
        self._T = np.linalg.inv(hzd.model.B_motor[1:])  # tau = T u
        k = hzd.model.n - 1
        self._G = 2.0 * np.diag(np.r_[np.ones(k), self.penalty])
        self.ticks = self.saturated_ticks = self.relaxed_ticks = 0
        self.delta_max = self.tau_peak = 0.0

    def problem(self, q: np.ndarray, dq: np.ndarray) -> dict[str, np.ndarray]:
        """The QP at a state: u = u0 + Ainv mu, tau = tau0 + K mu, the CLF row g . mu <= h + delta, mu_ref."""
        io = self._io_map(q, dq)
        y, dy = io["y"], io["dy"]
        ca, cb, cc, rate = self._clf
        V = float(ca * y @ y + 2.0 * cb * y @ dy + cc * dy @ dy)
        Ainv = np.linalg.inv(io["LgLf"])
        ref = -self.kp * y - self.kd * dy if self.reference == "pd" else np.zeros_like(y)
        return {
            "u0": io["u0"],
            "Ainv": Ainv,
            "tau0": self._T @ io["u0"],
            "K": self._T @ Ainv,
            "g": 2.0 * (cb * y + cc * dy),
            "h": float(-2.0 * (ca * y @ dy + cb * dy @ dy) - rate * V),
            "mu_ref": ref,
        }

    def __call__(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        pr = self.problem(q, dq)
        k = pr["mu_ref"].size
        # quadprog: min 1/2 z^T G z - a^T z subject to C^T z >= b, z = (mu, delta); columns: CLF, box
        box = self.torque_limit is not None
        C, rhs = np.zeros((k + 1, 1 + 2 * k * box)), np.empty(1 + 2 * k * box)
        C[:k, 0], C[k, 0], rhs[0] = -pr["g"], 1.0, -pr["h"]
        if box:
            L, K, t0 = self.torque_limit, pr["K"], pr["tau0"]
            C[:k, 1 : k + 1], C[:k, k + 1 :] = -K.T, K.T
            rhs[1 : k + 1], rhs[k + 1 :] = t0 - L, -L - t0
        a = np.zeros(k + 1)
        a[:k] = 2.0 * pr["mu_ref"]
        z, _, _, _, _, active = self._solve_qp(self._G, a, C, rhs)
        mu, delta = z[:k], float(z[k])
        u = pr["u0"] + pr["Ainv"] @ mu
        self.ticks += 1
        self.saturated_ticks += int(np.any(np.asarray(active) > 1))  # quadprog's active rows are 1-based
        if delta > 1e-9:
            self.relaxed_ticks += 1
            self.delta_max = max(self.delta_max, delta)
        self.tau_peak = max(self.tau_peak, float(np.abs(self._T @ u).max()))
        return u
