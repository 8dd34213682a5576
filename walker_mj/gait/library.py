"""The shipped gaits: the default gait and a library across walking speeds.

Files live in ``walker_mj/data/gaits/``: ``default.json`` (the gait ``demo`` and
MuJoCo use) and ``speed_0.40.json`` .. ``speed_1.00.json``, three-link gait files (read through
:func:`~walker_mj.gait.robot_gait.as_robot_gait` by the generic stack), designed with settings a physics engine with
soft contacts can walk (bounded motor torques, friction with margin, gentle touchdown, clearance) at an exact speed:
:data:`~walker_mj.gait.seed_design.SEED_PROBLEM`.  :func:`design_library` (what ``scripts/make_gait_library.py``
runs) designs them with the generic design (:mod:`walker_mj.gait.seed_design`).  The committed files were written
by the former closed-form design under the same settings, their cost on the seed's (u2, u3) (``design.settings``,
read by :func:`~walker_mj.gait.seed_design.problem_of`); the generic design reaches their optimum
(tests/test_seed_design.py).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Callable, Iterable

from walker_mj.exceptions import GaitError
from walker_mj.gait.gaitfile import Gait
from walker_mj.gait.planar_optimize import GaitProblem
from walker_mj.gait.seed_design import SEED_PROBLEM, as_three_link_gait, design_seed_walker
from walker_mj.params import WalkerParams

LIBRARY_SPEEDS = tuple(round(0.4 + 0.1 * k, 2) for k in range(7))
"""Speeds of the shipped library [m/s]: 0.4 .. 1.0 in 0.1 steps."""

DEFAULT_SPEED = 0.6
"""Speed of the default gait [m/s]."""


def gait_dir() -> Path:
    """Folder of the shipped gait files."""
    return Path(__file__).resolve().parents[1] / "data" / "gaits"


def library_filename(speed: float) -> str:
    """File name of the library gait at ``speed`` [m/s]."""
    return f"speed_{speed:.2f}.json"


def load_library(folder: str | Path | None = None) -> list[Gait]:
    """All library gaits in ``folder`` (default: the shipped ones), sorted by speed."""
    folder = Path(folder) if folder is not None else gait_dir()
    gaits = [Gait.load(p) for p in sorted(folder.glob("speed_*.json"))]
    return sorted(gaits, key=lambda g: float(g.metrics.get("speed", 0.0)))


def nearest_gait(speed: float, folder: str | Path | None = None) -> Gait:
    """The library gait whose speed is closest to ``speed`` [m/s]."""
    gaits = load_library(folder)
    if not gaits:
        raise GaitError("no gait library found")
    return min(gaits, key=lambda g: abs(float(g.metrics.get("speed", 0.0)) - speed))


def design_library(
    speeds: Iterable[float] = LIBRARY_SPEEDS,
    params: WalkerParams | None = None,
    problem: GaitProblem = SEED_PROBLEM,
    progress: Callable[[str], None] | None = None,
) -> dict[float, Gait]:
    """Design one three-link gait per speed with the generic design (``problem`` at each speed).

    Raises:
        GaitError: if some speed has no gait meeting every constraint.
    """
    params = params or WalkerParams()
    out: dict[float, Gait] = {}
    for v in speeds:
        p = dataclasses.replace(problem, speed=float(v))
        r = design_seed_walker(params, p)
        if not r["ok"]:
            raise GaitError(f"no feasible gait at {v:.2f} m/s: {r['result'].message}")
        extra = {"design": {"problem": dataclasses.asdict(p), "x": [float(e) for e in r["x"]]}}
        gait = as_three_link_gait(r["model"], p, r["x"], params, f"speed-{v:.2f}", extra)
        out[float(v)] = gait
        if progress is not None:
            m = gait.metrics
            progress(
                f"{v:.2f} m/s: cost {m['cost']:.1f}, |u| <= {m['max_torque']:.1f} N m, "
                f"delta2 {m['delta2']:.3f}, {r['wall_s']:.2f} s"
            )
    return out


def gait_summary(gait: Gait) -> dict[str, float]:
    """The headline metrics of a gait (for tables)."""
    keys = (
        "speed",
        "step_length",
        "step_period",
        "cost",
        "mechanical_cot",
        "max_torque",
        "delta2",
        "max_friction_ratio",
        "min_clearance",
        "touchdown_vx",
        "touchdown_vy",
    )
    return {k: float(gait.metrics[k]) for k in keys if k in gait.metrics}


def dump_table(gaits: Iterable[Gait]) -> str:
    """Markdown table of gait summaries."""
    rows = [gait_summary(g) for g in gaits]
    if not rows:
        return ""
    keys = list(rows[0])
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    for r in rows:
        lines.append("| " + " | ".join(f"{r[k]:.3f}" for k in keys) + " |")
    return "\n".join(lines)
