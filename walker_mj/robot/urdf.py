"""A URDF of a described robot, for rigid-body libraries (Pinocchio: tests/test_robot_crosscheck.py).

The planar floating base is written as joints: ``root_x`` (prismatic along x), ``root_z`` (prismatic along z, its
origin at the leg length so that zero is standing), ``root_pitch`` (about (0, -1, 0)), then per leg ``<joint>_<leg>``
hinges about (0, -1, 0): the coordinates of :mod:`walker_mj.model.floating`, the MJCF's.  Each leg ends in a fixed
frame ``foot_<leg>`` at its foot point (an arc foot's centre, with the arc's sphere as collision geometry, so that
:func:`walker_mj.robot.from_urdf` reads the radius back).  URDF has no rotor inertia: the gear ratio and rotor
inertia are written in ``<transmission>`` elements (``mechanicalReduction``, ``motorInertia``, as FROST's RABBIT URDF
does), which a library does not read.  Inertias are written whole (``ixx = iyy = izz``: a valid rigid body; only
``iyy`` acts in the plane).  Each link is drawn as a cylinder along it (the torso to its drawn top).
"""

from __future__ import annotations

from pathlib import Path

from walker_mj.robot.description import RobotDescription
from walker_mj.robot.mjcf import LEGS, _f
from walker_mj.util.atomic import atomic_write_text

_BIG = "1e6"  # limits of the unlimited prismatic joints (URDF requires a <limit>)


def _link(name: str, mass: float = 0.0, com_z: float = 0.0, inertia: float = 0.0, drawn: float = 0.0) -> list[str]:
    """A link; ``drawn`` [m] (signed along z): a visual cylinder from the frame's origin, as the MJCF draws it."""
    if mass == 0.0:
        return [f'  <link name="{name}"/>']
    i = _f(inertia)
    visual = [
        "    <visual>",
        f'      <origin xyz="0 0 {_f(drawn / 2)}" rpy="0 0 0"/>',
        f'      <geometry><cylinder length="{_f(abs(drawn))}" radius="0.02"/></geometry>',
        "    </visual>",
    ]
    return [
        f'  <link name="{name}">',
        "    <inertial>",
        f'      <origin xyz="0 0 {_f(com_z)}" rpy="0 0 0"/>',
        f'      <mass value="{_f(mass)}"/>',
        f'      <inertia ixx="{i}" ixy="0" ixz="0" iyy="{i}" iyz="0" izz="{i}"/>',
        "    </inertial>",
        *(visual if drawn else []),
        "  </link>",
    ]


def _foot_link(name: str, radius: float) -> list[str]:
    """The foot frame (at the foot point, or an arc foot's centre with its sphere as collision geometry)."""
    if not radius:
        return _link(name)
    return [
        f'  <link name="{name}">',
        "    <collision>",
        '      <origin xyz="0 0 0" rpy="0 0 0"/>',
        f'      <geometry><sphere radius="{_f(radius)}"/></geometry>',
        "    </collision>",
        "  </link>",
    ]


def _joint(
    name: str,
    kind: str,
    parent: str,
    child: str,
    z: float = 0.0,
    axis: str = "0 -1 0",
    limits: tuple[float | None, float | None] = (None, None),
) -> list[str]:
    lo, hi = limits
    if kind == "revolute" and lo is None and hi is None:
        kind = "continuous"
    lines = [
        f'  <joint name="{name}" type="{kind}">',
        f'    <origin xyz="0 0 {_f(z)}" rpy="0 0 0"/>',
        f'    <parent link="{parent}"/>',
        f'    <child link="{child}"/>',
    ]
    if kind != "fixed":
        lines.append(f'    <axis xyz="{axis}"/>')
    if kind == "prismatic":
        lines.append(f'    <limit lower="-{_BIG}" upper="{_BIG}" effort="{_BIG}" velocity="{_BIG}"/>')
    elif kind == "revolute":
        lines.append(
            f'    <limit lower="{_f(lo if lo is not None else -1e6)}" upper="{_f(hi if hi is not None else 1e6)}" '
            f'effort="{_BIG}" velocity="{_BIG}"/>'
        )
    return lines + ["  </joint>"]


def robot_urdf(robot: RobotDescription) -> str:
    """The URDF text of ``robot`` (see the module docstring)."""
    t = robot.torso
    lines = [
        '<?xml version="1.0"?>',
        f"<!-- {robot.name}: generated from its robot description by walker_mj.robot.urdf (do not edit). -->",
        f'<robot name="{robot.name}">',
        '  <link name="world"/>',
    ]
    lines += _link("root_x_link") + _link("root_z_link") + _link(t.name, t.mass, t.com, t.inertia, t.length)
    lines += _joint("root_x", "prismatic", "world", "root_x_link", axis="1 0 0")
    lines += _joint("root_z", "prismatic", "root_x_link", "root_z_link", z=robot.leg_length, axis="0 0 1")
    lines += _joint("root_pitch", "revolute", "root_z_link", t.name)
    foot_centre = robot.leg[-1].length - robot.foot.radius
    for leg in LEGS:
        parent, z = t.name, 0.0
        for link, joint in zip(robot.leg, robot.joints):
            child = f"{link.name}_{leg}"
            lines += _link(child, link.mass, -link.com, link.inertia, -link.length)
            lines += _joint(f"{joint.name}_{leg}", "revolute", parent, child, z=-z, limits=(joint.lower, joint.upper))
            parent, z = child, link.length
        lines += _foot_link(f"foot_{leg}", robot.foot.radius)
        lines += _joint(f"foot_{leg}_fixed", "fixed", parent, f"foot_{leg}", z=-foot_centre)
    for leg in LEGS:
        for joint in robot.joints:
            name = f"{joint.name}_{leg}"
            lines += [
                f'  <transmission name="{name}_transmission" type="SimpleTransmission">',
                f'    <joint name="{name}"/>',
                f'    <actuator name="{name}_motor"/>',
                f"    <mechanicalReduction>{_f(joint.gear)}</mechanicalReduction>",
                f"    <motorInertia>{_f(joint.rotor_inertia)}</motorInertia>",
                "  </transmission>",
            ]
    return "\n".join(lines + ["</robot>", ""])


def write_urdf(robot: RobotDescription, path: str | Path) -> Path:
    """Write the URDF (atomically) to ``path``."""
    return atomic_write_text(path, robot_urdf(robot))
