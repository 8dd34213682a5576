"""The controller seam: what every engine (ideal, MuJoCo, Drake, the Gymnasium
environment) may call on a controller, and nothing more.

Coordinates and units are the robot's (:mod:`walker_mj.model.planar`): q of n = 2 N + 1 entries [rad], q[0]
the stance leg's absolute angle and q[1:] relative ones (the seed's (q1, q2, q3) for N = 1), dq [rad/s].  A
controller returns the generalised forces u on q[1:] [N m] (the model's input matrix B; the seed's (u2, u3)).
"""

from __future__ import annotations

import abc
import math
from typing import Callable

import numpy as np

ScalarLaw = Callable[..., tuple[float, ...]]


class Controller(abc.ABC):
    """A state-feedback torque law in the robot's coordinates."""

    @abc.abstractmethod
    def torque(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """u on q[1:] [N m] at state (q [rad], dq [rad/s]), stance leg's frame."""

    def on_impact(self, q_plus: np.ndarray, dq_plus: np.ndarray) -> None:
        """Called by every engine right after each stance switch, and once at the start of a
        run (whose initial state is a post-impact state), with the post-impact state in the
        new stance leg's coordinates.  Default: nothing (memoryless law)."""

    def scalar(self) -> ScalarLaw:
        """A pure-float law ``f(*q, *dq) -> u`` for hot loops.

        The default wraps :meth:`torque`; a controller may return a faster path it
        owns.  It must return the same torques as :meth:`torque` (to rounding) and
        see the same :meth:`on_impact` state."""

        def law(*state: float) -> tuple[float, ...]:
            n = len(state) // 2
            return tuple(np.asarray(self.torque(np.array(state[:n]), np.array(state[n:])), dtype=float).tolist())

        return law

    def phase(self, q1: float) -> float:
        """The gait phase s(q1) the controller tracks (NaN for a law without one).

        Engines use it only for bookkeeping (records, perturbation hooks)."""
        return math.nan

    def __call__(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Same as :meth:`torque`."""
        return self.torque(q, dq)
