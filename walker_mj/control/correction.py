"""Impact-aware outputs: the hybrid-invariance correction of Morris and Grizzle (IEEE TAC 2009).

Off the designed orbit (a soft contact, a push, model error) the post-impact state is not on the zero-dynamics
surface, and a high-gain output law removes the error at once: a torque spike after every touchdown.  The correction
instead shifts the virtual constraints for the start of the step,

    b_c(s) = b(s) + p(s),    p(s0) = e+,  p'(s0) = e+',  p(s_c) = p'(s_c) = 0,

e+ the post-impact output error, e+' its rate with respect to the phase (de/dt / (ds/dt)), s0 the post-impact phase,
s_c the phase by which the correction has vanished: p is the cubic Hermite of these four conditions on [s0, s_c],
zero after s_c (b_c joins b with zero slope) and continued linearly before s0.  The corrected output starts at zero
error and rate, and the robot returns to the designed surface smoothly by s_c.  :func:`hermite_basis` is the one
pure-float form of the Hermite weights every path evaluates (numpy, interpreted and the compiled flat law of
:mod:`walker_mj.control.flat_law`), for a robot's n - 1 outputs.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np


def hermite_basis(s, s0, invL):
    """The weights (h00, h10, d00, d10, dd00, dd10) of the correction at phase s, for p = e h00 + w h10,
    dp/ds = e d00 + w d10, d2p/ds2 = e dd00 + w dd10 with w = v L (L = 1 / invL = s_c - s0): the cubic Hermite on
    (s0, s0 + L), its linear continuation before s0 and zero after (plain floats: compiled by numba as it is)."""
    x = (s - s0) * invL
    if x <= 0.0:
        return 1.0, x, 0.0, invL, 0.0, 0.0
    if x >= 1.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    x2 = x * x
    i2 = invL * invL
    return (
        2.0 * x2 * x - 3.0 * x2 + 1.0,
        x2 * x - 2.0 * x2 + x,
        (6.0 * x2 - 6.0 * x) * invL,
        (3.0 * x2 - 4.0 * x + 1.0) * invL,
        (12.0 * x - 6.0) * i2,
        (6.0 * x - 4.0) * i2,
    )


@dataclasses.dataclass(frozen=True)
class Correction:
    """The polynomial p(s) of one step on the outputs q[1:]: ``s0`` the phase at the impact, ``sc`` (> s0) the
    phase by which p and p' vanish, ``e`` = p(s0) the post-impact output error [rad] and ``v`` = p'(s0) its rate with
    respect to s [rad], each (k,)."""

    s0: float
    sc: float
    e: np.ndarray
    v: np.ndarray

    def eval_s(self, s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """p, dp/ds, d2p/ds2 at phase s, each (k,) (:func:`hermite_basis`)."""
        h00, h10, d00, d10, dd00, dd10 = hermite_basis(float(s), self.s0, 1.0 / (self.sc - self.s0))
        w = self.v * (self.sc - self.s0)
        return self.e * h00 + w * h10, self.e * d00 + w * d10, self.e * dd00 + w * dd10

    def packed(self) -> np.ndarray:
        """[s0, 1/L, e (k), v L (k)]: the correction as the compiled generic law takes it
        (:func:`walker_mj.control.flat_law.arm_correction`)."""
        L = self.sc - self.s0
        return np.ascontiguousarray(np.concatenate([[self.s0, 1.0 / L], self.e, self.v * L]), dtype=float)


def from_outputs(s0: float, sdot: float, y, dy, sc: float, min_phase_rate: float = 1e-3) -> Correction | None:
    """The correction of a step whose post-impact phase is s0 (rate ``sdot`` [1/s]) and outputs y [rad], dy/dt
    [rad/s] (any number), or None when it cannot apply (s0 >= sc, |sdot| < ``min_phase_rate``, a non-finite
    value): e = y, v = dy / sdot."""
    y, dy = np.asarray(y, dtype=float), np.asarray(dy, dtype=float)
    if not (np.all(np.isfinite(y)) and np.all(np.isfinite(dy)) and math.isfinite(s0) and math.isfinite(sdot)):
        return None
    if s0 >= sc or abs(sdot) < min_phase_rate:
        return None
    return Correction(s0=float(s0), sc=float(sc), e=y, v=dy / sdot)
