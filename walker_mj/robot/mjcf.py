"""MuJoCo models (MJCF) generated from a robot description, Menagerie style.

``robot_xml(robot)`` is the robot (``models/<name>/<name>.xml``), ``scene_xml(robot)`` the scene that includes it
(``models/<name>/scene.xml``: the three-link scene's floor, light, sky and side camera, raised to the robot's hip).
Planar: the root body is the torso at the hip with slides ``root_x``, ``root_z`` and the hinge ``root_pitch`` about
(0, -1, 0), then per leg the hinges ``<joint>_<leg>`` (coordinates: :mod:`walker_mj.model.floating`), each with the
reflected rotor inertia as ``armature`` and the description's limits as ``range``; each leg ends in a sphere foot
(the arc's radius, or the settings' small sphere for a point foot, its lowest point at the foot point) with a touch
sensor ``foot_<leg>_touch`` on its site ``foot_<leg>_site`` (the normal force the walking loop reads).  Options and
the foot contact come from the :class:`~walker_mj.sim.mujoco_settings.MujocoSettings` the caller passes
(``from_mjcf()``: the three-link MJCF's own, the matched contact of docs/validation.md): one home for both robots.  The shipped MJCF files are found in one
place, :func:`models_dir` (the settings read the MJCF's own values from them; every generated scene is the shipped
scene's).
"""

from __future__ import annotations

import os
import re
from pathlib import Path

from walker_mj.exceptions import SimulationError
from walker_mj.robot.description import RobotDescription
from walker_mj.util.atomic import atomic_write_text

ROBOT_XML = "three_link_walker.xml"
SCENE_XML = "scene.xml"


def models_dir() -> Path:
    """The folder holding the shipped MJCF files (SimulationError where it or its files are missing):
    ``WALKER_MJ_MODELS`` in the environment, else the installed package's ``walker_mj/models`` (a wheel ships
    ``models/`` there), then the source checkout's top-level ``models/`` (editable installs, running from the tree)."""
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


ROT_INERTIA_FLOOR = 1e-9
"""Rotational inertia written for a link whose description says 0 (MuJoCo needs > 0) [kg m^2]."""

LEGS = (0, 1)

LIMIT_SOLREF = (0.002, 1.0)
"""solreflimit of every joint limit (time constant [s], damping ratio): stiffer than MuJoCo's default (0.02, 1),
which lets a knee driven at 8 rad/s into its limit hyperextend by 0.059 rad (3.4 deg); with this, 0.0057 rad
(tests/test_rabbit_loop.py).  MuJoCo raises the time constant to 2 timesteps where the step is longer."""


COLOURS = {"torso": "0.25 0.45 0.75 1", 0: "0.85 0.55 0.2 1", 1: "0.35 0.7 0.35 1"}
"""The three-link walker's colours: torso blue, leg 0 orange, leg 1 green."""


def _f(x: float) -> str:
    """A number as MJCF text (15 significant digits, no negative zero)."""
    return f"{float(x) + 0.0:.15g}"


def _foot_radius(robot: RobotDescription, s) -> float:
    """The foot sphere's radius: the arc's, or the settings' small sphere for a point foot (below a tenth of the leg:
    the analytic model's foot is a point).

    Raises:
        SimulationError: a point foot's sphere of a tenth of the leg or more."""
    if robot.foot.kind == "arc":
        return robot.foot.radius
    if not 0.0 < s.foot_radius < robot.leg_length / 10:
        raise SimulationError(f"foot_radius must be in (0, r/10), got {s.foot_radius!r}")
    return s.foot_radius


MJCF_INTEGRATORS = {"euler": "Euler", "rk4": "RK4", "implicit": "implicit", "implicitfast": "implicitfast"}
"""MJCF's keyword for each integrator name of the settings."""


def _header(robot: RobotDescription, s) -> list[str]:
    foot_r = _foot_radius(robot, s)
    solref, solimp = " ".join(map(_f, s.solref)), " ".join(map(_f, s.solimp))
    return [
        f"<!-- {robot.name}: generated from its robot description by walker_mj.robot.mjcf (do not edit by hand;",
        "     regenerate with scripts/make_robot_models.py).  Planar: the root body is the torso at the hip",
        "     (root_x, root_z slides, root_pitch hinge about (0, -1, 0)); hinge angles are counter-clockwise",
        "     seen from -y, 0 = leg straight down under an upright torso; armature = gear^2 * rotor inertia. -->",
        f'<mujoco model="{robot.name}">',
        '  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>',
        f'  <option timestep="{_f(s.timestep)}" integrator="{MJCF_INTEGRATORS[s.integrator]}" cone="{s.cone}" '
        f'impratio="{_f(s.impratio)}" noslip_iterations="{int(s.noslip_iterations)}" gravity="0 0 {_f(-robot.gravity)}"/>',
        "  <custom>",
        f'    <numeric name="control_dt" data="{_f(s.control_dt)}"/>',
        "  </custom>",
        "  <default>",
        f'    <default class="{robot.name}">',
        '      <motor gear="1"/>',
        f'      <joint damping="0" frictionloss="0" solreflimit="{" ".join(map(_f, LIMIT_SOLREF))}"/>',
        '      <default class="visual">',
        '        <geom type="capsule" contype="0" conaffinity="0" group="2" density="0"/>',
        "      </default>",
        '      <default class="foot">',
        f'        <geom type="sphere" size="{_f(foot_r)}" contype="1" conaffinity="0" condim="3" group="3" '
        f'priority="1" friction="{_f(s.friction)} 0.005 0.0001" solref="{solref}" solimp="{solimp}" density="0"/>',
        "      </default>",
        '      <site type="sphere" size="0.01" group="4"/>',
        "    </default>",
        "  </default>",
    ]


