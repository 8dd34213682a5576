"""Gait files of the robot-generic HZD: JSON with the robot's name, the decision vector and its metrics.

The file stores ``x`` (:func:`walker_mj.gait.planar_optimize.unpack`), the problem it solves, whether the
robot's rotor inertia was modelled, and the metrics measured at design time; :func:`load_planar_gait`
rebuilds the impact-invariant HZD from ``x`` (alpha_0, alpha_1 and theta+- follow from it).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from walker_mj.gait.planar_hzd import PlanarHZD
from walker_mj.gait.planar_optimize import GaitProblem, unpack
from walker_mj.model.planar import PlanarModel
from walker_mj.robot import load_robot
from walker_mj.robot.description import RobotDescription

GAIT_DIR = Path(__file__).resolve().parent.parent / "data" / "gaits" / "rabbit"
"""Shipped RABBIT gaits."""


def without_rotors(robot: RobotDescription) -> RobotDescription:
    """The same robot with every rotor inertia set to zero (no reflected armature)."""
    joints = tuple(dataclasses.replace(j, rotor_inertia=0.0) for j in robot.joints)
    return dataclasses.replace(robot, joints=joints)


def save_planar_gait(
    path: Path,
    robot: str,
    rotors: bool,
    problem: GaitProblem,
    x: np.ndarray,
    metrics: dict,
    extra: dict | None = None,
    force: bool = False,
) -> None:
    """Write a gait file (``robot``: a shipped name or a description file's path); refuses to overwrite an
    existing file unless ``force`` (then replaced in one rename)."""
    path = Path(path)
    if path.exists() and not force:
        raise FileExistsError(f"path: {path} exists; remove it first")
    doc = {
        "robot": robot,
        "rotor_inertia_modelled": rotors,
        "problem": dataclasses.asdict(problem),
        "x": [float(v) for v in x],
        "metrics": {k: float(v) for k, v in metrics.items()},
    }
    doc.update(extra or {})
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(doc, indent=1) + "\n")
    tmp.replace(path)


def load_planar_gait(path: Path) -> tuple[PlanarHZD, float, dict]:
    """(hzd, zeta-, document) of a gait file, on the robot (with or without rotors) it was designed for."""
    doc = json.loads(Path(path).read_text())
    robot = load_robot(doc["robot"])
    if not doc["rotor_inertia_modelled"]:
        robot = without_rotors(robot)
    problem = GaitProblem(**{k: tuple(v) if isinstance(v, list) else v for k, v in doc["problem"].items()})
    hzd, zeta_minus = unpack(PlanarModel(robot), problem, np.array(doc["x"]))
    return hzd, zeta_minus, doc
