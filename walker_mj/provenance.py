"""Which software and machine made a result: the stamp every run file, metrics file and report carries.

One function builds it (:func:`stamp`); run files (``RunResult.to_dict``), metrics files, sweep and
map files and the markdown reports call it, and :func:`made_with` turns a stamp into the reports'
one-line "Made with ..." sentence.  Versions are read from the installed distributions' metadata
(no engine is imported for it); a package that is not installed is ``None``.
"""

from __future__ import annotations

import functools
import platform

from walker_mj.util.machine import cpu_model

STAMPED = ("mujoco", "drake", "numpy", "scipy", "numba")
"""Distributions whose versions a stamp records (besides Python)."""

LABELS = {"mujoco": "MuJoCo", "drake": "Drake", "numpy": "numpy", "scipy": "scipy", "numba": "numba"}
"""How :func:`made_with` names each of them."""


def _version(dist: str) -> str | None:
    import importlib.metadata  # here, not at import: importing walker_mj.sim must not need it

    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return None


@functools.lru_cache(maxsize=1)
def _cached() -> tuple:
    fields = {name: _version(name) for name in STAMPED}
    fields |= {
        "python": platform.python_version(),
        "platform": platform.platform(),
        "machine": platform.machine(),
        "cpu": cpu_model(),
    }
    return tuple(fields.items())


def stamp() -> dict:
    """The versions of MuJoCo, Drake, numpy, scipy, numba and Python, the platform and the CPU model.

    Keys: ``mujoco``, ``drake``, ``numpy``, ``scipy``, ``numba`` (version strings, ``None`` when not
    installed), ``python``, ``platform``, ``machine``, ``cpu``.  A fresh dict on every call.
    """
    return dict(_cached())


def made_with(st: dict | None = None) -> str:
    """``Made with MuJoCo 4.0.1, Drake 1.51.1, numpy ..., Python 3.11.7; Linux-..., <CPU>.`` from a stamp
    (default: this process's); packages that are not installed are left out."""
    st = stamp() if st is None else st
    if not isinstance(st, dict):
        raise TypeError(f"st: a stamp dict is needed, not {type(st).__name__}")
    parts = [f"{LABELS[k]} {st[k]}" for k in STAMPED if st.get(k)]
    parts.append(f"Python {st.get('python', '?')}")
    return f"Made with {', '.join(parts)}; {st.get('platform', '?')}, {st.get('cpu', '?')}."
