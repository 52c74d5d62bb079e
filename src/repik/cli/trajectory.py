"""``repik trajectory``: a closed loop timed for a controller (periodic, time-optimal or at a constant tool
speed), with CSV, plot and JSON."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer

from repik.algorithm import SolveResult, solve
from repik.cli._common import (
    clearance_payload,
    clearance_rows,
    console,
    joint_units,
    kv_table,
    parse_floats,
    print_json,
    q_row,
    q_to_cli,
)
from repik.cli._robot import complete_cli_loop
from repik.cli.checks import Checks
from repik.cli.options import Algorithm, Entry, Problem, Tracking, check_output_path, command, named_errors
from repik.errors import InvalidArgumentError
from repik.limits import check_gridpoints
from repik.status import Status
from repik.tracking.result import TrackResult
from repik.tracking.trackers import track_pinv
from repik.trajectory import Trajectory, plot_trajectory, resolve_limits, time_parametrize

#: library arguments of the time parametrisation -> options of this command
OPTIONS = {
    "vmax": "--vmax",
    "amax": "--amax",
    "tool_speed": "--tool-speed",
    "max_tool_speed": "--max-tool-speed",
    "gridpoints": "--gridpoints",
    "sample_rate": "--rate",
}
#: a pseudo-inverse loop is timed when it closes to within this many radians (it usually drifts)
CLOSURE_TOL = 1e-6


@dataclass
class Limits:
    """Joint rate limits overriding the robot's (URDF) ones; 1 rad/s and 1 rad/s² where neither gives one."""

    vmax: Annotated[
        str | None,
        typer.Option("--vmax", help="Joint velocity limits, rad/s (m/s prismatic): one value or one per joint."),
    ] = None
    amax: Annotated[
        str | None,
        typer.Option("--amax", help="Joint acceleration limits, rad/s² (m/s² prismatic): one value or one per joint."),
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
class Timing:
    """The time law."""

    tool_speed: Annotated[
        float | None,
        typer.Option("--tool-speed", help="Constant tool speed V (m/s; planar arms: link lengths/s) instead."),
    ] = None
    max_tool_speed: Annotated[
        float | None, typer.Option("--max-tool-speed", help="Upper bound on the tool speed (time-optimal law).")
    ] = None
    gridpoints: Annotated[int, typer.Option("--gridpoints", help="toppra's equal steps in s.")] = 1000
    rate: Annotated[float, typer.Option("--rate", help="Samples per second of the output (at least).")] = 1000.0

    def check(self) -> None:
        if self.tool_speed is not None and self.max_tool_speed is not None:
            raise InvalidArgumentError("--max-tool-speed", "give either --tool-speed (constant) or --max-tool-speed")
        for value, option in ((self.tool_speed, "--tool-speed"), (self.max_tool_speed, "--max-tool-speed")):
            if value is not None and not (np.isfinite(value) and value > 0):
                raise InvalidArgumentError(option, f"must be a positive speed, got {value}")
        if self.gridpoints < 8:
            raise InvalidArgumentError("--gridpoints", f"must be at least 8, got {self.gridpoints}")
        if not (np.isfinite(self.rate) and self.rate > 0):
            raise InvalidArgumentError("--rate", f"must be a positive number of samples per second, got {self.rate}")


@dataclass
class TrajectoryOutput:
    """What ``repik trajectory`` prints and writes."""

    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False
    csv: Annotated[
        Path | None,
        typer.Option("--csv", help="Write one cycle: t, q1..qn, qd1..qdn, qdd1..qddn (s, rad; m for prismatic)."),
    ] = None
    plot: Annotated[
        Path | None, typer.Option("--plot", help="Write a PNG of q, qd, qdd against t with the limits.")
    ] = None

    def check(self) -> None:
        if self.csv is not None:
            check_output_path(self.csv, "--csv", suffixes=(".csv",))
        if self.plot is not None:
            check_output_path(self.plot, "--plot", suffixes=(".png",))


def failed_payload(result: SolveResult | TrackResult, status: str, reason: str) -> dict[str, Any]:
    """The JSON of a loop that could not be timed (the run failed before the time parametrisation)."""
    return {"status": status, "reason": reason, "cycle_time_s": None, "length_deg": float(result.length_deg)}


def print_trajectory_table(traj: Trajectory, payload: dict[str, Any]) -> None:
    rows = [
        ("status", payload["status"] + (f" ({payload['reason']})" if payload["reason"] else "")),
        ("time law", traj.mode),
        ("cycle time [s]", f"{traj.cycle_time_s:.4f}"),
    ]
    if "stop_and_go_cycle_time_s" in payload:
        rows.append(("cycle time stopping at the seam [s]", f"{payload['stop_and_go_cycle_time_s']:.4f}"))
    rows += [
        ("loop length [deg]", f"{traj.length_deg:.3f}"),
        q_row("q_init", payload["solve"]["q_init_deg"], payload["joint_units"]),
        ("max task error (dense)", f"{traj.max_task_error:.3g}"),
        ("tool speed min / max", f"{traj.tool_speed_range[0]:.4g} / {traj.tool_speed_range[1]:.4g}"),
        ("samples", f"{len(traj.t)} (every {traj.cycle_time_s / len(traj.t) * 1e3:.4f} ms)"),
        *clearance_rows(payload),
    ]
    for j, (name, unit) in enumerate(zip(traj.joint_names, payload["joint_units"], strict=True)):
        per = "m" if unit == "m" else "rad"
        rows.append(
            (
                f"{name}: peak |qd|/vmax, |qdd|/amax",
                f"{traj.peak_velocity_ratio[j]:.3f} of {traj.vmax[j]:g} {per}/s, "
                f"{traj.peak_acceleration_ratio[j]:.3f} of {traj.amax[j]:g} {per}/s²",
            )
        )
    rows += [(f"wrote {k}", payload[k]) for k in ("csv", "plot") if k in payload]
    console.print(kv_table("repik trajectory", rows))


def _no_loop(result: SolveResult | TrackResult, solve_info: dict[str, Any], json_out: bool) -> int:
    """Say that no closed loop came to be timed; exit code 1."""
    status = str(result.status) if str(result.status) != Status.OK else str(Status.NOT_CLOSED)
    reason = str(result.reason) or f"the loop does not close (|q(1) - q(0)| = {result.closure_deg:.3g} deg)"
    payload = {**failed_payload(result, status, reason), "solve": solve_info}
    if json_out:
        print_json(payload)
    else:
        console.print(kv_table("repik trajectory", [("status", f"{status} ({reason})")]))
    return 1


def _track(
    method: str, robot: Any, loop: Any, q0: Any, family: str, tracker: Any, algorithm: Any, constraints: Any
) -> SolveResult | TrackResult:
    """The loop to time: the pseudo-inverse one (``pinv``) or the augmented one of section 4, checked by the
    constraints (limits, collisions)."""
    if method == "pinv":
        return track_pinv(robot, loop, q0, options=tracker, constraints=constraints)
    return solve(robot, loop, q0, family=family, tracker=tracker, algorithm=algorithm, constraints=constraints)


@command("trajectory")
def trajectory_cmd(
    problem: Problem,
    entry: Entry,
    tracking: Tracking,
    algo: Algorithm,
    rates: Limits,
    timing: Timing,
    checks: Checks,
    out: TrajectoryOutput,
    method: Annotated[str, typer.Option("--method", help="augmented (section 4) or pinv (eq. 4).")] = "augmented",
) -> int:
    """Time one repeatable loop for a controller: periodic, time-optimal under the joint limits (or at a
    constant tool speed), with no stop at the seam; CSV, plot and JSON."""
    if method not in ("augmented", "pinv"):
        raise InvalidArgumentError("--method", f"expected augmented or pinv, got {method!r}")
    tracker, algorithm = tracking.tracker(), algo.algorithm()
    limits = {**rates.limits(), "max_tool_speed": timing.max_tool_speed}
    timing.check()
    out.check()
    robot, loop = problem.build()
    named_errors(lambda: resolve_limits(robot, **limits), OPTIONS)  # limits checked against n before work
    check_gridpoints("--gridpoints", timing.gridpoints, gridpoints=timing.gridpoints, n=robot.n)
    constraints = checks.build(robot)
    q0 = entry.build(robot)
    loop = complete_cli_loop(robot, loop, q0, "--q-init")
    result = _track(method, robot, loop, q0, algo.family, tracker, algorithm, constraints)
    solve_info = {
        "method": method,
        "family": algo.family if method == "augmented" else None,
        "status": str(result.status),
        "reason": str(result.reason),
        "q_init_deg": q_to_cli(robot, result.path[0]),
        "closure_deg": float(result.closure_deg) if np.isfinite(result.closure_deg) else None,
        "points": tracker.points,
    }
    if str(result.status) != Status.OK or not result.closure_deg <= np.rad2deg(CLOSURE_TOL):
        return _no_loop(result, solve_info, out.json_out)
    traj = named_errors(
        lambda: time_parametrize(
            robot, result, loop=loop, tool_speed=timing.tool_speed, gridpoints=timing.gridpoints,
            sample_rate=timing.rate, closure_tol=CLOSURE_TOL, **limits,
        ),
        OPTIONS,
    )  # fmt: skip
    track = result.track if isinstance(result, SolveResult) else result
    payload = {**traj.to_dict(), **clearance_payload(track), "joint_units": joint_units(robot), "solve": solve_info}
    if traj.ok and out.csv is not None:
        traj.write_csv(out.csv)
        payload["csv"] = str(out.csv)
    if traj.ok and out.plot is not None:
        plot_trajectory(traj, out.plot, units=payload["joint_units"])
        payload["plot"] = str(out.plot)
    if out.json_out:
        print_json(payload)
    elif traj.ok:
        print_trajectory_table(traj, payload)
    else:
        console.print(kv_table("repik trajectory", [("status", f"{traj.status} ({traj.reason})")]))
    return 0 if traj.ok else 1