def _inertial(mass: float, com_z: float, inertia: float) -> str:
    i = _f(max(inertia, ROT_INERTIA_FLOOR))
    return f'<inertial pos="0 0 {_f(com_z)}" mass="{_f(mass)}" diaginertia="{i} {i} {i}"/>'


def _leg(robot: RobotDescription, leg: int, indent: str, foot_r: float) -> list[str]:
    lines, closers = [], []
    pos = 0.0
    for k, (link, joint) in enumerate(zip(robot.leg, robot.joints)):
        pad = indent + "  " * k
        limits = ""
        if joint.lower is not None or joint.upper is not None:
            lo = _f(joint.lower) if joint.lower is not None else "-1e10"
            hi = _f(joint.upper) if joint.upper is not None else "1e10"
            limits = f' range="{lo} {hi}"'
        lines += [
            f'{pad}<body name="{link.name}_{leg}" pos="0 0 {_f(-pos)}">',
            f'{pad}  <joint name="{joint.name}_{leg}" type="hinge" axis="0 -1 0" armature="{_f(joint.armature)}"{limits}/>',
            f"{pad}  {_inertial(link.mass, -link.com, link.inertia)}",
            f'{pad}  <geom name="{link.name}_{leg}_geom" class="visual" fromto="0 0 0 0 0 {_f(-link.length)}" size="0.02" '
            f'rgba="{COLOURS[leg]}"/>',
        ]
        closers.append(f"{pad}</body>")
        pos = link.length
    pad = indent + "  " * len(robot.leg)
    last = robot.leg[-1].length
    lines.append(f'{pad}<geom name="foot_{leg}" class="foot" pos="0 0 {_f(-(last - foot_r))}"/>')
    # the touch sensor counts contacts inside its site: a sphere that holds the foot sphere's contact point
    lines.append(f'{pad}<site name="foot_{leg}_site" pos="0 0 {_f(-last)}" size="{_f(2 * foot_r)}"/>')
    return lines + closers[::-1]


def robot_xml(robot: RobotDescription, s) -> str:
    """The robot's MJCF text (see the module docstring) under the MuJoCo settings ``s`` (``MujocoSettings.from_mjcf()``:
    the three-link MJCF's own)."""
    t = robot.torso
    lines = _header(robot, s) + [
        "  <worldbody>",
        f'    <body name="{t.name}" pos="0 0 {_f(robot.leg_length)}" childclass="{robot.name}">',
        '      <joint name="root_x" type="slide" axis="1 0 0"/>',
        '      <joint name="root_z" type="slide" axis="0 0 1"/>',
        '      <joint name="root_pitch" type="hinge" axis="0 -1 0"/>',
        f"      {_inertial(t.mass, t.com, t.inertia)}",
        f'      <geom name="{t.name}_geom" class="visual" fromto="0 0 0 0 0 {_f(t.length)}" size="0.03" '
        f'rgba="{COLOURS["torso"]}"/>',
        '      <site name="hip_site" pos="0 0 0"/>',
    ]
    for leg in LEGS:
        lines += _leg(robot, leg, "      ", _foot_radius(robot, s))
    lines += ["    </body>", "  </worldbody>", "  <actuator>"]
    limit = f' ctrlrange="{_f(-s.torque_limit)} {_f(s.torque_limit)}"' if s.torque_limit else ""
    lines += [
        f'    <motor name="{j.name}_{leg}_motor" joint="{j.name}_{leg}" class="{robot.name}"{limit}/>'
        for leg in LEGS
        for j in robot.joints
    ]
    lines += ["  </actuator>", "  <sensor>"]
    lines += [f'    <touch name="foot_{leg}_touch" site="foot_{leg}_site"/>' for leg in LEGS]
    lines += [
        "  </sensor>",
        "  <keyframe>",
        f'    <key name="home" qpos="{" ".join(["0"] * (3 + 2 * robot.n_links))}"/>',
        "  </keyframe>",
        "</mujoco>",
        "",
    ]
    return "\n".join(lines)


def scene_xml(robot: RobotDescription) -> str:
    """The scene (floor, light, sky, side camera) including ``<name>.xml``, from the three-link scene."""
    text = (models_dir() / SCENE_XML).read_text()
    hip = robot.leg_length
    subs = [
        (r'<include file="' + re.escape(ROBOT_XML) + '"/>', f'<include file="{robot.name}.xml"/>'),
        (r'<mujoco model="[^"]*"', f'<mujoco model="{robot.name}_scene"'),
        (
            r'<statistic center="0 0 [^"]*" extent="[^"]*"/>',
            f'<statistic center="0 0 {_f(0.8 * hip)}" extent="{_f(2 * hip)}"/>',
        ),
        (r'pos="0 -4 [^"]*"', f'pos="0 {_f(-4 * hip)} {_f(0.9 * hip)}"'),
    ]
    for pattern, new in subs:
        text, count = re.subn(pattern, new, text)
        if count != 1:
            raise RuntimeError(f"the three-link scene changed: {pattern!r} matched {count} times")
    return re.sub(r"<!--.*?-->\n", "", text, count=1, flags=re.S).replace(
        "<mujoco",
        f"<!-- Scene for {robot.name}: generated by walker_mj.robot.mjcf.scene_xml from the three-link "
        "scene (models/scene.xml). -->\n<mujoco",
        1,
    )


def write_models(robot: RobotDescription, folder: str | Path, settings) -> list[Path]:
    """Write ``<name>.xml`` (under MuJoCo ``settings``) and ``scene.xml`` into ``folder`` (atomically); return the paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    return [
        atomic_write_text(folder / f"{robot.name}.xml", robot_xml(robot, settings)),
        atomic_write_text(folder / "scene.xml", scene_xml(robot)),
    ]
