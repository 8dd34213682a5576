"""The stance foot's contact behaviour per step, as every walk prints it: bounces, time off the floor, slide.

A contact engine's :class:`~walker_mj.walk.records.StepRecord` holds, per step, ``bounces`` (the touching-down foot's
losses of contact during its impact and in the rebound right after it), ``stance_off_time`` (the time the stance foot
spent off the floor) and ``slip`` (the true slide of its rolling contact point). The ideal engine's are zero (a pinned
foot). A figure is printed only where it is not zero at the printed resolution (:data:`RESOLUTION`); whether it makes
the walk ``bouncing`` or ``slipping`` is :func:`walker_mj.walk.outcome.conclude`'s decision, not this module's.
"""

from __future__ import annotations

RESOLUTION = {"bounces": 1, "air": 5e-5, "slide": 5e-6}
"""The smallest figure printed: one bounce, 0.05 ms off the floor ([s], the table prints 0.1 ms), 0.005 mm
of slide ([m], the table prints 0.01 mm)."""

HEADERS = {"bounces": "bounces", "air": "air[ms]", "slide": "slide[mm]"}
"""Column headers of :func:`columns`."""


def per_step(step) -> dict:
    """One step's contact figures: ``bounces`` [-], ``air`` (time off the floor) [s], ``slide`` (|slip|) [m]."""
    return {"bounces": int(step.bounces), "air": float(step.stance_off_time), "slide": abs(float(step.slip))}


def shown(steps) -> list[str]:
    """The figures (keys of :data:`HEADERS`) that are not zero on some step, in table order."""
    rows = [per_step(s) for s in steps]
    return [k for k in HEADERS if any(r[k] >= RESOLUTION[k] for r in rows)]


def columns(steps) -> tuple[str, list[str]]:
    """(header suffix, one row suffix per step) of the figures :func:`shown` keeps ('' and ''s: none)."""
    keys = shown(steps)
    header = "".join(f" {HEADERS[k]:>9}" for k in keys)
    fmt = {"bounces": lambda v: f"{v:d}", "air": lambda v: f"{1e3 * v:.1f}", "slide": lambda v: f"{1e3 * v:.2f}"}
    rows = ["".join(f" {fmt[k](per_step(s)[k]):>9}" for k in keys) for s in steps]
    return header, rows


def summary(steps) -> str:
    """One line of the largest figures over the walk ('' when every figure is zero): bounces in all, the
    longest time off the floor and the largest slide of a step."""
    keys = shown(steps)
    if not keys:
        return ""
    rows = [per_step(s) for s in steps]
    parts = {
        "bounces": f"{sum(r['bounces'] for r in rows)} bounces in {len(rows)} steps",
        "air": f"off the floor up to {1e3 * max(r['air'] for r in rows):.1f} ms per step",
        "slide": f"slides up to {1e3 * max(r['slide'] for r in rows):.2f} mm per step",
    }
    return "stance foot: " + ", ".join(parts[k] for k in keys)
