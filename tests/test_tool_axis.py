"""The tool-axis task on 6-axis arms: a UR5 with a bent torch tracing a horizontal circle closes exactly while the
pseudo-inverse loop drifts (checked independently with Pinocchio); loops carrying tool directions (held, per
waypoint along great circles, from CSV); the command line."""

from __future__ import annotations

import importlib.metadata
import json
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import repik
from repik.cli import main
from repik.errors import InvalidArgumentError
from repik.loops import Held, Spline3D
from repik.tasks import ToolAxis, axis_angle_deg

#: the bent torch of the acceptance workload: 0.2 m beyond tool0, tilted 45 deg about tool0's x axis
TORCH = (0.0, 0.0, 0.2, np.deg2rad(45.0), 0.0, 0.0)
Q_UR5 = np.deg2rad([0.0, -90.0, 90.0, -90.0, -90.0, 0.0])
RADIUS = 0.1


def ur5_urdf() -> Path:
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        pytest.skip("example-robot-data is not installed (pip install 'repik[examples]'): no UR5")
    rel = "cmeel.prefix/share/example-robot-data/robots/ur_description/urdf/ur5_robot.urdf"
    path = Path(str(dist.locate_file(rel)))
    if not path.is_file():
        pytest.skip(f"example-robot-data has no UR5 at {path}")
    return path


def torch_workload() -> tuple[repik.UrdfArm, repik.Circle3D]:
    arm = repik.UrdfArm(ur5_urdf(), "tool0", task=ToolAxis("z"), tcp=TORCH)
    p0 = arm.frame_pose(Q_UR5)[:3, 3]
    return arm, repik.Circle3D(tuple(p0 - [RADIUS, 0.0, 0.0]), (0.0, 0.0, 1.0), RADIUS)


