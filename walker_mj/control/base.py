"""The controller seam: what every engine (ideal, MuJoCo, Drake, the Gymnasium
environment) may call on a controller, and nothing more.

Coordinates and units are the seed's: q = (q1, q2, q3) [rad] with q1 the absolute
stance-leg angle, q2 the swing leg and q3 the torso relative to the stance leg;
dq [rad/s].  A controller returns the generalised forces u = (u2, u3) [N m] on
(q2, q3) (the seed's input matrix B = [[0, 0], [1, 0], [0, 1]]); the engines map
them to the two hip motors (tau_stance = -(u2 + u3), tau_swing = u2).
"""

from __future__ import annotations

import abc
import math
from typing import Callable

import numpy as np

ScalarLaw = Callable[[float, float, float, float, float, float], tuple[float, float]]


class Controller(abc.ABC):
    """A state-feedback torque law for the three-link walker in the seed's coordinates."""

    @abc.abstractmethod
    def torque(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """u = (u2, u3) [N m] at state (q [rad], dq [rad/s]), stance leg's frame."""

    def on_impact(self, q_plus: np.ndarray, dq_plus: np.ndarray) -> None:
        """Called by every engine right after each stance switch, and once at the start of a
        run (whose initial state is a post-impact state), with the post-impact state in the
        new stance leg's coordinates.  Default: nothing (memoryless law)."""

    def scalar(self) -> ScalarLaw:
        """A pure-float law ``f(q1, q2, q3, dq1, dq2, dq3) -> (u2, u3)`` for hot loops.

        The default wraps :meth:`torque`; a controller may return a faster path it
        owns.  It must return the same torques as :meth:`torque` (to rounding) and
        see the same :meth:`on_impact` state."""

        def law(q1: float, q2: float, q3: float, d1: float, d2: float, d3: float) -> tuple[float, float]:
            u = self.torque(np.array([q1, q2, q3]), np.array([d1, d2, d3]))
            return float(u[0]), float(u[1])

        return law

    def phase(self, q1: float) -> float:
        """The gait phase s(q1) the controller tracks (NaN for a law without one).

        Engines use it only for bookkeeping (records, perturbation hooks)."""
        return math.nan

    def __call__(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Same as :meth:`torque`."""
        return self.torque(q, dq)
