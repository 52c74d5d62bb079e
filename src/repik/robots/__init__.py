"""Robots: the :class:`Kinematics` protocol, planar pendula (eq. 40) and serial chains from URDF."""

from repik.robots.base import Kinematics, wrap_angle
from repik.robots.planar import PlanarArm
from repik.robots.urdf import UrdfArm, packaged_urdf, packaged_urdfs

__all__ = ["Kinematics", "PlanarArm", "UrdfArm", "packaged_urdf", "packaged_urdfs", "wrap_angle"]
