"""Full-order Poincare map of the closed-loop hybrid system (controller included).

Section: the impact surface S = {swing foot on the ground, ahead of the stance
foot}.  With equal rigid legs the swing foot is on the ground ahead iff
q2 = -2 q1 (q1 < 0), so a point of S is the five-vector

    z = (q1, q3, dq1, dq2, dq3)     (pre-impact state, q2 = -2 q1).

P(z) applies the impact map, then integrates one step of the full closed-loop
single-support dynamics (:func:`walker_mj.sim.ideal.simulate_ideal` with an
:class:`~walker_mj.control.hzd.HZDController`) to the next impact.  The fixed
point is found by Newton's method on P(z) - z with a finite-difference Jacobian;
the eigenvalues of that Jacobian decide local exponential stability (all inside
the unit circle).  For high output gains one eigenvalue approaches the zero
dynamics' delta^2 and the others approach zero.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from walker_mj.control.gains import DEFAULT_GAINS, Gains
from walker_mj.control.hzd import HZDController
from walker_mj.exceptions import SimulationError
from walker_mj.gait.gaitfile import Gait
from walker_mj.model.three_link import ThreeLinkModel
from walker_mj.sim.compiled import step_batch
from walker_mj.sim.ideal import resolve_method, simulate_ideal


def state_to_z(q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """Section coordinates z = (q1, q3, dq1, dq2, dq3) of a pre-impact state."""
    return np.array([q[0], q[2], dq[0], dq[1], dq[2]], dtype=float)


def z_to_state(z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pre-impact state (q, dq) of section coordinates (q2 = -2 q1)."""
    z = np.asarray(z, dtype=float)
    return np.array([z[0], -2.0 * z[0], z[1]]), z[2:5].copy()


@dataclasses.dataclass
class PoincareResult:
    """Fixed point and linearisation of the full-order Poincare map.

    Attributes:
        z: Fixed point (q1, q3, dq1, dq2, dq3) [rad, rad/s].
        q_minus, dq_minus: The fixed point as a pre-impact state.
        residual: |P(z) - z| at the fixed point.
        jacobian: dP/dz (5, 5) by finite differences.
        eigenvalues: Its eigenvalues, sorted by decreasing modulus.
        iterations: Newton iterations used.
        period: Step duration on the fixed point [s].
        step_length: Step length on the fixed point [m].
    """

    z: np.ndarray
    q_minus: np.ndarray
    dq_minus: np.ndarray
    residual: float
    jacobian: np.ndarray
    eigenvalues: np.ndarray
    iterations: int
    period: float
    step_length: float

    @property
    def spectral_radius(self) -> float:
        """Largest eigenvalue modulus (< 1: locally exponentially stable)."""
        return float(np.max(np.abs(self.eigenvalues)))


