"""The option groups of ``repik trajectory`` beyond the shared ones: rate limits, time law, the whole motion
(cycles, home) and what it writes (CSV, plot, FollowJointTrajectory goal, rosbag2), each checked before any
work."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer

from repik.cli._common import parse_floats, q_from_cli
from repik.cli.options import check_output_path
from repik.errors import InvalidArgumentError
from repik.export.bag import BAG_STORAGES, DEFAULT_TOPIC, check_bag_options

__all__ = ["Limits", "Motion", "MotionOutput", "Rates", "Timing"]


@dataclass
class Rates:
    """Joint rate limits overriding the robot's (URDF) ones."""

    vmax: Annotated[
        str | None,
        typer.Option("--vmax", help="Joint velocity limits, rad/s (m/s prismatic): one value or one per joint."),
    ] = None
    amax: Annotated[
        str | None,
        typer.Option(
            "--amax",
            help="Joint acceleration limits, rad/s² (m/s² prismatic): one value or one per joint (needed where "
            "neither the URDF "
            "nor the table of robots known by name gives them, unless --torque-limits).",
        ),
    ] = None

    def limits(self) -> dict[str, Any]:
        """``vmax``/``amax`` for the library (one number or a list; ``None`` when not given)."""
        vmax = parse_floats(self.vmax, "--vmax")
        amax = parse_floats(self.amax, "--amax")
        return {
            "vmax": None if vmax is None else (vmax[0] if len(vmax) == 1 else vmax),
            "amax": None if amax is None else (amax[0] if len(amax) == 1 else amax),
        }


@dataclass
class Limits(Rates):
    """Joint rate limits overriding the robot's (URDF) ones, and the joint torque limits."""

    torque_limits: Annotated[
        bool,
        typer.Option(
            "--torque-limits", help="Limit the joint torques too (the URDF's efforts, Pinocchio's inverse dynamics)."
        ),
    ] = False


@dataclass
class Timing:
    """The time law of the cycle."""

    tool_speed: Annotated[
        float | None,
        typer.Option("--tool-speed", help="Constant tool speed V (m/s; planar arms: link lengths/s) instead."),
    ] = None
    max_tool_speed: Annotated[
        float | None, typer.Option("--max-tool-speed", help="Upper bound on the tool speed (time-optimal law).")
    ] = None
    gridpoints: Annotated[int, typer.Option("--gridpoints", help="toppra's equal steps in s.")] = 1000

    def check(self) -> None:
        if self.tool_speed is not None and self.max_tool_speed is not None:
            raise InvalidArgumentError("--max-tool-speed", "give either --tool-speed (constant) or --max-tool-speed")
        for value, option in ((self.tool_speed, "--tool-speed"), (self.max_tool_speed, "--max-tool-speed")):
            if value is not None and not (np.isfinite(value) and value > 0):
                raise InvalidArgumentError(option, f"must be a positive speed, got {value}")
        if self.gridpoints < 8:
            raise InvalidArgumentError("--gridpoints", f"must be at least 8, got {self.gridpoints}")


@dataclass
class Motion:
    """The whole motion: home -> entry, up to speed, N cycles, down to rest, home."""

    cycles: Annotated[int, typer.Option("--cycles", help="Cycles of the loop in the motion.")] = 1
    home: Annotated[
        str | None,
        typer.Option(
            "--home",
            help="Home configuration (deg; m for a prismatic joint; or ready) the motion starts and ends at "
            "(default: a robot by name's ready configuration, else the SRDF's ready/home state); 'entry': none, "
            "the motion starts and ends at the entry.",
        ),
    ] = None

    def check(self) -> None:
        if self.cycles < 1:
            raise InvalidArgumentError("--cycles", f"must be at least 1, got {self.cycles}")

    def home_rad(self, robot: Any, default: np.ndarray | None) -> np.ndarray | None:
        """The home in radians (metres for a prismatic joint), ``default`` where none is given."""
        if self.home is None:
            return default
        if self.home.strip().lower() == "entry":
            return None
        return q_from_cli(self.home, "--home", robot)


