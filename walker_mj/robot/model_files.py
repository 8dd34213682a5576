"""Where the shipped MJCF files are: the one place their folder is found (no MuJoCo import here).

The settings read the MJCF's own values from these files (:mod:`walker_mj.sim.mujoco_settings`), and every
robot's generated scene is the shipped scene's (:func:`walker_mj.robot.mjcf.scene_xml`).
"""

from __future__ import annotations

import os
from pathlib import Path

from walker_mj.exceptions import SimulationError

ROBOT_XML = "three_link_walker.xml"
SCENE_XML = "scene.xml"


def models_dir() -> Path:
    """The folder holding the MJCF files.

    ``WALKER_MJ_MODELS`` in the environment overrides the location; otherwise the
    installed package's ``walker_mj/models`` (a wheel ships ``models/`` there), then
    the source checkout's top-level ``models/`` (editable installs, running from the tree).

    Raises:
        SimulationError: if the folder or its files cannot be found.
    """
    env = os.environ.get("WALKER_MJ_MODELS")
    package = Path(__file__).resolve().parents[1]
    candidates = [Path(env)] if env else [package / "models", package.parent / "models"]
    for folder in candidates:
        if all((folder / name).is_file() for name in (ROBOT_XML, SCENE_XML)):
            return folder
    missing = next(folder / n for n in (ROBOT_XML, SCENE_XML) if not (folder / n).is_file())
    raise SimulationError(f"MJCF model '{missing}' not found (set WALKER_MJ_MODELS to the models folder)")


def model_path(scene: bool = True) -> Path:
    """Path of ``scene.xml`` (``scene=True``) or of the bare robot ``three_link_walker.xml``."""
    return models_dir() / (SCENE_XML if scene else ROBOT_XML)
