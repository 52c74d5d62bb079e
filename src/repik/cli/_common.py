"""Parsing and output helpers shared by the commands (degrees at this edge, radians inside)."""

from __future__ import annotations

import errno
import json
import math
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np
from rich.console import Console
from rich.markup import escape
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.table import Table

from repik.errors import InvalidArgumentError
from repik.loops import Circle, Polyline, degenerate_reason, sample_loop
from repik.robots.planar import PlanarArm


class _Console(Console):
    """rich's console, whose closed pipe is the command's failed write (one line in ``main``), not a silent exit."""

    def on_broken_pipe(self) -> None:
        self.quiet = True
        raise BrokenPipeError(errno.EPIPE, "Broken pipe")


console = _Console(width=None if sys.stdout is not None and sys.stdout.isatty() else 110)
err_console = Console(stderr=True)


def parse_floats(text: str | None, option: str, *, count: int | None = None) -> list[float] | None:
    """``"1,2.5,-3"`` -> ``[1.0, 2.5, -3.0]``: the one parser of comma lists of numbers.

    Every field must be a finite number (an empty field, as in ``1,,2``, is an error, not skipped), and with
    ``count`` there must be exactly that many; errors name the option as the user typed it.
    """
    if text is None:
        return None
    if not text.strip():
        raise InvalidArgumentError(option, "is empty: expected comma-separated numbers")
    parts = [p.strip() for p in text.split(",")]
    values: list[float] = []
    for i, p in enumerate(parts):
        if p == "":
            raise InvalidArgumentError(option, f"field {i + 1} of {text!r} is empty: expected comma-separated numbers")
        try:
            v = float(p)
        except ValueError:
            raise InvalidArgumentError(option, f"field {i + 1} of {text!r} is not a number ({p!r})") from None
        if not math.isfinite(v):
            raise InvalidArgumentError(option, f"field {i + 1} of {text!r} is not a finite number ({p!r})")
        values.append(v)
    if count is not None and len(values) != count:
        raise InvalidArgumentError(option, f"expected {count} numbers, got {len(values)} ({text!r})")
    return values


def parse_names(text: str, option: str) -> list[str]:
    """``"linear, quadratic"`` -> ``["linear", "quadratic"]``; an empty field is an error."""
    parts = [p.strip() for p in text.split(",")]
    for i, p in enumerate(parts):
        if p == "":
            raise InvalidArgumentError(option, f"field {i + 1} of {text!r} is empty: expected comma-separated names")
    return parts


def make_arm(arm: str | None, task: str) -> PlanarArm:
    if arm is None:
        raise InvalidArgumentError("--arm", "is required (link lengths, e.g. --arm 1,1,1,1)")
    links = parse_floats(arm, "--arm")
    assert links is not None
    try:
        return PlanarArm(tuple(links), task=task)  # type: ignore[arg-type]
    except InvalidArgumentError as exc:
        name = "--task" if exc.argument == "task" else "--arm"
        raise InvalidArgumentError(name, exc.message) from None


#: a loop constructor's argument -> the part of the option it came from
_CIRCLE_PARTS = {"center": "the centre CX,CY", "radius": "the radius R", "orientation": "--orientation"}


def make_loop(circle: str | None, loop_csv: str | None, task: str, orientation: float | None) -> Any:
    if (circle is None) == (loop_csv is None):
        raise InvalidArgumentError("--circle", "give exactly one of --circle CX,CY,R and --loop-csv FILE")
    if task == "pose" and orientation is None and circle is not None:
        raise InvalidArgumentError(
            "--orientation", "a pose task needs --orientation DEG (the constant tip orientation)"
        )
    if orientation is not None and task != "pose":
        raise InvalidArgumentError("--orientation", "only a pose task (--task pose) has an orientation")
    orient = None if orientation is None else math.radians(orientation)
    if circle is not None:
        cx, cy, radius = parse_floats(circle, "--circle", count=3)  # type: ignore[misc]
        if radius <= 0:
            raise InvalidArgumentError("--circle", f"radius must be positive, got {radius:g}")
        try:
            return Circle((cx, cy), radius, orientation=orient)
        except InvalidArgumentError as exc:
            raise InvalidArgumentError(
                "--circle", f"{_CIRCLE_PARTS.get(exc.argument, exc.argument)} {exc.message}"
            ) from None
    poly = Polyline.from_csv(loop_csv)  # type: ignore[arg-type]
    if task == "pose":
        if poly.orientations is None:
            if orient is None:
                raise InvalidArgumentError("--loop-csv", "a pose task needs an orientation_deg column or --orientation")
            poly = Polyline(poly.waypoints[:-1], np.full(len(poly.waypoints) - 1, orient))
    elif poly.orientations is not None:
        poly = Polyline(poly.waypoints[:-1])
    return poly


def check_loop_area(loop: Any, option: str) -> None:
    """A loop that encloses no area (a collinear out-and-back) is refused, naming the option that gave it."""
    why = degenerate_reason(sample_loop(loop, 256))
    if why is not None:
        raise InvalidArgumentError(option, f"the loop {why}")


# -- joint values at the command line: revolute joints in degrees, prismatic joints in metres ----------------
def joint_units(robot: Any) -> list[str]:
    """The unit of each joint at the command line: ``"deg"`` (revolute, continuous), ``"m"`` (prismatic)."""
    kinds = getattr(robot, "joint_types", None) or ("revolute",) * int(robot.n)
    return ["m" if kind == "prismatic" else "deg" for kind in kinds]


def _metres(robot: Any) -> np.ndarray:
    return np.array([u == "m" for u in joint_units(robot)], dtype=bool)


