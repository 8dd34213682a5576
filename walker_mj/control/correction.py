"""Impact-aware outputs: the hybrid-invariance correction of Morris and Grizzle (IEEE TAC 2009).

Off the designed orbit (a soft contact, a push, model error) the post-impact state
is not on the zero-dynamics surface, and a high-gain output law removes the error
at once: a torque spike right after every touchdown.  The correction instead
shifts the virtual constraints for the start of the step,

    b_c(s) = b(s) + p(s),    p(s0) = e+,  p'(s0) = e+',  p(s_c) = p'(s_c) = 0,

where e+ = q_b+ - b(s0) is the post-impact output error, e+' its rate with respect
to the phase (de/dt / (ds/dt)), s0 the post-impact phase and s_c the chosen phase by
which the correction has vanished.  p is the cubic Hermite polynomial of these four
conditions on [s0, s_c], zero after s_c (so b_c joins b with zero slope) and
continued linearly before s0.  The corrected output starts at zero error and zero
rate: the law then only holds the shifted constraint and the robot returns to the
designed surface smoothly by s_c.
"""

from __future__ import annotations

import dataclasses

import numpy as np


@dataclasses.dataclass(frozen=True)
class Correction:
    """The polynomial p(s) of one step (arrays of the two outputs q2, q3).

    Attributes:
        s0: Phase at the impact (start of the correction).
        sc: Phase by which p and p' vanish (> s0).
        e: p(s0) = post-impact output error [rad], shape (2,).
        v: p'(s0) = its rate with respect to s [rad], shape (2,).
    """

    s0: float
    sc: float
    e: np.ndarray
    v: np.ndarray

    def eval_s(self, s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """p, dp/ds, d2p/ds2 at phase s, each (2,)."""
        L = self.sc - self.s0
        x = (s - self.s0) / L
        if x >= 1.0:
            z = np.zeros(2)
            return z, z, z
        if x <= 0.0:
            return self.e + self.v * (s - self.s0), self.v.copy(), np.zeros(2)
        h00, h10 = 2 * x**3 - 3 * x**2 + 1, x**3 - 2 * x**2 + x
        d00, d10 = 6 * x**2 - 6 * x, 3 * x**2 - 4 * x + 1
        dd00, dd10 = 12 * x - 6, 6 * x - 4
        vL = self.v * L
        return (self.e * h00 + vL * h10, (self.e * d00 + vL * d10) / L, (self.e * dd00 + vL * dd10) / L**2)

    def scalar_terms(self) -> tuple[float, float, float, float, float, float]:
        """(s0, 1/L, e2, e3, v2 L, v3 L) for the pure-float path."""
        L = self.sc - self.s0
        return (float(self.s0), 1.0 / L, float(self.e[0]), float(self.e[1]), float(self.v[0] * L), float(self.v[1] * L))


def make_correction(
    vc, sc: float, q_plus: np.ndarray, dq_plus: np.ndarray, min_phase_rate: float = 1e-3
) -> Correction | None:
    """The correction of a step starting at (q+ [rad], dq+ [rad/s]), or None when it cannot apply.

    None when the post-impact phase is already at or past ``sc``, when the phase
    barely moves (|ds/dt| < ``min_phase_rate`` [1/s]: the rate with respect to s is
    undefined), or when the state is not finite.
    """
    q = np.asarray(q_plus, dtype=float)
    dq = np.asarray(dq_plus, dtype=float)
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(dq))):
        return None
    s0 = float(vc.phase(q[0]))
    sdot = dq[0] / vc.dtheta
    if s0 >= sc or abs(sdot) < min_phase_rate:
        return None
    b, db, _ = vc.eval_q1(q[0])
    e = q[1:] - b
    v = (dq[1:] - db * dq[0]) / sdot
    return Correction(s0=s0, sc=float(sc), e=e, v=v)
