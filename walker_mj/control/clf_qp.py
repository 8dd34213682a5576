"""A torque-saturated, contact-aware CLF-QP on the HZD outputs: the controller that respects the motors.

The outputs are the HZD controller's, y = q_b - b(s) (with the same impact-aware correction,
:mod:`walker_mj.control.correction`), with output dynamics ddy = Lf^2 y + LgLf y u.  In the
output acceleration mu = ddy the problem is linear:

* the rapidly exponentially stabilising control Lyapunov function of Ames, Galloway, Sreenath
  and Grizzle ("Rapidly exponentially stabilizing control Lyapunov functions and hybrid zero
  dynamics", IEEE TAC 59(4), 2014): eta = (y, dy), V = eta^T P_eps eta with P the solution of
  the continuous algebraic Riccati equation of the double integrator (Q = I, R = I) and
  P_eps = diag(I/eps, I) P diag(I/eps, I); Vdot = LfV + LgV mu, and the condition
  Vdot + (gamma / eps) V <= delta with gamma = lambda_min(Q) / lambda_max(P);
* the relaxation delta, penalised by p delta^2, as in Galloway, Sreenath, Ames and Grizzle
  ("Torque saturation in bipedal robotic walking through optimization-based control Lyapunov
  function based quadratic programs", IEEE Access 3, 2015), so that the QP stays feasible when
  the motors cannot give the decrease;
* the two hip motors in their box, |tau_stance|, |tau_swing| <= L (the project's motor basis,
  :mod:`walker_mj.model.actuation`: tau_stance = -(u2 + u3), tau_swing = u2);
* the pinned stance foot's unilateral normal force F_y >= F_min and friction cone
  |F_x| <= mu_f F_y: the ground reaction (:func:`~walker_mj.model.scalar_form.stance_force`)
  is affine in the accelerations, which are affine in u, so these are linear too.

The cost is |mu - mu_ref|^2 + p delta^2.  ``reference="pd"`` (the default) takes mu_ref =
-kp y - kd dy, the feedback-linearising law's output acceleration: wherever that law's torque
is inside every constraint and meets the CLF condition the two controllers apply the same
torque; ``reference="min-norm"`` takes mu_ref = 0, the pointwise min-norm controller of the
papers.  The QP is solved exactly by :mod:`walker_mj.control.qp`.

The input-output map is taken from the feedback-linearising law itself
(:func:`~walker_mj.control.hzd_fast.output_torque`), which is affine in the commanded output
acceleration v: u(v) = (LgLf y)^-1 (v - Lf^2 y).  Three evaluations give u0 = u(0) and the
columns of (LgLf y)^-1, so u = u0 + (LgLf y)^-1 mu with the very model and outputs of
:class:`~walker_mj.control.hzd.HZDController`.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from walker_mj.control import hzd_fast, qp
from walker_mj.control.base import Controller, ScalarLaw
from walker_mj.control.chain import compile_chain
from walker_mj.control.gains import DEFAULT_GAINS
from walker_mj.control.hzd import DEFAULT_CORRECTION_PHASE, HZDController, _check_positive
from walker_mj.control.hzd_fast import (
    LP_INV_DTH,
    LP_Q1P,
    arm_law,
    bezier_array,
    constraint,
    decoupling,
    dynamics,
    law_array,
    output_torque,
)
from walker_mj.control.qp import INFEASIBLE, solve, unconstrained
from walker_mj.exceptions import SimulationError
from walker_mj.model.scalar_form import cofactors, stance_force

if TYPE_CHECKING:
    from walker_mj.gait.virtual_constraints import VirtualConstraints
    from walker_mj.model.three_link import ThreeLinkModel

DEFAULT_EPS = 0.05
"""The RES-CLF's rate parameter eps [s]: V decays at least at gamma / eps = 7.3 1/s (gamma = 0.366).

