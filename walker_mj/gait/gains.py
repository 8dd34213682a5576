"""The output-feedback gains of the HZD controller and its impact-aware correction's phase: one default each for the
whole package."""

from __future__ import annotations

import dataclasses
import math

from walker_mj.exceptions import WalkerError


@dataclasses.dataclass(frozen=True)
class Gains:
    """PD gains on the HZD outputs h: d2h/dt2 + kd dh/dt + kp h = 0, ``kp`` [1/s^2] and ``kd`` [1/s]; the seed's
    3200 and 320 (kp = kd^2 / 32) give a damping ratio of about 2.8 (overdamped, poles near -10 and -310 1/s)."""

    kp: float = 3200.0
    kd: float = 320.0

    def __post_init__(self) -> None:
        for name in ("kp", "kd"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise WalkerError(f"gain '{name}' must be positive and finite, got {v!r}")
            object.__setattr__(self, name, float(v))


DEFAULT_GAINS = Gains()
"""The seed's gains, used wherever a caller does not choose its own."""


DEFAULT_CORRECTION_PHASE = 0.2
"""Default phase s_c by which the impact-aware correction vanishes (:mod:`walker_mj.control.correction`), chosen
from MuJoCo walks of the seed's default gait: the correction removes most of the motor-torque spike after touchdown
and leaves the period and dq1- where the plain outputs put them; docs/actuators.md states the measured peaks and
errors for each s_c and contact."""

PLANAR_GAINS = Gains(kp=400.0, kd=40.0)
"""Gains of the robot-generic HZD law [1/s^2, 1/s] (those of the ideal RABBIT walks and their Poincare map)."""

CONTROLLER_PRESETS = {
    "planar": (PLANAR_GAINS, {}),
    "seed": (DEFAULT_GAINS, {"correction_phase": DEFAULT_CORRECTION_PHASE}),
}
"""A robot's HZD controller by the name its gait index gives (``data/gaits/index.json``): (gains, options); the seed's
walker's is the seed's gains with the impact-aware correction, its committed figures' controller."""
