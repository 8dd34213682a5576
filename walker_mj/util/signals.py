"""Termination signals handled like Ctrl-C: SIGTERM and SIGHUP raise :class:`Terminated`.

Python's default for SIGTERM ends the process at once, skipping every ``finally`` and ``except`` block, so a run killed
in its write window left its temporary files behind.  With :func:`terminate_as_exception` installed, the signal raises
an exception in the main thread instead: :func:`walker_mj.util.atomic.atomic_path` removes its temporary file, the sweep
runner stops its workers, and the command line exits with 128 + the signal number."""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
from typing import Iterator


class Terminated(BaseException):
    """The process received SIGTERM or SIGHUP (a BaseException, like KeyboardInterrupt)."""

    def __init__(self, signum: int) -> None:
        super().__init__(f"terminated by {signal.Signals(signum).name}")
        self.signum = signum

    @property
    def exit_code(self) -> int:
        """The shell's convention for a process ended by the signal: 128 + its number."""
        return 128 + self.signum


def _raise(signum: int, _frame) -> None:
    raise Terminated(signum)


_SIGNALS = tuple(s for s in (getattr(signal, "SIGTERM", None), getattr(signal, "SIGHUP", None)) if s is not None)


@contextlib.contextmanager
def terminate_as_exception() -> Iterator[None]:
    """Within the block, SIGTERM and SIGHUP raise :class:`Terminated` (main thread only; elsewhere a no-op)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = {s: signal.signal(s, _raise) for s in _SIGNALS}
    try:
        yield
    except Terminated:
        # the signal may land inside a library object's __init__ (a Dask Future half built): its __del__ then
        # fails while the process winds down, and Python would print that "Exception ignored" traceback
        sys.unraisablehook = _quiet_unraisable
        raise
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)


def _quiet_unraisable(_unraisable) -> None:
    """After a termination signal: drop the exceptions of objects torn down half built (nothing to report)."""
