"""The impacts of a walk with contacts against the rigid impact map, for any robot: at each of the last steps, the
joint rates at the stance switch (the first sample of the next step, once the impact's compression is over) against
the rigid map's dq+ of the same touchdown's pre-impact state (:meth:`~walker_mj.model.planar.PlanarModel.impact`).

Unlike an isolated impact (one touchdown from the designed pre-impact state, the transient timed apart), this reads
the walk's own records: the error contains the finite impact's duration (the passive motion under gravity during it)
and up to one sample of motion after the switch, and it is measured at the state each engine actually reached.
"""

from __future__ import annotations

import numpy as np

from walker_mj.compare.closed_loop import step_blocks


def impact_errors(run, model, tail: int = 10) -> dict | None:
    """Mean and largest |dq(switch) - dq+| / |dq+| over the touchdowns that end the last ``tail`` steps followed by a
    recorded step, and the mean impact duration [s]; None for a walk without a trajectory or with under 2 steps."""
    if run.n_steps < 2 or "dq" not in run.traj or "stance" not in run.traj:
        return None
    blocks = step_blocks(run)
    ks = [k for k in range(max(0, run.n_steps - 1 - tail), run.n_steps - 1) if k + 1 < len(blocks)]
    errs = []
    for k in ks:
        s = run.steps[k]
        _, dq_plus, _ = model.impact(np.asarray(s.q_minus, float), np.asarray(s.dq_minus, float))
        dq_switch = run.traj["dq"][blocks[k + 1].start]
        errs.append(float(np.linalg.norm(dq_switch - dq_plus) / np.linalg.norm(dq_plus)))
    if not errs:
        return None
    return {
        "steps": len(errs),
        "dq_plus_error": float(np.mean(errs)),
        "dq_plus_error_max": float(np.max(errs)),
        "duration": float(np.mean([run.steps[k].impact_duration for k in ks])),
    }
