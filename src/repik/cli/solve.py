"""``repik solve`` and ``repik demo``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer

from repik.algorithm import SolveResult, solve
from repik.cli._common import (
    clearance_payload,
    clearance_rows,
    console,
    fmt_deg,
    joint_units,
    kv_table,
    print_json,
    q_row,
    q_to_cli,
)
from repik.cli._robot import complete_cli_loop
from repik.cli.checks import Checks
from repik.cli.options import Algorithm, Entry, Output, Problem, Tracking, Views, check_output_path, command
from repik.errors import InvalidArgumentError
from repik.tracking.result import TrackResult
from repik.tracking.trackers import track_augmented, track_pinv

EQ42_TEXT = "k3 = 0.49 q1 - 0.76 q2 + 0.16 q3 + 0.39 q4; k4 = 0.046 q1 + 0.26 q2 - 0.65 q3 + 0.71 q4"
MethodOpt = Annotated[str, typer.Option("--method", help="augmented (section 4) or pinv (eq. 4).")]


def result_payload(
    result: SolveResult | TrackResult, *, method: str, m: int, robot: Any, q_init: np.ndarray | None = None
) -> dict[str, Any]:
    """The JSON contract of ``repik solve`` (degrees; a prismatic joint's value in metres, as ``joint_units``
    says); ``q_init`` (radians) is the entry given, reported when the path has none (a run that fails at
    s = 0)."""
    if isinstance(result, SolveResult):
        tr = result.track
        aug = result.augmentation
        payload: dict[str, Any] = {
            "status": result.status,
            "reason": result.reason,
            "method": method,
            "family": result.family,
            "iterations": result.iterations,
            "stop_reason": result.stop_reason,
            "coefficients": aug.coefficients,
            "feature_names": aug.family.feature_names(int(np.asarray(result.q_init).shape[-1])),
            "functions": aug.describe(m=m, digits=3) if np.all(np.isfinite(aug.coefficients)) else [],
            "history": [
                {"iteration": h.iteration, "length_deg": h.length_deg, "criterion": h.criterion, "status": h.status}
                for h in result.history
            ],
        }
    else:
        tr = result
        payload = {
            "status": tr.status,
            "reason": tr.reason,
            "method": method,
            "family": None,
            "iterations": 1,
            "stop_reason": None,
            "coefficients": [],
            "functions": [],
            "history": [],
        }
    payload.update(
        {
            "length_deg": tr.length_deg,
            "length_rad": tr.length,
            "closure_deg": tr.closure_deg,
            # the entry the run started from: a run that fails at s = 0 has no path, but its entry is known
            "q_init_deg": q_to_cli(robot, _entry(result, q_init)),
            "q_end_deg": q_to_cli(robot, tr.q_end),
            "joint_units": joint_units(robot),
            "max_tracking_error": tr.max_tracking_error,
            "min_manipulability": tr.min_manipulability,
            "min_singular_value": tr.min_singular_value,
            **clearance_payload(tr),
            "unchecked": tr.unchecked,
            "points": int(tr.path.shape[-2] - 1),
        }
    )
    return payload


def _entry(result: SolveResult | TrackResult, given: np.ndarray | None) -> np.ndarray:
    q = np.asarray(result.q_init, dtype=float)
    return q if np.all(np.isfinite(q)) or given is None else np.asarray(given, dtype=float)


def print_solve_table(payload: dict[str, Any], title: str) -> None:
    rows = [
        ("status", payload["status"] + (f" ({payload['reason']})" if payload["reason"] else "")),
        ("method", payload["method"] + (f", family {payload['family']}" if payload["family"] else "")),
        q_row("q_init", payload["q_init_deg"], payload["joint_units"]),
        q_row("q_end", payload["q_end_deg"], payload["joint_units"]),
        ("loop length [deg]", f"{payload['length_deg']:.3f}"),
        ("closure [deg]", f"{payload['closure_deg']:.3g}"),
        ("max tracking error", f"{payload['max_tracking_error']:.3g}"),
        ("min manipulability", f"{payload['min_manipulability']:.4f}"),
        (
            "iterations",
            str(payload["iterations"]) + (f" (stop: {payload['stop_reason']})" if payload["stop_reason"] else ""),
        ),
    ]
    for key, label in (("max_position_error_m", "max position error [m]"),
                       ("max_orientation_error_deg", "max orientation error [deg]"),
                       ("max_tool_axis_error_deg", "max tool-axis error [deg]")):  # fmt: skip
        if key in payload:
            rows.append((label, f"{payload[key]:.3g}"))
    rows += clearance_rows(payload)
    if payload.get("unchecked"):
        rows.append(("not checked", payload["unchecked"]))
    if payload.get("note"):
        rows.append(("note", payload["note"]))
    rows += [("augmenting function", f) for f in payload["functions"]]
    console.print(kv_table(title, rows))


def _task_fields(robot: Any, loop: Any, points: int, path: np.ndarray) -> dict[str, Any]:
    """The task and its errors along the loop in report units (degrees for directions)."""
    from repik.task import path_task_errors, prepare_loop

    task = getattr(robot, "task", None)
    if task is None:
        return {}
    out = {"task": task.to_dict(), **path_task_errors(robot, prepare_loop(robot, loop, points), path)}
    note = getattr(robot, "redundancy_note", "")
    if note:
        out["note"] = note
    return out


def check_planar_plot(robot: Any, out: Output) -> None:
    if out.plot is not None and not hasattr(robot, "joint_positions"):
        raise InvalidArgumentError(
            "--plot", "stroboscopic views need a planar chain (--arm, or a planar URDF, --axes xy)"
        )


@command("solve")
def solve_cmd(
    problem: Problem,
    entry: Entry,
    tracking: Tracking,
    algo: Algorithm,
    checks: Checks,
    out: Output,
    views: Views,
    method: MethodOpt = "augmented",
) -> int:
    """Track one X-loop from one entry configuration (angles in degrees, prismatic joints in metres)."""
    if method not in ("augmented", "pinv"):
        raise InvalidArgumentError("--method", f"expected augmented or pinv, got {method!r}")
    tracker, algorithm = tracking.tracker(), algo.algorithm()
    out.check()
    views.check(tracker.points)
    robot, loop = problem.build()
    check_planar_plot(robot, out)
    constraints = checks.build(robot)
    q0 = entry.build(robot)
    loop = complete_cli_loop(robot, loop, q0, "--q-init")
    if method == "pinv":
        result: SolveResult | TrackResult = track_pinv(robot, loop, q0, options=tracker, constraints=constraints)
    else:
        result = solve(
            robot, loop, q0, family=algo.family, tracker=tracker, algorithm=algorithm, constraints=constraints
        )
    payload = result_payload(result, method=method, m=robot.m, robot=robot, q_init=q0)
    payload.update(_task_fields(robot, loop, tracker.points, result.path))
    if out.plot is not None:
        from repik.plotting import save_stroboscopic
        from repik.task import prepare_loop

        title = f"{method} loop: {payload['length_deg']:.1f} deg"
        save_stroboscopic(
            out.plot, robot, [result.path], x_loop=prepare_loop(robot, loop, tracker.points), titles=[title]
        )
        payload["plot"] = str(out.plot)
    if views.wanted:
        from repik.task import prepare_loop

        if isinstance(result, SolveResult):
            aug = result.augmentation
            rerun = None if result.ok else (lambda q: track_augmented(robot, loop, q, aug, options=tracker))
        else:
            rerun = lambda q: track_pinv(robot, loop, q, options=tracker)  # noqa: E731
        label = f"{method}: {payload['length_deg']:.1f} deg, closure {payload['closure_deg']:.2g} deg"
        x = prepare_loop(robot, loop, tracker.points)
        views.write(robot, x, [(label, result.path, rerun)], title="repik solve", payload=payload)
    if out.json_out:
        print_json(payload)
    else:
        print_solve_table(payload, "repik solve")
    return 0 if payload["status"] == "ok" else 1


@command("demo")
def demo_cmd(
    plot: Annotated[Path, typer.Option("--plot", help="Where to write the stroboscopic PNG.")] = Path("demo.png"),
) -> int:
    """The paper's second simulation: 4 links, circle (2.5, 0.5), R = 1.25, shortest entry configuration."""
    from repik.paper.demo import second_simulation
    from repik.plotting import save_stroboscopic

    check_output_path(plot, "--plot", suffixes=(".png",))
    sim = second_simulation()
    res, pinv = sim.augmented, sim.pinv
    rows = [
        ("entry q_init [deg] (projected onto x(0))", fmt_deg(np.rad2deg(res.q_init))),
        ("status", res.status),
        ("augmented loop length [deg]  (paper: 242.3)", f"{res.length_deg:.2f}"),
        ("augmented closure |q(1) - q(0)| [deg]", f"{res.closure_deg:.2e}"),
        ("iterations of section 4", f"{res.iterations} ({', '.join(f'{h.length_deg:.2f}' for h in res.history)})"),
        ("pseudo-inverse loop length [deg]", f"{pinv.length_deg:.2f}"),
        ("pseudo-inverse drift after one cycle [deg]", f"{pinv.closure_deg:.2f}"),
        *((f"fitted k{i + 3}(q)", s) for i, s in enumerate(res.augmentation.describe(m=2))),
        *((f"k{i + 3} rotated to eq. (42) (Theorem 1)", s) for i, s in enumerate(sim.rotated.describe(m=2))),
        (
            "eq. (42) of the paper",
            "k3 = 0.49 q1 - 0.76 q2 + 0.16 q3 + 0.39 q4; k4 = 0.046 q1 + 0.26 q2 - 0.65 q3 + 0.71 q4",
        ),
        ("gradient norms ||dk/dq||  (paper: 0.995, 0.996)", ", ".join(f"{v:.3f}" for v in sim.gradient_norms)),
    ]
    console.print(kv_table("repik demo: 4-link pendulum, circle (2.5, 0.5), R = 1.25", rows))
    titles = [
        f"augmented (linear): {res.length_deg:.1f} deg, closed",
        f"pseudo-inverse: {pinv.length_deg:.1f} deg, drift {pinv.closure_deg:.2f} deg",
    ]
    save_stroboscopic(plot, sim.arm, [res.path, pinv.path], x_loop=sim.x_loop(), titles=titles)
    console.print(f"wrote {plot}")
    return 0
