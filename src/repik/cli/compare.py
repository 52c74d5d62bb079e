"""``repik optimal`` (the shortest closed loop, the yardstick) and ``repik compare`` (every method side by side)."""

from __future__ import annotations

import csv
import time
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer
from rich.markup import escape
from rich.table import Table

from repik.algorithm import solve, solve_many
from repik.cli import app
from repik.cli._common import console, fmt_deg, kv_table, parse_floats, print_json, q_from_deg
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
from repik.entry import check_paths
from repik.errors import InvalidArgumentError
from repik.families import FAMILIES
from repik.optimal import DEFAULT_SEARCH_ENTRIES, OptimalResult, StartRecord, optimal_loop, start_entries
from repik.robots.base import Kinematics
from repik.task import prepare_loop, prepare_q_init
from repik.tracking.drift import DEFAULT_GAIN, track_drift_compensated
from repik.tracking.result import STATUS_OK, TrackResult
from repik.tracking.trackers import track_pinv

PointsOpt = Annotated[int, typer.Option("--points", help="Equal steps in s.")]
SeedOpt = Annotated[int, typer.Option("--seed", help="Seed of the random entries of the start search.")]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print one JSON object.")]


def _setup(task: str, **options: Any) -> Any:
    """``(robot, loop)`` from the robot and loop options shared with ``repik solve`` (planar or URDF)."""
    if task not in ("position", "pose"):
        raise InvalidArgumentError("--task", f"expected position or pose, got {task!r}")
    return make_robot_and_loop(task=task, **options)


def _acceptability(robot: Kinematics, path: np.ndarray) -> tuple[bool | None, str]:
    """Joint limits and (planar chains) self-collision along the loop, as ``repik search`` checks them."""
    if not np.all(np.isfinite(path)):
        return None, "no loop"
    ok, why = check_paths(robot, path[None])
    return bool(ok[0]), str(why[0])


def _check_points(points: int) -> None:
    if points < 4:
        raise InvalidArgumentError("--points", f"must be at least 4, got {points}")


def _start_payload(rec: StartRecord) -> dict[str, Any]:
    return {
        "label": rec.label,
        "status": rec.status,
        "reason": rec.reason,
        "initial_length_deg": rec.initial_length_deg,
        "length_deg": rec.length_deg,
        "optimality": rec.optimality,
        "iterations": rec.iterations,
        "time_s": rec.time,
    }


def optimal_payload(res: OptimalResult) -> dict[str, Any]:
    """The JSON contract of ``repik optimal`` (degrees)."""
    return {
        "status": res.status,
        "reason": res.reason,
        "method": "optimal",
        "fix_entry": res.fix_entry,
        "length_deg": res.length_deg,
        "length_rad": res.length,
        "closure_deg": res.closure_deg,
        "q_init_deg": np.rad2deg(res.q_init),
        "q_end_deg": np.rad2deg(res.q_end),
        "max_tracking_error": res.max_tracking_error,
        "max_joint_step_deg": res.max_joint_step_deg,
        "optimality": res.optimality,
        "optimality_max": res.optimality_max,
        "min_hessian_eigenvalue": res.min_hessian_eigenvalue,
        "min_singular_value": res.min_singular_value,
        "within_joint_limits": res.within_joint_limits,
        "iterations": res.iterations,
        "time_s": res.time,
        "points": int(res.path.shape[0] - 1),
        "start": None if res.start is None else _start_payload(res.start),
        "starts": [_start_payload(r) for r in res.starts],
    }


def _write_path_csv(path_csv: Path, path: np.ndarray, s: np.ndarray) -> None:
    try:
        with path_csv.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["s"] + [f"q{i + 1}_deg" for i in range(path.shape[-1])])
            for sk, q in zip(s, np.rad2deg(path), strict=True):
                w.writerow([f"{sk:.10g}"] + [f"{v:.12g}" for v in q])
    except OSError as exc:
        raise InvalidArgumentError("--path-csv", f"cannot write {path_csv}: {exc.strerror}") from None