@dataclass
class MotionOutput:
    """What ``repik trajectory`` prints and writes (every file complete or absent)."""

    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False
    csv: Annotated[
        Path | None,
        typer.Option(
            "--csv",
            help="Write the motion: t, segment, q_<joint>..., qd_<joint>..., qdd_<joint>... (s, rad; m prismatic).",
        ),
    ] = None
    plot: Annotated[
        Path | None, typer.Option("--plot", help="Write a PNG of q, qd, qdd of the motion with the limits.")
    ] = None
    ros2_goal: Annotated[
        Path | None,
        typer.Option("--ros2-goal", help="Write a control_msgs/action/FollowJointTrajectory goal (FILE.yaml)."),
    ] = None
    bag: Annotated[
        Path | None, typer.Option("--bag", help="Write a rosbag2 (a new folder): JointTrajectory and JointState.")
    ] = None
    bag_storage: Annotated[str, typer.Option("--bag-storage", help="mcap or sqlite3.")] = "mcap"
    topic: Annotated[str, typer.Option("--topic", help="The bag's JointTrajectory topic.")] = DEFAULT_TOPIC
    rate: Annotated[
        str, typer.Option("--rate", help="Samples per second of the CSV, goal and bag, or 'knots' (toppra's).")
    ] = "100"
    start_time: Annotated[
        float, typer.Option("--start-time", help="Time stamp of the bag's first message (s since the epoch).")
    ] = 0.0

    def check(self) -> None:
        """Every path and option before any work."""
        self.sample_rate()
        if self.csv is not None:
            check_output_path(self.csv, "--csv", suffixes=(".csv",))
        if self.plot is not None:
            check_output_path(self.plot, "--plot", suffixes=(".png",))
        if self.ros2_goal is not None:
            check_output_path(self.ros2_goal, "--ros2-goal", suffixes=(".yaml", ".yml"))
        names = {"bag": "--bag", "bag_storage": "--bag-storage", "topic": "--topic", "start_time": "--start-time"}
        if self.bag is not None or self.bag_storage != "mcap" or self.topic != DEFAULT_TOPIC or self.start_time:
            if self.bag is None:
                raise InvalidArgumentError("--bag", "--bag-storage, --topic and --start-time belong to --bag DIR")
            try:
                check_bag_options(self.bag, self.bag_storage, self.topic, self.start_time)
            except InvalidArgumentError as exc:
                raise InvalidArgumentError(names.get(exc.argument, exc.argument), exc.message) from None
            if self.bag_storage not in BAG_STORAGES:  # pragma: no cover (checked above)
                raise InvalidArgumentError("--bag-storage", self.bag_storage)

    def sample_rate(self) -> float | str:
        if self.rate.strip().lower() == "knots":
            return "knots"
        try:
            rate = float(self.rate)
        except ValueError:
            raise InvalidArgumentError("--rate", f"expected samples per second or 'knots', got {self.rate!r}") from None
        if not (math.isfinite(rate) and rate > 0):
            raise InvalidArgumentError("--rate", f"must be a positive number of samples per second, got {self.rate}")
        return rate

    def write(self, motion: Any, payload: dict[str, Any], *, units: list[str] | None = None) -> None:
        """Write the files asked for; record them (and whether the goal fits in one command-line argument)."""
        from repik.export import write_bag, write_ros2_goal
        from repik.export.ros2 import ARGUMENT_LIMIT

        rate = self.sample_rate()
        if self.csv is not None:
            motion.write_csv(self.csv, rate=rate)
            payload["csv"] = str(self.csv)
        if self.plot is not None:
            from repik.trajectory.plot import plot_motion

            plot_motion(motion, self.plot, units=units)
            payload["plot"] = str(self.plot)
        if self.ros2_goal is not None:
            write_ros2_goal(motion, self.ros2_goal, rate=rate)
            payload["ros2_goal"] = str(self.ros2_goal)
            payload["ros2_goal_fits_one_argument"] = self.ros2_goal.stat().st_size < ARGUMENT_LIMIT
        if self.bag is not None:
            write_bag(
                motion, self.bag, rate=rate, storage=self.bag_storage, topic=self.topic, start_time=self.start_time
            )
            payload["bag"] = str(self.bag)
