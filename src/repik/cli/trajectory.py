"""``repik trajectory``: a closed loop timed for a controller (periodic, time-optimal or at a constant tool
speed) inside the whole motion (home -> entry, up to speed, N cycles, down to rest, home), with CSV, plot,
FollowJointTrajectory goal, rosbag2 and JSON."""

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
    joint_units,
    kv_table,
    print_json,
    q_row,
    q_to_cli,
)
from repik.cli._motion import Limits, Motion, MotionOutput, Timing
from repik.cli._robot import complete_cli_loop
from repik.cli.checks import Checks
from repik.cli.options import Algorithm, Entry, Problem, Tracking, command, named_errors
from repik.constraints.apply import resolve_constraints
from repik.errors import InvalidArgumentError
from repik.limits import check_gridpoints
from repik.robots.rates import known_rates, ready_configuration
from repik.robots.urdf import packaged_urdfs
from repik.status import Status
from repik.tracking.result import TrackResult
from repik.tracking.trackers import track_pinv
from repik.trajectory import resolve_limits
from repik.trajectory.dynamics import TorqueModel
from repik.trajectory.motion import TimedMotion, check_home, plan_motion

#: library arguments of the time parametrisation and the motion -> options of this command
OPTIONS = {
    "vmax": "--vmax",
    "amax": "--amax",
    "tool_speed": "--tool-speed",
    "max_tool_speed": "--max-tool-speed",
    "gridpoints": "--gridpoints",
    "rate": "--rate",
    "cycles": "--cycles",
    "home": "--home",
    "torque_limits": "--torque-limits",
}
#: a pseudo-inverse loop is timed when it closes to within this many radians (it usually drifts)
CLOSURE_TOL = 1e-6


def robot_name(problem: Problem) -> str | None:
    """The name of a robot loaded by name (``--robot NAME``, or ``--urdf NAME`` of a URDF shipped with repik)."""
    name = getattr(problem, "robot", None)
    if name:
        return str(name)
    if problem.urdf is None or Path(problem.urdf).exists() or Path(problem.urdf).parent != Path("."):
        return None
    stem = Path(problem.urdf).stem
    return stem if stem in packaged_urdfs() else None


def resolved_limits(robot: Any, problem: Problem, rates: Limits, timing: Timing) -> dict[str, Any]:
    """``vmax``, ``amax`` (the table's for a robot known by name without them), ``max_tool_speed`` and
    ``torque_limits`` for the library, checked against the robot before any work; ``table``: the table's source
    where its accelerations were taken (not for the library)."""
    limits = {**rates.limits(), "max_tool_speed": timing.max_tool_speed}
    entry = known_rates(robot_name(problem), getattr(robot, "joint_names", None))
    own = np.asarray(getattr(robot, "acceleration_limits", None) if hasattr(robot, "acceleration_limits") else [])
    table = None
    if limits["amax"] is None and entry is not None and not (own.size and np.all(np.isfinite(own))):
        limits["amax"], table = entry.acceleration_limits().tolist(), f"table: {entry.source}"
    torques = named_errors(lambda: TorqueModel(robot), OPTIONS) if rates.torque_limits else None
    named_errors(lambda: resolve_limits(robot, torques=torques, **limits), OPTIONS)
    return {**limits, "torque_limits": rates.torque_limits, "table": table}


def default_home(robot: Any, problem: Problem, checks: Checks) -> np.ndarray | None:
    """The home where ``--home`` is not given: a robot by name's ready configuration, else the SRDF's ready state
    (``--srdf``, or the named robot's), else the ready pose of the table of robots known by name; else none."""
    ready = getattr(robot, "ready", None)
    if ready is not None:
        return np.asarray(ready, dtype=np.float64)
    names = tuple(getattr(robot, "joint_names", None) or ())
    srdf = checks.srdf if checks.srdf is not None else getattr(robot, "srdf_path", None)
    return ready_configuration(names, srdf=srdf, name=robot_name(problem))


def print_motion_table(motion: TimedMotion, payload: dict[str, Any], robot: Any) -> None:
    traj, units = motion.cycle, payload["joint_units"]
    rows = [
        ("status", payload["status"] + (f" ({payload['reason']})" if payload["reason"] else "")),
        ("time law", traj.mode),
        ("cycle time [s]", f"{motion.cycle_time_s:.4f}"),
    ]
    if payload.get("time_optimal_cycle_time_s") is not None:
        optimum, cost = payload["time_optimal_cycle_time_s"], payload["smoothness_cost"]
        rows.append(("toppra's time-optimal cycle [s]", f"{optimum:.4f} (continuous accelerations: +{cost:.1%})"))
    if motion.kinematic_cycle_time_s is not None:
        rows.append(("cycle time without torque limits [s]", f"{motion.kinematic_cycle_time_s:.4f}"))
    if "stop_and_go_cycle_time_s" in payload:
        rows.append(("cycle time stopping at the seam [s]", f"{payload['stop_and_go_cycle_time_s']:.4f}"))
    rows += [
        ("motion [s]", f"{motion.duration:.4f}: " + ", ".join(f"{s.name} {s.duration:.3f}" for s in motion.segments)),
        ("home", "none (starts and ends at the entry)")
        if motion.home is None
        else q_row("home", q_to_cli(robot, motion.home), units),
        q_row("entry", payload["solve"]["q_init_deg"], units),
        ("loop length [deg]", f"{traj.length_deg:.3f}"),
        ("max task error (dense)", f"{traj.max_task_error:.3g}"),
        *clearance_rows(payload),
    ]
    if np.isfinite(motion.approach_clearance_m):
        rows.append(("approach clearance [m]", f"{motion.approach_clearance_m:.4f}"))
    for j, (name, unit) in enumerate(zip(motion.joint_names, units, strict=True)):
        per = "m" if unit == "m" else "rad"
        torque = (
            "" if not np.isfinite(motion.peak_torque_ratio[j]) else f", |tau|/effort {motion.peak_torque_ratio[j]:.3f}"
        )
        rows.append(
            (
                f"{name}: peak |qd|/vmax, |qdd|/amax",
                f"{motion.peak_velocity_ratio[j]:.3f} of {traj.vmax[j]:g} {per}/s, "
                + (
                    f"{motion.peak_acceleration_ratio[j]:.3f} of {traj.amax[j]:g} {per}/s²"
                    if np.isfinite(traj.amax[j])
                    else "no acceleration limit"
                )
                + torque,
            )
        )
    rows += [(f"wrote {k}", payload[k]) for k in ("csv", "plot", "ros2_goal", "bag") if k in payload]
    if payload.get("ros2_goal_fits_one_argument") is False:
        rows.append(("note", "the goal is over 128 KiB, too long for one shell argument: lower --rate or play the bag"))
    console.print(kv_table("repik trajectory", rows))


