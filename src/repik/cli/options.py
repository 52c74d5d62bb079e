"""One way to declare command-line options: option groups as dataclasses, expanded by :func:`command`.

A group is a dataclass whose fields carry their ``typer.Option`` in an ``Annotated`` type. A command function
takes a group as one parameter annotated with the class; :func:`command` registers it on the app with the
group's fields as options and calls the function with the group built from them::

    @command("solve")
    def solve_cmd(problem: Problem, entry: Entry, run: RunOptions, out: Output) -> int: ...

Groups shared by several commands live here (robot and loop, entry, tracker/algorithm settings, outputs);
a command's own options stay ordinary typer parameters.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
import math
import typing
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer

from repik._validation import output_file
from repik.cli import app
from repik.cli._common import check_loop_area, parse_floats, q_from_cli
from repik.cli._process import OutputFailed
from repik.cli._robot import make_robot_and_loop
from repik.errors import InvalidArgumentError
from repik.families import FAMILIES
from repik.limits import check_view_frames
from repik.options import AlgorithmOptions, TrackerOptions
from repik.robots.base import Kinematics

__all__ = [
    "Algorithm",
    "Entry",
    "Output",
    "Problem",
    "Tracking",
    "Views",
    "check_output_path",
    "command",
    "named_errors",
    "prepare_output_dir",
]


def _expand(fn: Callable[..., Any]) -> Callable[..., Any]:
    """``fn`` with each dataclass-typed parameter replaced by the dataclass's fields (keyword options)."""
    hints = typing.get_type_hints(fn, include_extras=True)
    params: list[inspect.Parameter] = []
    groups: dict[str, tuple[type, list[str]]] = {}
    for name, p in inspect.signature(fn).parameters.items():
        ann = hints.get(name, p.annotation)
        if isinstance(ann, type) and dataclasses.is_dataclass(ann):
            fields = dataclasses.fields(ann)
            ghints = typing.get_type_hints(ann, include_extras=True)
            groups[name] = (ann, [f.name for f in fields])
            for f in fields:
                if any(q.name == f.name for q in params):
                    raise TypeError(f"option {f.name!r} declared twice in {fn.__name__}")
                params.append(
                    inspect.Parameter(
                        f.name, inspect.Parameter.KEYWORD_ONLY, default=f.default, annotation=ghints[f.name]
                    )
                )
        else:
            params.append(p.replace(kind=inspect.Parameter.KEYWORD_ONLY, annotation=ann))

    @functools.wraps(fn)
    def wrapper(**kwargs: Any) -> Any:
        for name, (cls, names) in groups.items():
            kwargs[name] = cls(**{n: kwargs.pop(n) for n in names})
        try:
            return fn(**kwargs)
        except OSError as exc:  # a full disk, a closed stdout: one line in main (click would hide a broken pipe)
            raise OutputFailed(exc) from exc

    wrapper.__signature__ = inspect.Signature(params)  # type: ignore[attr-defined]
    wrapper.__annotations__ = {p.name: p.annotation for p in params}
    del wrapper.__wrapped__  # typer reads the expanded signature, not the original one
    return wrapper


def command(name: str) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """Register ``fn`` as the command ``name`` with its option groups expanded."""

    def deco(fn: Callable[..., Any]) -> Callable[..., Any]:
        app.command(name)(_expand(fn))
        return fn

    return deco


#: seconds a pass and frames a second of the page (--html) and of the animation (--animate)
PAGE_SECONDS, PAGE_FPS = 6.0, 30
MOVIE_SECONDS, MOVIE_FPS = 4.0, 12
#: longest cycle shown at its real time (a longer one is shown at the seconds a pass above)
MAX_REAL_TIME_S = 60.0


