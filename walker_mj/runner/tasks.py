"""Run independent tasks on Dask (or in this process) with results in task order, streamed to a journal.

Each task is a plain ``(function, kwargs)`` pair; its random seed, if any, is part of
the kwargs, so results do not depend on the number of workers, the scheduler or the
order in which workers finish.  Where they run:

* ``scheduler=None`` and ``jobs > 1``: a local Dask cluster of ``jobs`` worker processes
  (:func:`walker_mj.runner.cluster.dask_client`); without Dask installed, this process,
  one task after the other, with a warning;
* ``scheduler=None`` and ``jobs == 1``: this process (no cluster to start);
* ``scheduler="tcp://host:port"``: the existing Dask cluster at that address, or a
  ``distributed.Client`` handed in (not closed here);
* ``executor``: any ``concurrent.futures.Executor`` (not shut down here).

With ``journal`` every finished result is appended to that file at once
(:class:`walker_mj.runner.journal.Journal`); a run started again with ``resume=True``
computes only the tasks the journal lacks.  A worker that dies (a crash, ``os._exit``,
the out-of-memory killer) is reported with its task's index and arguments: the run stops
with a :class:`WorkerDied` error, or, given ``on_death``, records ``on_death(kwargs,
message)`` as that task's result (not journaled, so a resume tries it again) and goes on.
"""

from __future__ import annotations

import concurrent.futures as cf
import os
import sys
import uuid
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from walker_mj.exceptions import WalkerError
from walker_mj.runner.cluster import dask_available, dask_client
from walker_mj.runner.journal import Journal
from walker_mj.util.progress import Progress


class WorkerDied(WalkerError):
    """A worker process died while it ran a task (the message names the task)."""


def task_seeds(seed: int, n: int) -> list[int]:
    """``n`` independent 32-bit seeds derived from ``seed`` with ``numpy.random.SeedSequence`` (stable across runs:
    a task's seed is part of its kwargs)."""
    return [int(c.generate_state(1)[0]) for c in np.random.SeedSequence(seed).spawn(n)]


def default_jobs() -> int:
    """Number of worker processes to use by default (the CPU count)."""
    return max(1, os.cpu_count() or 1)


def describe(i: int, kwargs: dict, width: int = 160) -> str:
    """One line naming task ``i`` by its arguments (values past 60 characters, and the line past ``width``, cut)."""
    cut = lambda text, n: text if len(text) <= n else text[: n - 3] + "..."  # noqa: E731
    text = ", ".join(f"{k}={cut(repr(v), 60)}" for k, v in kwargs.items())
    return f"task {i} ({cut(text, width)})"


def run_tasks(
    fn: Callable[..., Any],
    tasks: Sequence[dict],
    jobs: int = 1,
    executor: cf.Executor | None = None,
    label: str = "sweep",
    progress: bool = True,
    scheduler=None,
    journal: str | Path | None = None,
    resume: bool = False,
    on_death: Callable[[dict, str], Any] | None = None,
) -> list[Any]:
    """Run ``fn(**kwargs)`` for every kwargs dict in ``tasks``; results in task order.

    ``fn`` is a module-level (picklable) function; where the tasks run (``jobs`` local worker processes, 1 = this
    process; a ``concurrent.futures`` ``executor``; a Dask ``scheduler`` address or ``distributed.Client``), the
    ``journal`` file and ``resume``, and ``on_death(kwargs, message) -> result`` (default: stop): the module
    docstring.  ``label`` names the progress bar (``progress``: on stderr, with the time left) and the journal.
    """
    tasks = list(tasks)
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"jobs: expected a positive integer, got {jobs!r}")
    book = Journal(journal, tasks, label, resume) if journal is not None else None
    done = book.done if book is not None else {}
    results: list[Any] = [done.get(i) for i in range(len(tasks))]
    todo = [i for i in range(len(tasks)) if i not in done]
    resumed = len(tasks) - len(todo)
    bar = Progress(len(todo), label + (f" (resumed, {resumed} done before)" if resumed else ""), enabled=progress)

    def finish(i: int, value: Any) -> None:
        results[i] = book.record(i, value) if book is not None else value
        bar.update()

    try:
        if todo:
            _dispatch(fn, tasks, todo, jobs, executor, scheduler, finish, on_death, label, results, bar)
    except BaseException:
        if book is not None:
            book.discard_if_empty()
        raise
    finally:
        bar.close()
    return results


def _dispatch(fn, tasks, todo, jobs, executor, scheduler, finish, on_death, label, results, bar) -> None:
    """Send the tasks ``todo`` where they run (see the module docstring)."""
    if executor is not None:
        futures = {executor.submit(fn, **tasks[i]): i for i in todo}
        try:
            for fut in cf.as_completed(futures):
                finish(futures[fut], fut.result())
        finally:
            for fut in futures:
                fut.cancel()
        return
    if scheduler is None and (jobs == 1 or len(todo) == 1 or not dask_available()):
        if jobs > 1:
            print(
                f"walker-mj: warning: Dask is not installed, running the {len(todo)} tasks in this process "
                "(pip install 'walker_mj[dask]' for parallel runs)",
                file=sys.stderr,
            )
        for i in todo:
            finish(i, fn(**tasks[i]))
        return
    if scheduler is None or isinstance(scheduler, str):
        with dask_client(min(jobs, len(todo)), address=scheduler) as client:
            _on_dask(client, fn, tasks, todo, finish, on_death, label, results, bar)
    else:
        _on_dask(scheduler, fn, tasks, todo, finish, on_death, label, results, bar)


def _on_dask(client, fn, tasks, todo, finish, on_death, label, results, bar) -> None:
    """Submit ``todo`` to ``client``, collect as they finish; cancel what is left on any exit."""
    import distributed  # optional (the [dask] extra), and heavy: only when a cluster is used

    token = uuid.uuid4().hex[:8]
    futures = {client.submit(fn, **tasks[i], key=f"{label.replace(' ', '-')}-{i}-{token}", pure=False): i for i in todo}
    bar.restart()
    try:
        for fut in distributed.as_completed(list(futures), loop=client.loop):
            i = futures[fut]
            try:
                value = fut.result()
            except distributed.client.FutureCancelledError as exc:
                raise WorkerDied(f"{describe(i, tasks[i])} was cancelled by the scheduler: {exc}") from None
            except distributed.KilledWorker as exc:
                message = f"a worker died while it held {describe(i, tasks[i])}: {exc}"
                if on_death is None:
                    raise WorkerDied(message + " (finished tasks are kept in the journal, if any)") from None
                print(f"walker-mj: warning: {message}", file=sys.stderr)
                results[i] = on_death(tasks[i], message)
                bar.update()
                continue
            finish(i, value)
    finally:
        left = [f for f in futures if not f.done()]
        if left:
            client.cancel(left, force=True)
