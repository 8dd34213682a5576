"""The sweep runner: order and determinism do not depend on the number of jobs."""

import concurrent.futures as cf

import numpy as np

from walker_mj.runner.tasks import run_tasks, task_seeds


def _noisy_sum(seed: int, n: int) -> float:
    return float(np.random.default_rng(seed).normal(size=n).sum())


def test_results_identical_for_any_job_count():
    """A seeded sweep gives bit-identical results in-process, with 2 processes and with a thread pool."""
    tasks = [{"seed": s, "n": 100 + i} for i, s in enumerate(task_seeds(7, 12))]
    serial = run_tasks(_noisy_sum, tasks, jobs=1, progress=False)
    parallel = run_tasks(_noisy_sum, tasks, jobs=2, progress=False)
    with cf.ThreadPoolExecutor(3) as ex:
        threaded = run_tasks(_noisy_sum, tasks, executor=ex, progress=False)
    assert serial == parallel == threaded


def test_task_seeds_distinct_and_stable():
    """Derived seeds are distinct and the same for the same base seed."""
    a, b = task_seeds(1, 50), task_seeds(1, 50)
    assert a == b and len(set(a)) == 50
    assert task_seeds(2, 50) != a
