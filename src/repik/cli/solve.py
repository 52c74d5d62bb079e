"""``repik solve`` and ``repik demo``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer

from repik.algorithm import SolveResult, solve
from repik.cli import app
from repik.cli._common import console, fmt_deg, kv_table, print_json, q_from_deg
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
from repik.errors import InvalidArgumentError
from repik.families import FAMILIES
from repik.loops import Circle, sample_loop
from repik.nullspace import procrustes
from repik.robots.planar import PlanarArm
from repik.tracking.result import TrackResult
from repik.tracking.trackers import track_pinv

ArmOpt = Annotated[str | None, typer.Option("--arm", help="Link lengths of a planar arm, e.g. 1,1,1,1.")]
CircleOpt = Annotated[str | None, typer.Option("--circle", help="Circle CX,CY,R (eq. 41).")]
CsvOpt = Annotated[
    str | None,
    typer.Option(
        "--loop-csv", help="Closed loop: rows x,y[,orientation_deg]; URDF xyz: x,y,z[,roll_deg,pitch_deg,yaw_deg]."
    ),
]
QOpt = Annotated[str | None, typer.Option("--q-init", help="Entry configuration in degrees, comma-separated.")]
TaskOpt = Annotated[
    str, typer.Option("--task", help="position or pose (planar: m = 2 or 3; URDF: m = 3 or 6 before --axes).")
]
OrientOpt = Annotated[float | None, typer.Option("--orientation", help="Constant tip orientation (deg), pose task.")]


def result_payload(result: SolveResult | TrackResult, *, method: str, m: int) -> dict[str, Any]:
    """The JSON contract of ``repik solve`` (degrees)."""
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
            "q_init_deg": np.rad2deg(tr.q_init),
            "q_end_deg": np.rad2deg(tr.q_end),
            "max_tracking_error": tr.max_tracking_error,
            "min_manipulability": tr.min_manipulability,
            "min_singular_value": tr.min_singular_value,
            "points": int(tr.path.shape[-2] - 1),
        }
    )
    return payload


def _print_table(payload: dict[str, Any], title: str) -> None:
    rows = [
        ("status", payload["status"] + (f" ({payload['reason']})" if payload["reason"] else "")),
        ("method", payload["method"] + (f", family {payload['family']}" if payload["family"] else "")),
        ("q_init [deg]", fmt_deg(payload["q_init_deg"])),
        ("q_end [deg]", fmt_deg(payload["q_end_deg"])),
        ("loop length [deg]", f"{payload['length_deg']:.3f}"),
        ("closure [deg]", f"{payload['closure_deg']:.3g}"),
        ("max tracking error", f"{payload['max_tracking_error']:.3g}"),
        ("min manipulability", f"{payload['min_manipulability']:.4f}"),
        (
            "iterations",
            str(payload["iterations"]) + (f" (stop: {payload['stop_reason']})" if payload["stop_reason"] else ""),
        ),
    ]
    rows += [("augmenting function", f) for f in payload["functions"]]
    console.print(kv_table(title, rows))


@app.command("solve")
def solve_cmd(
    arm: ArmOpt = None,
    urdf: UrdfOpt = None,
    tip: TipOpt = None,
    base: BaseOpt = None,
    axes: AxesOpt = None,
    circle: CircleOpt = None,
    circle3d: Circle3DOpt = None,
    loop_csv: CsvOpt = None,
    interpolation: InterpolationOpt = "linear",
    q_init: QOpt = None,
    task: TaskOpt = "position",
    orientation: OrientOpt = None,
    rpy: RpyOpt = None,
    method: Annotated[str, typer.Option("--method", help="augmented (section 4) or pinv (eq. 4).")] = "augmented",
    family: Annotated[
        str, typer.Option("--family", help="linear | diagonal-quadratic | quadratic | harmonic")
    ] = "linear",
    points: Annotated[int, typer.Option("--points", help="Equal steps in s.")] = 360,
    region_size: Annotated[int, typer.Option("--region-size", help="Region N of Step 7.")] = 100,
    delta_deg: Annotated[float, typer.Option("--delta", help="Stop threshold of eq. (39), degrees.")] = 1e-3,
    max_iterations: Annotated[int, typer.Option("--max-iterations", help="Iteration cap.")] = 30,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
    plot: Annotated[Path | None, typer.Option("--plot", help="Write a stroboscopic PNG.")] = None,
) -> int:
    """Track one X-loop from one entry configuration (angles in degrees)."""
    if method not in ("augmented", "pinv"):
        raise InvalidArgumentError("--method", f"expected augmented or pinv, got {method!r}")
    if family not in FAMILIES:
        raise InvalidArgumentError("--family", f"unknown family {family!r}; choose one of {', '.join(FAMILIES)}")
    if task not in ("position", "pose"):
        raise InvalidArgumentError("--task", f"expected position or pose, got {task!r}")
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
    if plot is not None and not hasattr(robot, "joint_positions"):
        raise InvalidArgumentError(
            "--plot", "stroboscopic views need a planar chain (--arm, or a planar URDF, --axes xy)"
        )
    q0 = q_from_deg(q_init, "--q-init", robot.n)
    if method == "pinv":
        result: SolveResult | TrackResult = track_pinv(robot, loop, q0, points=points)
    else:
        result = solve(
            robot,
            loop,
            q0,
            family=family,
            points=points,
            region_size=region_size,
            delta=float(np.deg2rad(delta_deg)),
            max_iterations=max_iterations,
        )  # type: ignore[assignment]
    payload = result_payload(result, method=method, m=robot.m)
    if plot is not None:
        from repik.plotting import save_stroboscopic

        x = sample_loop(loop, points)
        save_stroboscopic(
            plot, robot, [result.path], x_loop=x, titles=[f"{method} loop: {payload['length_deg']:.1f} deg"]
        )
        payload["plot"] = str(plot)
    if json_out:
        print_json(payload)
    else:
        _print_table(payload, "repik solve")
    return 0 if payload["status"] == "ok" else 1


#: eq. (42) of the paper: augmenting functions of the shortest loop of the second simulation
PAPER_EQ42 = np.array([[0.49, -0.76, 0.16, 0.39], [0.046, 0.26, -0.65, 0.71]])


@app.command("demo")
def demo_cmd(
    plot: Annotated[Path, typer.Option("--plot", help="Where to write the stroboscopic PNG.")] = Path("demo.png"),
) -> int:
    """The paper's second simulation: 4 links, circle (2.5, 0.5), R = 1.25, shortest entry configuration."""
    arm = PlanarArm((1.0, 1.0, 1.0, 1.0))
    loop = Circle((2.5, 0.5), 1.25)
    q0 = np.deg2rad([28.3, -6.7, -21.6, -20.0])
    res = solve(arm, loop, q0)
    assert isinstance(res, SolveResult)
    pinv = track_pinv(arm, loop, q0)
    P = res.augmentation.coefficients
    rot = procrustes(P, PAPER_EQ42)
    rows = [
        ("entry q_init [deg] (projected onto x(0))", fmt_deg(np.rad2deg(res.q_init))),
        ("status", res.status),
        ("augmented loop length [deg]  (paper: 242.3)", f"{res.length_deg:.2f}"),
        ("augmented closure |q(1) - q(0)| [deg]", f"{res.closure_deg:.2e}"),
        ("iterations of section 4", f"{res.iterations} ({', '.join(f'{h.length_deg:.2f}' for h in res.history)})"),
        ("pseudo-inverse loop length [deg]", f"{pinv.length_deg:.2f}"),
        ("pseudo-inverse drift after one cycle [deg]", f"{pinv.closure_deg:.2f}"),
    ]
    rows += [(f"fitted k{i + 3}(q)", s) for i, s in enumerate(res.augmentation.describe(m=2))]
    rows += [
        (f"k{i + 3} rotated to eq. (42) (Theorem 1)", s)
        for i, s in enumerate(res.augmentation.rotated(rot).describe(m=2))
    ]
    rows += [
        (
            "eq. (42) of the paper",
            "k3 = 0.49 q1 - 0.76 q2 + 0.16 q3 + 0.39 q4; k4 = 0.046 q1 + 0.26 q2 - 0.65 q3 + 0.71 q4",
        )
    ]
    rows += [
        (
            "gradient norms ||dk/dq||  (paper: 0.995, 0.996)",
            ", ".join(f"{v:.3f}" for v in np.linalg.norm(rot @ P, axis=1)),
        )
    ]
    console.print(kv_table("repik demo: 4-link pendulum, circle (2.5, 0.5), R = 1.25", rows))
    from repik.plotting import save_stroboscopic

    save_stroboscopic(
        plot,
        arm,
        [res.path, pinv.path],
        x_loop=sample_loop(loop, 360),
        titles=[
            f"augmented (linear): {res.length_deg:.1f} deg, closed",
            f"pseudo-inverse: {pinv.length_deg:.1f} deg, drift {pinv.closure_deg:.2f} deg",
        ],
    )
    console.print(f"wrote {plot}")
    return 0