def pinocchio_tcp(arm: repik.UrdfArm, path: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """TCP positions and tool axes along ``path`` from Pinocchio alone (the URDF, the tip frame, the TCP offset)."""
    model = pin.buildModelFromUrdf(str(arm.path))
    data = model.createData()
    fid = model.getFrameId("tool0")
    tcp = pin.SE3(pin.rpy.rpyToMatrix(*TORCH[3:]), np.array(TORCH[:3]))
    pos, axes = [], []
    for q in path:
        pin.framesForwardKinematics(model, data, arm.to_pinocchio(q))
        M = data.oMf[fid] * tcp
        pos.append(M.translation.copy())
        axes.append(M.rotation[:, 2].copy())
    return np.array(pos), np.array(axes)


@pytest.mark.slow
def test_ur5_bent_torch_closes_and_stays_on_the_loop() -> None:
    arm, loop = torch_workload()
    res = repik.solve(arm, loop, Q_UR5)
    assert res.status == "ok", res.reason
    assert res.closure_deg <= 1e-8
    pos, axes = pinocchio_tcp(arm, res.path)
    s = np.linspace(0.0, 1.0, res.path.shape[0])
    assert np.max(np.linalg.norm(pos - loop(s), axis=-1)) <= 1e-9
    held = pinocchio_tcp(arm, Q_UR5[None])[1][0]  # the entry's tool axis, held
    assert np.max(axis_angle_deg(held, axes)) <= 1e-6
    tilt = axis_angle_deg(held, arm.frame_pose(Q_UR5)[:3, :3] @ [0, 0, 1.0])
    assert tilt < 1e-9


@pytest.mark.slow
def test_ur5_pinv_drifts_and_augmented_does_not_over_ten_cycles() -> None:
    arm, loop = torch_workload()
    cmp = repik.compare(arm, loop, Q_UR5, families=["linear"], search_entries=0, cycles=10)
    rows = {r.label: r for r in cmp.rows}
    assert rows["pinv (eq. 4)"].extra["drift_deg"] > 10.0
    assert rows["augmented linear"].extra["drift_deg"] < 1e-8
    assert cmp.as_dict()["inputs"]["cycles"] == 10


@pytest.mark.slow
def test_panda_tool_axis_has_two_degrees_of_redundancy() -> None:
    arm = repik.UrdfArm(repik.packaged_urdf("panda"), "panda_link8", task="tool-axis", tcp=(0, 0, 0.1, 0.5, 0, 0))
    q0 = np.deg2rad([0.0, -45.0, 0.0, -135.0, 0.0, 90.0, 45.0])
    p0 = arm.frame_pose(q0)[:3, 3]
    res = repik.solve(arm, repik.Circle3D(tuple(p0 - [0.1, 0, 0]), (0, 0, 1), 0.1), q0)
    assert (arm.n - arm.m, res.status) == (2, "ok")
    assert res.closure_deg < 1e-8


# -- loops with directions --------------------------------------------------------------------------------
def test_circle_with_a_tool_direction() -> None:
    c = repik.Circle3D((0, 0, 0.5), (0, 0, 1), 0.2, tool_direction=(0, 0, -2.0))
    x = c(np.linspace(0, 1, 5))
    assert c.dim == 6
    np.testing.assert_allclose(x[:, 3:], [[0, 0, -1.0]] * 5)


directions = arrays(np.float64, (5, 3), elements=st.floats(-1, 1, allow_nan=False)).filter(
    lambda d: bool(np.all(np.linalg.norm(d, axis=1) > 0.2))
)


@settings(max_examples=40)
@given(d=directions)
def test_spline_directions_follow_great_circles(d: np.ndarray) -> None:
    """Per-waypoint directions: unit length, at the waypoints at their knots, on the great circle between two
    consecutive ones at a constant angular rate; the lengths that were not 1 are listed."""
    unit = d / np.linalg.norm(d, axis=1, keepdims=True)
    closed = np.vstack([unit, unit[:1]])
    w = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [-0.5, 0.5, 0.2]], dtype=float)
    if np.any(np.sum(closed[:-1] * closed[1:], axis=1) < -1 + 1e-6):
        with pytest.raises(InvalidArgumentError):
            Spline3D(w, directions=d)
        return
    loop = Spline3D(w, directions=d, interpolation="linear")
    assert loop.dim == 6
    x = loop(loop.knots)
    np.testing.assert_allclose(x[:, 3:], closed, atol=1e-12)
    for k in range(5):
        s = np.linspace(loop.knots[k], loop.knots[k + 1], 7)
        t = loop(s)[:, 3:]
        np.testing.assert_allclose(np.linalg.norm(t, axis=1), 1.0, atol=1e-12)
        normal = np.cross(closed[k], closed[k + 1])
        if np.linalg.norm(normal) > 1e-6:
            np.testing.assert_allclose(t @ (normal / np.linalg.norm(normal)), 0.0, atol=1e-9)
        steps = axis_angle_deg(t[:-1], t[1:])
        np.testing.assert_allclose(steps, steps[0], atol=1e-7)
    changed = tuple(int(i) for i in np.flatnonzero(np.abs(np.linalg.norm(d, axis=1) - 1) > 1e-9))
    assert loop.normalised_directions == changed


def test_opposite_consecutive_directions_are_refused() -> None:
    w = [[0, 0, 0], [1, 0, 0], [1, 1, 0]]
    with pytest.raises(InvalidArgumentError, match="opposite"):
        Spline3D(w, directions=[[0, 0, 1], [0, 0, -1], [1, 0, 0]])


def test_csv_directions(tmp_path: Path) -> None:
    f = tmp_path / "cyl.csv"
    angle = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    # a nozzle kept normal to a cylinder of radius 0.1 about z while it goes round it (not unit: normalised)
    rows = [f"{0.1 * np.cos(a):.6f},{0.1 * np.sin(a):.6f},0.3,{-2 * np.cos(a):.6f},{-2 * np.sin(a):.6f},0"
            for a in angle]  # fmt: skip
    f.write_text("x,y,z,ax,ay,az\n" + "\n".join(rows) + "\n")
    loop = Spline3D.from_csv(f, directions=True)
    assert loop.dim == 6 and len(loop.normalised_directions) == 12
    np.testing.assert_allclose(loop(0.0)[3:], [-1.0, 0.0, 0.0], atol=1e-6)
    bad = tmp_path / "bad.csv"
    bad.write_text("x,y,z,ax,ay,az\n0,0,0,0,0,0\n1,0,0,0,0,1\n1,1,0,0,0,1\n")
    with pytest.raises(InvalidArgumentError) as info:
        Spline3D.from_csv(bad)
    assert info.value.argument == "loop_csv" and "zero" in info.value.message


