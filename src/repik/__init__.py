"""repik: repeatable inverse kinematics of redundant manipulators.

Reference: I. Dulęba and I. Karcz-Dulęba, "Suboptimal approximations in repeatable inverse kinematics for
robot manipulators", Bull. Pol. Ac.: Tech. 65(2), 2017. Radians inside, degrees at the edges.

The top level holds what a user needs: robots, loops, the trackers, the algorithm (:func:`solve`,
:func:`solve_many`), the entry search, the optimum, the comparison, studies, their options, statuses and
errors. Everything else stays importable from its module (``repik.nullspace``, ``repik.families``, ...).
"""

from repik.algorithm import BatchSolveResult, SolveResult, solve, solve_many
from repik.augmentation import Augmentation, fit_augmentation
from repik.compare import Comparison, compare
from repik.entry import SearchResult, search
from repik.errors import InvalidArgumentError, RepikError
from repik.families import Family, get_family
from repik.loops import Circle, Circle3D, Ellipse, Loop, Polyline, Spline3D, sample_loop
from repik.optimal import OptimalResult, optimal_loop
from repik.options import AlgorithmOptions, TrackerOptions
from repik.robots import Kinematics, PlanarArm, UrdfArm, packaged_urdf
from repik.status import Status
from repik.studies import Study, load_study, run_sweep
from repik.task import project_to_task
from repik.tracking import TrackResult, loop_length, track_augmented, track_drift_compensated, track_pinv
from repik.trajectory import Trajectory, time_parametrize

__version__ = "0.1.0"

__all__ = [
    "AlgorithmOptions",
    "Augmentation",
    "BatchSolveResult",
    "Circle",
    "Circle3D",
    "Comparison",
    "Ellipse",
    "Family",
    "InvalidArgumentError",
    "Kinematics",
    "Loop",
    "OptimalResult",
    "PlanarArm",
    "Polyline",
    "RepikError",
    "SearchResult",
    "SolveResult",
    "Spline3D",
    "Status",
    "Study",
    "TrackResult",
    "TrackerOptions",
    "Trajectory",
    "UrdfArm",
    "compare",
    "fit_augmentation",
    "get_family",
    "load_study",
    "loop_length",
    "optimal_loop",
    "packaged_urdf",
    "project_to_task",
    "run_sweep",
    "sample_loop",
    "search",
    "solve",
    "solve_many",
    "time_parametrize",
    "track_augmented",
    "track_drift_compensated",
    "track_pinv",
]
