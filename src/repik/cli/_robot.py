"""Robot and loop from the command-line options, shared by the commands (planar ``--arm`` or ``--urdf``).

Every command that takes a robot and an X-loop declares the options below and calls
:func:`make_robot_and_loop` with the raw strings; errors name the option (exit code 2 through ``main``).

Planar arm: ``--arm 1,1,1 [--task pose --orientation DEG] (--circle CX,CY,R | --loop-csv FILE)``.
A robot by name: ``--robot NAME [--tip FRAME]`` (``repik robots`` lists them; example-robot-data's arms).
URDF: ``--urdf FILE --tip FRAME [--base FRAME] [--task position|pose|tool-axis] [--axes ...] [--tcp X,Y,Z,R,P,Y]``
with

- a planar task (two position axes, e.g. ``--axes xy``, or ``xy,rz`` for a pose): ``--circle`` or
  ``--loop-csv`` (columns x,y[,orientation_deg]) exactly as for ``--arm``;
- a spatial task (``xyz``, or ``xyz,rxryrz`` for a pose, the defaults): ``--circle3d CX,CY,CZ,NX,NY,NZ,R`` or
  ``--loop-csv`` (columns x,y,z[,roll_deg,pitch_deg,yaw_deg]); a pose task takes its orientation from the CSV
  or, constant, from ``--rpy ROLL,PITCH,YAW`` (degrees, URDF convention);
- a tool-axis task (``--task tool-axis [--tool-axis z|x|y|AX,AY,AZ]``: position and the direction of one axis of
  the tool frame, spin free): ``--circle3d`` or ``--loop-csv`` (columns x,y,z[,ax,ay,az]); the direction comes
  from the CSV, from ``--tool-direction DX,DY,DZ`` (constant) or, without either, the entry's tool axis is held.

``--tcp X,Y,Z,ROLL,PITCH,YAW`` (metres, degrees) places the tool centre point in the tip frame. A task that leaves
the robot no redundancy (m >= n) is refused naming ``--task``.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from repik.cli._common import err_console, make_arm, make_loop, parse_floats
from repik.errors import InvalidArgumentError
from repik.loops import Circle3D, Spline3D, rpy_matrix
from repik.robots.base import Kinematics
from repik.robots.urdf import UrdfArm, packaged_urdf, packaged_urdfs
from repik.tasks import TASK_NAMES, Task, ToolAxis, as_task, unit_direction

__all__ = ["make_named_robot", "make_robot", "make_robot_and_loop", "make_task_loop"]

_URDF_ARGS = {"path": "--urdf", "tip": "--tip", "base": "--base", "axes": "--axes", "task": "--task", "tcp": "--tcp"}

#: the tasks the CLI offers, with their dimension on a spatial chain (for the advice when one leaves no redundancy)
_SPATIAL_M = (("position", 3), ("tool-axis", 5), ("pose", 6))


def _renamed(exc: InvalidArgumentError, mapping: dict[str, str], default: str) -> InvalidArgumentError:
    if exc.argument.startswith("--"):  # already an option's name
        return exc
    return InvalidArgumentError(mapping.get(exc.argument, default), exc.message)


def _urdf_path(urdf: str) -> Path:
    """A file path, or the name of a packaged URDF when no such file exists."""
    p = Path(urdf)
    if p.exists():
        return p
    stem = urdf[: -len(".urdf")] if urdf.endswith(".urdf") else urdf
    if stem in packaged_urdfs() and p.parent == Path("."):
        return packaged_urdf(stem)
    raise InvalidArgumentError("--urdf", f"no URDF file at {urdf} (packaged robots: {', '.join(packaged_urdfs())})")


def make_named_robot(
    robot: str,
    *,
    arm: str | None,
    urdf: str | None,
    tip: str | None,
    base: str | None,
    axes: str | None,
    task: str,
    tool_axis: str | None,
    tcp: str | None,
) -> UrdfArm:
    """The robot of ``--robot NAME`` (:func:`repik.robots.load`; ``--tip`` replaces its flange frame), with the
    task of ``--task/--axes/--tool-axis`` and the tool of ``--tcp``."""
    for value, option in ((arm, "--arm"), (urdf, "--urdf")):
        if value is not None:
            raise InvalidArgumentError(option, "give either --robot NAME, --urdf FILE or --arm, not two of them")
    if base is not None:
        raise InvalidArgumentError("--base", "belongs to --urdf FILE: --robot NAME keeps its base frame")
    from repik.robots.registry import load

    task_obj = cli_task(task, axes, tool_axis)
    try:
        named = load(robot, tip=tip, task=task_obj, tcp=_tcp(tcp))
    except InvalidArgumentError as exc:
        raise _renamed(exc, {**_URDF_ARGS, "robot": "--robot"}, "--robot") from None
    check_redundant(named, task)
    return named


def make_robot(
    *,
    arm: str | None = None,
    urdf: str | None = None,
    tip: str | None = None,
    base: str | None = None,
    axes: str | None = None,
    task: str = "position",
    tool_axis: str | None = None,
    tcp: str | None = None,
    robot: str | None = None,
) -> Kinematics:
    """The robot of ``--arm`` (a :class:`~repik.PlanarArm`), of ``--robot NAME`` or of
    ``--urdf/--tip/--base/--axes/--task/--tcp`` (a :class:`~repik.UrdfArm`: its revolute joints read and shown
    in degrees, prismatic ones in metres)."""
    if task not in TASK_NAMES:
        raise InvalidArgumentError("--task", f"expected {', '.join(TASK_NAMES)}, got {task!r}")
    if tool_axis is not None and task != "tool-axis":
        raise InvalidArgumentError("--tool-axis", f"belongs to --task tool-axis, not --task {task}")
    if robot is not None:
        return make_named_robot(robot, arm=arm, urdf=urdf, tip=tip, base=base, axes=axes, task=task,
                                tool_axis=tool_axis, tcp=tcp)  # fmt: skip
    if urdf is None:
        for value, option in ((tip, "--tip"), (base, "--base"), (axes, "--axes"), (tcp, "--tcp")):
            if value is not None:
                raise InvalidArgumentError(option, "belongs to a URDF robot: give --urdf FILE (or use --arm alone)")
        if task == "tool-axis":
            raise InvalidArgumentError("--task", "tool-axis needs a spatial chain (--urdf): a planar arm has none")
        return make_arm(arm, "pose" if task == "planar-pose" else task)
    if arm is not None:
        raise InvalidArgumentError("--urdf", "give either --arm (planar link lengths) or --urdf FILE, not both")
    if tip is None:
        raise InvalidArgumentError("--tip", "is required with --urdf (the frame that traces the loop)")
    task_obj = cli_task(task, axes, tool_axis)
    tcp_value = _tcp(tcp)
    try:
        robot = UrdfArm(_urdf_path(urdf), tip, base=base, task=task_obj, tcp=tcp_value)
    except InvalidArgumentError as exc:
        raise _renamed(exc, _URDF_ARGS, "--urdf") from None
    check_redundant(robot, task)
    return robot


def cli_task(task: str, axes: str | None, tool_axis: str | None) -> Task:
    """The task object of ``--task``, ``--axes`` and ``--tool-axis`` (errors name them)."""
    try:
        if task == "tool-axis":
            if axes is not None:
                raise InvalidArgumentError("--axes", "a tool-axis task keeps x, y, z and the tool axis: drop --axes")
            return ToolAxis(_axis(tool_axis))
        return as_task(task, axes)
    except InvalidArgumentError as exc:
        raise _renamed(exc, {**_URDF_ARGS, "tool_axis": "--tool-axis"}, "--task") from None


def _axis(text: str | None) -> Any:
    """``--tool-axis``: ``x``, ``y``, ``z`` (signed) or ``AX,AY,AZ`` (default ``z``)."""
    if text is None:
        return "z"
    if "," in text:
        return unit_direction(parse_floats(text, "--tool-axis", count=3), "--tool-axis")
    return unit_direction(text, "--tool-axis")


def _tcp(text: str | None) -> np.ndarray | None:
    """``--tcp X,Y,Z,ROLL,PITCH,YAW`` (metres, degrees) as the library's ``tcp`` (metres, radians)."""
    if text is None:
        return None
    v = np.array(parse_floats(text, "--tcp", count=6), dtype=np.float64)
    v[3:] = np.deg2rad(v[3:])
    return v


