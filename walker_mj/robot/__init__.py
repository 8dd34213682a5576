"""Robot descriptions: a planar biped as data (links, joints, feet, limits, sources)."""

from walker_mj.robot.description import BUILTIN, Foot, Joint, Link, RobotDescription, load_robot, three_link_description

__all__ = ["BUILTIN", "Foot", "Joint", "Link", "RobotDescription", "load_robot", "three_link_description"]