def _no_loop(result: SolveResult | TrackResult, solve_info: dict[str, Any], json_out: bool) -> int:
    """Say that no closed loop came to be timed; exit code 1."""
    status = str(result.status) if str(result.status) != Status.OK else str(Status.NOT_CLOSED)
    reason = str(result.reason) or f"the loop does not close (|q(1) - q(0)| = {result.closure_deg:.3g} deg)"
    payload = {
        "status": status, "reason": reason, "cycle_time_s": None, "length_deg": float(result.length_deg),
        "solve": solve_info,
    }  # fmt: skip
    if json_out:
        print_json(payload)
    else:
        console.print(kv_table("repik trajectory", [("status", f"{status} ({reason})")]))
    return 1


def _solve_info(robot: Any, result: SolveResult | TrackResult, method: str, family: str, points: int) -> dict[str, Any]:
    return {
        "method": method,
        "family": family if method == "augmented" else None,
        "status": str(result.status),
        "reason": str(result.reason),
        "q_init_deg": q_to_cli(robot, result.path[0]),
        "closure_deg": float(result.closure_deg) if np.isfinite(result.closure_deg) else None,
        "points": points,
    }


@command("trajectory")
def trajectory_cmd(
    problem: Problem, entry: Entry, tracking: Tracking, algo: Algorithm, checks: Checks, rates: Limits,
    timing: Timing, motion_opts: Motion, out: MotionOutput,
    method: Annotated[str, typer.Option("--method", help="augmented (section 4) or pinv (eq. 4).")] = "augmented",
) -> int:  # fmt: skip
    """Time a repeatable loop for a controller (periodic, time-optimal under the joint limits, or at a constant
    tool speed) inside the whole motion from home and back; CSV, plot, ROS 2 goal, rosbag2 and JSON."""
    if method not in ("augmented", "pinv"):
        raise InvalidArgumentError("--method", f"expected augmented or pinv, got {method!r}")
    tracker, algorithm = tracking.tracker(), algo.algorithm()
    timing.check()
    motion_opts.check()
    out.check()
    robot, loop = problem.build()
    constraints = checks.build(robot)
    limits = resolved_limits(robot, problem, rates, timing)
    check_gridpoints("--gridpoints", timing.gridpoints, gridpoints=timing.gridpoints, n=robot.n)
    table = limits.pop("table")
    home = motion_opts.home_rad(robot, default_home(robot, problem, checks))
    q0 = entry.build(robot)
    loop = complete_cli_loop(robot, loop, q0, "--q-init")
    named_errors(lambda: check_home(robot, home, resolve_constraints(robot, constraints)), OPTIONS)
    if method == "pinv":
        result: SolveResult | TrackResult = track_pinv(robot, loop, q0, options=tracker, constraints=constraints)
    else:
        result = solve(
            robot, loop, q0, family=algo.family, tracker=tracker, algorithm=algorithm, constraints=constraints
        )
    solve_info = _solve_info(robot, result, method, algo.family, tracker.points)
    if str(result.status) != Status.OK or not result.closure_deg <= np.rad2deg(CLOSURE_TOL):
        return _no_loop(result, solve_info, out.json_out)
    motion = named_errors(
        lambda: plan_motion(
            robot, result, loop=loop, cycles=motion_opts.cycles, home=home, constraints=constraints,
            tool_speed=timing.tool_speed, gridpoints=timing.gridpoints, closure_tol=CLOSURE_TOL, **limits,
        ),
        OPTIONS,
    )  # fmt: skip
    track = result.track if isinstance(result, SolveResult) else result
    payload = {**motion.cycle.to_dict(), **clearance_payload(track), "motion": motion.to_dict()}
    payload.update(joint_units=joint_units(robot), solve=solve_info)
    payload.update(status=str(motion.status), reason=motion.reason)
    if table is not None:  # the accelerations came from the table of robots known by name
        payload["acceleration_limit_source"] = table
    if motion.ok:
        out.write(motion, payload, units=payload["joint_units"])
    if out.json_out:
        print_json(payload)
    elif motion.ok:
        print_motion_table(motion, payload, robot)
    else:
        console.print(kv_table("repik trajectory", [("status", f"{motion.status} ({motion.reason})")]))
    return 0 if motion.ok else 1
