"""Gait-design constraints, evaluated on the closed-form zero dynamics.

Every constraint is written as ``g >= 0`` (inequalities) or ``h = 0``
(equalities), scaled to order one, and evaluated on the whole phase grid at once.
Two geometric facts are built in exactly by the parametrisation
(:mod:`walker_mj.gait.optimize`) rather than constrained:

* swing foot on the ground at s = 1: q2- = -2 q1- (equal rigid legs);
* both legs vertical together: with rigid legs of equal length the swing-foot
  height is 2 r sin(q2/2) sin(q1 + q2/2), so the foot can only get from behind the
  stance foot to in front of it through height zero at the instant q1 = 0 and
  q1 + q2 = 0.  With q1+ = -q1- that instant is s = 1/2, and b_q2(1/2) = 0.

The clearance profile past mid-stance is zero at s = 1/2 (quadratic onset) and at
s = 1 (quadratic too, so the foot may come down gently), with its peak
``clearance`` [m] at s = 3/4:  c(s) = clearance * 16 x^2 (1 - x)^2, x = 2 s - 1.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Mapping

import numpy as np

from walker_mj.exceptions import GaitError
from walker_mj.gait.gaitfile import MAX_DEGREE
from walker_mj.gait.zero_dynamics import ZeroDynamics
from walker_mj.model.actuation import BASES, DEFAULT_BASIS, in_basis


@dataclasses.dataclass(frozen=True)
class DesignSettings:
    """Settings of a gait design (all optional bounds are off when None).

    Attributes:
        degree: Bezier degree M (>= 4; default 8: with the exact eliminations M = 4 leaves 5 free
            parameters and no gait with 5 cm clearance).
        grid: Number of phase-grid points (odd).
        mu: Friction coefficient the stance force and the impact impulse must respect.
        clearance: Peak of the swing-foot clearance profile past mid-stance [m].
        speed: Required average speed [m/s] (equality), or None.
        speed_min, speed_max: Bounds on the average speed [m/s].
        torque_limit: Bound on every torque component along the step [N m], in ``torque_basis``.
        torque_basis: ``motor`` (the two hip motors, tau_stance and tau_swing; default) or
            ``seed`` (u2, u3 on q2, q3): the basis of the torque bound and of the cost
            (:mod:`walker_mj.model.actuation`).
        step_length_min, step_length_max: Bounds on the step length [m].
        touchdown_vx_max: Bound on |horizontal swing-foot velocity| at touchdown [m/s].
        touchdown_vy_max: Bound on the downward swing-foot speed at touchdown [m/s].
        touchdown_vy_min: Least downward swing-foot speed at touchdown [m/s] (> 0: it
            really lands).
        liftoff_vy_min: Least upward velocity of the new swing foot right after
            impact [m/s].
        delta2_min, delta2_max: Bounds on delta^2 (stability of the zero dynamics).
        fy_min: Least stance vertical force and impact vertical impulse as a
            fraction of the weight (force) [-].
        dq1_min: Least |dq1| along the step [rad/s] (the orbit must exist with margin).
        q1_minus_bounds: Bounds on q1- [rad].
    """

    degree: int = 8
    grid: int = 101
    mu: float = 0.6
    clearance: float = 0.05
    speed: float | None = None
    speed_min: float | None = None
    speed_max: float | None = None
    torque_limit: float | None = None
    torque_basis: str = DEFAULT_BASIS
    step_length_min: float | None = None
    step_length_max: float | None = None
    touchdown_vx_max: float | None = None
    touchdown_vy_max: float | None = None
    touchdown_vy_min: float = 0.05
    liftoff_vy_min: float = 0.02
    delta2_min: float = 0.01
    delta2_max: float = 0.9
    fy_min: float = 0.05
    dq1_min: float = 0.2
    q1_minus_bounds: tuple[float, float] = (-0.6, -0.08)

    def __post_init__(self) -> None:
        if isinstance(self.degree, bool) or not isinstance(self.degree, int) or self.degree < 4:
            raise GaitError(f"Bezier degree must be an integer >= 4, got {self.degree!r}")
        if self.degree > MAX_DEGREE:
            raise GaitError(f"Bezier degree {self.degree} is too high (at most {MAX_DEGREE})")
        if not (0.0 < self.mu <= 5.0):
            raise GaitError(f"friction coefficient must be in (0, 5], got {self.mu}")
        if not (0.0 <= self.clearance < 0.5):
            raise GaitError(f"clearance must be in [0, 0.5) m, got {self.clearance}")
        for name in (
            "speed",
            "speed_min",
            "speed_max",
            "torque_limit",
            "step_length_min",
            "step_length_max",
            "touchdown_vx_max",
            "touchdown_vy_max",
        ):
            v = getattr(self, name)
            if v is not None and not (np.isfinite(v) and v > 0):
                raise GaitError(f"setting '{name}' must be positive, got {v}")
        if self.torque_basis not in BASES:
            raise GaitError(f"setting 'torque_basis' must be one of {', '.join(BASES)}, got {self.torque_basis!r}")
        if not (0.0 <= self.delta2_min < self.delta2_max <= 1.0):
            raise GaitError("need 0 <= delta2_min < delta2_max <= 1")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        d = dataclasses.asdict(self)
        d["q1_minus_bounds"] = list(self.q1_minus_bounds)
        return d

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "DesignSettings":
        """Inverse of :meth:`to_dict` (unknown keys are an error).

        Settings recorded before the torque basis existed have no ``torque_basis``:
        they were designed in the seed basis, and are read as such.
        """
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - names)
        if unknown:
            raise GaitError(f"unknown design setting '{unknown[0]}'")
        d = dict(data)
        d.setdefault("torque_basis", "seed")
        if "q1_minus_bounds" in d:
            d["q1_minus_bounds"] = tuple(d["q1_minus_bounds"])
        return cls(**d)


def clearance_profile(s: np.ndarray, peak: float) -> np.ndarray:
    """Required swing-foot height [m]: 0 before mid-stance, peak * 16 x^2 (1-x)^2 after (x = 2s-1)."""
    s = np.asarray(s, dtype=float)
    x = np.clip(2.0 * s - 1.0, 0.0, 1.0)
    return peak * 16.0 * (x * (1.0 - x)) ** 2


def _masks(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Interior grid points before and after mid-stance (the exact zeros s=0, 1/2, 1 excluded)."""
    i = np.arange(n)
    mid = (n - 1) // 2
    return (i > 0) & (i < mid), (i > mid) & (i < n - 1)