def check_redundant(robot: Kinematics, task: str) -> None:
    """Refuse, naming ``--task``, a task that leaves the robot no redundancy (m >= n), saying which would."""
    if robot.m < robot.n:
        return
    others = [f"{name} (m = {m})" for name, m in _SPATIAL_M if m < robot.n and name != task]
    advice = f"; tasks that leave some: {', '.join(others)}" if others else "; no task of the CLI leaves any"
    raise InvalidArgumentError(
        "--task",
        f"{task} has m = {robot.m} task coordinates for the chain's n = {robot.n} joints: no redundancy left "
        f"(repeatable inverse kinematics needs m < n){advice}",
    )


def _rpy(rpy: str | None) -> np.ndarray | None:
    if rpy is None:
        return None
    roll, pitch, yaw = parse_floats(rpy, "--rpy", count=3)  # type: ignore[misc]
    return rpy_matrix(roll, pitch, yaw, degrees=True)


def make_task_loop(
    robot: Kinematics,
    *,
    circle: str | None = None,
    circle3d: str | None = None,
    loop_csv: str | None = None,
    orientation: float | None = None,
    rpy: str | None = None,
    interpolation: str = "linear",
    task: str = "position",
    tool_direction: str | None = None,
) -> Any:
    """The X-loop of ``--circle``, ``--circle3d`` or ``--loop-csv`` (exactly one), in the task coordinates of
    ``robot`` (see the module docstring for which loop fits which task)."""
    options = (("--circle", circle), ("--circle3d", circle3d), ("--loop-csv", loop_csv))
    given = [name for name, value in options if value is not None]
    if len(given) != 1:
        which = "none" if not given else " and ".join(given)
        raise InvalidArgumentError(
            given[1] if len(given) > 1 else "--circle",
            f"give exactly one of --circle CX,CY,R, --circle3d CX,CY,CZ,NX,NY,NZ,R and --loop-csv FILE (got {which})",
        )
    if interpolation not in ("linear", "spline"):
        raise InvalidArgumentError("--interpolation", f"expected linear or spline, got {interpolation!r}")
    if interpolation == "spline" and loop_csv is None:
        raise InvalidArgumentError("--interpolation", "applies to --loop-csv only")
    if tool_direction is not None and not isinstance(getattr(robot, "task", None), ToolAxis):
        raise InvalidArgumentError("--tool-direction", "belongs to --task tool-axis (the direction of the tool axis)")
    if not isinstance(robot, UrdfArm):
        if interpolation == "spline":
            raise InvalidArgumentError("--interpolation", "spline applies to spatial CSV loops (x,y,z columns)")
        if circle3d is not None:
            raise InvalidArgumentError("--circle3d", "a planar arm (--arm) traces planar loops: use --circle")
        if rpy is not None:
            raise InvalidArgumentError("--rpy", "a planar arm's pose task takes --orientation DEG")
        return make_loop(circle, loop_csv, task, orientation)
    pos, rot = robot.position_axes, robot.rotation_axes
    planar = len(pos) == 2 and len(rot) <= 1
    spatial = len(pos) == 3 and len(rot) in (0, 3)
    if planar:
        if circle3d is not None:
            raise InvalidArgumentError(
                "--circle3d", f"the task has the planar coordinates {robot.axes}: use --circle (or --axes xyz)"
            )
        if rpy is not None:
            raise InvalidArgumentError("--rpy", f"the task {robot.axes} has one angle: give --orientation DEG")
        if interpolation == "spline":
            raise InvalidArgumentError("--interpolation", "spline applies to spatial CSV loops (x,y,z columns)")
        return make_loop(circle, loop_csv, "pose" if robot.task.rotation_axes else "position", orientation)
    if not spatial:
        raise InvalidArgumentError(
            "--axes",
            f"the CLI builds loops for planar tasks (xy or xy,rz style) and spatial ones (xyz, xyz,rxryrz), "
            f"not {robot.axes}",
        )
    if circle is not None:
        raise InvalidArgumentError(
            "--circle", f"the task has the coordinates {robot.axes}: use --circle3d (or --axes xy for a planar arm)"
        )
    if orientation is not None:
        raise InvalidArgumentError("--orientation", "a spatial pose takes --rpy ROLL,PITCH,YAW (degrees)")
    if isinstance(robot.task, ToolAxis):
        return _tool_axis_loop(circle3d, loop_csv, rpy, interpolation, tool_direction)
    return _spatial_loop(robot, circle3d, loop_csv, rpy, interpolation)


