"""The figures of a generic gait's designed step (:class:`~walker_mj.gait.planar_hzd.PlanarZeroDynamics` at its
fixed point) under the three-link gait files' names, for any robot: what ``walker-mj evaluate`` reports and what
``walker-mj optimize`` writes into a three-link gait file."""

from __future__ import annotations

import numpy as np
from scipy.integrate import simpson

from walker_mj.gait.planar_hzd import PlanarZeroDynamics


def orbit_metrics(zd: PlanarZeroDynamics, basis: str = "motor") -> dict:
    """The zero dynamics' step at its fixed point: the figures of the three-link gait files, any robot (``cost_motor``
    and ``max_torque_motor`` on the motors, ``cost_seed`` and ``max_torque_seed`` on the actuated coordinates q[1:],
    the seed's (u2, u3) for its walker; ``cost`` and ``max_torque`` in ``basis``).

    Raises:
        ValueError: the zero dynamics do not cross the step (no orbit).
    """
    hzd, o = zd.hzd, zd.orbit()
    model, q = hzd.model, zd.q
    step = float(model.step_advance(q[-1]))
    per = hzd.dtheta / o["w"]  # dt / ds
    F, foot = o["force"], model.swing_foot(q)[..., 1]
    q_plus, dq_plus, impulse = model.impact(q[-1], o["dq"][-1])
    m = {
        "exists": 1.0,
        "step_length": step,
        "step_period": float(o["period"]),
        "speed": step / float(o["period"]),
        "torque_basis": basis,
        "cost_motor": float(o["cost"]) / step,
        "cost_seed": float(simpson(np.sum(o["u"] ** 2, axis=-1) * per, x=zd.s)) / step,
        "max_torque_motor": float(np.abs(o["tau"]).max()),
        "max_torque_seed": float(np.abs(o["u"]).max()),
        "delta2": float(zd.delta2),
        "min_clearance": float(foot.min()),
        "peak_swing_height": float(foot.max()),
        "max_friction_ratio": float(np.max(np.abs(F[:, 0] / F[:, 1]))),
        "min_normal_force": float(F[:, 1].min()),
        "impulse_x": float(impulse[0]),
        "impulse_y": float(impulse[1]),
        "impulse_friction_ratio": float(abs(impulse[0] / impulse[1])),
        "dq1_minus": float(o["dq"][-1][0]),
        "dq1_plus": float(dq_plus[0]),
        "min_dq1": float(np.abs(o["dq"][:, 0]).min()),
        "max_torque_per_motor": np.abs(o["tau"]).max(axis=0).tolist(),
        "mechanical_cot": _mechanical_cot(model, o, per, zd.s, step),
        **_foot_speeds(model, q[-1], o["dq"][-1], q_plus, dq_plus),
    }
    m["cost"], m["max_torque"] = m[f"cost_{basis}"], m[f"max_torque_{basis}"]
    return m


def _foot_speeds(model, q_minus, dq_minus, q_plus, dq_plus) -> dict:
    """The swing foot's velocity at touchdown and the new swing foot's vertical speed at lift-off [m/s]."""
    v = model.point_velocity("swing_foot", q_minus, dq_minus)
    lift = model.point_velocity("swing_foot", q_plus, dq_plus)
    return {"touchdown_vx": float(v[0]), "touchdown_vy": float(v[1]), "liftoff_vy": float(lift[1])}


def _mechanical_cot(model, orbit: dict, dt_ds: np.ndarray, s: np.ndarray, step: float) -> float:
    """Mechanical cost of transport: every motor's int |tau_k w_k| dt / (m g L) [-], w = B_motor^T dq the motor's own
    joint rate (positive and negative work both count); NaN for a step of zero length."""
    if step == 0.0:
        return float("nan")
    rates = np.asarray(orbit["dq"]) @ model.B_motor
    power = np.sum(np.abs(orbit["tau"] * rates), axis=-1)
    return float(simpson(power * dt_ds, x=s)) / (model.m_total * model.g * step)
