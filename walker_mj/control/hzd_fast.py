"""The three-link HZD output law in one source: its constants packed once, one body for every engine.

:func:`law` is plain Python on floats and arrays (or lists): :class:`FastHZD`, the controller's scalar law,
runs it interpreted on lists; the compiled ideal engine and MuJoCo ticks (:mod:`walker_mj.sim.kernel`,
:mod:`walker_mj.sim.mujoco_kernel`) compile this same function with numba (:func:`~walker_mj.control.chain.
compile_chain`), and the CLF-QP (:mod:`walker_mj.control.clf_qp`) builds its problem from :func:`decoupling`.
So every path performs the same floating-point operations (tests/test_mujoco_ticks.py compares records bit for
bit).  The functions call only one another and :mod:`walker_mj.model.scalar_form`.

Layouts (built once from the controller by :func:`law_array`, :func:`bezier_array`; armed by :func:`arm_law`):

* ``lp``: the controller model's 13 constants (:func:`~walker_mj.model.scalar_form.closed_form_constants`) |
  rho | q1+ | 1/dtheta | kp | kd | motor limit (inf: none) | correction armed (0/1) | s0, 1/L, e2, e3, w2, w3
  (from ``Correction.scalar_terms``) (indices ``LP_*``);
* ``bz``: (6, n) polynomial coefficients of b2, b3, db2/ds, db3/ds, d2b2/ds2, d2b3/ds2 in the phase s, highest
  power first (Horner, zero-padded);
* ``stats``: [law evaluations, evaluations with a clipped motor, largest motor demand (N m)].
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from walker_mj.model.scalar_form import closed_form_constants, cofactors, correction_terms, mass_bias

if TYPE_CHECKING:  # annotations only: hzd imports this module (HZDController.scalar)
    from walker_mj.control.hzd import HZDController

LP_RHO, LP_Q1P, LP_INV_DTH, LP_KP, LP_KD, LP_LIMIT, LP_ARMED, LP_CORR, LP_SIZE = 13, 14, 15, 16, 17, 18, 19, 20, 26


def law_array(controller: HZDController) -> np.ndarray:
    """The law layout ``lp`` of ``controller`` (correction slots unarmed)."""
    model, vc = controller.model, controller.vc
    lim = math.inf if controller.torque_limit is None else float(controller.torque_limit)
    head = [*closed_form_constants(model), float(model.rho), vc.q1_plus, 1.0 / vc.dtheta, controller.kp, controller.kd]
    return np.array([*head, lim, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0], dtype=float)


def arm_law(lp, controller) -> None:
    """Copy the controller's current impact-aware correction into the law layout ``lp`` (or unarm it)."""
    corr = controller.correction
    if corr is None:
        lp[LP_ARMED] = 0.0
    else:
        lp[LP_ARMED] = 1.0
        lp[LP_CORR:LP_SIZE] = corr.scalar_terms()


def bezier_array(controller: HZDController) -> np.ndarray:
    """``bz``: the (6, n) Horner coefficients of b, db/ds, d2b/ds2 (highest power first, zero-padded)."""
    c0, c1, c2 = controller.vc._poly
    n = c0.shape[1]
    out = np.zeros((6, n))
    for k, c in enumerate((c0, c1, c2)):
        out[2 * k : 2 * k + 2, n - c.shape[1] :] = c[:, ::-1]
    return out


def constraint(s, lp, bz):
    """b, db/ds, d2b/ds2 of both outputs at phase s, with the impact-aware correction when armed."""
    b0 = b1 = db0 = db1 = dd0 = dd1 = 0.0
    for j in range(len(bz[0])):
        b0 = b0 * s + bz[0][j]
        b1 = b1 * s + bz[1][j]
        db0 = db0 * s + bz[2][j]
        db1 = db1 * s + bz[3][j]
        dd0 = dd0 * s + bz[4][j]
        dd1 = dd1 * s + bz[5][j]
    if lp[LP_ARMED] == 0.0:
        return b0, b1, db0, db1, dd0, dd1
    c0, c1, c2, c3, c4, c5 = correction_terms(s, lp[20], lp[21], lp[22], lp[23], lp[24], lp[25])
    return b0 + c0, b1 + c1, db0 + c2, db1 + c3, dd0 + c4, dd1 + c5


def dynamics(q1, q2, q3, d1, d2, d3, c):
    """D's six entries and H of the model whose :func:`~walker_mj.model.scalar_form.mass_bias` constants
    are c[0:13]."""
    return mass_bias(
        q1, q2, q3, d1, d2, d3, c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8], c[9], c[10], c[11], c[12]
    )


def decoupling(d1, bd, cof, H):
    """(Lf^2 y, LgLf y) of the outputs y = (q2, q3) - b(q1) as (lf0, lf1, L00, L01, L10, L11).

    ``bd`` = (db0, db1, dd0, dd1): db/dq1 and d2b/dq1^2 [rad/rad, rad/rad^2]; ``cof``: D^-1 as the adjugate and
    1/det of the controller model's D (:func:`~walker_mj.model.scalar_form.cofactors`); ``H`` its bias [N m].
    """
    db0, db1, dd0, dd1 = bd
    A00, A01, A02, A11, A12, A22, inv = cof
    H0, H1, H2 = H
    # free acceleration -D^-1 H
    f0 = -(A00 * H0 + A01 * H1 + A02 * H2) * inv
    f1 = -(A01 * H0 + A11 * H1 + A12 * H2) * inv
    f2 = -(A02 * H0 + A12 * H1 + A22 * H2) * inv
    d1s = d1 * d1
    lf0 = -db0 * f0 + f1 - dd0 * d1s
    lf1 = -db1 * f0 + f2 - dd1 * d1s
    # L_g L_f y = [-db 1 0; -db 0 1] D^-1 B, with D^-1 B the columns 1 and 2 of D^-1
    L00 = (-db0 * A01 + A11) * inv
    L01 = (-db0 * A02 + A12) * inv
    L10 = (-db1 * A01 + A12) * inv
    L11 = (-db1 * A02 + A22) * inv
    return lf0, lf1, L00, L01, L10, L11


