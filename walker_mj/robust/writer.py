"""The one writer of the sweeps and the basin: the document (what the JSON holds), its JSON and figure written
together atomically, and the table printed."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import sys
from pathlib import Path
from typing import Callable

from walker_mj.gait.robot_gait import as_robot_gait
from walker_mj.provenance import stamp
from walker_mj.util.atomic import atomic_write_json, check_writable, staged_folder


def gait_fingerprint(gait) -> str:
    """Short hash of a gait's JSON (identifies the gait a sweep was run on)."""
    text = json.dumps(gait.to_dict(), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def document(kind: str, gait, spec, runs: list[dict], summary: dict, **fields) -> dict:
    """A sweep's document: its kind, gait, robot (the identity of the robot the generic stack walks for ``gait``,
    :meth:`RobotGait.identity`), spec, the kind's own ``fields``, summary, runs and provenance."""
    head = {"kind": kind, "gait": {"name": gait.name, "fingerprint": gait_fingerprint(gait)}}
    head["robot"] = as_robot_gait(gait).identity()
    tail = {"summary": summary, "n_runs": len(runs), "runs": runs, "provenance": stamp()}
    return head | {"spec": dataclasses.asdict(spec)} | fields | tail


def check_outputs(paths: tuple[Path, Path] | None, force: bool) -> None:
    """Refuse, before any work, outputs that exist (unless ``force``) or cannot be written."""
    for p in paths or ():
        check_writable(p, force)


def write_outputs(paths: tuple[Path, Path] | None, doc: dict, draw: Callable, force: bool = True) -> None:
    """Write ``doc`` to ``paths[0]`` and ``draw(path)`` its figure to ``paths[1]``: both files, or neither."""
    if not paths:
        return
    with staged_folder(paths[0].parent, force) as stage:
        atomic_write_json(stage / paths[0].name, doc)
        draw(stage / paths[1].name)


def report(stream, lines: list[str], paths: tuple[Path, Path] | None = None) -> None:
    """Print a sweep's table (its first line flush, the others indented) to ``stream`` ("stdout": the current
    sys.stdout; None: nowhere), and the files written."""
    stream = sys.stdout if stream == "stdout" else stream
    if stream is None:
        return
    tail = [f"wrote {paths[0]} and {paths[1]}"] if paths else []
    for i, line in enumerate(lines + tail):
        print(line if i == 0 else "  " + line, file=stream)
