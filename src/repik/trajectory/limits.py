"""The rate limits a timed trajectory respects: joint velocities and accelerations, optionally the tool's speed.

Joint limits come from the user (``vmax``, ``amax``), else from the robot (``velocity_limits``,
``acceleration_limits`` of :class:`~repik.robots.UrdfArm`, read from the URDF). There is no default: a joint that has
no limit from either is an :class:`~repik.InvalidArgumentError` naming ``vmax`` or ``amax`` (a URDF has
velocity limits but seldom acceleration limits; the paper's planar pendula have neither). The acceleration
limits may be left out when joint torque limits bound the accelerations instead (``torques``: a
:class:`~repik.trajectory.dynamics.TorqueModel`); they are then ``inf``. For robots known by name,
:mod:`repik.robots.rates` has published acceleration limits.

The tool is the position part of the task (m/s for a URDF arm, link lengths per second for a
:class:`~repik.robots.PlanarArm`; the whole task where it has no position, e.g. an angle in rad/s).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik._validation import positive_float
from repik.errors import InvalidArgumentError
from repik.robots.planar import PlanarArm

__all__ = ["RateLimits", "resolve_limits", "tool_rows", "tool_speed_unit"]

FloatArray = NDArray[np.float64]

_WHAT = {"vmax": ("velocity", "rad/s"), "amax": ("acceleration", "rad/s²")}


@dataclass(frozen=True)
class RateLimits:
    """Symmetric joint rate limits, where each came from, and the optional tool speed limit.

    Attributes
    ----------
    velocity : ndarray
        Velocity limits ``(n,)``.
    acceleration : ndarray
        Acceleration limits ``(n,)``.
    velocity_source : str
        ``"user"`` or ``"robot"``.
    acceleration_source : str
        ``"user"``, ``"robot"`` or ``"torques"`` (none: the torque limits bound the accelerations).
    tool_speed : float or None
        The tool speed limit, task units per second.
    torques : TorqueModel or None
        The joint torque limits (:class:`~repik.trajectory.dynamics.TorqueModel`).
    """

    velocity: FloatArray
    acceleration: FloatArray
    velocity_source: str
    acceleration_source: str
    tool_speed: float | None = None
    torques: Any = None


def _joint_rates(
    value: ArrayLike | float | None, robot: Any, robot_value: Any, n: int, argument: str, optional: bool
) -> tuple[FloatArray, str]:
    if value is not None:
        try:
            arr = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError):
            raise InvalidArgumentError(argument, f"expected {n} positive numbers, got {value!r}") from None
        if arr.ndim == 0:
            arr = np.full(n, float(arr))
        if arr.shape != (n,):
            raise InvalidArgumentError(argument, f"expected one value or {n} values (one per joint), got {arr.size}")
        if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
            raise InvalidArgumentError(argument, f"every limit must be positive and finite, got {arr.tolist()}")
        return arr, "user"
    arr = np.full(n, np.inf) if robot_value is None else np.asarray(robot_value, dtype=np.float64)
    given = (np.isfinite(arr) & (arr > 0)) if arr.shape == (n,) else np.zeros(n, dtype=bool)
    if np.all(given):
        return arr.copy(), "robot"
    if optional and not np.any(given):
        return np.full(n, np.inf), "torques"
    what, unit = _WHAT[argument]
    names = getattr(robot, "joint_names", None) or [f"joint{i + 1}" for i in range(n)]
    missing = [str(names[i]) for i in np.flatnonzero(~given)]
    shown = ", ".join(missing) if len(missing) < n else "any joint"
    raise InvalidArgumentError(
        argument,
        f"the robot gives no {what} limit for {shown}: give {argument} ({unit}, one value or one per joint)"
        + (", or joint torque limits" if argument == "amax" else ""),
    )


def resolve_limits(
    robot: Any,
    *,
    vmax: ArrayLike | float | None = None,
    amax: ArrayLike | float | None = None,
    max_tool_speed: float | None = None,
    torques: Any = None,
) -> RateLimits:
    """The limits to use: ``vmax``/``amax`` override the robot's.

    Parameters
    ----------
    robot : Kinematics
        The arm; its ``velocity_limits`` / ``acceleration_limits`` when it has them.
    vmax : float or array_like, optional
        Joint velocity limits, one value for all joints or one per joint.
    amax : float or array_like, optional
        Joint acceleration limits, likewise.
    max_tool_speed : float, optional
        An upper bound on the tool's speed.
    torques : TorqueModel, optional
        Joint torque limits, with which ``amax`` may be left out.

    Returns
    -------
    RateLimits
        The limits and where each came from.

    Raises
    ------
    InvalidArgumentError
        Naming ``vmax``, ``amax`` or ``max_tool_speed`` for a value that is not positive or of the wrong size,
        and ``vmax`` or ``amax`` for a joint without a limit from either (no default).
    """
    n = int(robot.n)
    vel, vsrc = _joint_rates(vmax, robot, getattr(robot, "velocity_limits", None), n, "vmax", False)
    acc, asrc = _joint_rates(amax, robot, getattr(robot, "acceleration_limits", None), n, "amax", torques is not None)
    tool = None if max_tool_speed is None else positive_float(max_tool_speed, "max_tool_speed")
    for arr in (vel, acc):
        arr.setflags(write=False)
    return RateLimits(vel, acc, vsrc, asrc, tool, torques)


def tool_rows(robot: Any) -> slice:
    """The rows of the robot's Jacobian that give the tool's velocity (the position part of the task).

    Parameters
    ----------
    robot : Kinematics
        The arm, whose ``position_axes`` (a URDF arm) or kind (a planar arm) say which rows are positions.

    Returns
    -------
    slice
        The rows (the whole task where it has no position part).
    """
    position_axes = getattr(robot, "position_axes", None)
    if position_axes is not None:
        k = len(position_axes) or int(robot.m)
    elif isinstance(robot, PlanarArm):
        k = 2
    else:
        k = int(robot.m)
    return slice(0, k)


def tool_speed_unit(robot: Any) -> str:
    """The unit of the tool speed.

    Parameters
    ----------
    robot : Kinematics
        The arm.

    Returns
    -------
    str
        ``m/s`` (a URDF arm's position), ``length units/s`` (a planar arm), ``rad/s`` (a task that is only an
        angle) or ``task units/s``.
    """
    position_axes = getattr(robot, "position_axes", None)
    if position_axes is not None:
        return "m/s" if position_axes else "rad/s"
    if isinstance(robot, PlanarArm):
        return "length units/s"
    return "task units/s"