# -- shared groups ----------------------------------------------------------------------------------------
@dataclass
class Problem:
    """The robot (planar ``--arm``, ``--robot NAME`` or ``--urdf``) and the X-loop it traces."""

    arm: Annotated[str | None, typer.Option("--arm", help="Link lengths of a planar arm, e.g. 1,1,1,1.")] = None
    robot: Annotated[
        str | None,
        typer.Option("--robot", help="A robot by name, e.g. ur5, panda, ur5_rail (repik robots lists them)."),
    ] = None
    urdf: Annotated[
        str | None,
        typer.Option("--urdf", help="URDF file in place of --arm, or a URDF shipped with repik: panda, pendulum3/4/5."),
    ] = None
    tip: Annotated[str | None, typer.Option("--tip", help="Tip frame of the URDF chain, e.g. panda_link8.")] = None
    base: Annotated[str | None, typer.Option("--base", help="Base frame of the URDF chain (default: the root).")] = None
    axes: Annotated[
        str | None,
        typer.Option(
            "--axes", help="URDF task coordinates kept: xy, xy,rz, xyz (position default), xyz,rxryrz (pose)."
        ),
    ] = None
    task: Annotated[
        str,
        typer.Option(
            "--task",
            help="position, pose or tool-axis (planar: m = 2 or 3; URDF: m = 3, 6 or 5 (position and a tool axis, "
            "spin free) before --axes).",
        ),
    ] = "position"
    tool_axis: Annotated[
        str | None,
        typer.Option("--tool-axis", help="Tool-axis task: the axis of the tool frame, z (default), x, y or AX,AY,AZ."),
    ] = None
    tool_direction: Annotated[
        str | None,
        typer.Option(
            "--tool-direction",
            help="Tool-axis task: constant direction DX,DY,DZ of the tool axis (base frame); default: from the CSV, "
            "else the entry's tool axis, held.",
        ),
    ] = None
    tcp: Annotated[
        str | None,
        typer.Option("--tcp", help="Tool centre point in the tip frame X,Y,Z,ROLL,PITCH,YAW (m, deg; URDF rpy)."),
    ] = None
    circle: Annotated[str | None, typer.Option("--circle", help="Circle CX,CY,R (eq. 41).")] = None
    circle3d: Annotated[
        str | None, typer.Option("--circle3d", help="Spatial circle CX,CY,CZ,NX,NY,NZ,R (URDF arms, base frame).")
    ] = None
    loop_csv: Annotated[
        str | None,
        typer.Option(
            "--loop-csv", help="Closed loop: rows x,y[,orientation_deg]; URDF xyz: x,y,z[,roll_deg,pitch_deg,yaw_deg]."
        ),
    ] = None
    interpolation: Annotated[
        str, typer.Option("--interpolation", help="Spatial --loop-csv: linear (closed polyline) or spline (periodic).")
    ] = "linear"
    orientation: Annotated[
        float | None, typer.Option("--orientation", help="Constant tip orientation (deg), pose task.")
    ] = None
    rpy: Annotated[
        str | None, typer.Option("--rpy", help="Constant tool orientation ROLL,PITCH,YAW (deg, URDF) for a pose task.")
    ] = None

    def build(self) -> tuple[Kinematics, Any]:
        """``(robot, loop)``; errors name the option."""
        if self.orientation is not None and not math.isfinite(self.orientation):
            raise InvalidArgumentError("--orientation", f"must be finite, got {self.orientation}")
        robot, loop = make_robot_and_loop(**dataclasses.asdict(self))
        check_loop_area(loop, self.loop_option)
        return robot, loop

    @property
    def loop_option(self) -> str:
        """The option that gave the loop, for error messages."""
        return "--circle" if self.circle else "--circle3d" if self.circle3d else "--loop-csv"

    def inputs(self) -> dict[str, Any]:
        """The robot and loop as the user gave them (numbers parsed), for a JSON record of the run."""
        return {
            "arm": parse_floats(self.arm, "--arm") if self.arm else None,
            "robot": self.robot,
            "urdf": self.urdf,
            "tip": self.tip,
            "base": self.base,
            "axes": self.axes,
            "task": self.task,
            "tool_axis": self.tool_axis,
            "tool_direction": parse_floats(self.tool_direction, "--tool-direction") if self.tool_direction else None,
            "tcp": parse_floats(self.tcp, "--tcp") if self.tcp else None,
            "circle": parse_floats(self.circle, "--circle") if self.circle else None,
            "circle3d": parse_floats(self.circle3d, "--circle3d") if self.circle3d else None,
            "loop_csv": self.loop_csv,
            "rpy_deg": parse_floats(self.rpy, "--rpy") if self.rpy else None,
            "orientation_deg": self.orientation,
        }