def _tool_axis_loop(
    circle3d: str | None, loop_csv: str | None, rpy: str | None, interpolation: str, tool_direction: str | None
) -> Any:
    """``--circle3d`` or ``--loop-csv`` (x,y,z[,ax,ay,az]) for a tool-axis task; the direction from the CSV, from
    ``--tool-direction`` or (neither) the entry's tool axis, held."""
    if rpy is not None:
        raise InvalidArgumentError("--rpy", "a tool-axis task takes --tool-direction DX,DY,DZ (its spin is free)")
    direction = None
    if tool_direction is not None:
        direction = unit_direction(parse_floats(tool_direction, "--tool-direction", count=3), "--tool-direction")
    if circle3d is not None:
        circle = _circle3d(circle3d, None)
        if direction is None:
            return circle
        return Circle3D(circle.center, circle.normal, circle.radius, tool_direction=tuple(direction))
    loop = Spline3D.from_csv(loop_csv, interpolation=interpolation, directions=True)  # type: ignore[arg-type]
    if loop.orientations is not None:
        raise InvalidArgumentError(
            "--loop-csv", "a tool-axis task reads directions ax,ay,az, not roll_deg,pitch_deg,yaw_deg"
        )
    if loop.directions is not None and direction is not None:
        raise InvalidArgumentError("--tool-direction", "the CSV already gives a direction per waypoint")
    if direction is not None:
        loop = Spline3D(loop.waypoints[:-1], interpolation=interpolation, directions=direction)
    if loop.normalised_directions:
        rows = ", ".join(str(i + 1) for i in loop.normalised_directions[:10])
        more = "" if len(loop.normalised_directions) <= 10 else f" and {len(loop.normalised_directions) - 10} more"
        err_console.print(f"note: --loop-csv: the direction of waypoint(s) {rows}{more} was not of unit length: "
                          "normalised")  # fmt: skip
    return loop