Chosen so that feedback linearisation's output acceleration at the default gains (kp = 3200,
kd = 320) meets the RES-CLF condition at every state: A_cl^T P_eps + P_eps A_cl + (gamma/eps) P_eps
is negative definite for eps in about [0.03, 0.07] (largest eigenvalue -52 at 0.05; +66 at 0.1,
where 20 % of the nominal MuJoCo ticks relaxed the condition and moved the period by 0.14 %).
So with the ``pd`` reference the CLF-QP applies feedback linearisation's torque wherever no motor
or contact constraint binds, and differs from it only where one does."""

DEFAULT_PENALTY = 1.0
"""Weight p of the relaxation delta^2 in the cost, against |mu - mu_ref|^2 (mu in rad/s^2, delta in the units
of dV/dt).  Not tuned: in a trial of four pushes at 1.5x the design peak (eps 0.1) p = 1 and p = 1e4 ended
alike in three and p = 1 better in the fourth."""

DEFAULT_FRICTION = 0.8
"""Friction coefficient the controller assumes for the stance foot's cone [-] (the default gait needs
0.38; the MJCF's foot has 2)."""

REFERENCES = ("pd", "min-norm")
"""The preferred output acceleration mu_ref of the cost (see the module docstring)."""

LABELS = ("stance_max", "stance_min", "swing_max", "swing_min", "normal_force", "friction_fwd", "friction_bwd")
"""The constraints by bit of the active-set mask: motor box (0-3), normal force (4), friction cone (5-6)."""

_NO_LIMIT = 1e6
"""The motor box used without a torque limit [N m] (keeps the polygon bounded; never reached)."""


def care_double_integrator() -> tuple[float, float, float, float]:
    """(p11, p12, p22, gamma): the CARE solution of one output channel's double integrator (Q = I,
    R = 1) and gamma = lambda_min(Q) / lambda_max(P)."""
    from scipy.linalg import solve_continuous_are

    P = solve_continuous_are(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]), np.eye(2), np.eye(1))
    return float(P[0, 0]), float(P[0, 1]), float(P[1, 1]), float(1.0 / np.linalg.eigvalsh(P).max())


