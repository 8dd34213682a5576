"""Robot descriptions: a planar biped as data (links, joints, feet, limits, sources)."""

from walker_mj.robot.description import BUILTIN, Foot, Joint, Link, RobotDescription, load_robot, three_link_description
from walker_mj.robot.importer import import_robot
from walker_mj.robot.mjcf_import import from_mjcf
from walker_mj.robot.urdf_import import from_urdf

__all__ = [
    "BUILTIN",
    "Foot",
    "Joint",
    "Link",
    "RobotDescription",
    "from_mjcf",
    "from_urdf",
    "import_robot",
    "load_robot",
    "three_link_description",
]
