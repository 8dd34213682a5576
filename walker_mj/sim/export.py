"""Trajectory export of a run: ``.npz`` (arrays as recorded) or ``.csv`` (one row per sample).

Columns: ``t`` [s], ``q1 ..`` [rad] and ``dq1 ..`` [rad/s] in the robot's coordinates, ``u2 ..`` [N m], ``stance``
(leg index), ``foot_x`` (stance foot point x [m]), ``s`` (phase), and what else the engine recorded (the contact
engines: ``foot_z`` [m], ``qpos0 ..``, MuJoCo's generalised positions; the ideal engine: ``tau0 ..`` [N m]).
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from walker_mj.exceptions import WalkerError
from walker_mj.util.atomic import atomic_write_bytes

FORMATS = (".npz", ".csv")

_FIRST = {"q": 1, "dq": 1, "u": 2, "qpos": 0}
"""Index of each array's first column name: q1.., dq1.., u2.. (u acts on q[1:]), qpos0.. (any robot's width)."""


def trajectory_columns(result) -> dict[str, np.ndarray]:
    """The run's trajectory as named 1-D columns of equal length (see the module docstring)."""
    traj = result.traj
    if not traj or "t" not in traj:
        raise WalkerError(f"the {result.engine} run recorded no trajectory")
    cols: dict[str, np.ndarray] = {}
    for key, values in traj.items():
        arr = np.asarray(values)
        if arr.ndim == 2:
            first = _FIRST.get(key, 0)
            names = tuple(f"{key}{first + i}" for i in range(arr.shape[1]))
            cols.update({n: arr[:, i] for i, n in enumerate(names)})
        else:
            cols[key] = arr
    return cols


def check_format(path: str | Path) -> None:
    """Refuse a trajectory file name whose suffix is not .npz or .csv (before any work)."""
    if Path(path).suffix.lower() not in FORMATS:
        raise WalkerError(f"trajectory file must end in .npz or .csv, got '{path}'")


def save_trajectory(result, path: str | Path, force: bool = True) -> Path:
    """Write the run's trajectory atomically; the format follows the suffix (.npz or .csv)."""
    check_format(path)
    cols = trajectory_columns(result)
    buf = io.BytesIO()
    if Path(path).suffix.lower() == ".npz":
        np.savez_compressed(buf, engine=np.array(result.engine), status=np.array(result.status), **cols)
    else:
        table = np.column_stack([np.asarray(v, dtype=float) for v in cols.values()])
        text = io.StringIO()
        np.savetxt(text, table, delimiter=",", header=",".join(cols), comments="", fmt="%.10g")
        buf.write(text.getvalue().encode("utf-8"))
    return atomic_write_bytes(path, buf.getvalue(), force)