@app.command("optimal")
def optimal_cmd(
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
    q_init: Annotated[
        list[str] | None,
        typer.Option("--q-init", help="Entry configuration (deg, comma-separated) to start from; repeatable."),
    ] = None,
    points: PointsOpt = 360,
    starts: Annotated[int, typer.Option("--starts", help="How many of the shortest starts are optimised.")] = 4,
    search_entries: Annotated[
        int | None,
        typer.Option(
            "--search-entries",
            help=f"Random entries of the start search (default {DEFAULT_SEARCH_ENTRIES} without --q-init, else 0).",
        ),
    ] = None,
    seed: SeedOpt = 0,
    fix_entry: Annotated[bool, typer.Option("--fix-entry", help="Keep q(0) at the start's entry.")] = False,
    gtol: Annotated[float, typer.Option("--gtol", help="Stop when the projected gradient's norm is below.")] = 1e-9,
    max_iterations: Annotated[int, typer.Option("--max-iterations", help="Newton iterations per start.")] = 300,
    json_out: JsonOpt = False,
    plot: Annotated[Path | None, typer.Option("--plot", help="Write a stroboscopic PNG of the loop.")] = None,
    path_csv: Annotated[Path | None, typer.Option("--path-csv", help="Write the loop (s, q in deg) as CSV.")] = None,
) -> int:
    """The shortest closed Q-loop tracing the X-loop (a local optimum from several starts; angles in degrees)."""
    robot, loop = _setup(
        task, arm=arm, urdf=urdf, tip=tip, base=base, axes=axes, circle=circle, circle3d=circle3d,
        loop_csv=loop_csv, orientation=orientation, rpy=rpy, interpolation=interpolation,
    )  # fmt: skip
    _check_points(points)
    if starts < 1:
        raise InvalidArgumentError("--starts", f"must be at least 1, got {starts}")
    if search_entries is not None and search_entries < 0:
        raise InvalidArgumentError("--search-entries", f"must be non-negative, got {search_entries}")
    if not q_init and search_entries == 0:
        raise InvalidArgumentError("--search-entries", "is 0 and no --q-init is given: nothing to start from")
    if gtol <= 0:
        raise InvalidArgumentError("--gtol", f"must be positive, got {gtol}")
    if max_iterations < 1:
        raise InvalidArgumentError("--max-iterations", f"must be at least 1, got {max_iterations}")
    x = _named(lambda: prepare_loop(robot, loop, points), _loop_option(circle, circle3d))
    entries = [q_from_deg(q, "--q-init", robot.n) for q in q_init] if q_init else None
    if entries is not None:
        _named(lambda: prepare_q_init(robot, x[0], np.asarray(entries)), "--q-init")
    res = optimal_loop(
        robot,
        x,
        points=points,
        starts=entries,
        fix_entry=fix_entry,
        search_entries=search_entries,
        max_starts=starts,
        seed=seed,
        gtol=gtol,
        max_iterations=max_iterations,
    )
    payload = optimal_payload(res)
    payload["acceptable"], payload["acceptability"] = _acceptability(robot, res.path)
    if path_csv is not None and res.start is not None:
        _write_path_csv(path_csv, res.path, res.s)
        payload["path_csv"] = str(path_csv)
    if plot is not None and res.start is not None:
        from repik.plotting import save_stroboscopic

        save_stroboscopic(
            plot,
            robot,
            [res.path],
            x_loop=x,
            titles=[f"optimal closed loop: {res.length_deg:.2f} deg"],
        )
        payload["plot"] = str(plot)
    if json_out:
        print_json(payload)
    else:
        rows = [
            ("status", payload["status"] + f" ({payload['reason']})"),
            ("q_init [deg]", fmt_deg(payload["q_init_deg"])),
            ("loop length [deg]", f"{res.length_deg:.4f}"),
            ("closure [deg]", f"{res.closure_deg:.3g}"),
            ("max tracking error", f"{res.max_tracking_error:.3g}"),
            ("largest joint step [deg]", f"{res.max_joint_step_deg:.3f}"),
            ("optimality (projected gradient)", f"{res.optimality:.3g}"),
            ("smallest Hessian eigenvalue", f"{res.min_hessian_eigenvalue:.3g}"),
            ("Newton iterations", str(res.iterations)),
            (
                "acceptable (limits, self-collision)",
                str(payload["acceptable"]) + f" {payload['acceptability']}".rstrip(),
            ),
            ("start", "-" if res.start is None else f"{res.start.label}: {res.start.initial_length_deg:.3f} deg"),
            ("time [s]", f"{res.time:.2f}"),
        ]
        console.print(kv_table("repik optimal", rows))
    return 0 if res.ok else 1


def _loop_option(circle: str | None, circle3d: str | None) -> str:
    return "--circle" if circle is not None else "--circle3d" if circle3d is not None else "--loop-csv"


def _named(fn: Any, option: str) -> Any:
    """Run ``fn``; an InvalidArgumentError of the library is re-raised under the CLI option's name."""
    try:
        return fn()
    except InvalidArgumentError as exc:
        raise InvalidArgumentError(option, str(exc).split(": ", 1)[-1]) from None


