"""Robot and loop from the command-line options, shared by the commands (planar ``--arm`` or ``--urdf``).

Every command that takes a robot and an X-loop declares the options below and calls
:func:`make_robot_and_loop` with the raw strings; errors name the option (exit code 2 through ``main``).

Planar arm: ``--arm 1,1,1 [--task pose --orientation DEG] (--circle CX,CY,R | --loop-csv FILE)``.
A robot by name: ``--robot NAME [--tip FRAME]`` (``repik robots`` lists them; example-robot-data's arms).
URDF: ``--urdf FILE --tip FRAME [--base FRAME] [--task position|pose] [--axes ...]`` with

- a planar task (two position axes, e.g. ``--axes xy``, or ``xy,rz`` for a pose): ``--circle`` or
  ``--loop-csv`` (columns x,y[,orientation_deg]) exactly as for ``--arm``;
- a spatial task (``xyz``, or ``xyz,rxryrz`` for a pose, the defaults): ``--circle3d CX,CY,CZ,NX,NY,NZ,R`` or
  ``--loop-csv`` (columns x,y,z[,roll_deg,pitch_deg,yaw_deg]); a pose task takes its orientation from the CSV
  or, constant, from ``--rpy ROLL,PITCH,YAW`` (degrees, URDF convention).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from repik.cli._common import make_arm, make_loop, parse_floats
from repik.errors import InvalidArgumentError
from repik.loops import Circle3D, Spline3D, rpy_matrix
from repik.robots.base import Kinematics
from repik.robots.urdf import UrdfArm, packaged_urdf, packaged_urdfs

__all__ = ["make_named_robot", "make_robot", "make_robot_and_loop", "make_task_loop"]

_URDF_ARGS = {"path": "--urdf", "tip": "--tip", "base": "--base", "axes": "--axes", "task": "--task"}


def _renamed(exc: InvalidArgumentError, mapping: dict[str, str], default: str) -> InvalidArgumentError:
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
    robot: str, *, arm: str | None, urdf: str | None, tip: str | None, base: str | None, axes: str | None, task: str
) -> UrdfArm:
    """The robot of ``--robot NAME`` (:func:`repik.robots.load`; ``--tip`` replaces its flange frame)."""
    for value, option in ((arm, "--arm"), (urdf, "--urdf")):
        if value is not None:
            raise InvalidArgumentError(option, "give either --robot NAME, --urdf FILE or --arm, not two of them")
    for value, option in ((base, "--base"), (axes, "--axes")):
        if value is not None:
            raise InvalidArgumentError(option, "belongs to --urdf FILE: --robot NAME keeps its base and all axes")
    from repik.robots.registry import load

    try:
        return load(robot, tip=tip, task=task)
    except InvalidArgumentError as exc:
        raise _renamed(exc, {"robot": "--robot", "tip": "--tip", "task": "--task"}, "--robot") from None


def make_robot(
    *,
    arm: str | None = None,
    urdf: str | None = None,
    tip: str | None = None,
    base: str | None = None,
    axes: str | None = None,
    task: str = "position",
    robot: str | None = None,
) -> Kinematics:
    """The robot of ``--arm`` (a :class:`~repik.PlanarArm`), of ``--robot NAME`` or of
    ``--urdf/--tip/--base/--axes`` (a :class:`~repik.UrdfArm`: its revolute joints read and shown in degrees,
    prismatic ones in metres)."""
    if task not in ("position", "pose"):
        raise InvalidArgumentError("--task", f"expected position or pose, got {task!r}")
    if robot is not None:
        return make_named_robot(robot, arm=arm, urdf=urdf, tip=tip, base=base, axes=axes, task=task)
    if urdf is None:
        for value, option in ((tip, "--tip"), (base, "--base"), (axes, "--axes")):
            if value is not None:
                raise InvalidArgumentError(option, "belongs to a URDF robot: give --urdf FILE (or use --arm alone)")
        return make_arm(arm, task)
    if arm is not None:
        raise InvalidArgumentError("--urdf", "give either --arm (planar link lengths) or --urdf FILE, not both")
    if tip is None:
        raise InvalidArgumentError("--tip", "is required with --urdf (the frame that traces the loop)")
    try:
        return UrdfArm(_urdf_path(urdf), tip, base=base, task=task, axes=axes)  # type: ignore[arg-type]
    except InvalidArgumentError as exc:
        raise _renamed(exc, _URDF_ARGS, "--urdf") from None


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
        return make_loop(circle, loop_csv, robot.task, orientation)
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
    return _spatial_loop(robot, circle3d, loop_csv, rpy, interpolation)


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
    robot_keys = ("arm", "urdf", "tip", "base", "axes", "robot", "task")
    robot = make_robot(**{k: v for k, v in options.items() if k in robot_keys})
    loop_options = {k: v for k, v in options.items() if k not in robot_keys[:-1]}
    return robot, make_task_loop(robot, **loop_options)