def _spatial_loop(
    robot: UrdfArm, circle3d: str | None, loop_csv: str | None, rpy: str | None, interpolation: str
) -> Any:
    """``--circle3d`` or a spatial ``--loop-csv`` for a task with three position axes (and three angles for a
    pose task, whose orientation comes from the CSV or, constant, from ``--rpy``)."""
    pose = len(robot.rotation_axes) == 3
    R = _rpy(rpy)
    if R is not None and not pose:
        raise InvalidArgumentError("--rpy", "only a pose task (--task pose) has an orientation")
    if circle3d is not None:
        if pose and R is None:
            raise InvalidArgumentError(
                "--rpy", "a pose task needs --rpy ROLL,PITCH,YAW (the constant tool orientation)"
            )
        return _circle3d(circle3d, R)
    loop = Spline3D.from_csv(loop_csv, interpolation=interpolation)  # type: ignore[arg-type]
    if pose:
        if loop.orientations is None:
            if R is None:
                raise InvalidArgumentError(
                    "--loop-csv", "a pose task needs roll_deg,pitch_deg,yaw_deg columns or --rpy ROLL,PITCH,YAW"
                )
            loop = Spline3D(loop.waypoints[:-1], R, interpolation=interpolation)
        elif R is not None:
            raise InvalidArgumentError("--rpy", "the CSV already gives an orientation per waypoint")
    elif loop.orientations is not None:
        loop = Spline3D(loop.waypoints[:-1], interpolation=interpolation)
    return loop


def _circle3d(circle3d: str, R: np.ndarray | None) -> Circle3D:
    cx, cy, cz, nx, ny, nz, radius = parse_floats(circle3d, "--circle3d", count=7)  # type: ignore[misc]
    if radius <= 0:
        raise InvalidArgumentError("--circle3d", f"radius must be positive, got {radius:g}")
    if math.hypot(nx, ny, nz) < 1e-12:
        raise InvalidArgumentError("--circle3d", f"the normal NX,NY,NZ must not be zero, got {nx:g},{ny:g},{nz:g}")
    parts = {"center": "the centre CX,CY,CZ", "normal": "the normal NX,NY,NZ", "radius": "the radius R"}
    try:
        return Circle3D((cx, cy, cz), (nx, ny, nz), radius, orientation=R)
    except InvalidArgumentError as exc:
        raise InvalidArgumentError("--circle3d", f"{parts.get(exc.argument, exc.argument)} {exc.message}") from None


def make_robot_and_loop(**options: Any) -> tuple[Kinematics, Any]:
    """``(robot, loop)`` from the raw option values of a command (``None`` where an option was not given): the
    keywords of :func:`make_robot` and :func:`make_task_loop`."""
    robot_keys = ("arm", "urdf", "tip", "base", "axes", "robot", "task", "tool_axis", "tcp")
    robot = make_robot(**{k: v for k, v in options.items() if k in robot_keys})
    loop_options = {k: v for k, v in options.items() if k not in robot_keys or k == "task"}
    return robot, make_task_loop(robot, **loop_options)


def complete_cli_loop(robot: Kinematics, loop: Any, q0: np.ndarray | None, option: str) -> Any:
    """The loop with the entry's tool axis held where a tool-axis loop gives no direction; without an entry that
    is an error naming ``option``."""
    from repik.task import complete_loop

    task = getattr(robot, "task", None)
    if isinstance(task, ToolAxis) and getattr(loop, "dim", 6) == 3:
        if q0 is None:
            where = f" and no entry ({option}) to hold it from" if option else ""
            raise InvalidArgumentError(
                "--tool-direction",
                f"the loop gives no tool direction{where}: give --tool-direction DX,DY,DZ or CSV columns ax,ay,az",
            )
        return complete_loop(robot, loop, q0)
    return loop
