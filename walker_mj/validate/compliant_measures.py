"""The runs behind the compliant theory's validation claims (issue 31): the theory against MuJoCo, one setting each.

Like :mod:`walker_mj.validate.measures`, a measure is a function of nothing returning a flat dict of figures in the
claims' display units (per cent as per-cent numbers); :mod:`walker_mj.validate.measures` lists them in its
``MEASURES``.
"""

from __future__ import annotations

import numpy as np

from walker_mj.gait.robot_gait import orbit_reference
from walker_mj.api import load_gait, simulate
from walker_mj.sim.mujoco_settings import resolve

STEPS, TAIL = 40, 30
"""Steps of each walk and the steady state's last steps: a 10-step mean of the matched walk moved by 0.14 points
under a rounding-level change of the theory's kernel (+0.04 -> +0.18 %), a 30-step mean by less (+0.09 % both)."""

SOFT = (0.02, 1.0)
"""The soft contact of the continuous claim: solref time constant 20 ms, damping ratio 1 (issue 31's table)."""


def _steady_period(run) -> float:
    periods = run.column("period")
    return float(np.mean(periods[-TAIL:])) if periods.size >= TAIL else float("nan")


def _pair(settings, theory: str) -> tuple[float, float, float]:
    """(MuJoCo's, the theory's steady period, the rigid orbit's period) of the default gait at ``settings``."""
    mj = simulate("default", engine="mujoco", steps=STEPS, settings=settings)
    th = simulate("default", engine=theory, steps=STEPS, settings=settings)
    return _steady_period(mj), _steady_period(th), float(orbit_reference(load_gait("default")).period)


def _figures(prefix: str, mj: float, th: float, rigid: float) -> dict:
    return {
        f"{prefix}_theory_vs_mujoco": 100.0 * (th / mj - 1.0),
        f"{prefix}_rigid_vs_mujoco": 100.0 * (rigid / mj - 1.0),
    }


def compliant_discrete_matched() -> dict:
    """The default gait, 40 steps in MuJoCo and in the discretised compliant theory at the matched preset; last 30."""
    return _figures("matched", *_pair(resolve("matched"), "compliant_discrete"))


def compliant_soft() -> dict:
    """The same in the continuous compliant theory at the matched preset with solref (20 ms, 1)."""
    return _figures("soft", *_pair(resolve("matched", solref=SOFT), "compliant"))


COMPLIANT_MEASURES = (compliant_discrete_matched, compliant_soft)
"""The compliant theory's measures, in the table's order."""
