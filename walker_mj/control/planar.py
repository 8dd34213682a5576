"""The robot-generic HZD law behind the controller seam, for any described robot in the walking loop.

:class:`PlanarHZDController` wraps :meth:`~walker_mj.gait.planar_hzd.PlanarHZD.closed_loop` (feedback
linearisation, ddy = -kp y - kd dy) in the robot's own coordinates (q, dq of n = 2 N + 1 entries, u on q[1:]).  With a
torque limit every motor's torque is clipped to [-L, L] and the clipped evaluations counted (``n_saturated``: a
``saturated`` status).  With ``correction_phase`` set, :meth:`~PlanarHZDController.on_impact` (called by every
engine's loop at the start and at each stance switch) arms the impact-aware correction of
:mod:`walker_mj.control.correction` and the law tracks y - p(s).  Where numba is installed the law is the compiled
flat law of :mod:`walker_mj.control.flat_law` (armed in place: the arrays the compiled MuJoCo ticks read), equal to
the numpy law to 1e-12; unarmed and past s_c the torques are bit for bit those of the plain law.
"""

from __future__ import annotations

import numpy as np

from walker_mj.control.base import Controller
from walker_mj.control.correction import Correction, from_outputs
from walker_mj.gait.gains import PLANAR_GAINS, Gains