def inequality_parts(zd: ZeroDynamics, settings: DesignSettings, weight: float) -> dict[str, np.ndarray]:
    """Named inequality constraints g >= 0 (scaled to order one), each an array.

    Args:
        zd: Zero dynamics of the candidate.
        settings: The design settings.
        weight: Robot weight m_tot g [N] (scales forces).
    """
    n = zd.s.size
    before, after = _masks(n)
    h = zd.foot[:, 1]
    prof = clearance_profile(zd.s, settings.clearance)
    mu = settings.mu
    Fx, Fy = zd.grf[:, 0], zd.grf[:, 1]
    Ix, Iy = zd.impulse
    v_scale = 1.0
    imp_scale = max(abs(Iy), 1e-3) + abs(Ix)
    out: dict[str, np.ndarray] = {
        # orbit exists with margin: dq1^2 = 2 zeta / I^2 >= dq1_min^2
        "dq1_margin": (2.0 * zd.zeta / zd.I**2 - settings.dq1_min**2),
        "inertia_positive": zd.I - 0.5,
        "delta_positive": np.array([zd.delta - np.sqrt(settings.delta2_min)]),
        "delta2_max": np.array([settings.delta2_max - zd.delta2]),
        "height_before_mid": h[before] / 0.01,
        "clearance_after_mid": (h[after] - prof[after]) / 0.01,
        "friction_plus": (mu * Fy - Fx) / weight,
        "friction_minus": (mu * Fy + Fx) / weight,
        "normal_force": Fy / weight - settings.fy_min,
        "impulse_friction_plus": np.array([(mu * Iy - Ix) / imp_scale]),
        "impulse_friction_minus": np.array([(mu * Iy + Ix) / imp_scale]),
        "impulse_normal": np.array([Iy / imp_scale - 0.05]),
        "liftoff": np.array([(zd.v_liftoff[1] - settings.liftoff_vy_min) / v_scale]),
        "touchdown_down": np.array([(-zd.v_touchdown[1] - settings.touchdown_vy_min) / v_scale]),
        "step_forward": np.array([zd.step_length - 0.05]),
    }
    if settings.torque_limit is not None:
        ul = settings.torque_limit
        tau = in_basis(zd.u, settings.torque_basis).ravel()
        out["torque"] = np.concatenate([(ul - tau) / ul, (ul + tau) / ul])
    if settings.speed_min is not None:
        out["speed_min"] = np.array([zd.speed - settings.speed_min])
    if settings.speed_max is not None:
        out["speed_max"] = np.array([settings.speed_max - zd.speed])
    if settings.step_length_min is not None:
        out["step_length_min"] = np.array([zd.step_length - settings.step_length_min])
    if settings.step_length_max is not None:
        out["step_length_max"] = np.array([settings.step_length_max - zd.step_length])
    if settings.touchdown_vx_max is not None:
        vx = zd.v_touchdown[0]
        out["touchdown_vx"] = np.array([settings.touchdown_vx_max - vx, settings.touchdown_vx_max + vx])
    if settings.touchdown_vy_max is not None:
        out["touchdown_vy"] = np.array([settings.touchdown_vy_max + zd.v_touchdown[1]])
    return out


