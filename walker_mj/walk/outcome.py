"""What a run's status means, decided once for every engine (ideal, MuJoCo, Drake).

A run first ends the engine's own way: it walked every step (the engine says ``ok``) or it
stopped with a failure (``fell``, ``no_impact``, ``diverged``, ``scuffed``, ``lost_contact``).
A walk of every step is then judged here, by :func:`conclude`, in this order:

1. ``bouncing``: the stance foot left the floor (over the orbit tail, more than
   :attr:`OrbitRule.airborne_limit` per step), on any floor, unless it also slid on a floor with less
   friction than the gait needs (then ``slipping``) (contact engines only);
2. ``slipping``: the stance foot slid (over the orbit tail, more than :attr:`OrbitRule.slip_limit`
   per step), on any floor (contact engines only; the message names the friction the gait needs and
   the floor's);
3. ``other_orbit``: the tail is not the designed orbit (:func:`classify_orbit`);
4. ``saturated``: the motors were clipped at their torque limit (on the designed orbit);
5. ``ok``: the designed walk, within the motor limit.

The designed orbit (:class:`~walker_mj.gait.orbit_reference.OrbitReference`) is the fixed point of the gait's zero dynamics on the generic
model of the gait file's own parameters (:attr:`~walker_mj.gait.robot_gait.RobotGait.orbit`); the file's ``metrics.step_period`` is used only when
it agrees with that fixed point.  Exit codes of the commands follow :func:`exit_code`.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from walker_mj.gait.orbit_reference import OrbitReference
from walker_mj.gait.orbit_reference import real as _real

STATUSES = (
    "ok",
    "saturated",
    "slipping",
    "bouncing",
    "other_orbit",
    "fell",
    "no_impact",
    "diverged",
    "scuffed",
    "lost_contact",
)
"""Every status of a run: the first five walked every step (see the module docstring), the rest end the run early
(``lost_contact``: the ideal engine's pinned stance foot would lift off or slip)."""

COMPLETED = ("ok", "saturated", "slipping", "bouncing", "other_orbit")
"""The statuses of a run that walked every requested step."""

IMPACT_TORQUES = ("zero", "hold", "old")
"""Torque of the contact engines between first contact and the stance switch."""


def completed(status: str) -> bool:
    """Whether a run with this status walked every requested step."""
    return status in COMPLETED


def exit_code(status: str) -> int:
    """A walking command's exit code: 0 ``ok``; 3 every step walked but not the designed walk
    (``saturated``, ``slipping``, ``bouncing``, ``other_orbit``); 1 the walk ended early."""
    if status == "ok":
        return 0
    return 3 if completed(status) else 1


def worst_exit_code(statuses) -> int:
    """The exit code of a command that walked several runs: 1 if any ended early, else 3 if any is
    not the designed walk, else 0."""
    codes = {exit_code(s) for s in statuses}
    return 1 if 1 in codes else (3 if 3 in codes else 0)


def verdict_line(engine: str, status: str, n_done: int, n_steps: int, message: str) -> str:
    """The one stderr line of a walk that is not ``ok`` (the wording every command uses)."""
    if completed(status):
        return (
            f"walker-mj: warning: the {engine} run walked all {n_done} steps, but not the designed walk: "
            f"{status} ({message})"
        )
    return f"walker-mj: error: the {engine} run ended early after {n_done} of {n_steps} steps: {status} ({message})"


@dataclasses.dataclass(frozen=True)
class OrbitRule:
    """When a walk of every step is the designed one (the same numbers in every engine).

    Attributes:
        orbit_tail: Steps at the end of the walk that decide (at most half the walk) [-].
        orbit_spread: Largest per-step period spread (max - min) / mean over the tail [-].
        orbit_period: Largest |period / designed period - 1| of the tail's mean [-].
        orbit_dq1: Largest |dq1- / designed dq1- - 1| of the tail's mean [-].
        slip_limit: Largest mean |slip| of the stance foot per step over the tail [m] (beyond: ``slipping``).
        airborne_limit: Largest mean time per step the stance foot is off the floor over the tail [s] (beyond:
            ``bouncing``).
    """

    orbit_tail: int = 10
    orbit_spread: float = 0.005
    orbit_period: float = 0.01
    orbit_dq1: float = 0.02
    slip_limit: float = 5e-4
    airborne_limit: float = 1e-3


def _tail(steps: list, rule) -> list:
    return steps[-max(1, min(rule.orbit_tail, len(steps) // 2)) :]


QUANTUM_STEPS = 1
"""Timesteps of period spread that a time-stepping engine's clock alone gives a truly periodic walk [-]: its
touchdowns fall on the timestep grid, so each period is a whole number of timesteps, the floor or the ceiling
of the true one (a spread of one timestep)."""


def spread_allowance(rule, period: float, timestep: float | None) -> float:
    """The largest per-step period spread the orbit rule allows [-]: ``rule.orbit_spread``, widened on a
    time-stepping engine to :data:`QUANTUM_STEPS` timesteps of the period where those are more (the
    resolution of its periods: a smaller allowance would judge the clock, not the walk)."""
    if timestep is None or not (_real(period) and period > 0):
        return float(rule.orbit_spread)
    return float(max(rule.orbit_spread, QUANTUM_STEPS * timestep / period))


def _spread_text(out: dict) -> str:
    """The spread figure as the verdict names it (in timesteps where the periods are quantised)."""
    text = f"{100 * out['period_spread']:.3f} %"
    if out.get("timestep") is not None:
        k = out["period_spread_steps"]
        text += f" ({k:g} timestep{'' if k == 1 else 's'} of {1e3 * out['timestep']:g} ms)"
    return text


def _on_the_grid(T: np.ndarray, rule, allowance: float, timestep: float) -> dict:
    """The spread of periods ``T`` on a timestep grid: in timesteps, and the rule that applied, in words."""
    period = float(T.mean())
    if allowance > rule.orbit_spread:
        text = (
            f"{100 * allowance:.3f} % = {QUANTUM_STEPS} timestep of {1e3 * timestep:g} ms (the periods' resolution; "
            f"the rule's {100 * rule.orbit_spread:g} % is finer)"
        )
    else:
        text = (
            f"{100 * allowance:g} % (= {allowance * period / timestep:.2f} timesteps of {1e3 * timestep:g} ms; "
            f"the periods' resolution is {100 * timestep / period:.3f} %)"
        )
    steps = float(np.round((T.max() - T.min()) / timestep, 3))
    return {"timestep": float(timestep), "period_spread_steps": steps, "spread_rule": text}


def over_spread(orbit: dict) -> bool:
    """Whether :func:`classify_orbit`'s period spread passes its allowance (1e-9: the periods' rounding)."""
    return orbit["period_spread"] > orbit["spread_allowance"] * (1 + 1e-9)


def classify_orbit(steps: list, reference: OrbitReference | None, rule, timestep: float | None = None) -> dict:
    """Whether the last steps are the designed orbit (JSON-ready; ``on_orbit`` None without a reference).

    ``rule``: an :class:`OrbitRule` or any options object with its ``orbit_*`` fields.  Decided over
    the last ``min(orbit_tail, n // 2)`` steps (at least 1): the per-step period spread, and the
    tail's mean period and dq1- against the reference.  ``timestep`` [s]: a time-stepping engine's, whose
    periods are whole timesteps; the spread is then also given in timesteps (``period_spread_steps``) and
    allowed at least one of them (:func:`spread_allowance`, ``spread_allowance`` and ``spread_rule`` say
    which applied).
    """
    n = len(steps)
    if not n:
        return {"on_orbit": None, "reason": "no steps"}
    tail = _tail(steps, rule)
    T = np.array([s.period for s in tail])
    dq1 = np.array([s.dq1_minus for s in tail])
    allowance = spread_allowance(rule, float(T.mean()), timestep)
    out = {
        "tail": len(tail),
        "period": float(T.mean()),
        "dq1_minus": float(dq1.mean()),
        "period_spread": float((T.max() - T.min()) / T.mean()),
        "spread_allowance": allowance,
    }
    if timestep is not None:
        out |= _on_the_grid(T, rule, allowance, timestep)
    if reference is None:
        return out | {"on_orbit": None, "reason": "no reference orbit given"}
    out["reference"] = reference.to_dict()
    out["period_rel_error"] = float(T.mean() / reference.period - 1.0)
    out["dq1_minus_rel_error"] = float((dq1.mean() - reference.dq1_minus) / abs(reference.dq1_minus))  # as the report
    why = []
    if over_spread(out):
        why.append(f"per-step period spread {_spread_text(out)} > {out.get('spread_rule', f'{100 * allowance:g} %')}")
    errors = (("period", "period_rel_error", rule.orbit_period), ("dq1-", "dq1_minus_rel_error", rule.orbit_dq1))
    for what, key, limit in errors:
        if abs(out[key]) > limit:
            why.append(f"{what} {100 * out[key]:+.2f} % from the designed orbit's (limit {100 * limit:g} %)")
    return out | {"on_orbit": not why, "reason": "; ".join(why)}


def stance_slide(steps: list, reference: OrbitReference | None, friction: float | None, rule) -> dict:
    """The stance foot's slip, time off the floor and bounces per step over the tail, and the friction
    the gait needs against what the floor gives (JSON-ready).

    ``sliding``: the mean |slip| per step is past ``rule.slip_limit``; ``bouncing``: the mean time off
    the floor per step is past ``rule.airborne_limit`` (either on any floor); ``moving``: either;
    ``short``: the floor gives less friction than the gait needs."""
    if not steps:
        return {"sliding": False, "bouncing": False, "moving": False}
    tail = _tail(steps, rule)
    slip = float(np.mean([abs(s.slip) for s in tail]))
    air = float(np.mean([s.stance_off_time for s in tail]))
    bounces = float(np.mean([s.bounces for s in tail]))
    need = reference.friction_ratio if reference is not None else None
    out = {
        "tail": len(tail),
        "slip_per_step": slip,
        "airborne_per_step": air,
        "bounces_per_step": bounces,
        "slip_limit": rule.slip_limit,
        "airborne_limit": rule.airborne_limit,
        "friction_needed": need,
        "friction": friction,
    }
    sliding, bouncing = slip > rule.slip_limit, air > rule.airborne_limit
    short = need is not None and friction is not None and friction < need
    text = (
        f"stance foot slips {1e3 * slip:.2f} mm (limit {1e3 * rule.slip_limit:g} mm) and is off the floor "
        f"{1e3 * air:.1f} ms (limit {1e3 * rule.airborne_limit:g} ms) per step, with {bounces:g} bounces per step"
    )
    if need is not None and friction is not None:
        text += f"; the gait needs a friction ratio of {need:.2f}, the floor gives {friction:.2f}"
    return out | {
        "sliding": bool(sliding),
        "bouncing": bool(bouncing),
        "moving": bool(sliding or bouncing),
        "short": bool(short),
        "text": text,
    }


class Saturation:
    """Counts, per step, the control evaluations at which a controller clipped its motors (its
    ``n_saturated``; nothing for a controller without a limit or without the count)."""

    def __init__(self, controller) -> None:
        self.ctrl = controller
        self.limit = getattr(controller, "torque_limit", None)
        self.first = self.last = self._count()
        self.per_step: list[int] = []

    def _count(self) -> int | None:
        v = getattr(self.ctrl, "n_saturated", None)
        return int(v) if isinstance(v, (int, np.integer)) and not isinstance(v, bool) else None

    def step_done(self) -> None:
        """Close one step's count (call it once per completed step)."""
        c = self._count()
        if c is not None and self.last is not None:
            self.per_step.append(c - self.last)
            self.last = c

    def info(self) -> dict:
        """JSON-ready: the limit [N m], clipped evaluations, steps with any, peak demand [N m]."""
        c = self._count()
        ticks = None if c is None or self.first is None else c - self.first
        demand = getattr(self.ctrl, "demand_peak", None)
        return {
            "torque_limit": self.limit,
            "ticks": ticks,
            "steps": sum(1 for k in self.per_step if k),
            "demand_peak": float(demand) if self.limit is not None and _real(demand) else None,
        }


def conclude(
    status: str,
    message: str,
    steps: list,
    reference: OrbitReference | None,
    rule,
    saturation: Saturation | None = None,
    friction: float | None = None,
    contact: bool = False,
    timestep: float | None = None,
) -> tuple[str, str, dict]:
    """The final (status, message, info) of a run whose engine said (status, message) (``ok``: every requested step
    walked), judged on its :class:`~walker_mj.walk.records.StepRecord` list against the designed orbit ``reference``
    (None: no orbit check) by ``rule`` (:class:`OrbitRule` or an options object with its fields).

    ``saturation``: the run's :class:`Saturation` (None: not tracked); ``contact``: the engine has a real contact
    (slip and time off the floor are measured, on a floor of ``friction``); ``timestep``: a time-stepping engine's
    [s] (:func:`classify_orbit`).  ``info`` holds ``orbit``, ``saturation`` and (contact) ``stance_slide``.
    """
    orbit = classify_orbit(steps, reference, rule, timestep)
    info: dict[str, Any] = {"orbit": orbit}
    if saturation is not None:
        info["saturation"] = saturation.info()
    if contact:
        info["stance_slide"] = stance_slide(steps, reference, friction, rule)
    sat, slide = info.get("saturation"), info.get("stance_slide")
    if status != "ok":
        return status, message, info
    n = len(steps)
    if slide is not None and slide["moving"]:
        bouncing = slide["bouncing"] and not (slide["sliding"] and slide["short"])  # a floor too slippery: slipping
        status, what = ("bouncing", "bouncing") if bouncing else ("slipping", "sliding")
        text = f"walked {n} steps {what}: {slide['text']} (last {slide['tail']} steps)"
        if orbit["on_orbit"] is False:
            text += f"; not on the designed orbit: {orbit['reason']}"
        return status, text, info
    if orbit["on_orbit"] is False:
        return "other_orbit", f"walked {n} steps, not on the designed orbit: {orbit['reason']}", info
    if sat is not None and sat["ticks"]:
        text = (
            f"walked {n} steps, but needed {sat['demand_peak']:.1f} N m against the {sat['torque_limit']:g} N m motor "
            f"limit (saturated at {sat['ticks']} control evaluations, on {sat['steps']} of {n} steps)"
        )
        return "saturated", text, info
    return "ok", message, info