def q_to_cli(robot: Any, q: Any) -> np.ndarray:
    """Joint values ``(..., n)`` (radians, metres) as the command line shows them (degrees, metres)."""
    q = np.asarray(q, dtype=np.float64)
    return np.where(_metres(robot), q, np.rad2deg(q))


def q_from_cli(text: str | None, option: str, robot: Any) -> np.ndarray:
    """``--q-init``-style joint values (degrees; metres for a prismatic joint) in radians and metres;
    ``ready`` gives the ready configuration of a robot chosen by name."""
    n = int(robot.n)
    units = joint_units(robot)
    if text is not None and text.strip() == "ready":
        ready = getattr(robot, "ready", None)
        if ready is None:
            raise InvalidArgumentError(option, "ready: only a robot chosen by --robot NAME has a ready configuration")
        return np.array(ready, dtype=np.float64)
    if text is None:
        what = f"{n} joint angles in degrees" if "m" not in units else f"{n} joint values ({q_units_text(robot)})"
        raise InvalidArgumentError(option, f"is required ({what})")
    vals = np.asarray(parse_floats(text, option, count=n))
    return np.where(_metres(robot), vals, np.deg2rad(vals))


def q_units_text(robot: Any) -> str:
    """``"deg"``, or e.g. ``"deg; q1 in m"`` for a chain with prismatic joints (table labels)."""
    return units_text(joint_units(robot))


def units_text(units: list[str]) -> str:
    """:func:`q_units_text` from a list of :func:`joint_units`."""
    metres = [f"q{i + 1}" for i, u in enumerate(units) if u == "m"]
    return "deg" if not metres else f"deg; {', '.join(metres)} in m"


def to_jsonable(value: Any) -> Any:
    """Numpy and non-finite values to plain JSON (NaN and inf become null)."""
    if isinstance(value, dict):
        return {k: to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


#: the clearances of a result in the JSON of the commands, apart: the self one with its two bodies, the obstacle
#: one with the body and the obstacle
CLEARANCE_KEYS = (
    "min_self_clearance_m", "self_clearance_bodies", "min_obstacle_clearance_m", "obstacle_clearance_bodies",
)  # fmt: skip


def clearance_payload(result: Any) -> dict[str, Any]:
    """The clearances of ``result`` (a track, an optimal loop: anything with the fields of
    :data:`CLEARANCE_KEYS`) for the JSON; bodies as lists, ``None`` where not measured."""
    out: dict[str, Any] = {}
    for key in CLEARANCE_KEYS:
        v = getattr(result, key, None)
        out[key] = (list(v) if v is not None else None) if key.endswith("bodies") else v
    return out


def clearance_rows(payload: dict[str, Any], prefix: str = "") -> list[tuple[str, str]]:
    """The table rows of the clearances of :func:`clearance_payload` that were measured."""
    rows = []
    for what, key, bodies in (("self", "min_self_clearance_m", "self_clearance_bodies"),
                              ("obstacle", "min_obstacle_clearance_m", "obstacle_clearance_bodies")):  # fmt: skip
        v = payload.get(key)
        if v is not None and math.isfinite(v):
            pair = payload.get(bodies)
            text = f"{v:.4f}" + (f" ({pair[0]}, {pair[1]})" if pair else "")
            rows.append((f"{prefix}min {what} clearance [m]", text))
    return rows


def print_json(payload: dict[str, Any]) -> None:
    sys.stdout.write(json.dumps(to_jsonable(payload), indent=2) + "\n")
    sys.stdout.flush()


def fmt_deg(values: Any, digits: int = 2) -> str:
    arr = np.atleast_1d(np.asarray(values, dtype=float))
    return "(" + ", ".join(f"{v:.{digits}f}" for v in arr) + ")"


def fmt_q(values: Any, units: list[str], digits: int = 2) -> str:
    """Joint values as :func:`fmt_deg` shows them, a prismatic joint's metres (``units``) with 2 more digits."""
    arr = np.atleast_1d(np.asarray(values, dtype=float))
    return "(" + ", ".join(f"{v:.{digits + 2 if u == 'm' else digits}f}" for v, u in zip(arr, units, strict=True)) + ")"


def q_row(label: str, values: Any, units: list[str]) -> tuple[str, str]:
    """A table row of joint values: ``("q_init [deg; q1 in m]", "(0.2000, -90.00, ...)")``."""
    return f"{label} [{units_text(units)}]", fmt_q(values, units)


def kv_table(title: str, rows: list[tuple[str, str]]) -> Table:
    table = Table(title=title, show_header=False, title_justify="left")
    table.add_column("quantity", style="bold")
    table.add_column("value")
    for k, v in rows:
        table.add_row(escape(k), escape(v))
    return table


@contextmanager
def progress_bar(enabled: bool, *, entries: bool = False) -> Iterator[Callable[[str, int, int], None] | None]:
    """A rich progress bar on stderr (``None`` when not ``enabled``); yields a ``progress(stage, done, total)``
    callback, one bar a stage. ``entries``: count entries (rows) and show the time left, as sweeps do."""
    if not enabled:
        yield None
        return
    if entries:
        columns: tuple[Any, ...] = (
            TextColumn("{task.completed}/{task.total} entries"), TimeElapsedColumn(), TextColumn("left"),
            TimeRemainingColumn(),
        )  # fmt: skip
    else:
        columns = (MofNCompleteColumn(), TimeElapsedColumn())
    with Progress(TextColumn("{task.description}"), BarColumn(), *columns, console=err_console, transient=True) as bar:
        tasks: dict[str, Any] = {}

        def update(stage: str, done: int, total: int) -> None:
            if stage not in tasks:  # the first call of a stage, once its total is known
                tasks[stage] = bar.add_task(escape(stage), total=total, completed=done)
            bar.update(tasks[stage], completed=done, total=total)

        yield update
