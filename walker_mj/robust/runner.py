"""Task seeds and job counts of the sweeps; the tasks run on :func:`walker_mj.runner.tasks.run_tasks`.

Each task is a plain, picklable ``(function, kwargs)`` pair; its random seed, if
any, is part of the kwargs (derived from the sweep's seed and the task index with
``numpy.random.SeedSequence``), so results do not depend on the number of workers
or on the order in which they finish.
"""

from __future__ import annotations

import os

import numpy as np

from walker_mj.runner.tasks import run_tasks

__all__ = ["default_jobs", "run_tasks", "task_seeds"]


def task_seeds(seed: int, n: int) -> list[int]:
    """``n`` independent 32-bit seeds derived from ``seed`` (stable across runs)."""
    children = np.random.SeedSequence(seed).spawn(n)
    return [int(c.generate_state(1)[0]) for c in children]


def default_jobs() -> int:
    """Number of worker processes to use by default (the CPU count)."""
    return max(1, os.cpu_count() or 1)
