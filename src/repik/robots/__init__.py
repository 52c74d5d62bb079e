"""Robots: the :class:`Kinematics` protocol, planar pendula (eq. 40), serial chains from URDF and the arms of
example-robot-data by name (:func:`load`)."""

from repik.robots.base import Kinematics, wrap_angle
from repik.robots.planar import PlanarArm
from repik.robots.registry import ROBOTS, load, robot_names
from repik.robots.urdf import UrdfArm, packaged_urdf, packaged_urdfs

__all__ = [
    "ROBOTS",
    "Kinematics",
    "PlanarArm",
    "UrdfArm",
    "load",
    "packaged_urdf",
    "packaged_urdfs",
    "robot_names",
    "wrap_angle",
]
