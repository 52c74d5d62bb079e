"""Time parametrisation of a closed joint path: a periodic, time-optimal cycle under rate (and torque) limits,
and the whole motion around it (home, ramps, cycles, home)."""

from repik.trajectory.dynamics import TorqueModel
from repik.trajectory.limits import RateLimits, resolve_limits
from repik.trajectory.motion import Segment, TimedMotion, plan_motion
from repik.trajectory.parametrize import cycle_times, time_parametrize
from repik.trajectory.path import PeriodicJointPath
from repik.trajectory.plot import plot_motion, plot_trajectory
from repik.trajectory.result import Trajectory

__all__ = [
    "PeriodicJointPath",
    "RateLimits",
    "Segment",
    "TimedMotion",
    "TorqueModel",
    "Trajectory",
    "cycle_times",
    "plan_motion",
    "plot_motion",
    "plot_trajectory",
    "resolve_limits",
    "time_parametrize",
]
