"""The walking loop's rules, shared by every engine: :class:`WalkOptions` (arming, scuffs, the
impact's end, falls, the orbit check), the designed orbit a walk is judged against
(:class:`OrbitReference`) and the judgement itself (:func:`classify_orbit`).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from walker_mj.exceptions import SimulationError

IMPACT_TORQUES = ("zero", "hold", "old")


def _real(v) -> bool:
    return not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)


def check_options(opt, positive=(), nonneg=(), positive_or_none=()) -> None:
    """Raise :class:`SimulationError` naming the first field of ``opt`` that is not a finite number
    > 0 (``positive``), >= 0 (``nonneg``), or > 0 or None (``positive_or_none``)."""
    for name in positive:
        v = getattr(opt, name)
        if not (_real(v) and v > 0):
            raise SimulationError(f"option '{name}' must be positive, got {v!r}")
    for name in nonneg:
        v = getattr(opt, name)
        if not (_real(v) and v >= 0):
            raise SimulationError(f"option '{name}' must be >= 0, got {v!r}")
    for name in positive_or_none:
        v = getattr(opt, name)
        if v is not None and not (_real(v) and v > 0):
            raise SimulationError(f"option '{name}' must be positive or None, got {v!r}")


@dataclasses.dataclass
class WalkOptions:
    """The walking loop's rules, one set for every contact engine (the engine's own settings
    are elsewhere: :class:`~walker_mj.sim.mujoco_settings.MujocoSettings`, ``DrakeContact``).

    Attributes:
        impact_end: The impact ends once the new foot's normal velocity is below this
            fraction of its approach speed while it is on the floor [-].
        impact_max: Longest impact [s]; the switch happens then anyway (recorded).  A loss of
            the new stance foot's contact within this time after the switch is a bounce.
        impact_torque: Torque between first contact and the switch: "zero", "hold" or "old".
        release_at_contact: Switch the old stance foot's floor collision off at the swing
            foot's first contact (the ideal impact's assumption: it leaves without an
            impulse); False keeps it until the stance switch.
        t_max_step: Longest step before the run stops with ``no_impact`` [s].
        fall_height: The run ``fell`` when the hip is below this fraction of r.
        torso_limit: The run ``fell`` when |torso angle from upright| exceeds this [rad].
        scuff_depth: The run is ``scuffed`` when the unarmed swing foot's lowest point is
            more than this below the stance foot's own (the floor as the loaded stance
            foot has pressed it, so a soft floor's sinking is not a scuff) [m] (None: off).
        fine_zone: Armed swing foot height below which physics steps are taken one by one [m].
        impulse_window: Time from first contact over which the touchdown foot's contact
            force is integrated into the recorded impulse [s].
        orbit_tail: Steps at the end of the walk that decide ``ok`` vs ``other_orbit``.
        orbit_spread: Largest per-step period spread (max - min) / mean over the tail [-].
        orbit_period: Largest |period / ideal period - 1| of the tail's mean [-].
        orbit_dq1: Largest |dq1- / ideal dq1- - 1| of the tail's mean [-].
        record_traj: Keep the sampled trajectory (one sample per control period, at the
            start of the period): the ideal engine's keys ``t, q, dq, u, stance, foot_x, s``
            plus ``foot_z`` (stance foot point height [m]) and ``qpos`` (N, 5).
    """

    impact_end: float = 0.05
    impact_max: float = 0.05
    impact_torque: str = "zero"
    release_at_contact: bool = True
    t_max_step: float = 2.0
    fall_height: float = 0.5
    torso_limit: float = 0.5 * math.pi
    scuff_depth: float | None = 5e-3
    fine_zone: float = 0.02
    impulse_window: float = 0.01
    orbit_tail: int = 10
    orbit_spread: float = 0.005
    orbit_period: float = 0.01
    orbit_dq1: float = 0.02
    record_traj: bool = True

    def validate(self) -> None:
        """Raise :class:`SimulationError` naming the first bad field."""
        check_options(self, positive=("impact_end", "impact_max", "t_max_step", "fall_height", "torso_limit",
                                      "fine_zone", "orbit_spread", "orbit_period", "orbit_dq1"),
                      nonneg=("impulse_window",), positive_or_none=("scuff_depth",))
        if isinstance(self.orbit_tail, bool) or not isinstance(self.orbit_tail, int) or self.orbit_tail < 1:
            raise SimulationError(f"option 'orbit_tail' must be a positive integer, got {self.orbit_tail!r}")
        if self.impact_torque not in IMPACT_TORQUES:
            raise SimulationError(f"option 'impact_torque' must be one of {', '.join(IMPACT_TORQUES)}, "
                                  f"got {self.impact_torque!r}")


@dataclasses.dataclass(frozen=True)
class OrbitReference:
    """The designed orbit a walk is checked against: the ideal fixed point's period [s] and dq1- [rad/s]."""

    period: float
    dq1_minus: float

    @classmethod
    def from_gait(cls, gait) -> OrbitReference | None:
        """The gait's own fixed point (None when the gait file carries no period)."""
        T = gait.metrics.get("step_period") if isinstance(gait.metrics, dict) else None
        if T is None or not math.isfinite(float(T)) or T <= 0:
            return None
        return cls(period=float(T), dq1_minus=float(gait.dq_minus[0]))


def classify_orbit(steps: list, reference: OrbitReference | None, opt: "WalkOptions") -> dict:
    """Whether the last steps are the designed orbit (JSON-ready; ``on_orbit`` None without a reference).

    Decided over the last ``min(orbit_tail, n // 2)`` steps (at least 1): the per-step
    period spread, and the tail's mean period and dq1- against the reference.
    """
    n = len(steps)
    if not n:
        return {"on_orbit": None, "reason": "no steps"}
    tail = steps[-max(1, min(opt.orbit_tail, n // 2)):]
    T = np.array([s.period for s in tail])
    dq1 = np.array([s.dq1_minus for s in tail])
    out = {"tail": len(tail), "period": float(T.mean()), "dq1_minus": float(dq1.mean()),
           "period_spread": float((T.max() - T.min()) / T.mean())}
    if reference is None:
        return out | {"on_orbit": None, "reason": "no reference orbit given"}
    out["period_rel_error"] = float(T.mean() / reference.period - 1.0)
    out["dq1_minus_rel_error"] = float((dq1.mean() - reference.dq1_minus) / abs(reference.dq1_minus))  # as the report
    why = []
    if out["period_spread"] > opt.orbit_spread:
        why.append(f"per-step period spread {100 * out['period_spread']:.2f} % > {100 * opt.orbit_spread:g} %")
    if abs(out["period_rel_error"]) > opt.orbit_period:
        why.append(f"period {100 * out['period_rel_error']:+.2f} % from the ideal (limit {100 * opt.orbit_period:g} %)")
    if abs(out["dq1_minus_rel_error"]) > opt.orbit_dq1:
        why.append(f"dq1- {100 * out['dq1_minus_rel_error']:+.2f} % from the ideal (limit {100 * opt.orbit_dq1:g} %)")
    return out | {"on_orbit": not why, "reason": "; ".join(why)}