class FullOrderMap:
    """The closed-loop Poincare map P on the impact surface.

    Args:
        model: Plant model (also used by the controller).
        controller: The HZD controller.
        rtol, atol: Integrator tolerances of each step.
        method: Ideal-engine method (see :func:`~walker_mj.sim.ideal.simulate_ideal`; "auto" by default).
    """

    def __init__(
        self,
        model: ThreeLinkModel,
        controller: HZDController,
        rtol: float = 1e-11,
        atol: float = 1e-11,
        method: str = "auto",
    ) -> None:
        self.model = model
        self.controller = controller
        self.rtol = rtol
        self.atol = atol
        self.method = method

    def step(self, z: np.ndarray) -> tuple[np.ndarray, float, float]:
        """One application of P: returns (P(z), step period [s], step length [m]).

        Raises:
            SimulationError: if the step does not end in an armed impact.
        """
        q_m, dq_m = z_to_state(z)
        q_p, dq_p, _ = self.model.impact(q_m, dq_m)
        self.controller.on_impact(q_p, dq_p)  # P starts with an impact: the controller sees it
        run = simulate_ideal(
            self.model,
            self.controller,
            q_p,
            dq_p,
            n_steps=1,
            rtol=self.rtol,
            atol=self.atol,
            sample_dt=0.05,
            method=self.method,
        )
        if run.status != "ok" or not run.steps:
            raise SimulationError(f"Poincare map: step did not complete ({run.status}: {run.message})")
        st = run.steps[0]
        return state_to_z(np.array(st.q_minus), np.array(st.dq_minus)), st.period, st.step_length

    def __call__(self, z: np.ndarray) -> np.ndarray:
        return self.step(z)[0]

    def batch(self, Z: np.ndarray) -> np.ndarray:
        """P at every row of Z (N, 5): one compiled call where the kernel runs, else one step each.

        Raises:
            SimulationError: if a step does not end in an armed impact.
        """
        Z = np.atleast_2d(np.asarray(Z, dtype=float))
        if resolve_method(self.method, self.controller) != "compiled":
            return np.array([self(z) for z in Z])
        post = [self.model.impact(*z_to_state(z))[:2] for z in Z]
        y, _, why = step_batch(
            self.model,
            self.controller,
            np.array([p[0] for p in post]),
            np.array([p[1] for p in post]),
            rtol=self.rtol,
            atol=self.atol,
        )
        bad = [w for w in why if w]
        if bad:
            raise SimulationError(f"Poincare map: step did not complete ({bad[0]})")
        return np.array([state_to_z(row[:3], row[3:]) for row in y])

    def jacobian(self, z: np.ndarray, h: float = 1e-6) -> np.ndarray:
        """Central-difference Jacobian dP/dz (5, 5): the 10 perturbed steps in one :meth:`batch`."""
        z = np.asarray(z, dtype=float)
        E = h * np.eye(5)
        P = self.batch(np.vstack([z + E, z - E]))
        return (P[:5] - P[5:]).T / (2 * h)

    def fixed_point(self, z0: np.ndarray, tol: float = 1e-10, max_iter: int = 20, h: float = 1e-6) -> PoincareResult:
        """Newton's method (chord variant) on P(z) - z from ``z0``.

        The Jacobian is computed at ``z0`` and reused while the iteration
        contracts; it is recomputed at the fixed point when the iterate moved
        noticeably, so the returned eigenvalues belong to the fixed point.

        Raises:
            SimulationError: if Newton does not converge to ``tol`` in ``max_iter`` steps.
        """
        z = np.asarray(z0, dtype=float).copy()
        J = self.jacobian(z, h)
        z_at_J = z.copy()
        last = np.inf
        for it in range(1, max_iter + 1):
            F = self(z) - z
            nF = float(np.linalg.norm(F))
            if nF < tol:
                break
            if nF > 0.5 * last:  # slow contraction: refresh the Jacobian
                J = self.jacobian(z, h)
                z_at_J = z.copy()
            last = nF
            z = z - np.linalg.solve(J - np.eye(5), F)
        else:
            raise SimulationError("Poincare map: Newton iteration did not converge")
        if np.linalg.norm(z - z_at_J) > 1e-5:
            J = self.jacobian(z, h)
        Pz, period, length = self.step(z)
        eig = np.linalg.eigvals(J)
        eig = eig[np.argsort(-np.abs(eig))]
        q_m, dq_m = z_to_state(z)
        return PoincareResult(
            z=z,
            q_minus=q_m,
            dq_minus=dq_m,
            residual=float(np.linalg.norm(Pz - z)),
            jacobian=J,
            eigenvalues=eig,
            iterations=it,
            period=period,
            step_length=length,
        )


def full_order_analysis(
    gait: Gait,
    kp: float = DEFAULT_GAINS.kp,
    kd: float = DEFAULT_GAINS.kd,
    tol: float = 1e-10,
    start: tuple[np.ndarray, np.ndarray] | None = None,
) -> PoincareResult:
    """Fixed point and eigenvalues of the full-order closed-loop map of a gait.

    Args:
        gait: The gait (its virtual constraints).
        kp, kd: Output-controller gains [1/s^2], [1/s] (the seed's by default).
        tol: Newton tolerance.
        start: Pre-impact state (q-, dq-) to start Newton from; default the gait's stored one.
    """
    model = ThreeLinkModel(gait.params)
    ctrl = gait.controller(Gains(kp, kd))
    fmap = FullOrderMap(model, ctrl)
    q0, dq0 = start if start is not None else (gait.q_minus, gait.dq_minus)
    return fmap.fixed_point(state_to_z(np.asarray(q0), np.asarray(dq0)), tol=tol)
