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
from repik.loops import Circle, Circle3D, Ellipse, Loop, Polyline, Spline3D, sample_loop
from repik.nullspace import augmented_jacobian, gram_schmidt_completion, manipulability, null_space_rows, pseudo_inverse
from repik.optimal import OptimalResult, StartRecord, close_up, optimal_loop
from repik.robots.base import Kinematics
from repik.robots.planar import PlanarArm
from repik.robots.urdf import UrdfArm, packaged_urdf
from repik.studies.spec import Study, load_study, parse_study
from repik.studies.sweep import SweepReport, read_summary, run_sweep
from repik.task import project_to_task
from repik.tracking.drift import track_drift_compensated
from repik.tracking.result import TrackResult, loop_length
from repik.tracking.trackers import track_augmented, track_pinv

__version__ = "0.1.0"

__all__ = [
    "Augmentation",
    "BatchSolveResult",
    "Circle",
    "Circle3D",
    "DiagonalQuadraticFamily",
    "Ellipse",
    "Family",
    "HarmonicFamily",
    "InvalidArgumentError",
    "IterationRecord",
    "Kinematics",
    "LinearFamily",
    "Loop",
    "OptimalResult",
    "PlanarArm",
    "Polyline",
    "QuadraticFamily",
    "RepikError",
    "SolveResult",
    "Spline3D",
    "StartRecord",
    "Study",
    "SweepReport",
    "TrackResult",
    "UrdfArm",
    "augmented_jacobian",
    "close_up",
    "criterion",
    "fit_augmentation",
    "get_family",
    "gram_schmidt_completion",
    "load_study",
    "loop_length",
    "manipulability",
    "null_space_rows",
    "optimal_loop",
    "packaged_urdf",
    "parse_study",
    "project_to_task",
    "pseudo_inverse",
    "read_summary",
    "run_sweep",
    "sample_loop",
    "solve",
    "solve_many",
    "track_augmented",
    "track_drift_compensated",
    "track_pinv",
]
