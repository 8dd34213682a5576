"""Standard output that fails cleanly: closed early (``| head -1``) or full (``> /dev/full``).

Inside :func:`guarded_stdout`, a write to ``sys.stdout`` that the operating system
refuses raises :class:`StdoutClosed` (broken pipe: the reader has gone, nothing to
say) or :class:`StdoutError` (any other error: one line for the user), and the
file descriptor is pointed at the null device so that Python's final flush at
exit does not print a second traceback.
"""

from __future__ import annotations

import contextlib
import errno
import os
import sys
from typing import Any, Iterator

from walker_mj.exceptions import WalkerError


class StdoutClosed(Exception):
    """The reader of standard output went away (EPIPE)."""


class StdoutError(WalkerError):
    """Standard output could not be written (disk full, I/O error)."""


def _silence(stream: Any) -> None:
    """Point ``stream``'s file descriptor at the null device (if it has one)."""
    with contextlib.suppress(Exception):
        fd = stream.fileno()
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, fd)
        os.close(null)


class _Guarded:
    """A text stream proxy turning OSError on write/flush into StdoutClosed / StdoutError."""

    def __init__(self, stream: Any) -> None:
        self._stream = stream

    def _call(self, name: str, *args: Any) -> Any:
        try:
            return getattr(self._stream, name)(*args)
        except OSError as exc:
            _silence(self._stream)
            if exc.errno == errno.EPIPE or isinstance(exc, BrokenPipeError):
                raise StdoutClosed() from None
            raise StdoutError(f"cannot write to standard output: {exc.strerror or exc}") from None

    def write(self, text: str) -> int:  # noqa: D102
        return self._call("write", text)

    def writelines(self, lines) -> None:  # noqa: D102
        return self._call("writelines", lines)

    def flush(self) -> None:  # noqa: D102
        return self._call("flush")

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


@contextlib.contextmanager
def guarded_stdout() -> Iterator[None]:
    """Within the block ``sys.stdout`` is guarded; it is flushed (still guarded) before the block ends."""
    original = sys.stdout
    if original is None:
        yield
        return
    sys.stdout = _Guarded(original)
    try:
        yield
        sys.stdout.flush()
    finally:
        sys.stdout = original
