"""Time parametrisation of a closed joint path: a periodic, time-optimal cycle under rate limits."""

from repik.trajectory.limits import RateLimits, resolve_limits
from repik.trajectory.parametrize import cycle_times, time_parametrize
from repik.trajectory.path import PeriodicJointPath
from repik.trajectory.plot import plot_trajectory
from repik.trajectory.result import Trajectory

__all__ = [
    "PeriodicJointPath",
    "RateLimits",
    "Trajectory",
    "cycle_times",
    "plot_trajectory",
    "resolve_limits",
    "time_parametrize",
]