def equality_parts(zd: ZeroDynamics, settings: DesignSettings) -> dict[str, np.ndarray]:
    """Named equality constraints h = 0."""
    out: dict[str, np.ndarray] = {}
    if settings.speed is not None:
        out["speed"] = np.array([zd.speed - settings.speed])
    return out


def constraint_report(zd: ZeroDynamics, settings: DesignSettings, weight: float, tol: float = 1e-6) -> dict[str, float]:
    """Smallest margin of each named constraint (negative: violated; equalities as -|h|)."""
    rep = {k: float(np.min(v)) if v.size else 0.0 for k, v in inequality_parts(zd, settings, weight).items()}
    rep.update({k: -float(np.max(np.abs(v))) for k, v in equality_parts(zd, settings).items()})
    return rep


def violations(zd: ZeroDynamics, settings: DesignSettings, weight: float, tol: float = 1e-6) -> list[str]:
    """Names of the constraints violated by more than ``tol`` (scaled units) on ``zd``'s grid, plus 'no_orbit'."""
    bad = [k for k, v in constraint_report(zd, settings, weight).items() if v < -tol]
    if not zd.exists:
        bad.insert(0, "no_orbit")
    return bad


CHECK_GRID = 1001
"""Phase-grid points on which a design's constraints are checked (10x the default design grid of 101): a bound
the optimiser meets at the design grid's nodes may be crossed between them (the 1.00 m/s library gait, designed
under 40 N m, peaks at 40.0248 N m between its nodes; at 1001 points the peak is read to 1e-6 N m)."""


CHECK_TOL = {"clearance_after_mid": 1e-3, "height_before_mid": 1e-3, "dq1_margin": 1e-3}
"""Tolerances of the check grid (scaled units) where it is not the design's 1e-6: the swing foot's clearance to
10 um (the contact's own resolution, ``sim.contact.LIFT``: next to the profile's quadratic zeros at s = 1/2 and 1
every library gait dips about 2 um under it between the design nodes) and the orbit's dq1 floor, itself a design
margin, to 1e-3 rad^2/s^2.  The torque bound, a motor's limit, is held to 1e-6 of itself."""

UNITS = {"torque": ("N m", "torque_limit"), "clearance_after_mid": ("m", 0.01), "height_before_mid": ("m", 0.01)}
"""How a scaled margin reads in its own unit: (unit, the scale or the setting that is the scale)."""


def _excess(name: str, margin: float, settings: DesignSettings) -> str:
    unit, scale = UNITS.get(name, ("scaled", 1.0))
    scale = getattr(settings, scale) if isinstance(scale, str) else scale
    return f"{name} by {-margin * scale:.3g} {unit}"


def check_design(design: ZeroDynamics, fine: ZeroDynamics, settings: DesignSettings, weight: float, tol: float = 1e-6):
    """The constraints of a design checked on its design grid (``design``) and on a fine grid (``fine``, normally
    :data:`CHECK_GRID` points; tolerances :data:`CHECK_TOL`), JSON-ready: ``violations`` (names, on either grid),
    ``grid`` and ``check_grid`` (the points of each), ``worst`` (name -> smallest margin on the fine grid, scaled
    units, for each violated one) and ``text`` (one line that says where it was checked and what failed, in the
    constraint's unit where it has one)."""
    bad = violations(design, settings, weight, tol)
    fine_report = constraint_report(fine, settings, weight)
    between = [k for k, v in fine_report.items() if v < -CHECK_TOL.get(k, tol) and k not in bad]
    worst = {k: fine_report[k] for k in (*bad, *between) if k in fine_report}
    text = f"constraints checked on the {design.s.size}-point design grid and a {fine.s.size}-point check grid: "
    if not bad and not between:
        text += "none violated"
    else:
        text += "violated " + ", ".join(_excess(k, worst[k], settings) if k in worst else k for k in (*bad, *between))
        if between:
            text += f" ({', '.join(between)} between the design grid's nodes only)"
    return {
        "violations": [*bad, *between],
        "grid": int(design.s.size),
        "check_grid": int(fine.s.size),
        "worst": worst,
        "text": text,
    }
