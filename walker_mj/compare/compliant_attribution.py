"""MuJoCo's residual against the rigid orbit, split into what the compliant theory predicts and the rest.

Given the steady periods (or any per-step measure) of the rigid theory (the designed orbit), the compliant
theory in continuous time (``compliant``), the compliant theory at MuJoCo's timestep
(``compliant_discrete``) and MuJoCo, all under one set of MuJoCo settings, :func:`split` returns

* ``residual``: MuJoCo - rigid, the error a user sees;
* ``compliance``: continuous - rigid, the soft contact's own physics;
* ``discretisation``: discrete - continuous, the timestep's part;
* ``unexplained``: MuJoCo - discrete, what the documented law does not contain (an engine effect, or the
  walk's own scatter where it is irregular);

each relative to the rigid value, and ``explained`` = 1 - |unexplained| / |residual|.  :func:`from_runs`
splits the means over the last steps of the three engines' walks of one gait and settings point
(``scripts/compliant_report.py`` walks them; ``compare`` can show the same split).
"""

from __future__ import annotations

import math

import numpy as np


def split(rigid: float, mujoco: float, continuous: float | None, discrete: float) -> dict:
    """The attribution of ``mujoco - rigid`` (see the module docstring); ``continuous`` None: not walked
    (compliance then includes the discretisation)."""
    rel = lambda a, b: (a - b) / rigid  # noqa: E731
    residual = rel(mujoco, rigid)
    unexplained = rel(mujoco, discrete)
    return {
        "residual": residual,
        "compliance": rel(continuous, rigid) if continuous is not None else rel(discrete, rigid),
        "discretisation": rel(discrete, continuous) if continuous is not None else math.nan,
        "unexplained": unexplained,
        "explained": 1.0 - abs(unexplained) / abs(residual) if residual else math.nan,
    }


def from_runs(reference, runs: dict, tail: int = 10, key: str = "period") -> dict:
    """:func:`split` of the mean of ``key`` over the last ``tail`` steps of ``runs`` (RunResults by engine
    name: ``mujoco``, ``compliant`` (optional), ``compliant_discrete``) against ``reference`` (the designed
    orbit: an :class:`~walker_mj.sim.outcome.OrbitReference`); plus each engine's mean and status."""
    mean = {e: _tail_mean(r, tail, key) for e, r in runs.items()}
    c = mean.get("compliant")
    out = split(float(getattr(reference, key)), mean["mujoco"], c, mean["compliant_discrete"])
    out.update({f"{e}_{key}": v for e, v in mean.items()})
    out["status"] = {e: r.status for e, r in runs.items()}
    return out


def _tail_mean(run, tail: int, key: str) -> float:
    last = run.steps[-tail:]
    return float(np.mean([getattr(s, key) for s in last])) if last else math.nan
