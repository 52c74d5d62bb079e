"""A ``trajectory_msgs/JointTrajectory`` from a timed motion, and the FollowJointTrajectory goal as YAML.

The goal is what ``ros2 action send_goal /<controller>/follow_joint_trajectory
control_msgs/action/FollowJointTrajectory "$(cat FILE.yaml)"`` reads: a mapping ``trajectory`` with
``joint_names`` (the URDF's) and ``points``, each with ``positions``, ``velocities``, ``accelerations`` (rad,
rad/s, rad/s²) and ``time_from_start`` as ``sec`` and ``nanosec``. No header is written: its zero stamp tells
ROS 2's joint_trajectory_controller to start the trajectory on arrival.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from repik._atomic import atomic_write
from repik.errors import InvalidArgumentError

__all__ = ["JointTrajectory", "goal_yaml", "joint_trajectory", "write_ros2_goal"]

FloatArray = NDArray[np.float64]

#: Linux passes at most this many bytes in one command-line argument (MAX_ARG_STRLEN): a longer goal file
#: cannot go through ``"$(cat FILE.yaml)"``
ARGUMENT_LIMIT = 131072


@dataclass(frozen=True)
class JointTrajectory:
    """Samples of a motion as a ``trajectory_msgs/JointTrajectory`` carries them.

    Attributes
    ----------
    joint_names : tuple of str
        The joints' names (the URDF's, in chain order).
    t : ndarray
        Times ``(K,)`` seconds, from 0, strictly increasing.
    positions : ndarray
        ``(K, n)`` radians (metres for prismatic joints).
    velocities : ndarray
        ``(K, n)`` rad/s.
    accelerations : ndarray
        ``(K, n)`` rad/s².
    segments : tuple of str
        The name of the motion's segment each sample falls in ``(K,)``.
    """

    joint_names: tuple[str, ...]
    t: FloatArray
    positions: FloatArray
    velocities: FloatArray
    accelerations: FloatArray
    segments: tuple[str, ...]

    def time_from_start(self) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """Each sample's ``time_from_start`` as ``builtin_interfaces/Duration`` fields.

        Returns
        -------
        tuple of ndarray
            ``(sec, nanosec)``, each ``(K,)`` integers, rounded to the nanosecond.
        """
        ns = np.round(self.t * 1e9).astype(np.int64)
        return ns // 1_000_000_000, ns % 1_000_000_000


def joint_trajectory(motion: Any, *, rate: float | str = 100.0) -> JointTrajectory:
    """The samples of a planned motion, from 0 to its end (included).

    Parameters
    ----------
    motion : TimedMotion
        A successful motion (:func:`~repik.trajectory.plan_motion`).
    rate : float or "knots"
        Samples per second, or ``"knots"``: every gridpoint of every segment's time law.

    Returns
    -------
    JointTrajectory
        The samples.

    Raises
    ------
    InvalidArgumentError
        Naming ``motion`` for anything but a successful motion, ``rate`` for a bad rate.
    """
    if not getattr(motion, "ok", False) or not hasattr(motion, "sample_times"):
        raise InvalidArgumentError("motion", "expected a planned TimedMotion (repik.trajectory.plan_motion) that is ok")
    t = motion.sample_times(rate)
    q, qd, qdd = motion.at(t)
    names = tuple(motion.segments[i].name for i in motion.segment_index(t))
    return JointTrajectory(tuple(motion.joint_names), t, q, qd, qdd, names)


def _number(v: float) -> str:
    """A float as YAML 1.1 reads it back as a float (PyYAML, which ``ros2`` uses, wants a dot before an
    exponent): 12 significant digits."""
    text = f"{v + 0.0:.12g}"  # (+ 0.0: no "-0")
    if "e" in text and "." not in text.split("e")[0]:
        mantissa, exponent = text.split("e")
        text = f"{mantissa}.0e{exponent}"
    elif "e" not in text and "." not in text and "n" not in text:
        text += ".0"
    return text


def _row(values: FloatArray) -> str:
    return "[" + ", ".join(_number(float(v)) for v in values) + "]"


def goal_yaml(trajectory: JointTrajectory) -> str:
    """The FollowJointTrajectory goal (module docstring) as YAML text.

    Parameters
    ----------
    trajectory : JointTrajectory
        The samples (:func:`joint_trajectory`).

    Returns
    -------
    str
        The goal: ``trajectory.joint_names`` and ``trajectory.points`` (positions, velocities, accelerations,
        ``time_from_start``), numbers with 12 significant digits that YAML reads back as floats.
    """
    sec, nsec = trajectory.time_from_start()
    lines = ["trajectory:", "  joint_names: [" + ", ".join(trajectory.joint_names) + "]", "  points:"]
    for k in range(trajectory.t.shape[0]):
        lines += [
            f"  - positions: {_row(trajectory.positions[k])}",
            f"    velocities: {_row(trajectory.velocities[k])}",
            f"    accelerations: {_row(trajectory.accelerations[k])}",
            f"    time_from_start: {{sec: {int(sec[k])}, nanosec: {int(nsec[k])}}}",
        ]
    return "\n".join(lines) + "\n"


def write_ros2_goal(motion: Any, path: str | os.PathLike[str], *, rate: float | str = 100.0) -> Path:
    """Write the FollowJointTrajectory goal of a motion, complete or not at all (a temporary file renamed).

    A file longer than 128 KiB does not fit in one command-line argument on Linux (``"$(cat FILE.yaml)"``): a
    lower ``rate`` or the bag replay serve then.

    Parameters
    ----------
    motion : TimedMotion or JointTrajectory
        A successful motion, or its samples already taken.
    path : str or path-like
        The YAML file to write.
    rate : float or "knots"
        As for :func:`joint_trajectory` (ignored for samples already taken).

    Returns
    -------
    Path
        ``path``, now holding the goal.

    Raises
    ------
    InvalidArgumentError
        For a failed motion or a bad rate (:func:`joint_trajectory`).
    """
    trajectory = motion if isinstance(motion, JointTrajectory) else joint_trajectory(motion, rate=rate)
    text = goal_yaml(trajectory)
    out = Path(path)
    with atomic_write(out, "w") as fh:
        fh.write(text)
    return out
