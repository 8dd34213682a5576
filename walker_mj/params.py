"""Physical parameters of the planar three-link biped: the one source of truth.

The MJCF model, the analytic model, gait files and sweeps all take their numbers
from a :class:`WalkerParams`.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from pathlib import Path
from typing import Any, Mapping

from walker_mj.exceptions import ParamsError
from walker_mj.util.jsonfile import parse_json, read_json

_FIELDS = ("r", "l", "m", "m_hip", "m_torso", "g")
_OPTIONAL = ("foot_radius",)  # written to JSON only when not at its default (old files stay valid)


@dataclasses.dataclass(frozen=True)
class WalkerParams:
    """Point-mass parameters of the three-link biped (Westervelt/Grizzle values).

    Attributes:
        r: Leg length, hip to foot [m].
        l: Distance from the hip to the torso point mass [m].
        m: Point mass of each leg, located at r/2 from the hip [kg].
        m_hip: Point mass at the hip [kg].
        m_torso: Point mass of the torso [kg].
        g: Gravitational acceleration [m/s^2].
        foot_radius: Radius rho of each leg's circular-arc foot, centred on the leg axis
            at r - rho from the hip and rolling without slip in stance [m]; 0 (default)
            is the point foot.  Must be in [0, r).
    """

    r: float = 1.0
    l: float = 0.5
    m: float = 5.0
    m_hip: float = 15.0
    m_torso: float = 10.0
    g: float = 9.81
    foot_radius: float = 0.0

    def __post_init__(self) -> None:
        for name in _FIELDS:
            object.__setattr__(self, name, positive_number(getattr(self, name), f"parameter '{name}'"))
        rho = real_number(self.foot_radius, "parameter 'foot_radius'")
        if not 0.0 <= rho < self.r:
            raise ParamsError(f"parameter 'foot_radius' must be a number in [0, r), got {self.foot_radius!r}")
        object.__setattr__(self, "foot_radius", rho)

    @property
    def m_total(self) -> float:
        """Total mass 2 m + m_hip + m_torso [kg]."""
        return 2.0 * self.m + self.m_hip + self.m_torso

    def to_dict(self) -> dict[str, float]:
        """Return the parameters as a plain dict (the JSON schema; foot_radius only when > 0)."""
        out = {name: getattr(self, name) for name in _FIELDS}
        if self.foot_radius:
            out["foot_radius"] = self.foot_radius
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "WalkerParams":
        """Build parameters from a mapping with the six fields (and optionally foot_radius).

        Raises:
            ParamsError: on unknown keys, missing keys or invalid values.
        """
        if not isinstance(data, Mapping):
            raise ParamsError(f"parameters must be a JSON object, got {type(data).__name__}")
        unknown = sorted(set(data) - set(_FIELDS) - set(_OPTIONAL))
        if unknown:
            raise ParamsError(f"unknown parameter '{unknown[0]}' (expected {', '.join(_FIELDS + _OPTIONAL)})")
        missing = [name for name in _FIELDS if name not in data]
        if missing:
            raise ParamsError(f"missing parameter '{missing[0]}'")
        return cls(**{name: data[name] for name in _FIELDS + _OPTIONAL if name in data})

    @classmethod
    def from_json(cls, path_or_text: str | Path) -> "WalkerParams":
        """Load from a JSON file path (or a JSON string starting with '{')."""
        text = str(path_or_text)
        if not text.lstrip().startswith("{"):
            data = read_json(text, "parameter file", ParamsError)
            try:
                return cls.from_dict(data)
            except ParamsError as exc:
                raise ParamsError(f"parameter file '{text}': {exc}") from None
        return cls.from_dict(parse_json(text, "parameters", ParamsError))

    def replace(self, **changes: float) -> "WalkerParams":
        """Return a copy with some fields changed (validated)."""
        return dataclasses.replace(self, **changes)


def real_number(value: Any, what: str, error: type[Exception] = ParamsError) -> float:
    """``value`` as a finite float: any real number type (numpy's included), not a bool or a string.

    Raises:
        error: "<what> must be a finite number, got ..." (also for integers too large for a float).
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or type(value).__name__ == "bool_":
        raise error(f"{what} must be a number, got {value!r}")
    try:
        result = float(value)
    except (OverflowError, ValueError):
        result = math.inf
    if not math.isfinite(result):
        raise error(f"{what} must be a finite number, got {short_repr(value)}")
    return result


def positive_number(value: Any, what: str, error: type[Exception] = ParamsError) -> float:
    """``value`` as a positive finite float (see :func:`real_number`)."""
    result = real_number(value, what, error)
    if result <= 0.0:
        raise error(f"{what} must be positive and finite, got {value!r}")
    return result


def short_repr(value: Any) -> str:
    """``repr(value)``, cut to about 40 characters (for error messages)."""
    text = repr(value)
    return text if len(text) <= 40 else f"{text[:20]}...({len(text)} characters)"
