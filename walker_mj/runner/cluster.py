"""Where the tasks run: a Dask cluster, local by default, or an existing one named by its address.

:func:`dask_client` yields a ``distributed.Client``: on a ``LocalCluster`` of ``jobs``
single-threaded worker processes started for the run (no server to start; it listens on
127.0.0.1 only, its status pages on a free port; its scratch space in a temporary folder), or on the scheduler at ``address``.  Leaving
the block (normally, on an error, Ctrl-C or SIGTERM) closes the client and the local
cluster, kills any of its worker processes still alive and removes the scratch folder.
Local workers ignore SIGINT (the parent handles Ctrl-C).  Each worker holds only the task
it runs (``worker-saturation`` 1) and a worker that dies fails its tasks at once
(``allowed-failures`` 0), so the runner names the case; the scheduler fails every task
the worker held, which can include one that had just finished but was not yet reported.
"""

from __future__ import annotations

import contextlib
import importlib.util
import logging
import os
import re
import shutil
import signal
import tempfile
from typing import Iterator

from walker_mj.exceptions import WalkerError

ADDRESS = re.compile(r"^(tcp|tls|ws|wss|ucx|inproc)://\S+$")
"""What a scheduler address looks like (``tcp://host:8786``)."""

CONNECT_TIMEOUT = "10s"
"""How long to wait for a scheduler named by its address."""

CLOSE_TIMEOUT = 10
"""Seconds the local cluster gets to close before its workers are killed."""


def dask_available() -> bool:
    """Whether ``dask.distributed`` can be imported (the ``[dask]`` extra)."""
    try:
        import distributed  # noqa: F401
    except ImportError:
        return False
    return True


def check_address(address: str) -> str:
    """``address`` if it looks like a scheduler address this run's Dask can reach, else a ValueError
    naming the argument (the scheme is judged before any connection: see :func:`scheme_problem`)."""
    if not isinstance(address, str) or not ADDRESS.match(address):
        raise ValueError(f"scheduler: expected an address such as tcp://host:8786, got {address!r}")
    problem = scheme_problem(address.split("://", 1)[0])
    if problem:
        raise ValueError(f"scheduler {address!r}: {problem}")
    return address


def scheme_problem(scheme: str) -> str | None:
    """Why Dask cannot connect to a scheduler of this scheme from here (None: it can try).

    ``tcp`` and ``ws`` need nothing more; ``tls``/``wss`` need the certificates of Dask's
    ``distributed.comm.tls`` configuration; ``ucx`` needs the UCX bindings; ``inproc`` names a
    scheduler inside one process, never one another command can reach.
    """
    if scheme == "inproc":
        return "an inproc:// scheduler lives inside one Python process; name a tcp:// address"
    if scheme == "ucx" and importlib.util.find_spec("ucp") is None:
        return "ucx:// needs the UCX bindings (ucx-py), which are not installed; name a tcp:// address"
    if scheme in ("tls", "wss") and not _tls_configured():
        return (
            f"{scheme}:// needs TLS certificates in Dask's configuration (distributed.comm.tls.ca-file and "
            "client certificate), and none is set; name a tcp:// address"
        )
    return None


def _tls_configured() -> bool:
    """Whether Dask's configuration names a CA file for TLS connections (False without Dask)."""
    try:
        import dask.config  # optional (the [dask] extra): only for a tls:// address
    except ImportError:
        return False
    return bool(dask.config.get("distributed.comm.tls.ca-file", None))


def _worker_setup() -> int:
    """Run once in each local worker: leave SIGINT (a Ctrl-C to the process group) to the parent; its pid."""
    with contextlib.suppress(ValueError):  # not the main thread: nothing to do
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    return os.getpid()


def _is_child(pid: int) -> bool:
    """Whether ``pid`` is still a child of this process (so a recycled pid is never killed)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return int(f.read().rsplit(")", 1)[1].split()[1]) == os.getpid()
    except (OSError, ValueError, IndexError):
        return False


@contextlib.contextmanager
def dask_client(jobs: int, address: str | None = None, processes: bool = True) -> Iterator:
    """A ``distributed.Client`` for one run (see the module docstring): on the scheduler at ``address``, else on
    ``jobs`` local workers (each one process with one thread; ``processes=False``: threads of this process)."""
    if not dask_available():
        raise WalkerError("Dask is not installed: pip install 'walker_mj[dask]'")
    import dask
    import distributed  # optional (the [dask] extra), and heavy: only when a cluster is used

    if address is not None:
        check_address(address)
        try:
            client = distributed.Client(address, timeout=CONNECT_TIMEOUT, set_as_default=False)
        except Exception as exc:  # noqa: BLE001 - any failure to connect is one line, never a traceback
            text = " ".join(str(exc).split()) or type(exc).__name__
            raise WalkerError(f"cannot reach the Dask scheduler at {address}: {text}") from None
        try:
            yield client
        finally:
            client.close()
        return
    scratch = tempfile.mkdtemp(prefix="walker-mj-dask-")
    cluster = client = None
    pids: list[int] = []
    try:
        with dask.config.set(
            {
                "distributed.scheduler.allowed-failures": 0,
                "distributed.scheduler.worker-saturation": 1.0,
                "distributed.worker.daemon": True,
                "temporary-directory": scratch,
                "distributed.admin.tick.limit": "1h",
            }
        ):
            cluster = distributed.LocalCluster(
                n_workers=max(1, int(jobs)) if processes else 1,
                threads_per_worker=1 if processes else max(1, int(jobs)),
                processes=processes,
                dashboard_address=":0",
                host="127.0.0.1" if processes else None,
                local_directory=scratch,
                silence_logs=logging.CRITICAL,
            )
            client = distributed.Client(cluster, set_as_default=False)
        if processes:
            pids = list(client.run(_worker_setup).values())
        yield client
    finally:
        _close(client, cluster, pids)
        shutil.rmtree(scratch, ignore_errors=True)


def _close(client, cluster, pids: list[int]) -> None:
    """Close the client and cluster, then SIGKILL any worker process that survived."""
    with contextlib.suppress(Exception):
        if client is not None:
            client.close(timeout=CLOSE_TIMEOUT)
    with contextlib.suppress(Exception):
        if cluster is not None:
            cluster.close(timeout=CLOSE_TIMEOUT)
    for pid in pids:
        if _is_child(pid):
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)
