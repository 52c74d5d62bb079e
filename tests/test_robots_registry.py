"""Robots by name (``repik.robots.load``, ``--robot NAME``, ``repik robots``) and prismatic joints on the command
line: every registered robot loads with its tip, its ready configuration inside its limits and free of
self-collision with its SRDF; the track robot's prismatic joint against Pinocchio; errors name ``--robot``."""

from __future__ import annotations

import importlib.metadata
import json
import pickle
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from repik.cli import main
from repik.constraints import SelfCollision
from repik.errors import InvalidArgumentError
from repik.robots import ROBOTS, load, robot_names
from repik.robots.geometry import CollisionGeometry
from repik.robots.registry import ERD_VERSION, INSTALL_HINT, erd_version, example_robot_data_share

ERD = erd_version()
needs_erd = pytest.mark.skipif(ERD is None, reason=f"example-robot-data is not installed ({INSTALL_HINT})")


def _cli(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, Any, str]:
    code = main(list(args))
    out = capsys.readouterr()
    payload = json.loads(out.out) if out.out.strip().startswith("{") else None
    return code, payload, out.err


@pytest.fixture
def no_erd(monkeypatch: pytest.MonkeyPatch) -> None:
    """example-robot-data looks absent (its distribution cannot be found)."""
    real = importlib.metadata.distribution

    def distribution(name: str) -> Any:
        if name == "example-robot-data":
            raise importlib.metadata.PackageNotFoundError(name)
        return real(name)

    monkeypatch.setattr(importlib.metadata, "distribution", distribution)
    monkeypatch.setattr(importlib.metadata, "version", lambda name: distribution(name).version)


# -- the table ---------------------------------------------------------------------------------------------
def test_the_table_has_the_arms_and_says_where_each_comes_from() -> None:
    assert {"ur3", "ur5", "ur10", "ur5_rail", "panda", "z1", "kinova", "xarm7"} <= set(robot_names())
    for spec in ROBOTS.values():
        assert spec.source == f"example-robot-data {ERD_VERSION} {spec.urdf}"
        assert spec.n >= 6 and spec.ready_source and spec.description
    assert ROBOTS["ur5_rail"].n == 7 and ROBOTS["ur5_rail"].track is not None


def _group_state(srdf: Path, name: str) -> dict[str, float]:
    """The joint values (radians) of a group_state, joint names without a ``robot/`` prefix."""
    root = ET.parse(srdf).getroot()
    state = next(s for s in root.iter("group_state") if s.get("name") == name)
    return {str(j.get("name")).split("/")[-1]: float(j.get("value", "nan")) for j in state.iter("joint")}


@needs_erd
@pytest.mark.parametrize("name", [n for n, s in ROBOTS.items() if s.ready_source.startswith("SRDF group_state")])
def test_ready_configurations_are_the_srdf_group_states(name: str) -> None:
    """Where the record says its ready configuration is an SRDF group_state, it is (kinova's joint 3 a turn
    further, as the record says), to the 1e-4 deg the record keeps."""
    spec = ROBOTS[name]
    arm = load(name)
    state = _group_state(arm.srdf_path, spec.ready_source.split("'")[1])
    values = np.array([state[j] for j in arm.joint_names])
    if name == "kinova":
        values[2] += 2.0 * np.pi
    np.testing.assert_allclose(np.rad2deg(arm.ready), np.rad2deg(values), atol=1e-4)


@needs_erd
@pytest.mark.parametrize("name", list(ROBOTS))
def test_every_robot_loads_ready_inside_its_limits_and_free_of_self_collision(name: str) -> None:
    spec = ROBOTS[name]
    arm = load(name)
    assert arm.name == name and arm.n == spec.n and arm.tip == spec.tip
    assert arm.model.existFrame(spec.tip)
    assert (arm.srdf_path is None) == (spec.srdf is None)
    assert arm.package_dirs == (example_robot_data_share(),)
    assert arm.ready.shape == (arm.n,) and bool(arm.within_limits(arm.ready))
    geometry = CollisionGeometry(arm, srdf=arm.srdf_path)  # the meshes found through arm.package_dirs
    assert geometry.available
    v = SelfCollision(arm, geometry=geometry).check(np.stack([arm.ready, arm.ready]))
    assert v.status == "ok" and v.checked and v.min_clearance > 0.0, (v.bodies, v.min_clearance)
    again = pickle.loads(pickle.dumps(arm))  # the named attributes travel with the robot (worker processes)
    assert again.name == name and again.srdf_path == arm.srdf_path and again.package_dirs == arm.package_dirs
    np.testing.assert_array_equal(again.ready, arm.ready)
    np.testing.assert_allclose(again.fk(arm.ready), arm.fk(arm.ready), atol=1e-15)