class PlanarHZDController(Controller):
    """u = the feedback-linearising input of the :class:`~walker_mj.gait.planar_hzd.PlanarHZD` ``hzd`` at output
    gains ``kp``, ``kd`` [1/s^2, 1/s], motors clipped at ``torque_limit`` [N m] (None: none); ``correction_phase``:
    the phase s_c in (0, 1] by which the impact-aware correction (armed by :meth:`on_impact`) vanishes, None (the
    default) for the plain outputs."""

    def __init__(
        self,
        hzd,
        kp: float = PLANAR_GAINS.kp,
        kd: float = PLANAR_GAINS.kd,
        torque_limit: float | None = None,
        correction_phase: float | None = None,
    ) -> None:
        Gains(kp, kd)  # validates both
        if torque_limit is not None and not (np.isfinite(torque_limit) and torque_limit > 0):
            raise ValueError(f"torque_limit must be a positive number [N m] or None, got {torque_limit!r}")
        if correction_phase is not None and (
            isinstance(correction_phase, bool) or not (0.0 < float(correction_phase) <= 1.0)
        ):
            raise ValueError(f"correction_phase must be in (0, 1] or None, got {correction_phase!r}")
        self.correction_phase = None if correction_phase is None else float(correction_phase)
        self.correction: Correction | None = None
        """The armed correction (None: the plain outputs)."""
        self.corr_packed: np.ndarray | None = None
        """:attr:`correction` packed for the compiled law (:meth:`Correction.packed`), None when unarmed."""
        self.hzd, self.kp, self.kd = hzd, float(kp), float(kd)
        self.torque_limit = None if torque_limit is None else float(torque_limit)
        self.n = hzd.model.n
        self.n_saturated, self.demand_peak = 0, 0.0
        self._to_u = hzd.model.B_motor[1:]
        # numba's import takes about a second: only once a controller is built
        from walker_mj.control import flat_law

        self.compiled = flat_law.CompiledHZD(hzd) if flat_law.available() and not hzd.model.rho else None
        """The compiled law (None: the numpy one), armed with :attr:`correction` by :meth:`on_impact`."""
        self._T = np.ascontiguousarray(np.linalg.inv(self._to_u))  # tau = T u
        self._to_u = np.ascontiguousarray(self._to_u)
        self._saturate = flat_law.saturate

    def on_impact(self, q_plus: np.ndarray, dq_plus: np.ndarray) -> None:
        """Arm the impact-aware correction for the step starting at (q+ [rad], dq+ [rad/s]) (with a
        ``correction_phase``; none where the phase is already past it or barely moves)."""
        self.correction = self._correction(np.asarray(q_plus, dtype=float), np.asarray(dq_plus, dtype=float))
        self.corr_packed = None if self.correction is None else self.correction.packed()
        if self.compiled is not None:
            self.compiled.arm(self.corr_packed)

    def _correction(self, q: np.ndarray, dq: np.ndarray) -> Correction | None:
        if self.correction_phase is None or not (np.all(np.isfinite(q)) and np.all(np.isfinite(dq))):
            return None
        hzd = self.hzd
        y, dy = hzd.outputs(q, dq)
        sdot = float(hzd.theta_row(q) @ dq) / hzd.dtheta
        return from_outputs(float(hzd.phase(q)), sdot, y, dy, self.correction_phase)

    def corrected_io(self, q: np.ndarray, dq: np.ndarray) -> dict[str, np.ndarray]:
        """:meth:`PlanarHZD.io_map` of the corrected outputs y - p(s) in numpy (the equations of the flat law's
        armed correction, :func:`walker_mj.control.flat_law._law_sized`; past s_c, and unarmed, the plain map)."""
        hzd, q, dq, corr = self.hzd, np.asarray(q, dtype=float), np.asarray(dq, dtype=float), self.correction
        io = hzd.io_map(q, dq)
        s = float(hzd.phase(q))
        if corr is None or (s - corr.s0) / (corr.sc - corr.s0) >= 1.0:
            return io
        row, dth = hzd.theta_row(q), hzd.dtheta
        ds = float(row @ dq) / dth
        p, dp, ddp = corr.eval_s(s)
        A = io["LgLf"] - np.outer(dp, row @ io["DiB"]) / dth
        curv = float(hzd.theta_curvature(q, dq))
        rhs = io["LgLf"] @ io["u0"] - dp * float(row @ io["DiH"]) / dth + ddp * ds**2 + dp * curv / dth
        return io | {"y": io["y"] - p, "dy": io["dy"] - dp * ds, "LgLf": A, "u0": np.linalg.solve(A, rhs)}

    def io_map(self, q: np.ndarray, dq: np.ndarray) -> dict[str, np.ndarray]:
        """The outputs' dynamics the law tracks at (q, dq) (corrected while armed): {"y", "dy", "LgLf", "u0",
        "DiB", "DiH"} as :meth:`PlanarHZD.io_map`, compiled where numba is."""
        if self.compiled is not None:
            return self.compiled.io_map(q, dq)
        return self.corrected_io(q, dq) if self.corr_packed is not None else self.hzd.io_map(q, dq)

    def corrected(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """The law in numpy on :meth:`corrected_io`: u on q[1:] giving ddy_c = -kp y_c - kd dy_c."""
        io = self.corrected_io(q, dq)
        return io["u0"] + np.linalg.solve(io["LgLf"], -self.kp * io["y"] - self.kd * io["dy"])

    def _law(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """The unclipped input: the compiled flat law (armed or not), else the corrected law in numpy while a
        correction is armed, else the plain one."""
        if self.compiled is not None:
            return self.compiled.closed_loop(q, dq, self.kp, self.kd)[0]
        return self.hzd.closed_loop(q, dq, self.kp, self.kd)[0] if self.corr_packed is None else self.corrected(q, dq)

    def torque(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """The input u on q[1:] (clipped in the motor basis to ``torque_limit``); raises FloatingPointError where the
        law is not finite (a non-finite state, a singular decoupling matrix), which the loop reads as ``diverged``."""
        u = self._law(q, dq)
        if not np.isfinite(u).all():
            raise FloatingPointError(f"the HZD law is not finite at q={np.asarray(q).tolist()}")
        if self.torque_limit is None:
            return u
        if self.compiled is not None:  # the compiled ticks' own clipping (flat_law.saturate)
            stats = np.array([0.0, 0.0, self.demand_peak])
            self._saturate(self._T, self._to_u, self.torque_limit, u, stats)
            self.n_saturated += int(stats[1])
            self.demand_peak = float(stats[2])
            return u
        tau = self.hzd.motor_torque(u)
        self.demand_peak = max(self.demand_peak, float(np.abs(tau).max()))
        if np.abs(tau).max() <= self.torque_limit:
            return u
        self.n_saturated += 1
        return self._to_u @ np.clip(tau, -self.torque_limit, self.torque_limit)

    def phase(self, q) -> float:
        """The phase s(q) = (c q - theta+) / (theta- - theta+) of the whole configuration."""
        if self.compiled is not None:
            return float(self.compiled.phase_of(q))
        return float(self.hzd.phase(np.asarray(q, dtype=float)))