def test_a_position_loop_holds_the_entry_tool_axis() -> None:
    arm = repik.UrdfArm(repik.packaged_urdf("panda"), "panda_link8", task=ToolAxis("z"))
    q0 = np.deg2rad([0.0, -45.0, 0.0, -135.0, 0.0, 90.0, 45.0])
    p0 = arm.frame_pose(q0)[:3, 3]
    loop = repik.Circle3D(tuple(p0 - [0.05, 0, 0]), (0, 0, 1), 0.05)
    held = repik.task.complete_loop(arm, loop, q0)
    assert isinstance(held, Held) and held.dim == 6
    np.testing.assert_allclose(held(0.3)[3:], arm.fk(q0)[3:])
    with pytest.raises(InvalidArgumentError, match="positions only"):
        repik.task.prepare_loop(arm, loop, 36)


# -- the command line -------------------------------------------------------------------------------------
def run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, Any, str]:
    code = main(list(args))
    out = capsys.readouterr()
    return code, json.loads(out.out) if out.out.strip().startswith("{") else None, out.err


def _torch_args() -> list[str]:
    _, loop = torch_workload()
    c = ",".join(f"{v:.9f}" for v in loop.center)
    return ["--urdf", str(ur5_urdf()), "--tip", "tool0", "--task", "tool-axis", "--tcp", "0,0,0.2,45,0,0",
            "--circle3d", f"{c},0,0,1,{RADIUS}", "--q-init", "0,-90,90,-90,-90,0"]  # fmt: skip


@pytest.mark.slow
def test_cli_solve_reports_the_tool_axis_error(capsys: pytest.CaptureFixture[str]) -> None:
    code, payload, _ = run(capsys, "solve", *_torch_args(), "--json")
    assert code == 0 and payload["status"] == "ok"
    assert payload["task"]["name"] == "tool-axis"
    assert payload["max_tool_axis_error_deg"] < 1e-6 and payload["max_position_error_m"] < 1e-9


@pytest.mark.slow
def test_cli_compare_drift_after_cycles(capsys: pytest.CaptureFixture[str]) -> None:
    code, payload, _ = run(capsys, "compare", *_torch_args(), "--cycles", "10", "--families", "linear",
                           "--search-entries", "0", "--json")  # fmt: skip
    rows = {r["label"]: r for r in payload["methods"]}
    assert rows["pinv (eq. 4)"]["drift_deg"] > 10 and rows["pinv (eq. 4)"]["cycles"] == 10
    assert rows["augmented linear"]["drift_deg"] < 1e-8
    assert code in (0, 1)


@pytest.mark.parametrize(
    ("extra", "option"),
    [
        (["--task", "pose", "--rpy", "0,0,0"], "--task"),  # a UR5 with a full pose: no redundancy
        (["--task", "tool-axis", "--tool-axis", "0,0,0"], "--tool-axis"),
        (["--task", "tool-axis", "--tool-axis", "w"], "--tool-axis"),
        (["--task", "tool-axis", "--tool-direction", "0,0,0"], "--tool-direction"),
        (["--task", "tool-axis", "--tool-direction", "nan,0,1"], "--tool-direction"),
        (["--task", "position", "--tool-direction", "0,0,1"], "--tool-direction"),
        (["--task", "position", "--tool-axis", "z"], "--tool-axis"),
        (["--task", "tool-axis", "--tcp", "0,0,0.2"], "--tcp"),
        (["--task", "tool-axis", "--rpy", "0,0,0"], "--rpy"),
    ],
)
def test_cli_errors_name_the_option(capsys: pytest.CaptureFixture[str], extra: list[str], option: str) -> None:
    args = ["solve", "--urdf", str(ur5_urdf()), "--tip", "tool0", "--circle3d", "0.4,0.1,0.3,0,0,1,0.1",
            "--q-init", "0,-90,90,-90,-90,0", *extra]  # fmt: skip
    code, _, err = run(capsys, *args)
    assert code == 2
    assert err.strip().count("\n") == 0 and option in err


def test_cli_full_pose_on_six_joints_says_which_tasks_leave_redundancy(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "solve", "--urdf", str(ur5_urdf()), "--tip", "tool0", "--task", "pose",
                       "--circle3d", "0.4,0.1,0.3,0,0,1,0.1", "--rpy", "0,0,0", "--q-init", "0,0,0,0,0,0")  # fmt: skip
    assert code == 2 and "no redundancy" in err and "tool-axis (m = 5)" in err and "position (m = 3)" in err