# -- compare ---------------------------------------------------------------------------------------------
def _row(method: str, label: str, path: np.ndarray, *, status: str, reason: str, length: float, closure_max: float,
         max_err: float, seconds: float, **extra: Any) -> dict[str, Any]:  # fmt: skip
    finite = np.all(np.isfinite(path))
    steps = np.abs(np.diff(path, axis=0)) if finite else np.full((1,), np.nan)
    return {
        "method": method,
        "label": label,
        "status": status,
        "reason": reason,
        "length_deg": float(np.rad2deg(length)),
        "closure_deg": float(np.rad2deg(closure_max)),
        "max_joint_step_deg": float(np.rad2deg(np.max(steps))),
        "max_tracking_error": float(max_err),
        "time_s": seconds,
        "q_init_deg": np.rad2deg(path[0]),
        "q_end_deg": np.rad2deg(path[-1]),
        **extra,
    }


def _track_row(method: str, label: str, tr: TrackResult, seconds: float, **extra: Any) -> dict[str, Any]:
    return _row(
        method, label, tr.path, status=str(tr.status), reason=str(tr.reason), length=float(tr.length),
        closure_max=float(tr.closure_max), max_err=float(tr.max_tracking_error), seconds=seconds, **extra,
    )  # fmt: skip


def _optimal_row(label: str, res: OptimalResult, **extra: Any) -> dict[str, Any]:
    return _row(
        "optimal", label, res.path, status=res.status, reason=res.reason, length=res.length,
        closure_max=res.closure_max, max_err=res.max_tracking_error, seconds=res.time, fix_entry=res.fix_entry,
        optimality=res.optimality, min_hessian_eigenvalue=res.min_hessian_eigenvalue, **extra,
    )  # fmt: skip


def _default_entry(robot: Kinematics, x: np.ndarray, count: int, seed: int) -> tuple[np.ndarray, str]:
    """The entry of the shortest repeatable (linear) loop among ``count`` random entries (the first entry when
    none closes)."""
    entries = start_entries(robot, x[0], count=count, seed=seed)
    if len(entries) == 0:
        raise InvalidArgumentError("--q-init", "no random configuration reaches x(0); give --q-init")
    res = solve_many(robot, x, entries)
    lengths = np.where(res.ok, res.length, np.inf)
    if not np.any(np.isfinite(lengths)):  # the rows will say how each method fares from it
        return res.q_init[0], f"first of {len(entries)} random entries (seed {seed}; none gave a repeatable loop)"
    i = int(np.argmin(lengths))
    return res.q_init[i], f"shortest linear loop of {len(entries)} random entries (seed {seed})"


