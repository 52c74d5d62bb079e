"""repik: repeatable inverse kinematics of redundant manipulators.

Reference: I. Dulęba and I. Karcz-Dulęba, "Suboptimal approximations in repeatable inverse kinematics for
robot manipulators", Bull. Pol. Ac.: Tech. 65(2), 2017. Radians inside, degrees at the edges.
"""

from repik.algorithm import BatchSolveResult, IterationRecord, SolveResult, solve, solve_many
from repik.augmentation import Augmentation, criterion, fit_augmentation
from repik.errors import InvalidArgumentError, RepikError
from repik.families import (
    DiagonalQuadraticFamily,
    Family,
    HarmonicFamily,
    LinearFamily,
    QuadraticFamily,
    get_family,
)
from repik.kinematics import Kinematics, PlanarArm
from repik.loops import Circle, Ellipse, Loop, Polyline, sample_loop
from repik.nullspace import augmented_jacobian, gram_schmidt_completion, manipulability, null_space_rows, pseudo_inverse
from repik.tracking import TrackResult, loop_length, project_to_task, track_augmented, track_pinv

__version__ = "0.1.0"

__all__ = [
    "Augmentation",
    "BatchSolveResult",
    "Circle",
    "DiagonalQuadraticFamily",
    "Ellipse",
    "Family",
    "HarmonicFamily",
    "InvalidArgumentError",
    "IterationRecord",
    "Kinematics",
    "LinearFamily",
    "Loop",
    "PlanarArm",
    "Polyline",
    "QuadraticFamily",
    "RepikError",
    "SolveResult",
    "TrackResult",
    "augmented_jacobian",
    "criterion",
    "fit_augmentation",
    "get_family",
    "gram_schmidt_completion",
    "loop_length",
    "manipulability",
    "null_space_rows",
    "project_to_task",
    "pseudo_inverse",
    "sample_loop",
    "solve",
    "solve_many",
    "track_augmented",
    "track_pinv",
]
