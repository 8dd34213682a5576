"""Video frame times and the run samples shown at them (shared by the robot and the ghost)."""

from __future__ import annotations

import numpy as np

from walker_mj.exceptions import RenderError


def frame_times(t_end: float, fps: float) -> np.ndarray:
    """Video frame times ``k / fps`` for every k with ``k / fps <= t_end`` [s]."""
    if not (fps > 0):
        raise RenderError(f"fps must be positive, got {fps}")
    n = int(np.floor(t_end * fps + 1e-9)) + 1
    return np.arange(max(n, 1)) / float(fps)


def sample_indices(t: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Index of the last sample at or before each time (clipped to the run)."""
    idx = np.searchsorted(np.asarray(t, dtype=float), np.asarray(times, dtype=float) + 1e-9, side="right") - 1
    return np.clip(idx, 0, len(t) - 1)
