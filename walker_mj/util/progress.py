"""A dependency-free progress bar on stderr (one updating line on a terminal,
periodic plain lines otherwise, so CI logs stay readable)."""

from __future__ import annotations

import sys
import time


class Progress:
    """Progress on stderr of ``total`` items, ``label`` in front of the bar (``enabled=False``: silent)."""

    def __init__(self, total: int, label: str = "", enabled: bool = True) -> None:
        self.total = max(int(total), 0)
        self.label = label
        self.stream = sys.stderr
        self.enabled = enabled
        self.done = 0
        self.t0 = time.perf_counter()
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._last = 0.0

    def restart(self) -> None:
        """Start the clock again (the work begins now, e.g. once a cluster is up), so the time left is right."""
        self.t0 = time.perf_counter()

    def update(self, n: int = 1) -> None:
        """Mark ``n`` more items done."""
        self.done += n
        if not self.enabled:
            return
        now = time.perf_counter()
        final = self.done >= self.total
        if not final and now - self._last < (0.2 if self._tty else 5.0):
            return
        self._last = now
        frac = self.done / self.total if self.total else 1.0
        elapsed = now - self.t0
        eta = elapsed / frac - elapsed if frac > 0 else float("nan")
        bar = "#" * int(30 * frac) + "-" * (30 - int(30 * frac))
        line = f"{self.label} [{bar}] {self.done}/{self.total} {elapsed:6.1f}s eta {eta:5.1f}s"
        if self._tty:
            self.stream.write("\r" + line + ("\n" if final else ""))
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def close(self) -> None:
        """Finish the bar (prints the final state once)."""
        if self.enabled and self.done < self.total:
            self.stream.write("\n" if self._tty else "")
            self.stream.flush()
