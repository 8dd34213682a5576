"""The figures of a walk's records, for any robot: its steps' sample ranges, its steady state (the mean of the last
steps) and the joints over the phase of two walks (one per engine) against each other.
"""

from __future__ import annotations

import numpy as np

from walker_mj.walk.records import RunResult


def step_blocks(run: RunResult) -> list[slice]:
    """Sample ranges of each completed step in ``run.traj`` (one per stance period)."""
    st = run.traj["stance"]
    breaks = np.flatnonzero(np.diff(st) != 0) + 1
    starts = np.r_[0, breaks]
    ends = np.r_[breaks, len(st)]
    return [slice(int(a), int(b)) for a, b in zip(starts, ends)][: run.n_steps]


def _phase_grid(s_a, s_b, n=201):
    lo = max(0.0, float(np.min(s_a)), float(np.min(s_b)))
    hi = min(1.0, float(np.max(s_a)), float(np.max(s_b)))
    return np.linspace(lo, hi, n)


def _interp_s(s, y, grid):
    order = np.argsort(s, kind="stable")
    return np.stack([np.interp(grid, s[order], y[order, k]) for k in range(y.shape[1])], axis=-1)


def phase_rms(ideal: RunResult, mj: RunResult) -> dict:
    """Per-step RMS difference of the actuated coordinates q[1:] (the outputs' q_b; the unactuated q[0] is tied to s)
    as functions of the phase s, for any robot: for each step k both engines' samples are interpolated on a common
    grid of the phase each recorded (``traj["s"]``, within [0, 1] and both ranges).

    Returns:
        dict of the per-step list ``q_rms`` [rad].
    """
    out = {"q_rms": []}
    for a, b in zip(step_blocks(ideal), step_blocks(mj)):
        si, sm = ideal.traj["s"][a], mj.traj["s"][b]
        grid = _phase_grid(si, sm)
        dq_ = _interp_s(sm, mj.traj["q"][b], grid) - _interp_s(si, ideal.traj["q"][a], grid)
        out["q_rms"].append(float(np.sqrt(np.mean(dq_[:, 1:] ** 2))))
    return out


def last_step_rms(ideal: RunResult, run: RunResult) -> float | None:
    """RMS over the phase of the actuated coordinates (:func:`phase_rms`), ``run``'s last step against the ideal
    walk's last step (both on the orbit at the steady state); None where either recorded no phase or no complete
    step."""
    if not (ideal.n_steps and run.n_steps and "s" in ideal.traj and "s" in run.traj):
        return None
    last = lambda r: RunResult(r.engine, r.status, steps=r.steps[-1:], traj=block(r, r.n_steps - 1))  # noqa: E731
    rms = phase_rms(last(ideal), last(run))["q_rms"]
    return rms[0] if rms else None


def block(run: RunResult, k: int) -> dict:
    """The sampled trajectory of ``run``'s step ``k`` (every per-sample array)."""
    b = step_blocks(run)[k]
    return {key: v[b] for key, v in run.traj.items() if np.ndim(v) and len(v) == len(run.traj["stance"])}


def steady_state(run: RunResult, tail: int = 10) -> dict:
    """Mean of the per-step period, step length, dq1- and peak torque over the last ``tail`` steps ({} for none)."""
    steps = run.steps[-tail:]
    keys = ("period", "step_length", "dq1_minus", "peak_torque")
    return {k: float(np.mean(np.array([getattr(s, k) for s in steps], dtype=float))) for k in keys} if steps else {}