class CLFQPController(Controller):
    """The relaxed RES-CLF-QP with motor box and stance-foot contact constraints (see the module).

    Args:
        model: Analytic model used by the controller (may differ from the plant).
        constraints: Virtual constraints of the gait.
        torque_limit: Motor torque limit L [N m] on both hip motors (None: no box).
        eps: RES-CLF rate parameter [s] (> 0).
        penalty: Weight p of delta^2 (> 0).
        friction: Friction coefficient of the stance-foot cone (> 0), or None for no cone.
        min_normal_force: Smallest normal force the QP allows [N] (>= 0), or None for no
            unilateral constraint.
        reference: ``"pd"`` or ``"min-norm"`` (:data:`REFERENCES`).
        kp, kd: Gains of the ``"pd"`` reference [1/s^2, 1/s].
        correction_phase: The impact-aware correction of the outputs (as in HZDController).

    Attributes (statistics since construction or :meth:`reset_stats`):
        ticks: Control evaluations.
        n_saturated: Ticks at which a motor-box constraint was active.
        n_contact: Ticks at which a contact constraint (normal force, cone) was active.
        n_relaxed: Ticks with delta > 0 (the CLF condition could not be met, or not cheaply).
        n_infeasible: Ticks at which the contact constraints excluded the whole box (solved on
            the box alone).
        delta_max: Largest relaxation delta.
        demand_peak: Largest motor torque of the QP's optimum without its linear constraints [N m].
        active_counts: Ticks each constraint of :data:`LABELS` was active.
    """

    def __init__(
        self,
        model: ThreeLinkModel,
        constraints: VirtualConstraints,
        torque_limit: float | None = None,
        eps: float = DEFAULT_EPS,
        penalty: float = DEFAULT_PENALTY,
        friction: float | None = DEFAULT_FRICTION,
        min_normal_force: float | None = 0.0,
        reference: str = "pd",
        kp: float = DEFAULT_GAINS.kp,
        kd: float = DEFAULT_GAINS.kd,
        correction_phase: float | None = DEFAULT_CORRECTION_PHASE,
    ) -> None:
        self.hzd = HZDController(model, constraints, kp=kp, kd=kd, correction_phase=correction_phase)
        self.model, self.vc = model, constraints
        self.torque_limit = _check_positive("torque_limit", torque_limit, allow_none=True)
        self.eps = _check_positive("eps", eps)
        self.penalty = _check_positive("penalty", penalty)
        self.friction = _check_positive("friction", friction, allow_none=True)
        if min_normal_force is not None and (
            isinstance(min_normal_force, bool)
            or not isinstance(min_normal_force, (int, float))
            or not math.isfinite(min_normal_force)
            or min_normal_force < 0
        ):
            raise SimulationError(f"controller 'min_normal_force' must be >= 0 and finite, got {min_normal_force!r}")
        self.min_normal_force = None if min_normal_force is None else float(min_normal_force)
        if reference not in REFERENCES:
            raise SimulationError(f"controller 'reference' must be one of {', '.join(REFERENCES)}, got {reference!r}")
        self.reference = reference
        p11, p12, p22, gamma = care_double_integrator()
        self._clf = (p11 / eps**2, p12 / eps, p22, gamma / eps)
        self._lp, self._bz, self._armed = law_array(self.hzd), bezier_array(self.hzd), None
        cp = np.zeros(CP_SIZE)
        if reference == "pd":
            cp[CP_KP], cp[CP_KD] = float(kp), float(kd)
        cp[CP_CLF : CP_RATE + 1] = self._clf
        cp[CP_L] = _NO_LIMIT if self.torque_limit is None else self.torque_limit
        cp[CP_PENALTY] = self.penalty
        cp[CP_FRICTION] = -1.0 if self.friction is None else self.friction
        cp[CP_FMIN] = -1.0 if self.min_normal_force is None else self.min_normal_force
        weight, mrho = float(model.m_total * model.params.g), float(model.m_total * model.rho)
        cp[CP_FORCE:CP_SIZE] = [*(float(x) for x in model._p1), weight, mrho]
        self._cp = cp
        self._plain = (self._lp.tolist(), self._bz.tolist(), cp.tolist())  # interpreted, floats beat numpy scalars
        self.reset_stats()

    @property
    def correction(self):
        """The armed impact-aware correction (or None)."""
        return self.hzd.correction

    def reset_stats(self) -> None:
        """Zero the statistics."""
        self.ticks = self.n_saturated = self.n_contact = self.n_relaxed = self.n_infeasible = 0
        self.delta_max = self.demand_peak = 0.0
        self.active_counts = [0] * len(LABELS)

    def stats(self) -> dict:
        """The statistics as a JSON-ready dict."""
        return {
            "ticks": self.ticks,
            "saturated_ticks": self.n_saturated,
            "contact_active_ticks": self.n_contact,
            "relaxed_ticks": self.n_relaxed,
            "infeasible_ticks": self.n_infeasible,
            "delta_max": self.delta_max,
            "demand_peak_motor_torque": self.demand_peak,
            "active_counts": dict(zip(LABELS, self.active_counts)),
        }

    def on_impact(self, q_plus: np.ndarray, dq_plus: np.ndarray) -> None:
        """Arm the outputs' impact-aware correction for the step starting at (q+, dq+)."""
        self.hzd.on_impact(q_plus, dq_plus)

    def phase(self, q1: float) -> float:
        """Gait phase s(q1) of the virtual constraints."""
        return self.hzd.phase(q1)

    def torque(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """u = (u2, u3) [N m] (seed basis) at (q [rad], dq [rad/s])."""
        q = np.asarray(q, dtype=float)
        dq = np.asarray(dq, dtype=float)
        return np.array(self.law(*(float(v) for v in q), *(float(v) for v in dq)))

    def scalar(self) -> ScalarLaw:
        """The pure-float law (:meth:`law`)."""
        return self.law

    def _layouts(self, plain: bool = False) -> tuple:
        """(lp, bz, cp), the law's layout armed with the current impact-aware correction (as lists for the
        interpreted law)."""
        corr = self.hzd.correction
        if corr is not self._armed:
            self._armed = corr
            arm_law(self._lp, self.hzd)
            self._plain = (self._lp.tolist(), *self._plain[1:])
        return self._plain if plain else (self._lp, self._bz, self._cp)

    def law(self, q1: float, q2: float, q3: float, d1: float, d2: float, d3: float) -> tuple[float, float]:
        """u = (u2, u3) [N m] (seed basis): the QP's optimum (:func:`clf_qp_torque`), statistics updated."""
        core = _core()
        u2, u3, delta, active, status, demand = core((q1, q2, q3, d1, d2, d3), *self._layouts(core is clf_qp_torque))
        if not (math.isfinite(u2) and math.isfinite(u3)):
            # FloatingPointError: every engine turns it into a 'diverged' status
            raise FloatingPointError(f"non-finite torque at q=({q1}, {q2}, {q3}), dq=({d1}, {d2}, {d3})")
        self._count(delta, active, status, demand)
        return u2, u3

    def problem(self, q1: float, q2: float, q3: float, d1: float, d2: float, d3: float) -> tuple:
        """The QP at a state (plain Python, :func:`clf_qp_problem`'s tuple; for benches and checks)."""
        return clf_qp_problem((q1, q2, q3, d1, d2, d3), *self._layouts(plain=True))

    def _count(self, delta: float, active: int, status: int, demand: float) -> None:
        self.ticks += 1
        if status == qp.INFEASIBLE:
            self.n_infeasible += 1
        if active & 0b1111:
            self.n_saturated += 1
        if active & 0b1110000:
            self.n_contact += 1
        if delta > 0.0:
            self.n_relaxed += 1
            if delta > self.delta_max:
                self.delta_max = delta
        if active:
            for i in range(len(LABELS)):
                if active >> i & 1:
                    self.active_counts[i] += 1
        if demand > self.demand_peak:
            self.demand_peak = demand

    def __repr__(self) -> str:
        lim = "none" if self.torque_limit is None else f"{self.torque_limit:g} N m"
        return (
            f"CLFQPController(eps={self.eps:g}, penalty={self.penalty:g}, reference={self.reference}, "
            f"torque_limit={lim}, friction={self.friction}, {self.model!r})"
        )


# ------------------------------------------------------------------ the law on plain floats
CP_KP, CP_KD, CP_CLF, CP_RATE, CP_L, CP_PENALTY, CP_FRICTION, CP_FMIN, CP_FORCE, CP_SIZE = (
    0,
    1,
    2,
    5,
    6,
    7,
    8,
    9,
    10,
    15,
)
"""The QP's layout ``cp``: the reference's gains kp, kd (0, 0: min-norm) | (p11 / eps^2, p12 / eps, p22) and
gamma / eps of the RES-CLF | the motor limit L [N m] | the relaxation's weight | the friction coefficient and the
smallest normal force [N] (< 0: that constraint off) | the stance-force constants p0, p1, p2 [kg m], m g [N],
m rho [kg m]."""


def clf_qp_problem(x, lp, bz, cp):
    """The QP at x = (q, dq) in the output accelerations mu: (u0, u1, i00, i01, i10, i11, r0, r1, g0, g1, h, box,
    planes).

    ``lp``, ``bz``: the HZD law's layouts (:mod:`walker_mj.control.hzd_fast`: the controller model, the
    outputs and their correction); ``cp``: the QP's (:data:`CP_SIZE` entries).  Returns u = u0 + Ainv mu's u0
    and Ainv = (LgLf y)^-1, the reference mu_ref = r, the relaxed CLF row g . mu <= h + delta, the motor box's
    labelled corners in mu and the contact half-planes (a0, a1, b, label).
    """
    q1, q2, q3, d1, d2, d3 = x[0], x[1], x[2], x[3], x[4], x[5]
    k = lp[LP_INV_DTH]
    b0, b1, db0, db1, dd0, dd1 = constraint((q1 - lp[LP_Q1P]) * k, lp, bz)
    db0, db1 = db0 * k, db1 * k
    D00, D01, D02, D11, D12, D22, H0, H1, H2 = dynamics(q1, q2, q3, d1, d2, d3, lp)
    cof = cofactors(D00, D01, D02, D11, D12, D22)
    A00, A01, A02, A11, A12, A22, inv = cof
    lie = decoupling(d1, (db0, db1, dd0 * k * k, dd1 * k * k), cof, (H0, H1, H2))
    y0, y1 = q2 - b0, q3 - b1
    v0, v1 = d2 - db0 * d1, d3 - db1 * d1
    # the law is affine in the commanded output acceleration: u(v) = Ainv (v - Lf^2 y)
    u0, u1 = output_torque((b0 - b0, b1 - b1, v0, v1), lie, 0.0, 0.0)
    a0, a1 = output_torque(((b0 - 1.0) - b0, b1 - b1, v0, v1), lie, 1.0, 0.0)
    c0, c1 = output_torque((b0 - b0, (b1 - 1.0) - b1, v0, v1), lie, 1.0, 0.0)
    i00, i01, i10, i11 = a0 - u0, c0 - u0, a1 - u1, c1 - u1
    # the RES-CLF row LgV mu <= -LfV - rate V + delta
    ca, cb, cc, rate = cp[CP_CLF], cp[CP_CLF + 1], cp[CP_CLF + 2], cp[CP_RATE]
    V = ca * (y0 * y0 + y1 * y1) + 2.0 * cb * (y0 * v0 + y1 * v1) + cc * (v0 * v0 + v1 * v1)
    g0, g1 = 2.0 * (cb * y0 + cc * v0), 2.0 * (cb * y1 + cc * v1)
    h = -2.0 * (ca * (y0 * v0 + y1 * v1) + cb * (v0 * v0 + v1 * v1)) - rate * V
    box = motor_box(u0, u1, (i00, i01, i10, i11), cp[CP_L])
    planes = [(0.0, 0.0, 0.0, 0)]
    planes.pop()
    friction, fmin = cp[CP_FRICTION], cp[CP_FMIN]
    if friction >= 0.0 or fmin >= 0.0:
        fx, fy, ax, ay, bx, by = contact_rows(x, (u0, u1, i00, i01, i10, i11), cof, (H0, H1, H2), cp)
        if fmin >= 0.0:
            planes.append((-ay, -by, fy - fmin, 4))
        if friction >= 0.0:
            planes.append((ax - friction * ay, bx - friction * by, friction * fy - fx, 5))
            planes.append((-ax - friction * ay, -bx - friction * by, friction * fy + fx, 6))
    kp, kd = cp[CP_KP], cp[CP_KD]
    return u0, u1, i00, i01, i10, i11, -kp * y0 - kd * v0, -kp * y1 - kd * v1, g0, g1, h, box, planes


def motor_box(u0, u1, inv_map, L):
    """The motor box |tau_stance|, |tau_swing| <= L in the output accelerations mu (tau = tau0 + T mu): its four
    corners, each with the label of the edge to the next one."""
    i00, i01, i10, i11 = inv_map
    ts0, tw0 = -(u0 + u1), u0
    T00, T01, T10, T11 = -(i00 + i10), -(i01 + i11), i00, i01
    det = T00 * T11 - T01 * T10
    return [
        ((T11 * (L - ts0) - T01 * (L - tw0)) / det, (T00 * (L - tw0) - T10 * (L - ts0)) / det, 2),
        ((T11 * (-L - ts0) - T01 * (L - tw0)) / det, (T00 * (L - tw0) - T10 * (-L - ts0)) / det, 1),
        ((T11 * (-L - ts0) - T01 * (-L - tw0)) / det, (T00 * (-L - tw0) - T10 * (-L - ts0)) / det, 3),
        ((T11 * (L - ts0) - T01 * (-L - tw0)) / det, (T00 * (-L - tw0) - T10 * (L - ts0)) / det, 0),
    ]


def contact_rows(x, affine, cof, H, cp):
    """(fx, fy, ax, ay, bx, by): the stance force F = f + (a, b) mu [N] at mu = 0 and its columns in mu.

    The stance force is affine in ddq, ddq = D^-1 (B u - H) affine in mu; ``affine`` = (u0, u1, i00, i01, i10,
    i11) is the law's u = u0 + Ainv mu, ``cof`` D^-1 (:func:`~walker_mj.model.scalar_form.cofactors`), ``H`` the
    bias.
    """
    q1, q2, q3, d1, d2, d3 = x[0], x[1], x[2], x[3], x[4], x[5]
    u0, u1, i00, i01, i10, i11 = affine
    A00, A01, A02, A11, A12, A22, inv = cof
    H0, H1, H2 = H
    p0, p1, p2, weight, mrho = cp[CP_FORCE], cp[CP_FORCE + 1], cp[CP_FORCE + 2], cp[CP_FORCE + 3], cp[CP_FORCE + 4]
    e0, e1, e2 = -H0, u0 - H1, u1 - H2
    x0 = (A00 * e0 + A01 * e1 + A02 * e2) * inv
    x1 = (A01 * e0 + A11 * e1 + A12 * e2) * inv
    x2 = (A02 * e0 + A12 * e1 + A22 * e2) * inv
    fx, fy = stance_force(q1, q2, q3, d1, d2, d3, x0, x1, x2, p0, p1, p2, weight, mrho)
    a1 = x0 + (A01 * i00 + A02 * i10) * inv
    a2 = x1 + (A11 * i00 + A12 * i10) * inv
    a3 = x2 + (A12 * i00 + A22 * i10) * inv
    ax, ay = stance_force(q1, q2, q3, d1, d2, d3, a1, a2, a3, p0, p1, p2, weight, mrho)
    a1 = x0 + (A01 * i01 + A02 * i11) * inv
    a2 = x1 + (A11 * i01 + A12 * i11) * inv
    a3 = x2 + (A12 * i01 + A22 * i11) * inv
    bx, by = stance_force(q1, q2, q3, d1, d2, d3, a1, a2, a3, p0, p1, p2, weight, mrho)
    return fx, fy, ax - fx, ay - fy, bx - fx, by - fy


def clf_qp_torque(x, lp, bz, cp):
    """(u2, u3, delta, active, status, demand): the CLF-QP's seed-basis torque [N m] at x = (q, dq).

    The arguments are :func:`clf_qp_problem`'s.  ``active`` is the bit mask of :data:`LABELS`, ``status``
    :func:`~walker_mj.control.qp.solve`'s (where the contact half-planes exclude the whole box it is solved on
    the box alone), ``demand`` the larger motor torque of the optimum without the linear constraints.
    """
    u0, u1, i00, i01, i10, i11, r0, r1, g0, g1, h, box, planes = clf_qp_problem(x, lp, bz, cp)
    penalty = cp[CP_PENALTY]
    m0, m1, delta, active, status = solve(r0, r1, g0, g1, h, penalty, box, planes)
    if status == INFEASIBLE:
        m0, m1, delta, active, _ = solve(r0, r1, g0, g1, h, penalty, box, planes[:0])
    w0, w1 = unconstrained(r0, r1, g0, g1, h, penalty)
    w2, w3 = u0 + i00 * w0 + i01 * w1, u1 + i10 * w0 + i11 * w1
    demand = max(abs(w2 + w3), abs(w2))
    return u0 + i00 * m0 + i01 * m1, u1 + i10 * m0 + i11 * m1, delta, active, status, demand


_CORE = None


def _core():
    """:func:`clf_qp_torque`, compiled with numba where it is installed (else the plain function)."""
    global _CORE
    if _CORE is None:
        qp_chain = (qp.clip, qp._f, qp._clamp, qp._edge_min, qp.unconstrained, qp._inside, qp._feasible, qp.solve)
        own = (stance_force, motor_box, contact_rows, clf_qp_problem, clf_qp_torque)
        _CORE = compile_chain((*hzd_fast.CHAIN, *qp_chain, *own))["clf_qp_torque"]
    return _CORE
