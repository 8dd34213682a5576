"""The robot-generic HZD law behind the controller seam, for any described robot in the walking loop.

:class:`PlanarHZDController` wraps :meth:`~walker_mj.gait.planar_hzd.PlanarHZD.closed_loop`
(feedback linearisation, ddy = -kp y - kd dy) as a :class:`~walker_mj.control.base.Controller` in
the robot's own coordinates (q, dq of n = 2 N + 1 entries, u the n - 1 generalised forces on
q[1:]), so the contact engines walk a described robot through the one loop as they walk the
three-link walker.  With a torque limit every motor's joint torque is clipped to [-L, L] and the
clipped evaluations are counted (``n_saturated``: a ``saturated`` status, as for the three-link).
Where numba is installed the law and the phase are the compiled ones
(:class:`~walker_mj.sim.planar_compiled.CompiledHZD`, equal to the numpy law to 1e-12), which the compiled
MuJoCo ticks run too.
"""

from __future__ import annotations

import numpy as np

from walker_mj.control.base import Controller
from walker_mj.control.gains import Gains

PLANAR_GAINS = Gains(kp=400.0, kd=40.0)
"""Gains of the robot-generic HZD law [1/s^2, 1/s] (those of the ideal RABBIT walks and their Poincare map)."""


class PlanarHZDController(Controller):
    """u = the feedback-linearising input of a :class:`~walker_mj.gait.planar_hzd.PlanarHZD`.

    Args:
        hzd: The virtual constraints on their analytic model.
        kp, kd: Output gains [1/s^2, 1/s].
        torque_limit: Motor torque limit [N m] (None: none).
    """

    def __init__(
        self, hzd, kp: float = PLANAR_GAINS.kp, kd: float = PLANAR_GAINS.kd, torque_limit: float | None = None
    ) -> None:
        Gains(kp, kd)  # validates both
        if torque_limit is not None and not (np.isfinite(torque_limit) and torque_limit > 0):
            raise ValueError(f"torque_limit must be a positive number [N m] or None, got {torque_limit!r}")
        self.hzd, self.kp, self.kd = hzd, float(kp), float(kd)
        self.torque_limit = None if torque_limit is None else float(torque_limit)
        self.n = hzd.model.n
        self.n_saturated, self.demand_peak = 0, 0.0
        self._to_u = hzd.model.B_motor[1:]
        from walker_mj.sim import planar_compiled  # numba's import takes about a second: only for a described robot

        self.compiled = planar_compiled.CompiledHZD(hzd) if planar_compiled.available() and not hzd.model.rho else None
        """The compiled law (None: the numpy one)."""
        self._T = np.ascontiguousarray(np.linalg.inv(self._to_u))  # tau = T u
        self._to_u = np.ascontiguousarray(self._to_u)
        self._saturate = planar_compiled.saturate

    def torque(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        u = (self.compiled or self.hzd).closed_loop(q, dq, self.kp, self.kd)[0]
        if self.torque_limit is None:
            return u
        if self.compiled is not None:  # the compiled ticks' own clipping (planar_compiled.saturate)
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

    def scalar(self):
        n = self.n

        def law(*state: float) -> tuple:
            return tuple(self.torque(np.array(state[:n]), np.array(state[n:])).tolist())

        return law

    def phase(self, q) -> float:
        """The phase s(q) = (c q - theta+) / (theta- - theta+) of the whole configuration."""
        if self.compiled is not None:
            return float(self.compiled.phase_of(q))
        return float(self.hzd.phase(np.asarray(q, dtype=float)))