@dataclass
class Entry:
    """One entry configuration: degrees (metres for a prismatic joint), or ``ready`` for a robot by name."""

    q_init: Annotated[
        str | None,
        typer.Option(
            "--q-init", help="Entry configuration in degrees (m for a prismatic joint), comma-separated; or ready."
        ),
    ] = None

    def build(self, robot: Kinematics) -> np.ndarray:
        return q_from_cli(self.q_init, "--q-init", robot)


@dataclass
class Tracking:
    """Sampling of the loop (every command that tracks)."""

    points: Annotated[int, typer.Option("--points", help="Equal steps in s.")] = 360

    def tracker(self) -> TrackerOptions:
        return _named(lambda: TrackerOptions(points=self.points), {"points": "--points"})


@dataclass
class Algorithm:
    """The augmenting family and the region algorithm of section 4."""

    family: Annotated[
        str, typer.Option("--family", help="linear | diagonal-quadratic | quadratic | harmonic (search: also all)")
    ] = "linear"
    region_size: Annotated[int, typer.Option("--region-size", help="Region N of Step 7.")] = 100
    delta_deg: Annotated[float, typer.Option("--delta", help="Stop threshold of eq. (39), degrees.")] = 1e-3
    max_iterations: Annotated[int, typer.Option("--max-iterations", help="Iteration cap.")] = 30

    def algorithm(self, *, allow_all: bool = False) -> AlgorithmOptions:
        """The algorithm options; ``allow_all``: ``--family all`` (commands that try every family) is valid."""
        if self.family not in FAMILIES and not (allow_all and self.family == "all"):
            choices = ", ".join(FAMILIES) + (", all" if allow_all else "")
            raise InvalidArgumentError("--family", f"unknown family {self.family!r}; choose one of {choices}")
        if not math.isfinite(self.delta_deg) or self.delta_deg < 0:
            raise InvalidArgumentError("--delta", f"must be a non-negative number of degrees, got {self.delta_deg}")
        return _named(
            lambda: AlgorithmOptions(
                region_size=self.region_size, delta=math.radians(self.delta_deg), max_iterations=self.max_iterations
            ),
            {"region_size": "--region-size", "max_iterations": "--max-iterations"},
        )


@dataclass
class Output:
    """What a command prints and writes."""

    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False
    plot: Annotated[Path | None, typer.Option("--plot", help="Write a stroboscopic PNG.")] = None

    def check(self) -> None:
        """Output paths are checked before any work."""
        if self.plot is not None:
            check_output_path(self.plot, "--plot", suffixes=(".png",))


