"""Extensions found the Python way: package entry points, read lazily (as pytest and Gymnasium find theirs).

An installed package extends walker_mj by naming objects in its ``pyproject.toml``::

    [project.entry-points."walker_mj.engines"]
    mujoco_python = "my_plugin:ENGINE"          # an engines.Engine, or a runner (engines' module docstring)
    [project.entry-points."walker_mj.controllers"]
    critical = "my_plugin:make_controller"      # make(gait, gains, torque_limit) -> Controller
    [project.entry-points."walker_mj.sweeps"]
    leg_mass = "my_plugin:LEG_MASS"             # a robust.sweeps.SweepKind
    [project.entry-points."walker_mj.robots"]
    hare = "my_plugin:robot_file"               # a RobotDescription, a description file, or a callable giving one

The registries (:mod:`walker_mj.engines`, :mod:`walker_mj.control`, :mod:`walker_mj.robust.sweeps`,
:func:`walker_mj.robot.load_robot`) read their group the first time they are asked for names, so the
command line offers an installed extension in its choices and ``--help`` and a worker process finds it
too.  A plugin that fails to load, or names a built-in, is left out with one warning naming it (the
command line prints it as one ``walker-mj: warning:`` line); the other commands are not stopped.
This module sits below every other one: it imports nothing of the package's.
"""

from __future__ import annotations

import functools
import warnings
from importlib import metadata
from typing import Any, Callable

KINDS = {
    "walker_mj.engines": "engine",
    "walker_mj.controllers": "controller",
    "walker_mj.sweeps": "sweep kind",
    "walker_mj.robots": "robot",
}
"""The entry-point groups walker_mj reads, with what each entry names."""

GROUPS = tuple(KINDS)


class PluginWarning(UserWarning):
    """A plugin left out (it failed to load, gave the wrong kind of object, or named a built-in)."""


def entry_points(group: str) -> tuple[metadata.EntryPoint, ...]:
    """The installed entry points of ``group``, by name (the first distribution's where two share a name)."""
    if group not in GROUPS:
        raise ValueError(f"unknown plugin group {group!r} (walker_mj reads {', '.join(GROUPS)})")
    seen: dict[str, metadata.EntryPoint] = {}
    for ep in metadata.entry_points(group=group):
        seen.setdefault(ep.name, ep)
    return tuple(seen[name] for name in sorted(seen))


def _origin(ep: metadata.EntryPoint) -> str:
    dist = getattr(ep, "dist", None)
    return f"{ep.value}" + (f" from {dist.name}" if dist is not None and getattr(dist, "name", None) else "")


def warn(group: str, ep: metadata.EntryPoint, why: str) -> None:
    """One warning line naming the plugin left out and why."""
    warnings.warn(f"plugin {KINDS[group]} '{ep.name}' ({_origin(ep)}) left out: {why}", PluginWarning, stacklevel=3)


@functools.cache
def load(group: str, builtins: tuple[str, ...] = (), check: Callable[[Any], str] | None = None) -> dict[str, Any]:
    """The loaded objects of ``group`` by entry-point name, once per process.

    ``builtins``: names a plugin may not take (it is left out with a warning); ``check(obj)`` returns
    why an object is not of the group's kind ("" when it is).  A plugin whose import raises anything
    is left out with a warning, never an exception.
    """
    found: dict[str, Any] = {}
    for ep in entry_points(group):
        if ep.name in builtins:
            warn(group, ep, f"'{ep.name}' is a built-in name")
            continue
        try:
            obj = ep.load()
        except Exception as exc:  # a broken plugin must not stop the other commands
            warn(group, ep, f"{type(exc).__name__}: {exc}".splitlines()[0])
            continue
        why = check(obj) if check is not None else ""
        if why:
            warn(group, ep, why)
            continue
        found[ep.name] = obj
    return found
