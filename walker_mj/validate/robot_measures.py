"""The runs behind a described robot's validation claims (``walker-mj validate --robot rabbit``), each through the
engine registry (:func:`walker_mj.engines.get`) on the robot's shipped gait, as the commands walk it.

Like :mod:`walker_mj.validate.measures`, a measure is a function of nothing returning a flat dict of figures in the
claims' display units (per cent as per-cent numbers, N m); :data:`ROBOT_MEASURES` names them.
"""

from __future__ import annotations

import numpy as np

from walker_mj import engines
from walker_mj.gait.robot_gait import robot_gait
from walker_mj.robot import load_robot
from walker_mj.validate.measures import Skip, _need_drake

TAIL = 10
"""Steps of a walk's steady state (the loop's orbit rule judges the same last 10)."""

CLF_BOX = 24.0
"""The CLF-QP claim's motor box [N m]: below RABBIT's design peak (26.8 N m), so the box binds every step."""


def _rabbit():
    return robot_gait(load_robot("rabbit"))


def _tail_error(run, key: str, designed: float) -> float:
    """100 (mean of ``key`` over the last :data:`TAIL` steps / designed - 1); nan for a walk too short."""
    values = run.column(key)
    if values.size < TAIL:
        return float("nan")
    return 100.0 * (float(np.mean(values[-TAIL:])) / designed - 1.0)


def _walk(gait, engine: str, steps: int, **kw):
    return engines.get(engine).run(gait, steps, gains=gait.default_gains, **kw)


def rabbit_walks() -> dict:
    """RABBIT's shipped gait: 12 steps in the ideal engine and 30 in MuJoCo (matched), feedback linearisation, last 10."""
    g = _rabbit()
    ref = g.reference()
    ideal, mj = _walk(g, "ideal", 12), _walk(g, "mujoco", 30)
    return {
        "status_ok": float(ideal.status == "ok" and mj.status == "ok"),
        "ideal_period": _tail_error(ideal, "period", float(g.doc["metrics"]["period"])),
        "period": _tail_error(mj, "period", ref.period),
        "dq1_minus": _tail_error(mj, "dq1_minus", ref.dq1_minus),
        "peak_torque": float(max(s.peak_torque for s in mj.steps)) if mj.steps else float("nan"),
    }


def rabbit_clf_qp() -> dict:
    """RABBIT's shipped gait, 12 MuJoCo steps (matched) under the CLF-QP with a 24 N m motor box."""
    run = _walk(_rabbit(), "mujoco", 12, controller="clf-qp", torque_limit=CLF_BOX)
    return {
        "box_peak": float(max(s.peak_torque for s in run.steps)) if run.steps else float("nan"),
        "box_saturated": float(run.status == "saturated" and run.n_steps == 12),
    }


def rabbit_drake() -> dict:
    """RABBIT's shipped gait, 20 steps in Drake (contact mapped from the MJCF), feedback linearisation, last 10."""
    _need_drake()
    g = _rabbit()
    run = _walk(g, "drake", 20)
    return {"status_ok": float(run.status == "ok"), "period": _tail_error(run, "period", g.reference().period)}


ROBOT_MEASURES = {f.__name__: f for f in (rabbit_walks, rabbit_clf_qp, rabbit_drake)}
"""Measure name -> function (the described robots' measures)."""

__all__ = ["ROBOT_MEASURES", "Skip"]
