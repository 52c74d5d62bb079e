"""``repik optimal`` (the shortest closed loop) and ``repik compare`` (every method side by side)."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer
from rich.markup import escape
from rich.table import Table

from repik._atomic import atomic_write
from repik.cli._common import (
    clearance_payload,
    clearance_rows,
    console,
    fmt_q,
    joint_units,
    kv_table,
    parse_floats,
    parse_names,
    print_json,
    q_from_cli,
    q_row,
    q_to_cli,
    units_text,
)
from repik.cli._robot import complete_cli_loop
from repik.cli.checks import Checks
from repik.cli.options import Output, Problem, Tracking, Views, check_output_path, command, named_errors
from repik.compare import DEFAULT_SEARCH_ENTRIES, Comparison, compare
from repik.constraints import check_all
from repik.constraints.apply import resolve_constraints
from repik.errors import InvalidArgumentError
from repik.families import FAMILIES
from repik.optimal import OptimalResult, StartRecord, optimal_loop
from repik.task import prepare_loop
from repik.tracking.drift import DEFAULT_GAIN
from repik.tracking.trackers import track_pinv

SeedOpt = Annotated[int, typer.Option("--seed", help="Seed of the random entries of the start search.")]
SearchEntriesOpt = Annotated[
    int, typer.Option("--search-entries", help="Random entries for the free-entry optimum (and default entry).")
]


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


def optimal_payload(res: OptimalResult, robot: Any) -> dict[str, Any]:
    """The JSON contract of ``repik optimal`` (degrees; a prismatic joint's value in metres, ``joint_units``)."""
    return {
        "status": res.status,
        "reason": res.reason,
        "method": "optimal",
        "fix_entry": res.fix_entry,
        "length_deg": res.length_deg,
        "length_rad": res.length,
        "closure_deg": res.closure_deg,
        "q_init_deg": q_to_cli(robot, res.q_init),
        "q_end_deg": q_to_cli(robot, res.q_end),
        "joint_units": joint_units(robot),
        "max_tracking_error": res.max_tracking_error,
        "max_joint_step_deg": res.max_joint_step_deg,
        "optimality": res.optimality,
        "optimality_max": res.optimality_max,
        "min_hessian_eigenvalue": res.min_hessian_eigenvalue,
        "min_singular_value": res.min_singular_value,
        "within_joint_limits": res.within_joint_limits,
        **clearance_payload(res),
        "unchecked": res.unchecked,
        "iterations": res.iterations,
        "time_s": res.time,
        "points": int(res.path.shape[0] - 1),
        "start": None if res.start is None else _start_payload(res.start),
        "starts": [_start_payload(r) for r in res.starts],
    }


def _write_path_csv(path_csv: Path, robot: Any, path: np.ndarray, s: np.ndarray) -> None:
    try:
        with atomic_write(path_csv, newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["s"] + [f"q{i + 1}_{unit}" for i, unit in enumerate(joint_units(robot))])
            for sk, q in zip(s, q_to_cli(robot, path), strict=True):
                w.writerow([f"{sk:.10g}"] + [f"{v:.12g}" for v in q])
    except OSError as exc:
        raise InvalidArgumentError("--path-csv", f"cannot write {path_csv}: {exc.strerror}") from None


def print_optimal_table(res: OptimalResult, payload: dict[str, Any]) -> None:
    rows = [
        ("status", payload["status"] + f" ({payload['reason']})"),
        q_row("q_init", payload["q_init_deg"], payload["joint_units"]),
        ("loop length [deg]", f"{res.length_deg:.4f}"),
        ("closure [deg]", f"{res.closure_deg:.3g}"),
        ("max tracking error", f"{res.max_tracking_error:.3g}"),
        ("largest joint step [deg]", f"{res.max_joint_step_deg:.3f}"),
        ("optimality (projected gradient)", f"{res.optimality:.3g}"),
        ("smallest Hessian eigenvalue", f"{res.min_hessian_eigenvalue:.3g}"),
        ("Newton iterations", str(res.iterations)),
        ("acceptable (limits, collisions)", str(payload["acceptable"]) + f" {payload['acceptability']}".rstrip()),
        *clearance_rows(payload),
        ("start", "-" if res.start is None else f"{res.start.label}: {res.start.initial_length_deg:.3f} deg"),
        ("time [s]", f"{res.time:.2f}"),
    ]
    console.print(kv_table("repik optimal", rows))


def acceptability(robot: Any, path: np.ndarray, constraints: Any = None) -> tuple[bool | None, str]:
    if not np.all(np.isfinite(path)):
        return None, "no loop"
    v = check_all(resolve_constraints(robot, constraints), path)
    return bool(v.status == "ok"), str(v.reason or ("" if v.checked else v.note))


@command("optimal")
def optimal_cmd(
    problem: Problem,
    tracking: Tracking,
    checks: Checks,
    out: Output,
    views: Views,
    q_init: Annotated[
        list[str] | None,
        typer.Option(
            "--q-init", help="Entry configuration (deg; m for a prismatic joint) to start from; repeatable."
        ),
    ] = None,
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
    path_csv: Annotated[
        Path | None, typer.Option("--path-csv", help="Write the loop (s, q in deg; m for prismatic) as CSV.")
    ] = None,
) -> int:
    """The shortest closed Q-loop tracing the X-loop (a local optimum from several starts; angles in degrees)."""
    tracker = tracking.tracker()
    out.check()
    views.check(tracker.points)
    if path_csv is not None:
        check_output_path(path_csv, "--path-csv", suffixes=(".csv",))
    robot, loop = problem.build()
    constraints = checks.build(robot)
    entries = [q_from_cli(q, "--q-init", robot) for q in q_init] if q_init else None
    loop = complete_cli_loop(robot, loop, entries[0] if entries else None, "--q-init")
    x = named_errors(lambda: prepare_loop(robot, loop, tracker.points), {"loop": problem.loop_option})
    res = optimal_loop(
        robot, x, points=tracker.points, starts=entries, fix_entry=fix_entry, search_entries=search_entries,
        max_starts=starts, seed=seed, gtol=gtol, max_iterations=max_iterations, constraints=constraints,
    )  # fmt: skip
    payload = optimal_payload(res, robot)
    payload["acceptable"], payload["acceptability"] = acceptability(robot, res.path, constraints)
    if path_csv is not None and res.start is not None:
        _write_path_csv(path_csv, robot, res.path, res.s)
        payload["path_csv"] = str(path_csv)
    if out.plot is not None and res.start is not None:
        from repik.plotting import save_stroboscopic

        save_stroboscopic(
            out.plot, robot, [res.path], x_loop=x, titles=[f"optimal closed loop: {res.length_deg:.2f} deg"]
        )
        payload["plot"] = str(out.plot)
    if res.start is not None:
        label = f"optimal closed loop: {res.length_deg:.2f} deg"
        views.write(robot, x, [(label, res.path, None)], title="repik optimal", payload=payload)
    print_json(payload) if out.json_out else print_optimal_table(res, payload)
    return 0 if res.ok else 1


def print_comparison_table(result: Comparison, payload: dict[str, Any]) -> None:
    source = result.q_init_source
    entry = fmt_q(payload["inputs"]["q_init_deg"], payload["joint_units"], 2)
    table = Table(
        title=f"repik compare: entry {entry} {units_text(payload['joint_units'])} ({source})", title_justify="left"
    )
    rows = payload["methods"]
    for col in (
        "method",
        "length [deg]",
        "closure [deg]",
        "max step [deg]",
        "FK error",
        "time [s]",
        "status",
        "acceptable",
    ):
        table.add_column(
            escape(col),
            justify="left" if col in ("method", "status") else "right",
            no_wrap=col in ("method", "acceptable"),
        )
    for r in rows:
        table.add_row(
            escape(r["label"]), f"{r['length_deg']:.3f}", f"{r['closure_deg']:.3g}", f"{r['max_joint_step_deg']:.3f}",
            f"{r['max_tracking_error']:.2g}", f"{r['time_s']:.2f}", escape(r["status"]),
            "-" if r["acceptable"] is None else ("yes" if r["acceptable"] else escape(r["acceptability"])),
        )  # fmt: skip
    console.print(table)


def _write_views(views: Views, robot: Any, loop: Any, tracker: Any, result: Comparison, payload: dict) -> None:
    """The shortest closed augmented loop beside the pseudo-inverse loop, tracked again pass after pass."""
    x = prepare_loop(robot, loop, tracker.points)
    closed = [r for r in result.rows if r.method == "augmented" and r.status == "ok"]
    shows = []
    if closed:
        best = min(closed, key=lambda r: r.length)
        shows.append((f"{best.label}: closes ({np.rad2deg(best.closure_max):.1g} deg)", best.path, None))
    pinv = next(r for r in result.rows if r.method == "pinv")
    drift = "drifts" if pinv.status == "ok" else str(pinv.status)
    shows.append((f"{pinv.label}: {drift}", pinv.path, lambda q: track_pinv(robot, x, q, options=tracker)))
    views.write(robot, x, shows, title="repik compare", payload=payload)


@command("compare")
def compare_cmd(
    problem: Problem,
    tracking: Tracking,
    checks: Checks,
    views: Views,
    q_init: Annotated[
        str | None,
        typer.Option("--q-init", help="Entry configuration (deg; m for prismatic); default: from a start search."),
    ] = None,
    gain: Annotated[
        str, typer.Option("--gain", help="Drift-compensation gain(s) k per traversal, comma-separated.")
    ] = f"{DEFAULT_GAIN:g}",
    families: Annotated[str, typer.Option("--families", help="Augmenting families, comma-separated.")] = ",".join(
        FAMILIES
    ),
    search_entries: SearchEntriesOpt = DEFAULT_SEARCH_ENTRIES,
    seed: SeedOpt = 0,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
    plot: Annotated[
        Path | None, typer.Option("--plot", help="Write the joint trajectories of all methods (PNG).")
    ] = None,
) -> int:
    """One X-loop, one entry: pseudo-inverse (eq. 4), drift compensation, augmented with each family (section 4)
    and the optimal closed loops (through the entry and free), side by side. Times are wall-clock seconds. Each
    tracker also runs --cycles passes of the loop: its drift from the entry after them is in the JSON."""
    tracker = tracking.tracker()
    if plot is not None:
        check_output_path(plot, "--plot", suffixes=(".png",))
    views.check(tracker.points)
    gains = parse_floats(gain, "--gain")
    fams = parse_names(families, "--families")
    robot, loop = problem.build()
    constraints = checks.build(robot)
    q0 = None if q_init is None else q_from_cli(q_init, "--q-init", robot)
    loop = complete_cli_loop(robot, loop, q0, "--q-init")
    result = compare(robot, loop, q0, points=tracker.points, gains=gains or [], families=fams,
                     search_entries=search_entries, seed=seed, constraints=constraints,
                     cycles=views.cycles)  # fmt: skip
    payload = {**result.as_dict(lambda q: q_to_cli(robot, q)), "joint_units": joint_units(robot)}
    payload["inputs"] = {**problem.inputs(), **payload["inputs"]}
    if plot is not None:
        from repik.plotting import plot_joints

        units = payload["joint_units"]
        entry = f"{fmt_q(payload['inputs']['q_init_deg'], units, 1)} {units_text(units)}"
        plot_joints(plot, result.paths, title=f"joint trajectories, entry {entry}", units=payload["joint_units"])
        payload["plot"] = str(plot)
    if views.wanted:
        _write_views(views, robot, loop, tracker, result, payload)
    if json_out:
        print_json(payload)
    else:
        print_comparison_table(result, payload)
        if plot is not None:
            console.print(f"wrote {plot}")
    return 0 if result.ok else 1
