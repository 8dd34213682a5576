"""Gait files of the robot-generic HZD: JSON with the design robot's identity, the decision vector and its metrics.

The file stores ``x`` (:func:`walker_mj.gait.planar_optimize.unpack`), the problem it solves, whether the
robot's rotor inertia was modelled, the metrics measured at design time and its design robot: ``robot`` (a
name, or a description file, relative to the gait file's folder) and ``robot_sha256``
(:func:`walker_mj.robot.identity.robot_sha256` of the robot as modelled: without its rotors where the file says
so).  :func:`design_robot` finds that robot (:func:`walker_mj.robot.identity.find_robot`: shipped, installed or
next to the gait file); a file without ``robot_sha256`` (written before it existed) is taken to be the named
shipped robot's, and the origin says so.  :func:`load_planar_gait` rebuilds the impact-invariant HZD from ``x``
(alpha_0, alpha_1 and theta+- follow from it) on that robot.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import warnings
from pathlib import Path
from typing import NamedTuple

import numpy as np

from walker_mj.exceptions import GaitError
from walker_mj.gait.planar_hzd import PlanarHZD
from walker_mj.gait.planar_optimize import GaitProblem, unpack
from walker_mj.model.planar import PlanarModel
from walker_mj.robot.description import RobotDescription
from walker_mj.robot.identity import builtin_robot, find_robot, robot_sha256, short
from walker_mj.util.atomic import atomic_write_text
from walker_mj.util.jsonfile import read_json

GAIT_DIR = Path(__file__).resolve().parent.parent / "data" / "gaits" / "rabbit"
"""Shipped RABBIT gaits (the shipped gaits' folder is its parent; located next to the package source)."""


def without_rotors(robot: RobotDescription) -> RobotDescription:
    """The same robot with every rotor inertia set to zero (no reflected armature)."""
    joints = tuple(dataclasses.replace(j, rotor_inertia=0.0) for j in robot.joints)
    return dataclasses.replace(robot, joints=joints)


def modelled(robot: RobotDescription, rotors: bool) -> RobotDescription:
    """The robot as a gait's design modelled it: ``robot``, without its rotors unless ``rotors``."""
    return robot if rotors else without_rotors(robot)


def planar_gait_doc(
    robot: RobotDescription, rotors: bool, problem: GaitProblem, x: np.ndarray, metrics: dict, extra: dict | None = None
) -> dict:
    """The gait file's document of a design on ``robot`` (its name and the hash of its modelled physics recorded)."""
    doc = {
        "robot": robot.name,
        "robot_sha256": robot_sha256(modelled(robot, rotors)),
        "rotor_inertia_modelled": rotors,
        "problem": dataclasses.asdict(problem),
        "x": [float(v) for v in x],
        "metrics": {k: float(v) for k, v in metrics.items()},
    }
    doc.update(extra or {})
    return doc


def save_planar_gait(
    path: Path,
    robot: RobotDescription,
    rotors: bool,
    problem: GaitProblem,
    x: np.ndarray,
    metrics: dict,
    extra: dict | None = None,
    force: bool = False,
) -> None:
    """Write :func:`planar_gait_doc`'s gait file atomically (:func:`~walker_mj.util.atomic.atomic_write_text`: an
    existing file is replaced only with ``force``)."""
    atomic_write_text(
        path, json.dumps(planar_gait_doc(robot, rotors, problem, x, metrics, extra), indent=1) + "\n", force
    )


def _names_a_file(spec: str) -> bool:
    return spec.endswith(".json") or "/" in spec or "\\" in spec


class DesignRobot(NamedTuple):
    """A gait file's design robot: as modelled, where it was found, its sha256 and its description file (None: the
    description was given)."""

    robot: RobotDescription
    origin: str
    sha256: str
    file: Path | None


def design_robot(doc: dict, path: Path, given: RobotDescription | None = None) -> DesignRobot:
    """The design robot of the gait file ``path`` read as ``doc``: ``given`` where its physics (as the gait modelled
    them) have the recorded sha256, else the file or the name the gait records (:func:`~walker_mj.robot.identity.find_robot`).

    Raises:
        GaitError: the named robot (or file) is not found, or its physics are not the recorded hash's.
    """
    path, spec, recorded = Path(path), doc["robot"], doc.get("robot_sha256")
    rotors = bool(doc["rotor_inertia_modelled"])
    if not isinstance(spec, str) or not spec:
        raise GaitError(f"gait file '{path}': 'robot' must be a robot's name or a description file, got {spec!r}")
    if recorded is not None and not (isinstance(recorded, str) and len(recorded) == 64):
        raise GaitError(f"gait file '{path}': 'robot_sha256' must be 64 hex digits, got {recorded!r}")
    if given is not None and recorded is not None and robot_sha256(modelled(given, rotors)) == recorded:
        return DesignRobot(modelled(given, rotors), "the robot given", recorded, None)
    if _names_a_file(spec):
        file = Path(spec) if Path(spec).is_absolute() else path.parent / spec
        robot, origin = RobotDescription.from_json(file), f"file {file}"
    elif recorded is not None:
        found = find_robot(spec, recorded, path.parent, lambda r: modelled(r, rotors))
        if found is None:
            raise GaitError(
                f"gait '{path.stem}' was designed for robot '{spec}' (sha256 {short(recorded)}), which is none of "
                f"the shipped or installed robots nor a description next to the gait file (in {path.parent})"
            )
        robot, origin, file = found
    else:
        shipped = builtin_robot(spec)
        if shipped is None:
            raise GaitError(f"gait file '{path}': robot '{spec}' is no shipped robot and the file records no sha256")
        robot, file = shipped
        origin = f"the shipped robot '{spec}' (assumed: the gait file records no robot_sha256)"
        warnings.warn(
            f"gait '{path.stem}' records no robot_sha256: taken to be designed for the shipped robot '{spec}'",
            stacklevel=2,
        )
    robot = modelled(robot, rotors)
    sha = robot_sha256(robot)
    if recorded is not None and sha != recorded:
        raise GaitError(
            f"gait '{path.stem}' was designed for robot '{robot.name}' (sha256 {short(recorded)}), but its {origin} "
            f"is another robot (sha256 {short(sha)})"
        )
    return DesignRobot(robot, origin, sha, file)


def read_gait_doc(path: str | Path) -> dict:
    """A gait file's JSON object (:func:`~walker_mj.util.jsonfile.read_json`: a regular file of bounded size only).

    Raises:
        GaitError: the file cannot be read, is no JSON or no JSON object.
    """
    doc = read_json(path, "gait file", GaitError)
    if not isinstance(doc, dict):
        raise GaitError(f"gait file '{path}' must hold a JSON object, got {type(doc).__name__}")
    return doc


@functools.cache
def gait_index() -> dict:
    """``data/gaits/index.json``: each robot's gait names (files relative to its folder), default design problem,
    controller preset and map gaits, by the description's name (read once per process: package data; callers only
    read it)."""
    return read_json(GAIT_DIR.parent / "index.json", "gait index", GaitError)


def gait_problem(doc: dict) -> GaitProblem:
    """The design problem a gait file records."""
    return GaitProblem(**{k: tuple(v) if isinstance(v, list) else v for k, v in doc["problem"].items()})


def hzd_on(robot: RobotDescription, doc: dict) -> tuple[PlanarHZD, float]:
    """(hzd, zeta-) of the gait document's decision vector on ``robot``'s model (impact invariance on it)."""
    return unpack(PlanarModel(robot), gait_problem(doc), np.array(doc["x"]))


def load_planar_gait(path: Path) -> tuple[PlanarHZD, float, dict]:
    """(hzd, zeta-, document) of a gait file, on the robot (with or without rotors) it was designed for."""
    doc = read_gait_doc(path)
    robot = design_robot(doc, Path(path)).robot
    hzd, zeta_minus = hzd_on(robot, doc)
    return hzd, zeta_minus, doc
