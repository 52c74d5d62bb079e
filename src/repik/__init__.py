"""repik: repeatable inverse kinematics of redundant manipulators.

Reference: I. Dulęba and I. Karcz-Dulęba, "Suboptimal approximations in repeatable inverse kinematics for
robot manipulators", Bull. Pol. Ac.: Tech. 65(2), 2017. Radians inside, degrees at the edges.

The top level holds the verbs and the types they return: the trackers (:func:`track_pinv`,
:func:`track_augmented`, :func:`track_drift_compensated`), the algorithm (:func:`solve`, :func:`solve_many`),
the entry search (:func:`search`), the optimum (:func:`optimal_loop`), the comparison (:func:`compare`), the
time law (:func:`time_parametrize`), their options, the statuses and the errors. The nouns live in named
submodules, each with its own ``__all__``: :mod:`repik.robots`, :mod:`repik.loops`, :mod:`repik.constraints`,
:mod:`repik.trajectory`, :mod:`repik.viewer`, :mod:`repik.studies`, :mod:`repik.tasks`, :mod:`repik.families`,
:mod:`repik.augmentation`, :mod:`repik.tracking`. Everything else stays importable from its module.
"""

import importlib
from types import ModuleType

# the named submodules (``repik.loops.Circle`` works after ``import repik``), re-exported as such
from repik import augmentation as augmentation
from repik import constraints as constraints
from repik import families as families
from repik import loops as loops
from repik import robots as robots
from repik import studies as studies
from repik import tasks as tasks
from repik import tracking as tracking
from repik import trajectory as trajectory
from repik.algorithm import BatchSolveResult, SolveResult, solve, solve_many
from repik.compare import Comparison, compare
from repik.entry import SearchResult, search
from repik.errors import InvalidArgumentError, RepikError
from repik.optimal import OptimalResult, optimal_loop
from repik.options import AlgorithmOptions, SearchOptions, TrackerOptions
from repik.status import Status
from repik.tracking import TrackResult, track_augmented, track_drift_compensated, track_pinv
from repik.trajectory import Trajectory, time_parametrize

__version__ = "0.1.0"


def __getattr__(name: str) -> ModuleType:
    """``repik.viewer`` on first use (it loads matplotlib; the other named submodules are imported above)."""
    if name == "viewer":
        return importlib.import_module("repik.viewer")
    raise AttributeError(f"module 'repik' has no attribute {name!r}")


# at most 25 names: the verbs, the results they return, their options, statuses and errors
__all__ = [
    "AlgorithmOptions",
    "BatchSolveResult",
    "Comparison",
    "InvalidArgumentError",
    "OptimalResult",
    "RepikError",
    "SearchOptions",
    "SearchResult",
    "SolveResult",
    "Status",
    "TrackResult",
    "TrackerOptions",
    "Trajectory",
    "compare",
    "optimal_loop",
    "search",
    "solve",
    "solve_many",
    "time_parametrize",
    "track_augmented",
    "track_drift_compensated",
    "track_pinv",
]
