"""Parallel, deterministic runner for sweeps, built on ``concurrent.futures.Executor``.

Each task is a plain, picklable ``(function, kwargs)`` pair; its random seed, if
any, is part of the kwargs (derived from the sweep's seed and the task index with
``numpy.random.SeedSequence``), so results do not depend on the number of jobs or
on the order in which workers finish.  Any ``Executor`` works: the default is a
process pool; a Dask (``distributed.Client.get_executor()``) or Ray executor can be
handed in for cluster-sized sweeps.

Worker processes of the default pool never outlive the sweep: they die with
their parent (``PR_SET_PDEATHSIG`` on Linux, and a parent-pid watchdog thread
everywhere, for a parent killed with SIGKILL), they are terminated when the
parent stops early (an exception, Ctrl-C, SIGTERM), and they leave SIGINT to the
parent.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
import sys
import threading
from typing import Any, Callable, Sequence

import numpy as np

from walker_mj.util.limits import worker_count
from walker_mj.util.progress import Progress
from walker_mj.util.signals import default_signals_in_worker

WATCHDOG_PERIOD = 0.5
"""How often a worker checks that its parent is alive [s]."""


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
        jobs: Worker processes when no executor is given (1 = run in this process); never more
            are started than there are tasks, nor than :func:`walker_mj.util.limits.max_jobs`.
        executor: Optional executor to use instead (not shut down here).
        label: Progress-bar label.
        progress: Show a progress bar on stderr.
    """
    bar = Progress(len(tasks), label, enabled=progress)
    results: list[Any] = [None] * len(tasks)
    jobs = worker_count(jobs, len(tasks))
    if executor is None and jobs <= 1:
        for i, kw in enumerate(tasks):
            results[i] = fn(**kw)
            bar.update()
        bar.close()
        return results
    own = executor is None
    if own:
        executor = worker_pool(jobs)
    try:
        futures = {executor.submit(fn, **kw): i for i, kw in enumerate(tasks)}
        for fut in cf.as_completed(futures):
            results[futures[fut]] = fut.result()
            bar.update()
    except BaseException:
        if own:
            stop_workers(executor)
        raise
    finally:
        bar.close()
        if own:
            executor.shutdown(cancel_futures=True)
    return results


def worker_pool(jobs: int) -> cf.ProcessPoolExecutor:
    """A process pool whose workers die with this process (see the module docstring)."""
    ctx = multiprocessing.get_context("fork" if hasattr(os, "fork") else "spawn")
    return cf.ProcessPoolExecutor(max_workers=jobs, mp_context=ctx, initializer=_worker_init,
                                  initargs=(os.getpid(),))


def stop_workers(executor: cf.ProcessPoolExecutor, timeout: float = 5.0) -> None:
    """Terminate the pool's worker processes now (running tasks are abandoned)."""
    procs = list((getattr(executor, "_processes", None) or {}).values())
    executor.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        if p.is_alive():
            p.terminate()
    for p in procs:
        p.join(timeout)
        if p.is_alive():
            p.kill()


def _worker_init(parent_pid: int) -> None:
    """Runs first in each worker: default signal handling, die with the parent."""
    default_signals_in_worker()
    if sys.platform.startswith("linux"):
        import ctypes
        import signal

        try:
            ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL))  # 1 = PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent_pid:  # the parent died before the line above
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent_pid,), daemon=True, name="parent-watchdog").start()


def _watch_parent(parent_pid: int) -> None:
    """Exit the worker as soon as its parent is gone (it is re-parented, so the parent pid changes)."""
    import time

    while os.getppid() == parent_pid:
        time.sleep(WATCHDOG_PERIOD)
    os._exit(1)