@dataclass
class Views:
    """The loop in motion: an animated 3-D web page and a GIF/MP4 animation (``solve``, ``search``, ``optimal``,
    ``compare``). A closed loop is repeated; a drifting (pseudo-inverse) one is tracked again from where each
    pass ended."""

    html: Annotated[
        Path | None,
        typer.Option("--html", help="Write the animated 3-D scene as one self-contained web page (FILE.html)."),
    ] = None
    animate: Annotated[
        Path | None, typer.Option("--animate", help="Write an animation: FILE.gif, or FILE.mp4 (needs ffmpeg).")
    ] = None
    cycles: Annotated[
        int,
        typer.Option(
            "--cycles",
            help="Passes of the loop: shown by --html and --animate; compare: each tracker's drift after them.",
        ),
    ] = 3

    def check(self, points: int, *, timed: bool = False) -> None:
        """Output paths (and what writing them needs) and the size of ``--cycles`` passes of ``points`` samples
        (``timed``: passes that may play at a real cycle time up to :data:`MAX_REAL_TIME_S`) are checked before
        any work."""
        import importlib.util
        import shutil

        if self.cycles < 1:
            raise InvalidArgumentError("--cycles", f"must be at least 1, got {self.cycles}")
        if self.html is not None or self.animate is not None:
            page_s, movie_s = (MAX_REAL_TIME_S, MAX_REAL_TIME_S) if timed else (PAGE_SECONDS, MOVIE_SECONDS)
            per_pass = (page_s * PAGE_FPS if self.html is not None else 0) + (
                movie_s * MOVIE_FPS if self.animate is not None else 0
            )
            check_view_frames("--cycles", self.cycles, cycles=self.cycles, points=points, frames_per_pass=per_pass)
        if self.html is not None:
            check_output_path(self.html, "--html", suffixes=(".html", ".htm"))
            if importlib.util.find_spec("meshcat") is None:
                raise InvalidArgumentError("--html", "needs the meshcat package: pip install 'repik[viewer]'")
        if self.animate is not None:
            check_output_path(self.animate, "--animate", suffixes=(".gif", ".mp4"))
            if self.animate.suffix.lower() == ".mp4" and shutil.which("ffmpeg") is None:
                raise InvalidArgumentError(
                    "--animate", "an MP4 needs the program ffmpeg, which is not on PATH: install it or write a .gif"
                )

    @property
    def wanted(self) -> bool:
        return self.html is not None or self.animate is not None

    def write(
        self,
        robot: Kinematics,
        x_loop: Any,
        shows: list[tuple[str, Any, Callable[[Any], Any] | None]],
        *,
        title: str,
        payload: dict[str, Any],
        timing: Sequence[Any] | None = None,
    ) -> None:
        """Write the page and/or the animation of ``shows``: ``(label, path (S, n), rerun)`` where ``rerun(q)``
        tracks one more pass from ``q`` (a loop that drifts) or is None (a closed loop, repeated as it is).
        ``timing``: per show its timed cycle (a :class:`~repik.Trajectory`) or None; when the first is timed
        (a cycle of at most :data:`MAX_REAL_TIME_S`), the views play at the real cycle time, every timed path
        along its own time law. Paths without a finite sample are left out. Records the files in ``payload``."""
        if not self.wanted:
            return
        from repik.viewer import animate, chain_cycles, write_html

        cycle = _real_time(timing)
        labels, paths = [], []
        for i, (label, path, rerun) in enumerate(shows):
            path = np.asarray(path, dtype=np.float64)
            traj = None if timing is None or i >= len(timing) else timing[i]
            if not np.all(np.isfinite(path[:2])):
                continue
            if cycle is not None and traj is not None and traj.ok:
                path = traj.at(np.linspace(0.0, cycle * self.cycles, round(cycle * self.cycles * PAGE_FPS) + 1))[0]
            elif self.cycles > 1 and rerun is not None:
                path = chain_cycles(rerun, path[0], self.cycles)
            elif self.cycles > 1:
                path = np.concatenate([path] + [path[1:]] * (self.cycles - 1), axis=0)
            labels.append(label)
            paths.append(path)
        if not paths:
            return
        names = {"package_dirs": "--urdf", "loop": "--circle"}
        if cycle is not None:
            title = f"{title} (real time: a cycle of {cycle:.4g} s)"
        common = {"loop": x_loop, "path_labels": labels, "title": title}
        if self.html is not None:
            html, seconds = self.html, (cycle or PAGE_SECONDS) * self.cycles
            _named(lambda: write_html(robot, paths, out=html, duration=seconds, fps=PAGE_FPS, **common), names)
            payload["html"] = str(html)
        if self.animate is not None:
            film, seconds = self.animate, (cycle or MOVIE_SECONDS) * self.cycles
            _named(lambda: animate(robot, paths, out=film, duration=seconds, fps=MOVIE_FPS, **common), names)
            payload["animation"] = str(film)


def _real_time(timing: Sequence[Any] | None) -> float | None:
    """The cycle time the views play at: the first show's, when it was timed and is at most MAX_REAL_TIME_S."""
    first = None if not timing else timing[0]
    if first is None or not first.ok:
        return None
    cycle = float(first.cycle_time_s)
    return cycle if math.isfinite(cycle) and 0.0 < cycle <= MAX_REAL_TIME_S else None


def check_output_path(path: Path, option: str, *, suffixes: tuple[str, ...]) -> None:
    """A file the command will write: the right suffix, in an existing writable folder, not a folder."""
    output_file(path, option, suffixes)


def prepare_output_dir(out: Path, option: str) -> None:
    """A folder the command will write into: created if missing, and shown to be writable before any work."""
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise InvalidArgumentError(option, f"cannot write to {out}: {exc.strerror}") from None


def _named(fn: Callable[[], Any], names: dict[str, str]) -> Any:
    """Run ``fn``; a library InvalidArgumentError is re-raised under the command-line option's name."""
    try:
        return fn()
    except InvalidArgumentError as exc:
        raise InvalidArgumentError(names.get(exc.argument, exc.argument), exc.message) from None


named_errors = _named
