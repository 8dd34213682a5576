"""The MuJoCo sections of ``walker-mj compare``'s report for any robot (:mod:`walker_mj.compare.registry_report`):
the isolated impact against the model's impact map (:mod:`walker_mj.compare.robot_impact`) and MuJoCo's own Poincare
map against the ideal one (:mod:`walker_mj.compare.mujoco_poincare`); the targets of these and of the free dynamics
(:mod:`walker_mj.compare.free_dynamics`), which the report's headline reads; the settings slice's scores.  Each
measure, run through :func:`measured`, returns a JSON-ready dict (``{"error": ...}`` where MuJoCo could not measure
it) and each section its Markdown lines (none when not run).
"""

from __future__ import annotations

import math

from walker_mj.exceptions import SimulationError
from walker_mj.util.report import md_lines

IMPACT_TARGETS = (
    ("dq_plus_error", "post-impact joint rates, |dq+ error|/|dq+|", 0.05),
    ("impulse_error", "impulse on the impacting foot, |J - F2|/|F2|", 0.10),
)
"""(key, measure, target) of the isolated impact against the rigid map."""

FREE_TARGET = 1e-6
"""Target of the free accelerations and the energy against MuJoCo's (relative to their scale)."""

FIXED_POINT_TOL = 0.01
"""Largest |P(z*) - z*| / |z*| of MuJoCo's map at the designed pre-impact state z* for its eigenvalues to speak for
MuJoCo's own orbit (beyond it the target is not met: the walk is elsewhere)."""

SCORE_SCALE = {"max_period_error": 0.01, "dq1_error": 0.02, "dq_plus_error": 0.05}
"""A slice row's score: the largest of these errors over its scale (the steady-state targets and the isolated
impact's dq+ target; ``dq_plus_error`` is read from the row's ``impact``); below 1 is good."""


STANCE_FORCE_ERRORS = (SimulationError, ValueError, IndexError)
"""What stops the stance force's measure (IndexError: not one tick walked)."""


def measured(measure, *args, errors: tuple = (SimulationError,)) -> dict:
    """``measure(*args)`` (:func:`~walker_mj.compare.robot_impact.isolated_impact`,
    :func:`~walker_mj.compare.mujoco_poincare.mujoco_poincare`, :func:`~walker_mj.compare.ground_force.stance_force`
    with :data:`STANCE_FORCE_ERRORS`), or the error that stopped it, ``{"error": ...}``."""
    try:
        return measure(*args)
    except errors as exc:
        return {"error": str(exc)}


def score(row: dict) -> float | None:
    """A slice row's score (:data:`SCORE_SCALE`; None for a walk that is not ``ok``: it has none)."""
    if row["status"] != "ok":
        return None
    figures = row | {"dq_plus_error": (row.get("impact") or {}).get("dq_plus_error")}
    return max(abs(figures.get(k) or 0.0) / s for k, s in SCORE_SCALE.items())


def scored(rows: list[dict]) -> list[dict]:
    """The slice rows with their ``score`` (a finished study's rows scored again, the same rule)."""
    return [r | {"score": score(r)} for r in rows]


def impact_section(imp: dict | None, settings: str) -> list[str]:
    """The isolated impact's table."""
    if not imp:
        return []
    head = ["", f"## The isolated impact in MuJoCo against the model's impact map (`{settings}`)", ""]
    if "error" in imp:
        return [*head, f"Not measured: {imp['error']}."]
    passive = imp.get("dq_plus_error_passive_ref")
    rows = [
        ("quantity", "value"),
        ("|dq+ error| / |dq+|", f"{100 * imp['dq_plus_error']:.2f} %"),
        (
            "  against the rigid dq+ then passive motion for the transient's duration",
            "-" if passive is None else f"{100 * passive:.2f} %",
        ),
        ("stance rate dq1+, rel. error", f"{100 * imp['dq1_plus_rel_error']:+.2f} %"),
        ("impulse on the impacting foot, |J - F2| / |F2|", f"{100 * imp['impulse_error']:.2f} %"),
        ("transient duration [ms]", f"{1e3 * imp['duration']:.2f}"),
        ("peak penetration [mm]", f"{1e3 * imp['peak_penetration']:.3f}"),
        ("rebound (release speed / approach speed)", f"{imp['restitution']:.3f}"),
        ("bounce height [mm]", f"{1e3 * imp['bounce_height']:.3f}"),
        ("angular momentum about the impact point, after / before: rigid map", f"{imp['ratio_ideal']:.5f}"),
        ("  MuJoCo", f"{imp['ratio_mujoco']:.5f}"),
        ("  gravity's moment alone over the transient", f"{imp['ratio_gravity']:.5f}"),
    ]
    return [
        *head,
        "The robot in the gait's pre-impact state, the motors at zero, stepped through the touchdown with the walk's "
        "contact code (walker_mj.compare.robot_impact), against the rigid map of its model.",
        "",
        *md_lines(rows),
    ]


def poincare_section(pc: dict | None, ideal: dict | None) -> list[str]:
    """MuJoCo's Poincare map's eigenvalues beside the ideal map's."""
    if not pc:
        return []
    head = ["", "## MuJoCo's Poincare map against the ideal one", ""]
    if "error" in pc:
        return [*head, f"Not measured: {pc['error']}."]
    mods = lambda ev: ", ".join(f"{math.hypot(*e):.3f}" for e in ev[:4])  # noqa: E731
    lines = [
        *head,
        f"Central differences (step {pc['h']:g} rad, rad/s) on the {len(pc['eigenvalues'])} coordinates of the "
        "switching surface at the designed pre-impact state, each perturbed state through MuJoCo's own impact and one "
        "step (walker_mj.compare.mujoco_poincare); fixed-point residual |P(z*) - z*| / |z*| "
        f"{pc['fixed_point_residual']:.1e}. The ideal map's eigenvalues are those of its 2 n post-impact coordinates "
        "(one more, about 0: the surface's normal).",
        "",
    ]
    rows = [("map", "largest |eigenvalues|"), ("MuJoCo", mods(pc["eigenvalues"]))]
    return lines + md_lines(rows + ([("ideal hybrid model", mods(ideal["eigenvalues"]))] if ideal else []))


def best_line(rows: list[dict]) -> list[str]:
    """The slice's best-scored row."""
    finite = [r for r in rows if r.get("score") is not None]
    if not finite:
        return ["", "Score: no walk of the slice is `ok`."]
    best = min(finite, key=lambda r: r["score"])
    return [
        "",
        f"Score: the largest of |max period error| / 1 %, |dq1- error| / 2 % and the isolated impact's dq+ error / 5 % "
        f"(-: not `ok`); best: {best['case']} ({best['score']:.2f}).",
    ]
