"""A rosbag2 of the motion, written with the ``rosbags`` library (no ROS installation needed).

Two topics: the whole motion as one ``trajectory_msgs/msg/JointTrajectory`` on ``topic`` (default the
command topic of ROS 2's joint_trajectory_controller, ``/joint_trajectory_controller/joint_trajectory``) at
the start time, and the samples as ``sensor_msgs/msg/JointState`` on ``/joint_states`` (position, velocity;
one message a sample, stamped ``start_time + t``). ``ros2 bag play DIR`` replays them: the controller then
runs the trajectory. The bag is rosbag2 format version 8 (read by ROS 2 Iron, Jazzy and later), MCAP by
default or SQLite 3; the message definitions are ROS 2 Jazzy's (the same for these two types in every
distribution since Foxy).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from repik._atomic import atomic_directory
from repik.errors import InvalidArgumentError
from repik.export.ros2 import JointTrajectory, joint_trajectory

__all__ = ["BAG_STORAGES", "DEFAULT_TOPIC", "JOINT_STATE_TOPIC", "write_bag"]

DEFAULT_TOPIC = "/joint_trajectory_controller/joint_trajectory"
JOINT_STATE_TOPIC = "/joint_states"
BAG_STORAGES = ("mcap", "sqlite3")


def check_bag_options(path: str | os.PathLike[str], storage: str, topic: str, start_time: float) -> None:
    """Check the bag's options before any work.

    Parameters
    ----------
    path : str or path-like
        The bag: a folder that does not exist yet, in a writable one.
    storage : str
        ``"mcap"`` or ``"sqlite3"``.
    topic : str
        An absolute ROS topic name.
    start_time : float
        Seconds since the epoch, finite and not negative.

    Raises
    ------
    InvalidArgumentError
        Naming ``bag_storage``, ``topic``, ``start_time`` or ``bag`` for the option that is wrong.
    """
    if storage not in BAG_STORAGES:
        raise InvalidArgumentError("bag_storage", f"expected one of {', '.join(BAG_STORAGES)}, got {storage!r}")
    if not isinstance(topic, str) or not topic.startswith("/") or any(c.isspace() for c in topic) or topic == "/":
        raise InvalidArgumentError(
            "topic", f"expected an absolute ROS topic name such as {DEFAULT_TOPIC}, got {topic!r}"
        )
    if not np.isfinite(start_time) or start_time < 0:
        raise InvalidArgumentError("start_time", f"must be a finite time >= 0 in seconds, got {start_time}")
    out = Path(path)
    if out.exists():
        raise InvalidArgumentError("bag", f"{out} exists already (a bag is a new folder)")
    parent = out.parent if str(out.parent) else Path(".")
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise InvalidArgumentError("bag", f"cannot create {out}: {parent} is not a writable folder")


def _stamp(types: dict[str, Any], ns: int) -> Any:
    return types["builtin_interfaces/msg/Time"](sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))


def write_bag(
    motion: Any,
    path: str | os.PathLike[str],
    *,
    rate: float | str = 100.0,
    storage: str = "mcap",
    topic: str = DEFAULT_TOPIC,
    start_time: float = 0.0,
) -> Path:
    """Write the bag of a motion (module docstring) as a new folder, complete or not at all (filled under a
    temporary name, then renamed).

    Parameters
    ----------
    motion : TimedMotion or JointTrajectory
        A successful motion, or its samples already taken.
    path : str or path-like
        The bag's folder, which must not exist yet.
    rate : float or "knots"
        As for :func:`~repik.export.joint_trajectory`: the JointState samples and the trajectory's points.
    storage : str
        ``"mcap"`` (default) or ``"sqlite3"``.
    topic : str
        The JointTrajectory's topic (default: the joint trajectory controller's command topic).
    start_time : float
        Seconds since the epoch of the first message.

    Returns
    -------
    Path
        The bag's folder.

    Raises
    ------
    InvalidArgumentError
        As for :func:`check_bag_options`, before anything is written.
    """
    check_bag_options(path, storage, topic, start_time)
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    types = store.types
    traj = motion if isinstance(motion, JointTrajectory) else joint_trajectory(motion, rate=rate)
    sec, nsec = traj.time_from_start()
    t0 = round(start_time * 1e9)
    Header, Duration = types["std_msgs/msg/Header"], types["builtin_interfaces/msg/Duration"]
    Point = types["trajectory_msgs/msg/JointTrajectoryPoint"]
    points = [
        Point(
            positions=traj.positions[k].copy(), velocities=traj.velocities[k].copy(),
            accelerations=traj.accelerations[k].copy(), effort=np.zeros(0),
            time_from_start=Duration(sec=int(sec[k]), nanosec=int(nsec[k])),
        )
        for k in range(traj.t.shape[0])
    ]  # fmt: skip
    names = list(traj.joint_names)
    message = types["trajectory_msgs/msg/JointTrajectory"](
        header=Header(stamp=_stamp(types, t0), frame_id=""), joint_names=names, points=points  # pyright: ignore[reportArgumentType]  # rosbags' generated types
    )
    State = types["sensor_msgs/msg/JointState"]
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    with atomic_directory(path) as folder:
        with Writer(folder, version=8, storage_plugin=plugin) as writer:
            kind = "trajectory_msgs/msg/JointTrajectory"
            command = writer.add_connection(topic, kind, typestore=store)
            writer.write(command, t0, store.serialize_cdr(message, kind))
            kind = "sensor_msgs/msg/JointState"
            states = writer.add_connection(JOINT_STATE_TOPIC, kind, typestore=store)
            ns = t0 + np.round(traj.t * 1e9).astype(np.int64)
            for k in range(traj.t.shape[0]):
                state = State(
                    header=Header(stamp=_stamp(types, int(ns[k])), frame_id=""), name=names,
                    position=traj.positions[k].copy(), velocity=traj.velocities[k].copy(), effort=np.zeros(0),
                )  # fmt: skip
                writer.write(states, int(ns[k]), store.serialize_cdr(state, kind))
    return Path(path)
