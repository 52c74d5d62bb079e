"""``repik search``: the free entry configuration (outer loop of section 4)."""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from repik.cli import app
from repik.cli._common import err_console, fmt_deg, kv_table, print_json
from repik.cli._robot import (
    AxesOpt,
    BaseOpt,
    Circle3DOpt,
    InterpolationOpt,
    RpyOpt,
    TipOpt,
    UrdfOpt,
    make_robot_and_loop,
)
from repik.cli.solve import ArmOpt, CircleOpt, CsvOpt, OrientOpt, TaskOpt
from repik.entry import SearchResult, search
from repik.errors import InvalidArgumentError
from repik.families import FAMILIES
from repik.robots.planar import PlanarArm


@contextmanager
def progress_bar(enabled: bool) -> Any:
    """A rich progress bar on stderr; yields a ``progress(stage, done, total)`` callback."""
    if not enabled:
        yield None
        return
    with Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=err_console,
        transient=True,
    ) as bar:
        tasks: dict[str, Any] = {}

        def update(stage: str, done: int, total: int) -> None:
            if stage not in tasks:
                tasks[stage] = bar.add_task(stage, total=total)
            bar.update(tasks[stage], completed=done, total=total)

        yield update


def loop_summary(res: Any) -> dict[str, Any] | None:
    if res is None:
        return None
    return {
        "length_deg": res.length_deg,
        "q_init_deg": np.rad2deg(res.q_init),
        "closure_deg": res.closure_deg,
        "iterations": res.iterations,
        "max_tracking_error": res.track.max_tracking_error,
        "coefficients": res.augmentation.coefficients,
    }


def search_payload(result: SearchResult) -> dict[str, Any]:
    return {
        "best": loop_summary(result.best),
        "worst": loop_summary(result.worst),
        "generated": result.generated,
        "accepted": result.accepted,
        "passed": result.passed,
        "evaluations": result.evaluations,
        "seconds": result.seconds,
        "refinement": result.refinement,
    }


@app.command("search")
def search_cmd(
    arm: ArmOpt = None,
    urdf: UrdfOpt = None,
    tip: TipOpt = None,
    base: BaseOpt = None,
    axes: AxesOpt = None,
    circle: CircleOpt = None,
    circle3d: Circle3DOpt = None,
    loop_csv: CsvOpt = None,
    interpolation: InterpolationOpt = "linear",
    task: TaskOpt = "position",
    orientation: OrientOpt = None,
    rpy: RpyOpt = None,
    family: Annotated[
        str, typer.Option("--family", help="linear | diagonal-quadratic | quadratic | harmonic")
    ] = "linear",
    samples: Annotated[int, typer.Option("--samples", help="Random entries drawn on the manifold.")] = 300,
    seed: Annotated[int, typer.Option("--seed", help="Seed of the random entries.")] = 0,
    method: Annotated[str, typer.Option("--method", help="random (any robot) or grid (planar).")] = "random",
    grid_step: Annotated[float, typer.Option("--grid-step", help="Grid step in degrees (--method grid).")] = 30.0,
    refine: Annotated[int, typer.Option("--refine", help="Best entries refined over the manifold (0: none).")] = 6,
    joint_limit: Annotated[float | None, typer.Option("--joint-limit", help="|q_i| <= DEG for every joint.")] = None,
    no_collision: Annotated[bool, typer.Option("--no-collision-check", help="Skip the self-collision check.")] = False,
    points: Annotated[int, typer.Option("--points", help="Equal steps in s.")] = 360,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
    plot: Annotated[Path | None, typer.Option("--plot", help="Stroboscopic PNG of the best and worst loops.")] = None,
) -> int:
    """Search the entry configuration: shortest and longest repeatable loops and the counts of Table 3."""
    if family not in FAMILIES:
        raise InvalidArgumentError("--family", f"unknown family {family!r}; choose one of {', '.join(FAMILIES)}")
    if samples < 1:
        raise InvalidArgumentError("--samples", f"must be at least 1, got {samples}")
    if refine < 0:
        raise InvalidArgumentError("--refine", f"must be non-negative, got {refine}")
    if method not in ("random", "grid"):
        raise InvalidArgumentError("--method", f"expected random or grid, got {method!r}")
    if grid_step <= 0:
        raise InvalidArgumentError("--grid-step", f"must be positive, got {grid_step}")
    if joint_limit is not None and joint_limit <= 0:
        raise InvalidArgumentError("--joint-limit", f"must be positive, got {joint_limit}")
    robot, loop = make_robot_and_loop(
        arm=arm,
        urdf=urdf,
        tip=tip,
        base=base,
        axes=axes,
        task=task,
        circle=circle,
        circle3d=circle3d,
        loop_csv=loop_csv,
        orientation=orientation,
        rpy=rpy,
        interpolation=interpolation,
    )
    if method == "grid" and not isinstance(robot, PlanarArm):
        raise InvalidArgumentError("--method", "grid entries need a planar --arm; use --method random for URDF arms")
    if plot is not None and not hasattr(robot, "joint_positions"):
        raise InvalidArgumentError("--plot", "stroboscopic views need a planar chain (--arm, or a planar URDF)")
    limits = None if joint_limit is None else (-np.deg2rad(joint_limit), np.deg2rad(joint_limit))
    try:
        with progress_bar(err_console.is_terminal) as update:
            result = search(
                robot,
                loop,
                family=family,
                method=method,
                samples=samples,
                seed=seed,
                grid_step_deg=grid_step,
                refine=refine,
                joint_limits=limits,
                self_collision=not no_collision,
                points=points,
                progress=update,
            )
    except InvalidArgumentError as exc:
        if exc.argument == "entries":
            raise InvalidArgumentError("--samples", str(exc).split(": ", 1)[1]) from None
        raise
    payload = search_payload(result)
    if plot is not None and result.best is not None:
        from repik.loops import sample_loop
        from repik.plotting import save_stroboscopic

        loops = [result.best.path] + ([result.worst.path] if result.worst is not None else [])
        titles = [f"shortest: {result.best.length_deg:.1f} deg"]
        if result.worst is not None:
            titles.append(f"longest: {result.worst.length_deg:.1f} deg")
        save_stroboscopic(plot, robot, loops, titles=titles, x_loop=sample_loop(loop, points))
        payload["plot"] = str(plot)
    if json_out:
        print_json(payload)
    else:
        from repik.cli._common import console

        rows = [
            ("candidates generated / accepted / passed", f"{result.generated} / {result.accepted} / {result.passed}")
        ]
        for name in ("best", "worst"):
            s = payload[name]
            if s is not None:
                rows.append((f"{name} loop length [deg]", f"{s['length_deg']:.3f}"))
                rows.append((f"{name} q_init [deg]", fmt_deg(s["q_init_deg"])))
                rows.append((f"{name} closure [deg]", f"{s['closure_deg']:.3g}"))
        rows.append(("evaluations of the algorithm", str(result.evaluations)))
        rows.append(("time [s]", f"{result.seconds:.1f}"))
        console.print(kv_table("repik search", rows))
    return 0 if result.best is not None else 1
