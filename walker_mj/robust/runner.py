"""Parallel, deterministic runner for sweeps, built on ``concurrent.futures.Executor``.

Each task is a plain, picklable ``(function, kwargs)`` pair; its random seed, if
any, is part of the kwargs (derived from the sweep's seed and the task index with
``numpy.random.SeedSequence``), so results do not depend on the number of jobs or
on the order in which workers finish.  Any ``Executor`` works: the default is a
process pool; a Dask (``distributed.Client.get_executor()``) or Ray executor can be
handed in for cluster-sized sweeps.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
from typing import Any, Callable, Iterable, Sequence

import numpy as np

from walker_mj.util.progress import Progress


def task_seeds(seed: int, n: int) -> list[int]:
    """``n`` independent 32-bit seeds derived from ``seed`` (stable across runs)."""
    children = np.random.SeedSequence(seed).spawn(n)
    return [int(c.generate_state(1)[0]) for c in children]


def default_jobs() -> int:
    """Number of worker processes to use by default (the CPU count)."""
    return max(1, os.cpu_count() or 1)


def run_tasks(fn: Callable[..., Any], tasks: Sequence[dict], jobs: int = 1,
              executor: cf.Executor | None = None, label: str = "sweep", progress: bool = True) -> list[Any]:
    """Run ``fn(**kwargs)`` for every kwargs dict in ``tasks``; results in task order.

    Args:
        fn: A module-level (picklable) function.
        tasks: Keyword arguments for each call.
        jobs: Worker processes when no executor is given (1 = run in this process).
        executor: Optional executor to use instead (not shut down here).
        label: Progress-bar label.
        progress: Show a progress bar on stderr.
    """
    bar = Progress(len(tasks), label, enabled=progress)
    results: list[Any] = [None] * len(tasks)
    if executor is None and jobs <= 1:
        for i, kw in enumerate(tasks):
            results[i] = fn(**kw)
            bar.update()
        bar.close()
        return results
    own = executor is None
    if own:
        ctx = multiprocessing.get_context("fork" if hasattr(os, "fork") else "spawn")
        executor = cf.ProcessPoolExecutor(max_workers=jobs, mp_context=ctx)
    try:
        futures = {executor.submit(fn, **kw): i for i, kw in enumerate(tasks)}
        for fut in cf.as_completed(futures):
            results[futures[fut]] = fut.result()
            bar.update()
    finally:
        bar.close()
        if own:
            executor.shutdown(cancel_futures=True)
    return results


def chunked(items: Iterable[Any], size: int) -> list[list[Any]]:
    """Split ``items`` into lists of at most ``size``."""
    items = list(items)
    return [items[i:i + size] for i in range(0, len(items), size)]
