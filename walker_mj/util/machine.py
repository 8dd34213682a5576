"""What machine a measurement ran on (every absolute timing names it)."""

from __future__ import annotations

import os
import platform
import time
from pathlib import Path


def cpu_model() -> str:
    """The CPU model from /proc/cpuinfo (else what ``platform`` knows)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


_IMPORTED = time.monotonic()
"""When this module was imported (the fallback start of the command where /proc is not readable)."""


def _process_age() -> float | None:
    """Seconds since this process started, from /proc (Linux), else None."""
    try:
        fields = Path("/proc/self/stat").read_text().rsplit(")", 1)[1].split()
        start_ticks = int(fields[19])  # field 22 of stat(5): start time after boot, in clock ticks
        uptime = float(Path("/proc/uptime").read_text().split()[0])
        return uptime - start_ticks / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return None


def command_wall_time() -> float:
    """Wall time of this command so far [s]: since the process started (interpreter start-up and
    imports included), or since :mod:`walker_mj` was imported where the process's start is unknown."""
    age = _process_age()
    return age if age is not None and age >= 0 else time.monotonic() - _IMPORTED


def cpu_text(scheduler: str | None = None) -> str:
    """The measured CPU of this run: model and logical core count, as read here; with a remote
    ``scheduler`` it says the workers' CPUs were not recorded (only this process's machine is known)."""
    text = f"{cpu_model()} ({os.cpu_count() or '?'} logical cores, as read from this machine)"
    if scheduler is not None:
        text += f"; the points ran on the cluster at {scheduler}, whose CPUs were not recorded"
    return text
