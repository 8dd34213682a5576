"""A robot's identity: its name and a content hash of its physics, and where robots of a name are found.

:func:`physics` is the canonical form of every physical value of a description (gravity; the torso's and each
leg link's mass, length, centre of mass and inertia; each joint's gear, rotor inertia and limits; the foot), in
the description's order and without its names, prose or sources; :func:`robot_sha256` is the SHA-256 of that
form written as canonical JSON (sorted keys, no spaces, every number as Python's shortest exact float repr).
Two descriptions with the same hash are the same physics to the bit, whatever they are called.

A gait file names its design robot by name and hash; :func:`find_robot` looks for it among the
:func:`robot_sources`: the shipped descriptions, those that extensions add (:func:`add_robot_source`) and the
description files next to the gait file.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Callable, Iterable

from walker_mj.exceptions import RobotError
from walker_mj.robot.description import BUILTIN, RobotDescription, load_robot, plugin_robots, robots_dir

_SOURCES: list[Callable[[], Iterable[str | Path]]] = []
"""Extensions' robot sources (:func:`add_robot_source`): functions returning description files."""

MAX_SCANNED = 200
"""At most this many ``*.json`` files of a gait file's folder are read as candidate descriptions."""

MAX_DESCRIPTION_BYTES = 1_000_000
"""A candidate file next to a gait larger than this is no description (skipped unread)."""


def _num(value: float | None) -> float | None:
    """A value as it enters the hash (``-0.0`` as ``0.0``; None stays None: no limit)."""
    return None if value is None else float(value) + 0.0


def physics(robot: RobotDescription) -> dict:
    """Every physical value of ``robot`` (see the module docstring), as plain JSON data."""

    def link(ln) -> dict:
        return {k: _num(getattr(ln, k)) for k in ("mass", "length", "com", "inertia")}

    return {
        "gravity": _num(robot.gravity),
        "torso": link(robot.torso),
        "leg": [link(ln) for ln in robot.leg],
        "joints": [{k: _num(getattr(j, k)) for k in ("gear", "rotor_inertia", "lower", "upper")} for j in robot.joints],
        "foot": {"type": robot.foot.kind, "radius": _num(robot.foot.radius)},
    }


def robot_sha256(robot: RobotDescription) -> str:
    """The SHA-256 (hex) of :func:`physics` as canonical JSON."""
    text = json.dumps(physics(robot), sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def short(sha256: str) -> str:
    """The first 12 hex digits of a hash, as messages print it."""
    return sha256[:12]


def add_robot_source(source: Callable[[], Iterable[str | Path]]) -> None:
    """Register a function that returns robot description files (an installed extension's robots):
    :func:`robot_sources` then lists them after the shipped ones."""
    if not callable(source):
        raise TypeError(f"a robot source must be callable, got {type(source).__name__}")
    _SOURCES.append(source)


def robot_sources(folder: str | Path | None = None) -> list[tuple[str, Path]]:
    """(where, description file) of every candidate robot: the shipped ones, the registered sources'
    (:func:`add_robot_source`) and, given a gait file's ``folder``, the ``*.json`` files in it (at most
    :data:`MAX_SCANNED`, sorted)."""
    out = [("shipped", robots_dir() / f) for f in dict.fromkeys(BUILTIN.values())]  # a file once, whatever its names
    for source in _SOURCES:
        out += [("installed", Path(p)) for p in source()]
    if folder is not None:
        files = sorted(Path(folder).glob("*.json"))[:MAX_SCANNED]
        out += [(f"next to the gait in {folder}", p) for p in files]
    return out


def _candidate(path: Path) -> RobotDescription | None:
    """The description in ``path``, or None where the file is no (valid) description."""
    try:
        if path.stat().st_size > MAX_DESCRIPTION_BYTES:
            return None
        return RobotDescription.from_json(path)
    except (RobotError, OSError):
        return None


def find_robot(
    name: str, sha256: str, folder: str | Path | None = None, modelled=None
) -> tuple[RobotDescription, str, Path] | None:
    """The first robot of :func:`robot_sources`, then of the installed plugins' robots, called ``name`` whose physics
    (after ``modelled``, a map of the description, e.g. dropping the rotors) hashes to ``sha256``: (description,
    where it was found, its file -- for a plugin's robot its registered name, which ``load_robot`` and ``--robot``
    take); None if there is none."""
    for where, path in robot_sources(folder):
        robot = _candidate(path)
        if robot is None or robot.name != name:
            continue
        model = modelled(robot) if modelled is not None else robot
        if robot_sha256(model) == sha256:
            return robot, f"{where}: {path}", path
    for key in plugin_robots():  # the installed plugins' robots (entry points), by their registered name
        try:
            robot = load_robot(key)
        except RobotError:
            continue
        model = modelled(robot) if modelled is not None else robot
        if robot.name == name and robot_sha256(model) == sha256:
            return robot, f"installed plugin robot '{key}'", Path(key)
    return None


def builtin_robot(name: str) -> tuple[RobotDescription, Path] | None:
    """The shipped robot whose description is called ``name`` (or whose command-line name is ``name``) and its
    file, or None."""
    for key, file in BUILTIN.items():
        robot = RobotDescription.from_json(robots_dir() / file)
        if name in (key, robot.name):
            return robot, robots_dir() / file
    return None
