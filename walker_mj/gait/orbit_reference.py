"""The designed orbit a walk is checked against (:class:`OrbitReference`): the gait's own, read or computed once."""

from __future__ import annotations

import dataclasses
import math

AGREE = 1e-4
"""Largest relative difference between a gait file's period / dq1- and its computed fixed point
for the file to count as describing its own parameters [-]."""


def real(v) -> bool:
    return not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)


@dataclasses.dataclass(frozen=True)
class OrbitReference:
    """The designed orbit a walk is checked against: step ``period`` [s], stance-leg rate before touchdown
    ``dq1_minus`` [rad/s], ``step_length`` [m] and the largest |Fx / Fy| the stance foot needs, ``friction_ratio``
    (None: unknown); ``source``: ``"gait file"`` (its metrics agree with its parameters) or ``"zero dynamics"``
    (computed from the constraints and the parameters), ``note``: why the file's own figures were not used."""

    period: float
    dq1_minus: float
    step_length: float | None = None
    friction_ratio: float | None = None
    source: str = "gait file"
    note: str = ""

    @classmethod
    def from_gait(cls, gait, fixed: tuple | None = None) -> OrbitReference | None:
        """The gait's designed orbit for its own parameters: ``fixed`` (period [s], dq1- [rad/s], step length [m],
        largest |Fx / Fy|) is its zero dynamics' orbit (:func:`walker_mj.gait.robot_gait.orbit_reference` computes
        it), checked against the file's own figures; None when there is none and the file gives no usable period."""
        metrics = gait.metrics if isinstance(gait.metrics, dict) else {}
        T_file, dq1_file = metrics.get("step_period"), float(gait.dq_minus[0])
        file_ok = real(T_file) and T_file > 0 and math.isfinite(dq1_file) and dq1_file != 0.0
        if fixed is None:
            length, mu = ratio(metrics.get("step_length")), ratio(metrics.get("max_friction_ratio"))
            return cls(float(T_file), dq1_file, length, mu) if file_ok else None
        T, dq1, length, mu = fixed
        note = file_misfit(T_file, dq1_file, T, dq1)
        if file_ok and not note:
            return cls(float(T_file), dq1_file, ratio(metrics.get("step_length")) or length, mu)
        return cls(T, dq1, length, mu, source="zero dynamics", note=note)

    def to_dict(self) -> dict:
        """JSON-ready dict."""
        return dataclasses.asdict(self)


def file_misfit(T_file, dq1_file: float, T: float, dq1: float) -> str:
    """Why a gait file's recorded step_period ``T_file`` [s] and dq1- [rad/s] are not its parameters' fixed point
    (``T``, ``dq1``) ('' where both agree to :data:`AGREE`)."""
    if not (isinstance(T_file, (int, float)) and T_file > 0 and math.isfinite(T_file)):
        return f"the gait file gives no usable step_period ({T_file!r})"
    if abs(T_file / T - 1.0) <= AGREE and math.isfinite(dq1_file) and abs(dq1_file / dq1 - 1.0) <= AGREE:
        return ""
    return (
        f"the gait file's step_period {T_file:.4g} s and dq1- {dq1_file:.4g} rad/s are not its "
        f"parameters' fixed point ({T:.4g} s, {dq1:.4g} rad/s)"
    )


def ratio(v) -> float | None:
    """v as a float where it is a real positive number, else None."""
    return float(v) if real(v) and v > 0 else None