@needs_erd
def test_ur_ready_pose_points_the_flange_down() -> None:
    """The UR ready configuration (0, -90, 90, -90, -90, 0) deg: tool0's z axis along -z of the base."""
    arm = load("ur5")
    np.testing.assert_allclose(np.rad2deg(arm.ready), [0.0, -90.0, 90.0, -90.0, -90.0, 0.0], atol=1e-12)
    # the URDF writes pi/2 as 1.57079632679: 1e-11 off
    np.testing.assert_allclose(arm.frame_pose(arm.ready)[:3, 2], [0.0, 0.0, -1.0], atol=1e-10)


@needs_erd
def test_track_robot_is_the_ur5_moved_along_its_rail_checked_with_pinocchio() -> None:
    """ur5_rail: q = (d, q_ur5) puts tool0 where the UR5 puts it, moved d along x and raised by the carriage;
    its prismatic joint has the record's travel and velocity limit; Pinocchio's own forward kinematics and
    Jacobian of the same URDF text agree (1e-12)."""
    import pinocchio as pin

    rail, ur5 = load("ur5_rail"), load("ur5")
    track = ROBOTS["ur5_rail"].track
    assert rail.joint_types[0] == "prismatic" and rail.joint_names[0] == track.joint
    assert rail.joint_limits[0][0] == track.lower and rail.joint_limits[1][0] == track.upper
    assert rail.velocity_limits[0] == track.velocity
    rng = np.random.default_rng(7)
    q6 = rng.uniform(-np.pi, np.pi, size=(20, 6))
    d = rng.uniform(track.lower, track.upper, size=20)
    T_rail = rail.frame_pose(np.column_stack([d, q6]))
    T_ur5 = ur5.frame_pose(q6)
    shift = np.column_stack([d, np.zeros(20), np.full(20, track.height)])
    np.testing.assert_allclose(T_rail[:, :3, 3], T_ur5[:, :3, 3] + shift, atol=1e-12)
    np.testing.assert_allclose(T_rail[:, :3, :3], T_ur5[:, :3, :3], atol=1e-12)
    model = rail.model
    data = model.createData()
    fid = model.getFrameId(rail.tip)
    for qk in np.column_stack([d, q6])[:5]:
        qp = rail.to_pinocchio(qk)
        pin.computeJointJacobians(model, data, qp)
        pin.framesForwardKinematics(model, data, qp)
        J = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        np.testing.assert_allclose(rail.frame_pose(qk), data.oMf[fid].homogeneous, atol=1e-12)
        np.testing.assert_allclose(rail.jacobian(qk), J[:3, [model.joints[j].idx_v for j in rail.pinocchio_joint_ids]],
                                   atol=1e-12)  # fmt: skip


@needs_erd
def test_load_takes_another_tip_and_the_task() -> None:
    arm = load("panda", tip="panda_hand_tcp", task="pose")
    assert arm.tip == "panda_hand_tcp" and arm.m == 6 and arm.ready is not None