def output_torque(e, lie, kp, kd):
    """Seed-basis torques (u2, u3) [N m] solving L_g L_f y u = -kp y - kd dy/dt - L_f^2 y.

    ``e`` = (y0, y1, dy0, dy1) [rad, rad/s]; ``lie`` :func:`decoupling`'s tuple; kp, kd the gains.
    """
    y0, y1, v0, v1 = e
    lf0, lf1, L00, L01, L10, L11 = lie
    r0 = -kp * y0 - kd * v0 - lf0
    r1 = -kp * y1 - kd * v1 - lf1
    ldet = L00 * L11 - L01 * L10
    return (L11 * r0 - L01 * r1) / ldet, (L00 * r1 - L10 * r0) / ldet


def motor_clip(u2, u3, limit):
    """(u2, u3, demand): seed-basis torques [N m] with both motor torques (tau_stance = -(u2 + u3),
    tau_swing = u2) clipped to [-limit, limit], and the larger motor demand before clipping."""
    ts, tw = -(u2 + u3), u2
    demand = max(abs(ts), abs(tw))
    if demand <= limit:
        return u2, u3, demand
    ts = min(max(ts, -limit), limit)
    tw = min(max(tw, -limit), limit)
    return tw, -(ts + tw), demand


def law(q1, q2, q3, d1, d2, d3, lp, bz, stats):
    """Seed-basis torques (u2, u3) [N m] of the HZD law at (q [rad], dq [rad/s]), motor-clipped when lp holds
    a limit, counting into ``stats``."""
    k = lp[LP_INV_DTH]
    b0, b1, db0, db1, dd0, dd1 = constraint((q1 - lp[LP_Q1P]) * k, lp, bz)
    D00, D01, D02, D11, D12, D22, H0, H1, H2 = dynamics(q1, q2, q3, d1, d2, d3, lp)
    db0, db1 = db0 * k, db1 * k
    lie = decoupling(d1, (db0, db1, dd0 * k * k, dd1 * k * k), cofactors(D00, D01, D02, D11, D12, D22), (H0, H1, H2))
    u2, u3 = output_torque((q2 - b0, q3 - b1, d2 - db0 * d1, d3 - db1 * d1), lie, lp[LP_KP], lp[LP_KD])
    stats[0] += 1.0
    lim = lp[LP_LIMIT]
    if lim < math.inf:
        u2, u3, demand = motor_clip(u2, u3, lim)
        stats[2] = max(stats[2], demand)
        if demand > lim:
            stats[1] += 1.0
    return u2, u3


CHAIN = (correction_terms, mass_bias, cofactors, constraint, dynamics, decoupling, output_torque, motor_clip, law)
""":func:`law` and its callees in dependency order (for :func:`~walker_mj.control.chain.compile_chain`)."""


class FastHZD:
    """The law of an :class:`HZDController` in pure floats (:func:`law` interpreted on lists).

    Same analytic model, gains, motor limit and impact-aware correction: it reads
    the controller's correction at every call, so the engine's
    ``controller.on_impact`` arms both paths, and it updates the controller's
    saturation statistics.  A test checks it against :meth:`HZDController.torque`.
    Calling the object is the same as :meth:`torque` (it is the controller's
    :meth:`~walker_mj.control.base.Controller.scalar` law).
    """

    def __init__(self, controller: HZDController) -> None:
        self.controller = controller
        self.lp = law_array(controller).tolist()
        self.bz = bezier_array(controller).tolist()
        self.q1p, self.inv_dth = self.lp[LP_Q1P], self.lp[LP_INV_DTH]
        self.limit = controller.torque_limit
        self._stats = [0.0, 0.0, 0.0]
        self._corr_src = None

    def phase(self, q1: float) -> float:
        """Gait phase s(q1)."""
        return (q1 - self.q1p) * self.inv_dth

    def sync(self) -> list:
        """The law layout ``lp`` armed with the controller's current correction."""
        corr = self.controller.correction
        if corr is not self._corr_src:
            self._corr_src = corr
            arm_law(self.lp, self.controller)
        return self.lp

    def torque(self, q1: float, q2: float, q3: float, d1: float, d2: float, d3: float) -> tuple[float, float]:
        """u = (u2, u3) [N m] (seed basis) at seed state (q [rad], dq [rad/s])."""
        st = self._stats
        u2, u3 = law(q1, q2, q3, d1, d2, d3, self.sync(), self.bz, st)
        if not (math.isfinite(u2) and math.isfinite(u3)):
            # FloatingPointError: every engine turns it into a 'diverged' status
            raise FloatingPointError(f"non-finite torque at q=({q1}, {q2}, {q3}), dq=({d1}, {d2}, {d3})")
        if self.limit is not None:  # the same statistics as HZDController.saturate
            ctrl = self.controller
            if st[2] > ctrl.demand_peak:
                ctrl.demand_peak = st[2]
            if st[1]:
                ctrl.n_saturated += 1
            st[1] = st[2] = 0.0
        return u2, u3

    __call__ = torque
