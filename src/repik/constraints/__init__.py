"""Constraints on joint paths, one protocol (:class:`Constraint`: ``check(path) -> Violation``): joint
limits, self-collision and obstacles, checked along whole loops by the trackers, the entry search, the
optimum and the studies."""

from repik.constraints.base import Constraint, Violation, check_all
from repik.constraints.collision import Obstacles, SelfCollision
from repik.constraints.limits import JointLimits
from repik.constraints.motion import check_segment
from repik.constraints.obstacles import (
    Box,
    Capsule,
    Circle,
    HalfSpace,
    Obstacle,
    Sphere,
    load_obstacles,
    parse_obstacles,
)

__all__ = [
    "Box",
    "Capsule",
    "Circle",
    "Constraint",
    "HalfSpace",
    "JointLimits",
    "Obstacle",
    "Obstacles",
    "SelfCollision",
    "Sphere",
    "Violation",
    "check_all",
    "check_segment",
    "load_obstacles",
    "parse_obstacles",
]
