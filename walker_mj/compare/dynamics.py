"""MuJoCo against the analytic model, without contact: mass matrix, accelerations, energy.

Everything is compared in MuJoCo's coordinates through the exact coordinate change of
:mod:`walker_mj.sim.mujoco_model`: the five extended seed coordinates
``qe = (q1, q2, q3, x_st, z_st)`` (the stance-foot point free) satisfy ``qe_dot = J qvel``
with ``J = extended_jacobian(qpos)``, so

* MuJoCo's mass matrix must equal ``J^T De(q) J`` (plus the 1e-9 kg m^2 rotational
  inertias MuJoCo needs, reported separately);
* MuJoCo's free accelerations (contacts disabled) must satisfy
  ``J qacc + dJ/dt qvel = De^-1 (Be u - He)``;
* MuJoCo's energy (``mjENBL_ENERGY``, ``data.energy = (potential, kinetic)``) must equal
  the analytic ``0.5 qe_dot^T De qe_dot + V(q) + m_tot g z_st`` -- for a pinned foot this
  is ``ThreeLinkModel.energy(q, dq)`` shifted by the foot height -- and a passive free
  swing (no contact, no torque) must conserve it up to the integrator's error.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
from scipy.integrate import solve_ivp

from walker_mj.model.three_link import ThreeLinkModel
from walker_mj.params import WalkerParams
from walker_mj.sim import mujoco_model as mm

INTEGRATORS = {
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
}
"""MuJoCo integrators by lower-case name."""


def random_states(n: int, seed: int = 0) -> list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """``n`` reproducible random states (q [rad], dq [rad/s], foot [m], foot_vel [m/s], u [N m]).

    Configurations cover a walking range (|q1| <= 0.5, |q2| <= 1, torso within 0.6 rad of
    upright), rates up to 3 rad/s, foot velocities up to 1 m/s, torques up to 100 N m.
    """
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        q = np.array([rng.uniform(-0.5, 0.5), rng.uniform(-1.0, 1.0), math.pi + rng.uniform(-0.6, 0.6)])
        out.append(
            (
                q,
                rng.uniform(-3.0, 3.0, 3),
                rng.uniform(-1.0, 1.0, 2),
                rng.uniform(-1.0, 1.0, 2),
                rng.uniform(-100.0, 100.0, 2),
            )
        )
    return out


def rot_inertia_matrix() -> np.ndarray:
    """Mass-matrix contribution (5, 5) of the tiny rotational inertias in qpos coordinates [kg m^2]."""
    # angular rates of the four bodies: torso and torso mass (theta), legs (theta + psi_i)
    rows = [np.array([0, 0, 1, 0, 0.0])] * 2 + [np.array([0, 0, 1, 1, 0.0]), np.array([0, 0, 1, 0, 1.0])]
    return mm.ROT_INERTIA * sum(np.outer(a, a) for a in rows)


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    """max|a - b| / max|b| (max-norm relative error)."""
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def mass_matrix_error(params: WalkerParams | None = None, n: int = 20, seed: int = 0) -> dict:
    """Relative error of MuJoCo's mass matrix against ``J^T De J`` over random states, both stance legs.

    Returns:
        dict with ``max_rel_error`` (analytic point-mass model, the target quantity),
        ``max_rel_error_with_rot_inertia`` (after adding the known 1e-9 kg m^2 inertias),
        ``n_states``.
    """
    p = params or WalkerParams()
    w = mm.MujocoWalker(p, scene=False)
    model = ThreeLinkModel(p)
    M = np.zeros((5, 5))
    worst = worst_rot = 0.0
    states = random_states(n, seed)
    for k, (q, dq, foot, fv, _) in enumerate(states):
        stance = k % 2
        w.set_state(stance, q, dq, foot, fv)
        mujoco.mj_fullM(w.model, w.data, M)
        J = mm.extended_jacobian(w.data.qpos, stance, p.r)
        expected = J.T @ model.De(q) @ J
        worst = max(worst, _rel(M, expected))
        worst_rot = max(worst_rot, _rel(M, expected + rot_inertia_matrix()))
    return {"max_rel_error": worst, "max_rel_error_with_rot_inertia": worst_rot, "n_states": len(states)}


def free_acceleration_error(params: WalkerParams | None = None, n: int = 20, seed: int = 1) -> dict:
    """Relative error of MuJoCo's accelerations (contacts off, random torques) against the extended model.

    MuJoCo's ``qacc`` is mapped to ``qe'' = J qacc + dJ/dt qvel`` and compared with
    ``De^-1 (Be u - He)``; ``pinned_rel_error`` also compares the joint accelerations
    of the pinned model (``ThreeLinkModel.accel``) with MuJoCo's when the stance foot's
    acceleration is constrained to zero by construction (an equality-free check: the
    pinned accelerations follow from the extended ones by eliminating the foot rows).

    Returns:
        dict with ``max_rel_error``, ``pinned_rel_error``, ``n_states``.
    """
    p = params or WalkerParams()
    w = mm.MujocoWalker(p, scene=True)
    w.model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    model = ThreeLinkModel(p)
    worst = worst_pin = 0.0
    states = random_states(n, seed)
    for k, (q, dq, foot, fv, u) in enumerate(states):
        stance = k % 2
        w.data.ctrl[:] = mm.ctrl_from_u(u, stance)
        w.set_state(stance, q, dq, foot, fv)
        J = mm.extended_jacobian(w.data.qpos, stance, p.r)
        qe_dd = J @ w.data.qacc + mm.jdot_qvel(w.data.qpos, w.data.qvel, stance, p.r)
        Be_u = np.concatenate([model.B @ u, np.zeros(2)])
        De, He = model.De(q), model.He(q, dq)
        analytic = np.linalg.solve(De, Be_u - He)
        worst = max(worst, _rel(qe_dd, analytic))
        # pinned foot: eliminate the foot rows with the foot acceleration MuJoCo produced;
        # De_qq q'' + De_qf a_f + H_q = B u  ->  q'' = D^-1 (B u - H - A a_f)
        pinned = np.linalg.solve(De[:3, :3], model.B @ u - He[:3] - De[:3, 3:] @ qe_dd[3:])
        worst_pin = max(worst_pin, _rel(qe_dd[:3], pinned))
    return {"max_rel_error": worst, "pinned_rel_error": worst_pin, "n_states": len(states)}


def energy_error(params: WalkerParams | None = None, n: int = 20, seed: int = 2) -> dict:
    """MuJoCo's ``data.energy`` against ``ThreeLinkModel.energy`` at random states with the stance foot at rest.

    With the foot point at rest at height z_st the coordinate change gives
    ``E_mujoco = ThreeLinkModel.energy(q, dq) + m_tot g z_st`` (plus the kinetic energy of
    the 1e-9 kg m^2 inertias).

    Returns:
        dict with ``max_rel_error`` (relative to |E|) and ``max_abs_error`` [J].
    """
    p = params or WalkerParams()
    w = mm.MujocoWalker(p, scene=False)
    w.model.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    model = ThreeLinkModel(p)
    worst = worst_abs = 0.0
    for k, (q, dq, foot, _, _) in enumerate(random_states(n, seed)):
        w.set_state(k % 2, q, dq, foot, (0.0, 0.0))
        e_mj = float(w.data.energy[0] + w.data.energy[1])
        e_an = float(model.energy(q, dq)) + model.m_total * p.g * foot[1]
        worst_abs = max(worst_abs, abs(e_mj - e_an))
        worst = max(worst, abs(e_mj - e_an) / max(abs(e_an), 1e-12))
    return {"max_rel_error": worst, "max_abs_error": worst_abs, "n_states": n}


def analytic_energy(model: ThreeLinkModel, q, dq, foot, foot_vel) -> float:
    """Energy of the free (flying) robot in seed coordinates [J].

    ``0.5 qe_dot^T De qe_dot + V(q) + m_tot g z_st``; with ``foot_vel = 0`` it is
    ``ThreeLinkModel.energy(q, dq) + m_tot g z_st``.
    """
    qe_dot = np.concatenate([np.asarray(dq, float), np.asarray(foot_vel, float)])
    kin = 0.5 * qe_dot @ model.De(q) @ qe_dot
    return float(kin + model.potential(q) + model.m_total * model.params.g * foot[1])


@dataclasses.dataclass
class SwingResult:
    """A passive free swing in MuJoCo against the analytic extended model.

    Attributes:
        t: Sample times [s].
        energy_mujoco: MuJoCo's potential + kinetic energy at each sample [J].
        energy_analytic: Analytic energy of MuJoCo's state at each sample [J].
        energy_ideal: Analytic energy along the analytic model's own trajectory [J].
        state_error: max |qe - qe_analytic| over the swing (positions [m, rad]).
        rate_error: max |qe_dot - qe_dot_analytic| over the swing [rad/s, m/s].
    """

    t: np.ndarray
    energy_mujoco: np.ndarray
    energy_analytic: np.ndarray
    energy_ideal: np.ndarray
    state_error: float
    rate_error: float

    def metrics(self) -> dict:
        """JSON-ready figures: coordinate-change agreement, drift and trajectory errors."""
        e0 = self.energy_mujoco[0]
        return {
            "energy_initial": float(e0),
            "energy_map_max_abs_error": float(np.max(np.abs(self.energy_mujoco - self.energy_analytic))),
            "energy_map_max_rel_error": float(np.max(np.abs(self.energy_mujoco - self.energy_analytic)) / abs(e0)),
            "mujoco_energy_drift": float(np.max(np.abs(self.energy_mujoco - e0))),
            "mujoco_energy_drift_rel": float(np.max(np.abs(self.energy_mujoco - e0)) / abs(e0)),
            "analytic_energy_drift": float(np.max(np.abs(self.energy_ideal - self.energy_ideal[0]))),
            "state_error": self.state_error,
            "rate_error": self.rate_error,
            "duration": float(self.t[-1] - self.t[0]),
        }


def _extended_rhs(model: ThreeLinkModel):
    def rhs(t, x):
        q, dq = x[:3], x[5:8]
        qe_dot = x[5:]
        acc = np.linalg.solve(model.De(q), -model.He(q, dq))
        return np.concatenate([qe_dot, acc])

    return rhs


def free_swing(
    params: WalkerParams | None = None,
    duration: float = 0.5,
    timestep: float = 1e-4,
    integrator: str = "rk4",
    q0=None,
    dq0=None,
    foot_vel0=(0.3, 1.5),
) -> SwingResult:
    """Passive free swing (no contact, no torque) in MuJoCo and in the analytic extended model.

    The robot is thrown (foot velocity ``foot_vel0``) with its joints swinging; MuJoCo's
    energy flag reports ``data.energy`` at each step, compared with the analytic energy of
    the same state (exact coordinate change) and with the energy at the start (drift).  The
    analytic extended model is integrated with DOP853 (rtol 1e-12) for the trajectory error.

    Args:
        params: Physical parameters.
        duration: Length of the swing [s].
        timestep: MuJoCo timestep [s].
        integrator: "euler", "implicitfast", "implicit" or "rk4".
        q0, dq0: Initial seed state (default: a mid-stance-like pose with large rates).
        foot_vel0: Initial velocity of the stance-foot point [m/s].
    """
    p = params or WalkerParams()
    model = ThreeLinkModel(p)
    w = mm.MujocoWalker(p, scene=True, timestep=timestep)
    w.model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    w.model.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    w.model.opt.integrator = INTEGRATORS[integrator]
    q0 = np.array([0.2, -0.4, math.pi + 0.1]) if q0 is None else np.asarray(q0, float)
    dq0 = np.array([-1.5, 2.0, 1.0]) if dq0 is None else np.asarray(dq0, float)
    foot0 = np.array([0.0, 0.5])
    w.data.ctrl[:] = 0.0
    w.set_state(0, q0, dq0, foot0, foot_vel0)
    n = int(round(duration / timestep))
    t = np.empty(n + 1)
    e_mj = np.empty(n + 1)
    e_an = np.empty(n + 1)
    states = np.empty((n + 1, 10))
    for k in range(n + 1):
        if k:
            mujoco.mj_step(w.model, w.data)
            mujoco.mj_forward(w.model, w.data)  # energy of the new state (mj_step reports the old one)
        q, dq, foot, fv = w.seed_state(0)
        t[k] = w.data.time
        e_mj[k] = float(w.data.energy[0] + w.data.energy[1])
        e_an[k] = analytic_energy(model, q, dq, foot, fv)
        states[k] = np.concatenate([q, foot, dq, fv])
    x0 = np.concatenate([q0, foot0, dq0, foot_vel0])
    sol = solve_ivp(_extended_rhs(model), (0.0, t[-1]), x0, method="DOP853", rtol=1e-12, atol=1e-12, t_eval=t)
    ref = sol.y.T
    e_id = np.array([analytic_energy(model, x[:3], x[5:8], x[3:5], x[8:]) for x in ref])
    return SwingResult(
        t=t,
        energy_mujoco=e_mj,
        energy_analytic=e_an,
        energy_ideal=e_id,
        state_error=float(np.max(np.abs(states[:, :5] - ref[:, :5]))),
        rate_error=float(np.max(np.abs(states[:, 5:] - ref[:, 5:]))),
    )


def compare_dynamics(params: WalkerParams | None = None) -> dict:
    """All contact-free comparisons (mass matrix, accelerations, free swing) as one JSON-ready dict."""
    return {
        "mass_matrix": mass_matrix_error(params),
        "free_acceleration": free_acceleration_error(params),
        "energy_pinned": energy_error(params),
        "free_swing_rk4": free_swing(params).metrics(),
        "free_swing_implicitfast": free_swing(params, timestep=2e-4, integrator="implicitfast").metrics(),
    }
