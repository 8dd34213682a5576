"""Import a planar biped from the format it comes in: URDF (:func:`from_urdf`) or MJCF (:func:`from_mjcf`).

:func:`import_robot` picks the reader by the file's root element (``<robot>``: URDF, ``<mujoco>``: MJCF).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

from walker_mj.exceptions import RobotError
from walker_mj.robot.description import RobotDescription
from walker_mj.robot.mjcf_import import from_mjcf
from walker_mj.robot.urdf_import import from_urdf


def import_robot(path: str | Path, name: str | None = None) -> RobotDescription:
    """The description of the URDF or MJCF file ``path`` (named ``name``, default the file's own).

    Raises:
        RobotError: unreadable file, neither format, or a robot outside the family (one line each).
    """
    path = Path(path)
    if not path.is_file():
        raise RobotError(f"robot import: no such file '{path}'")
    try:
        tag = ET.parse(path).getroot().tag
    except ET.ParseError as exc:
        raise RobotError(f"robot import: '{path}' is not XML ({exc})") from None
    if tag == "robot":
        return from_urdf(path, name)
    if tag == "mujoco":
        return from_mjcf(path, name)
    raise RobotError(f"robot import: '{path}' is neither URDF (<robot>) nor MJCF (<mujoco>): its root is <{tag}>")