def test_cli_planar_arm_has_no_tool_axis(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "solve", "--arm", "1,1,1", "--task", "tool-axis", "--circle", "1.5,0.5,0.9",
                       "--q-init", "51,-34,-52")  # fmt: skip
    assert code == 2 and "--task" in err


def test_a_tool_axis_on_the_last_joint_says_nothing_drifts() -> None:
    """A straight tool along tool0's z (the last joint's axis): the spin is that joint alone; the result says
    so. The bent torch has no such note."""
    straight = repik.UrdfArm(ur5_urdf(), "tool0", task=ToolAxis("z"), tcp=(0.0, 0.0, 0.2, 0.0, 0.0, 0.0))
    assert "last joint ('wrist_3_joint')" in straight.redundancy_note
    assert torch_workload()[0].redundancy_note == ""
    p0 = straight.frame_pose(Q_UR5)[:3, 3]
    res = repik.solve(straight, repik.Circle3D(tuple(p0 - [RADIUS, 0, 0]), (0, 0, 1), RADIUS), Q_UR5, points=90)
    assert res.note == straight.redundancy_note


@pytest.mark.slow
@pytest.mark.parametrize(
    "command",
    [
        ["search", "--samples", "40", "--refine", "1", "--tool-direction", "0.7071068,0,-0.7071068"],
        ["optimal", "--q-init", "0,-90,90,-90,-90,0"],
        ["trajectory", "--q-init", "0,-90,90,-90,-90,0", "--vmax", "1", "--amax", "2"],
    ],
    ids=lambda c: c[0],
)
def test_every_command_runs_the_tool_axis_task(capsys: pytest.CaptureFixture[str], command: list[str]) -> None:
    """search (entries on the curve of x(0) with the direction given), optimal and trajectory on the bent torch,
    with the UR5's SRDF for self-collision."""
    srdf = ur5_urdf().parents[1] / "srdf" / "ur5.srdf"
    args = [a for a in _torch_args() if a not in ("--q-init", "0,-90,90,-90,-90,0")]
    extra = [] if command[0] == "trajectory" else ["--srdf", str(srdf)]
    code, payload, err = run(capsys, command[0], *args, *command[1:], *extra, "--json")
    assert code == 0, err
    assert payload["status"] == "ok" if "status" in payload else payload["best"] is not None


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ur3", "ur10", "kinova", "ur5_rail", "panda"])
def test_other_arms_close_a_tool_axis_loop(name: str) -> None:
    """Arms of example-robot-data by name (the UR5 on a linear rail: 7 joints, a prismatic one, m = 5; the Panda:
    r = 2), a tool tilted 0.5 rad and 0.1 m out, a horizontal circle through the TCP at the ready configuration:
    closed, on the circle and the axis held, checked with Pinocchio from the arm's URDF text."""
    from repik.robots import load

    ur5_urdf()  # skips without example-robot-data
    tcp = (0.0, 0.0, 0.1, 0.5, 0.0, 0.0)
    arm = load(name, task=ToolAxis("z"), tcp=tcp)
    q0 = np.asarray(arm.ready, dtype=float)
    p0 = arm.frame_pose(q0)[:3, 3]
    loop = repik.Circle3D(tuple(p0 - [0.05, 0.0, 0.0]), (0.0, 0.0, 1.0), 0.05)
    res = repik.solve(arm, loop, q0)
    assert res.status == "ok", res.reason
    assert res.closure_deg < 1e-8
    model = pin.buildModelFromXML(arm.urdf_xml)
    data = model.createData()
    fid = model.getFrameId(arm.tip)
    M_tcp = pin.SE3(pin.rpy.rpyToMatrix(*tcp[3:]), np.array(tcp[:3]))
    s = np.linspace(0.0, 1.0, res.path.shape[0])
    target = arm.fk(q0)[3:]
    for q, x in zip(res.path[::15], loop(s)[::15], strict=True):
        pin.framesForwardKinematics(model, data, arm.to_pinocchio(q))
        M = data.oMf[fid] * M_tcp
        assert np.linalg.norm(M.translation - x) < 1e-9
        assert axis_angle_deg(target, M.rotation[:, 2]) < 1e-6
