"""Per-step records and run results shared by both engines (compared line by line)."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from walker_mj.provenance import stamp

ARM_DISTANCE = 0.1
"""Impact guard arming [m]: the swing foot's impact counts only once it is this far
ahead of the stance foot (past mid-stance).  Both engines use this one value: the
ideal model ignores the floor for the swing foot before, and MuJoCo enables the
swing foot's floor collision only after."""


def _clean(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    return value


@dataclasses.dataclass
class StepRecord:
    """One step, from one touchdown to the next.

    Attributes:
        index: Step number, from 0.
        t_touchdown: Time of the touchdown that ends the step [s].
        period: Duration of the step [s].
        step_length: Horizontal distance from stance foot to the new stance foot [m].
        dq1_minus: Stance-leg rate just before touchdown [rad/s].
        q_minus: Configuration just before touchdown (seed coordinates) [rad].
        dq_minus: Joint rates just before touchdown [rad/s].
        peak_torque: Largest motor torque max(|tau_stance|, |tau_swing|) during the step [N m].
        peak_normal_force: Largest stance vertical ground force during the step [N].
        slip: True slip of the stance foot's rolling contact point over the stance phase,
            from the end of its own impact to its release at this step's touchdown [m] (0 ideal).
        impulse: Impulse on the touching-down foot (horizontal, vertical) [N s].
        impact_duration: First contact to the end of this step's impact [s] (0 ideal).
        bounces: Times the touching-down foot lost contact during the impact or in the rebound
            right after it (within ``MujocoOptions.impact_max`` of the switch) (0 ideal).
        impact_slip: Slip of the touching-down foot's rolling contact point during the impact [m] (0 ideal).
        stance_off_time: Time during the step with the stance foot off the floor (no contact
            force and its lowest point more than ``walker_mj.walk.plant.LIFT`` above the floor),
            sampled at the control period away from touchdowns [s] (0 ideal).

    ``peak_motor_torque`` is ``peak_torque`` under its other name (a read-only alias; run files written before
    this record had one value keep it under both names, and nothing reads it from files).
    """

    index: int
    t_touchdown: float
    period: float
    step_length: float
    dq1_minus: float
    q_minus: list
    dq_minus: list
    peak_torque: float
    peak_normal_force: float
    slip: float = 0.0
    impulse: list | None = None
    impact_duration: float = 0.0
    bounces: int = 0
    impact_slip: float = 0.0
    stance_off_time: float = 0.0

    @property
    def peak_motor_torque(self) -> float:
        """The step's largest hip motor torque [N m]: :attr:`peak_torque`."""
        return self.peak_torque

    def to_dict(self) -> dict:
        """JSON-ready dict."""
        return _clean(dataclasses.asdict(self))


@dataclasses.dataclass
class RunResult:
    """Result of a walk in any engine (``engine``, its name): its ``status``, one of
    :data:`walker_mj.walk.outcome.STATUSES` (the same meaning in every engine), the reason of a non-ok one
    (``message``), per-step records (``steps``), what the engine used (``info``) and the sampled trajectory
    (``traj``: arrays ``t`` [s], ``q`` (N, n) [rad], ``dq`` [rad/s], ``u`` (N, n - 1) [N m], ``stance`` (N,) leg
    index, ``foot_x`` (N,) stance-foot world x [m], ``s`` (N,) phase; the contact engines also ``foot_z``, ``qpos``).
    """

    engine: str
    status: str
    message: str = ""
    steps: list[StepRecord] = dataclasses.field(default_factory=list)
    traj: dict[str, np.ndarray] = dataclasses.field(default_factory=dict)
    info: dict[str, Any] = dataclasses.field(default_factory=dict)

    def __repr__(self) -> str:
        n = len(self.traj.get("t", ()))
        msg = f", message={self.message!r}" if self.message else ""
        return f"RunResult(engine={self.engine!r}, status={self.status!r}, n_steps={self.n_steps}, samples={n}{msg})"

    @property
    def n_steps(self) -> int:
        """Number of completed steps."""
        return len(self.steps)

    def column(self, name: str) -> np.ndarray:
        """One per-step field as an array (e.g. ``period``)."""
        return np.array([getattr(s, name) for s in self.steps], dtype=float)

    def to_dict(self, with_traj: bool = False) -> dict:
        """JSON-ready dict of the run (trajectory optional), with the software and machine that made it
        (``provenance``: :func:`walker_mj.provenance.stamp`)."""
        out = {
            "engine": self.engine,
            "status": self.status,
            "message": self.message,
            "n_steps": self.n_steps,
            "steps": [s.to_dict() for s in self.steps],
            "info": _clean(self.info),
            "provenance": stamp(),
        }
        if with_traj:
            out["traj"] = _clean(self.traj)
        return out