# -- errors ------------------------------------------------------------------------------------------------
def test_an_unknown_name_lists_the_known_ones(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(InvalidArgumentError) as info:
        load("ur7")
    assert info.value.argument == "robot" and "ur5" in info.value.message and "panda" in info.value.message
    code, _, err = _cli(capsys, "solve", "--robot", "ur7", "--circle3d", "0.4,0.1,0.4,0,0,1,0.1", "--q-init", "ready")
    assert code == 2 and err.startswith("repik: error: --robot: unknown robot 'ur7'; known robots: ur3, ur5")
    assert len(err.strip().splitlines()) == 1


def test_without_example_robot_data_the_error_gives_the_install_command(
    no_erd: None, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(InvalidArgumentError) as info:
        load("ur5")
    assert info.value.argument == "robot" and "pip install example-robot-data" in info.value.message
    code, _, err = _cli(capsys, "solve", "--robot", "ur5", "--circle3d", "0.4,0.1,0.4,0,0,1,0.1", "--q-init", "ready")
    assert code == 2 and err.startswith("repik: error: --robot: example-robot-data is not installed")
    assert "pip install 'repik[examples]'" in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize(
    ("extra", "option"),
    [(["--urdf", "panda"], "--urdf"), (["--arm", "1,1,1"], "--arm"), (["--base", "base_link"], "--base"),
     (["--task", "pose"], "--task")],
)  # fmt: skip
def test_robot_refuses_options_of_other_robots(
    capsys: pytest.CaptureFixture[str], extra: list[str], option: str
) -> None:
    if option == "--task" and not _erd_installed():
        pytest.skip("a full pose on the UR5 is refused for its lack of redundancy: that needs the UR5 loaded "
                    "(example-robot-data is not installed)")
    code, _, err = _cli(capsys, "solve", "--robot", "ur5", *extra, "--circle3d", "0.4,0.1,0.4,0,0,1,0.1")
    assert code == 2 and err.startswith(f"repik: error: {option}: ")


def test_ready_needs_a_robot_by_name(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = _cli(capsys, "solve", "--arm", "1,1,1", "--circle", "1.5,0.5,0.9", "--q-init", "ready")
    assert code == 2 and err.startswith("repik: error: --q-init: ready: only a robot chosen by --robot NAME")


# -- repik robots --------------------------------------------------------------------------------------------
def test_robots_command_lists_the_table(capsys: pytest.CaptureFixture[str]) -> None:
    code, payload, _ = _cli(capsys, "robots", "--json")
    assert code == 0 and payload["example_robot_data"] == ERD
    assert [r["name"] for r in payload["robots"]] == robot_names()
    rail = next(r for r in payload["robots"] if r["name"] == "ur5_rail")
    assert rail["n"] == 7 and rail["joint_units"] == ["m"] + ["deg"] * 6 and rail["tip"] == "tool0"
    assert rail["ready"] == [0.0, 0.0, -90.0, 90.0, -90.0, -90.0, 0.0]
    assert rail["source"] == f"example-robot-data {ERD_VERSION} ur_description/urdf/ur5_robot.urdf"
    code = main(["robots"])
    table = capsys.readouterr().out
    assert code == 0 and all(name in table for name in robot_names()) and "ready [deg]" in table


def test_robots_command_says_when_example_robot_data_is_missing(
    no_erd: None, capsys: pytest.CaptureFixture[str]
) -> None:
    code, payload, _ = _cli(capsys, "robots", "--json")
    assert code == 0 and payload["example_robot_data"] is None and payload["install"] == INSTALL_HINT
    assert main(["robots"]) == 0
    assert "example-robot-data is not installed: pip install example-robot-data" in capsys.readouterr().out


# -- the command line with a robot by name and a prismatic joint ------------------------------------------------
@needs_erd
def test_solve_ur5_by_name_uses_its_srdf_and_ready_entry(capsys: pytest.CaptureFixture[str]) -> None:
    """``--robot ur5 --q-init ready``: the loop closes, the SRDF's pairs are what the check uses (fewer pairs
    than without it), the JSON names the robot."""
    arm = load("ur5")
    x0 = arm.fk(arm.ready)
    centre = f"{x0[0] - 0.1:.12f},{x0[1]:.12f},{x0[2]:.12f}"  # the circle starts at the tool
    args = ["solve", "--robot", "ur5", "--circle3d", f"{centre},0,0,1,0.1", "--q-init", "ready", "--json"]
    code, payload, err = _cli(capsys, *args)
    assert code == 0, err
    assert payload["status"] == "ok" and payload["closure_deg"] < 1e-8
    assert payload["joint_units"] == ["deg"] * 6 and np.isfinite(payload["min_self_clearance_m"])
    with_srdf = CollisionGeometry(arm, srdf=arm.srdf_path).self_pairs
    assert len(with_srdf) < len(CollisionGeometry(arm).self_pairs)


@needs_erd
def test_solve_rail_robot_reads_and_shows_metres_for_the_prismatic_joint(capsys: pytest.CaptureFixture[str]) -> None:
    """``repik solve --robot ur5_rail`` with a position task (r = 4) and ``--q-init`` in metres then degrees:
    the entry's first value is metres (0.2 m along the rail, as the tool's x shows), the loop closes and stays
    inside the rail's travel; the table labels the metres."""
    arm = load("ur5_rail")
    q0 = np.array([0.2, *np.deg2rad([0.0, -90.0, 90.0, -90.0, -90.0, 0.0])])
    x0 = arm.fk(q0)
    centre = f"{x0[0] - 0.1:.12f},{x0[1]:.12f},{x0[2]:.12f}"  # the circle starts at the tool
    args = ["solve", "--robot", "ur5_rail", "--circle3d", f"{centre},0,0,1,0.1", "--q-init", "0.2,0,-90,90,-90,-90,0"]
    code, payload, err = _cli(capsys, *args, "--json")
    assert code == 0, err
    assert payload["status"] == "ok" and payload["closure_deg"] < 1e-8
    assert payload["joint_units"] == ["m"] + ["deg"] * 6
    np.testing.assert_allclose(payload["q_init_deg"], [0.2, 0.0, -90.0, 90.0, -90.0, -90.0, 0.0], atol=1e-9)
    assert abs(payload["q_end_deg"][0] - 0.2) < 1e-9
    assert load("ur5_rail").ready[0] == 0.0
    code = main(args)
    table = capsys.readouterr().out
    assert code == 0 and "q_init [deg; q1 in m]" in table and "(0.2000, 0.00, -90.00" in table


@needs_erd
def test_rail_robot_trajectory_times_the_prismatic_joint_in_metres(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """``repik trajectory --robot ur5_rail``: the rail's velocity limit (1 m/s) is in the time law and the
    table says m/s for it; the plot is written."""
    arm = load("ur5_rail")
    x0 = arm.fk(arm.ready)
    centre = f"{x0[0] - 0.1:.12f},{x0[1]:.12f},{x0[2]:.12f}"
    plot = tmp_path / "t.png"
    args = ["trajectory", "--robot", "ur5_rail", "--circle3d", f"{centre},0,0,1,0.1", "--q-init", "ready"]
    code, _, err = _cli(capsys, *args)  # no acceleration limits (none published for the UR5): no default
    assert code == 2 and err.startswith("repik: error: --amax: ")
    args += ["--amax", "4"]
    code, payload, err = _cli(capsys, *args, "--json", "--plot", str(plot))
    assert code == 0, err
    assert payload["status"] == "ok" and payload["vmax"][0] == 1.0 and payload["joint_units"][0] == "m"
    assert max(payload["peak_velocity_ratio"]) <= 1.0 + 1e-9 and plot.is_file()
    assert main([*args]) == 0
    assert "of 1 m/s" in capsys.readouterr().out


@needs_erd
def test_viewer_draws_the_rail_robot_with_meshes() -> None:
    """The rail and carriage boxes and the UR5's meshes, from the URDF text and the robot's package folder."""
    pytest.importorskip("meshcat")
    from repik.viewer.bodies import has_visual_geometry, robot_bodies

    arm = load("ur5_rail")
    assert arm.path is None and has_visual_geometry(arm)
    path = np.stack([arm.ready, arm.ready + np.r_[0.5, np.zeros(6)]])
    bodies = robot_bodies(arm, [path])[0]
    kinds = {part.kind for body in bodies for part in body.parts}
    assert {"mesh", "box"} <= kinds
    carriage = next(b for b in bodies if b.parts[0].kind == "box" and b.poses[1, 0, 3] != b.poses[0, 0, 3])
    assert carriage.poses[1, 0, 3] - carriage.poses[0, 0, 3] == pytest.approx(0.5, abs=1e-12)


@needs_erd
def test_rail_entry_outside_its_travel_is_bad_input_in_metres(capsys: pytest.CaptureFixture[str]) -> None:
    """The track's joint limits are read in metres at the command line: 1.2 m is 0.2 m beyond its travel."""
    args = ["solve", "--robot", "ur5_rail", "--circle3d", "1.5869,0.10915,0.47186,0,0,1,0.1"]
    code, _, err = _cli(capsys, *args, "--q-init", "1.2,0,-90,90,-90,-90,0")
    assert code == 2
    assert err.strip() == (
        "repik: error: --q-init: rail_joint = 1.2000 m is outside its limits [-1.0000 m, 1.0000 m] by 0.2000 m"
    )


@needs_erd
def test_checks_take_the_robots_srdf_unless_srdf_is_given() -> None:
    """The constraint options of the commands: a robot by name brings its SRDF (and mesh folder); ``--srdf``
    replaces it (here ERD's SRDF of the joint-limited UR5, which disables three pairs more)."""
    from repik.cli.checks import Checks

    arm = load("ur5")
    default = Checks().build(arm)[0]
    assert len(default.pairs) == len(CollisionGeometry(arm, srdf=arm.srdf_path).self_pairs)
    other = arm.srdf_path.parent / "ur5_joint_limited_robot.srdf"
    given = Checks(srdf=other).build(arm)[0]
    assert len(given.pairs) == len(CollisionGeometry(arm, srdf=other).self_pairs) < len(default.pairs)


def _erd_installed() -> bool:
    try:
        importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        return False
    return True