@app.command("compare")
def compare_cmd(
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
    q_init: Annotated[
        str | None, typer.Option("--q-init", help="Entry configuration (deg); default: found by a start search.")
    ] = None,
    points: PointsOpt = 360,
    gain: Annotated[
        str, typer.Option("--gain", help="Drift-compensation gain(s) k per traversal, comma-separated.")
    ] = f"{DEFAULT_GAIN:g}",
    families: Annotated[str, typer.Option("--families", help="Augmenting families, comma-separated.")] = ",".join(
        FAMILIES
    ),
    search_entries: Annotated[
        int, typer.Option("--search-entries", help="Random entries for the free-entry optimum (and default entry).")
    ] = DEFAULT_SEARCH_ENTRIES,
    seed: SeedOpt = 0,
    json_out: JsonOpt = False,
    plot: Annotated[
        Path | None, typer.Option("--plot", help="Write the joint trajectories of all methods (PNG).")
    ] = None,
) -> int:
    """One X-loop, one entry: pseudo-inverse (eq. 4), drift compensation, augmented with each family (section 4)
    and the optimal closed loops (through the entry and free), side by side. Times are wall-clock seconds."""
    robot, loop = _setup(
        task, arm=arm, urdf=urdf, tip=tip, base=base, axes=axes, circle=circle, circle3d=circle3d,
        loop_csv=loop_csv, orientation=orientation, rpy=rpy, interpolation=interpolation,
    )  # fmt: skip
    _check_points(points)
    gains = parse_floats(gain, "--gain")
    assert gains is not None
    if any(g < 0 or g > points for g in gains):
        raise InvalidArgumentError("--gain", f"every gain must lie in [0, --points] = [0, {points}], got {gain!r}")
    fam_names = [f.strip() for f in families.split(",") if f.strip()]
    unknown = [f for f in fam_names if f not in FAMILIES]
    if unknown or not fam_names:
        raise InvalidArgumentError("--families", f"unknown {unknown or families!r}; choose from {', '.join(FAMILIES)}")
    if search_entries < 0:
        raise InvalidArgumentError("--search-entries", f"must be non-negative, got {search_entries}")
    x = _named(lambda: prepare_loop(robot, loop, points), _loop_option(circle, circle3d))
    if q_init is None:
        if search_entries == 0:
            raise InvalidArgumentError("--q-init", "is required when --search-entries is 0")
        q0, source = _default_entry(robot, x, search_entries, seed)
    else:
        q0 = _named(lambda: prepare_q_init(robot, x[0], q_from_deg(q_init, "--q-init", robot.n)), "--q-init")
        source = "given (projected onto x(0))"
    # warm-up: the compiled tracking kernels load (or compile once) outside the timed rows
    track_pinv(robot, x[:4], q0)

    rows: list[dict[str, Any]] = []
    curves: dict[str, np.ndarray] = {}
    t = time.perf_counter()
    pinv = track_pinv(robot, x, q0)
    rows.append(_track_row("pinv", "pinv (eq. 4)", pinv, time.perf_counter() - t))
    curves["pinv"] = pinv.path
    for k in gains:
        t = time.perf_counter()
        dc = track_drift_compensated(robot, x, q0, gain=k)
        label = f"drift compensation k={k:g}"
        rows.append(_track_row("drift_compensation", label, dc, time.perf_counter() - t, gain=k))
        curves[label] = dc.path
    closed: list[np.ndarray] = []
    for name in fam_names:
        t = time.perf_counter()
        res = solve(robot, x, q0, family=name)
        label = f"augmented {name}"
        rows.append(_track_row("augmented", label, res.track, time.perf_counter() - t, family=name))  # type: ignore[union-attr]
        curves[label] = res.path
        if res.ok:
            closed.append(res.path)
    starts = [q0, *closed]
    fixed = optimal_loop(robot, x, starts=starts, fix_entry=True, search_entries=0)
    rows.append(_optimal_row("optimal, entry fixed", fixed))
    # the loop through the entry is feasible for the free problem: the free optimum is never longer
    free_starts = starts + ([fixed.path] if fixed.start is not None else [])
    free = optimal_loop(robot, x, starts=free_starts, search_entries=search_entries, seed=seed)
    rows.append(_optimal_row("optimal, free entry", free))
    curves["optimal, entry fixed"] = fixed.path
    curves["optimal, free entry"] = free.path
    paths = [pinv.path, *(curves[r["label"]] for r in rows[1:-2]), fixed.path, free.path]
    for r, path in zip(rows, paths, strict=True):
        r["acceptable"], r["acceptability"] = _acceptability(robot, path)

    payload: dict[str, Any] = {
        "inputs": {
            "arm": parse_floats(arm, "--arm") if arm else None,
            "urdf": urdf,
            "tip": tip,
            "base": base,
            "axes": axes,
            "task": task,
            "circle": parse_floats(circle, "--circle") if circle else None,
            "circle3d": parse_floats(circle3d, "--circle3d") if circle3d else None,
            "loop_csv": loop_csv,
            "rpy_deg": parse_floats(rpy, "--rpy") if rpy else None,
            "orientation_deg": orientation,
            "points": points,
            "q_init_deg": np.rad2deg(q0),
            "q_init_source": source,
            "gains": gains,
            "families": fam_names,
            "search_entries": search_entries,
            "seed": seed,
        },
        "methods": rows,
    }
    if plot is not None:
        from repik.plotting import plot_joints

        plot_joints(plot, curves, title=f"joint trajectories, entry {fmt_deg(np.rad2deg(q0), 1)} deg")
        payload["plot"] = str(plot)
    if json_out:
        print_json(payload)
    else:
        table = Table(title=f"repik compare: entry {fmt_deg(np.rad2deg(q0), 2)} deg ({source})", title_justify="left")
        for col in ("method", "length [deg]", "closure [deg]", "max step [deg]", "FK error", "time [s]",
                    "status", "acceptable"):  # fmt: skip
            table.add_column(
                escape(col),
                justify="left" if col in ("method", "status") else "right",
                no_wrap=col in ("method", "acceptable"),
            )
        for r in rows:
            table.add_row(
                escape(r["label"]),
                f"{r['length_deg']:.3f}",
                f"{r['closure_deg']:.3g}",
                f"{r['max_joint_step_deg']:.3f}",
                f"{r['max_tracking_error']:.2g}",
                f"{r['time_s']:.2f}",
                escape(r["status"]),
                "-" if r["acceptable"] is None else ("yes" if r["acceptable"] else escape(r["acceptability"])),
            )
        console.print(table)
        if plot is not None:
            console.print(f"wrote {plot}")
    return 0 if all(r["status"] == STATUS_OK for r in rows) else 1
