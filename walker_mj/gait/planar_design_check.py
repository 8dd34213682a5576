"""A generic gait's design constraints, checked by name on its design grid and on a fine check grid.

:func:`design_check` evaluates :func:`walker_mj.gait.planar_optimize.evaluate` at the gait's decision vector on the
problem's own grid and on :data:`CHECK_GRID` points without margins, and names the constraints (``ineq_names``)
that fail on either: what ``walker-mj evaluate`` reports for any robot's gait.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from walker_mj.gait.planar_hzd import PlanarHZD, PlanarZeroDynamics
from walker_mj.gait.planar_optimize import GaitProblem, evaluate, pack

CHECK_GRID = 1001
"""Phase-grid points of the check grid (the closed-form design check's)."""

TOL = 1e-6
"""Largest violation of a constraint row (its scaled unit) counted as met."""

CHECK_TOL = {"clearance_after_mid": 1e-3, "height_before_mid": 1e-3, "dq1_margin": 1e-3}
"""Looser tolerances on the check grid where the rows are node-by-node profiles (between nodes the Bezier path
may dip by a fraction of a millimetre, the seed's design check's)."""

EQUALITIES = ("swing_foot_on_ground", "fixed_point", "speed", "legs_together_at_mid")
"""Names of :func:`~walker_mj.gait.planar_optimize.evaluate`'s equality rows, in order."""


def decision_vector(hzd: PlanarHZD, n_grid: int) -> np.ndarray:
    """The decision vector of ``hzd`` with zeta- the fixed point of its zero dynamics on ``n_grid`` points."""
    return pack(hzd, PlanarZeroDynamics.build(hzd, n_grid).zeta_star)


def _violated(out: dict, tols: dict) -> dict:
    """name -> smallest row of each inequality below its tolerance."""
    worst: dict = {}
    for name, value in zip(out["ineq_names"], np.asarray(out["ineq"], float)):
        if not value >= -tols.get(name, TOL):
            worst[name] = min(float(value), worst.get(name, np.inf))
    return worst


def design_check(hzd: PlanarHZD, problem: GaitProblem, check_grid: int = CHECK_GRID) -> dict:
    """The gait's constraints under ``problem`` on its design grid and on ``check_grid`` points (no margins),
    JSON-ready: ``violations`` (names, on either grid), ``grid``, ``check_grid``, ``worst`` (name -> smallest row on
    the grid it failed on, scaled units), ``max_eq`` (largest equality residual on the design grid, by name) and
    ``text`` (one line)."""
    x = decision_vector(hzd, problem.n_grid)
    design = evaluate(hzd.model, problem, x)
    fine = evaluate(hzd.model, dataclasses.replace(problem, n_grid=check_grid, margin=0.0), x)
    bad = _violated(design, {})
    between = {k: v for k, v in _violated(fine, CHECK_TOL).items() if k not in bad}
    eq = np.abs(np.asarray(design["eq"], float))
    max_eq = {name: float(v) for name, v in zip(EQUALITIES, eq) if np.isfinite(v)}  # a free speed: NaN, unchecked
    text = f"constraints checked on the {problem.n_grid}-point design grid and a {check_grid}-point check grid: "
    text += "none violated" if not (bad or between) else "violated " + ", ".join([*bad, *between])
    if between:
        text += f" ({', '.join(between)} between the design grid's nodes only)"
    return {
        "violations": [*bad, *between],
        "grid": problem.n_grid,
        "check_grid": check_grid,
        "worst": {**bad, **between},
        "max_eq": max_eq,
        "text": text,
    }
