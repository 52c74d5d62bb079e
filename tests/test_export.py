"""Files complete or absent, the export's own checks, the table of robots known by name, and the trajectory
command on the example-robot-data Panda with the solve options (--srdf) and the ROS 2 outputs."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from repik import solve
from repik._atomic import atomic_directory, atomic_write
from repik.errors import InvalidArgumentError
from repik.loops import Circle
from repik.robots import PlanarArm
from repik.robots.rates import KNOWN_RATES, known_rates, ready_configuration
from repik.trajectory import plan_motion

ARM3, LOOP3 = PlanarArm((1.0, 1.0, 1.0)), Circle((1.5, 0.5), 0.9)


def test_atomic_write_leaves_the_old_file_or_the_whole_new_one(tmp_path: Path) -> None:
    target = tmp_path / "out.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError), atomic_write(target, "w") as fh:
        fh.write("half a fi")
        raise RuntimeError("interrupted")
    assert target.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["out.txt"]
    with atomic_write(target, "w") as fh:
        fh.write("new")
    assert target.read_text() == "new" and [p.name for p in tmp_path.iterdir()] == ["out.txt"]
    with pytest.raises(RuntimeError), atomic_directory(tmp_path / "bag") as folder:
        folder.mkdir()
        (folder / "part").write_text("x")
        raise RuntimeError("interrupted")
    assert [p.name for p in tmp_path.iterdir()] == ["out.txt"]


@pytest.fixture(scope="module")
def motion():
    res = solve(ARM3, LOOP3, np.deg2rad([51.0, -34.0, -52.0]), points=120)
    return plan_motion(ARM3, res, loop=LOOP3, vmax=1.0, amax=1.0, gridpoints=300)


def test_bag_options_are_checked_before_writing(motion, tmp_path: Path) -> None:
    from repik.export import write_bag

    for kwargs, argument in (
        ({"storage": "rosbag1"}, "bag_storage"),
        ({"topic": "joint_trajectory"}, "topic"),
        ({"start_time": float("nan")}, "start_time"),
        ({"rate": 0.0}, "rate"),
    ):
        with pytest.raises(InvalidArgumentError) as err:
            write_bag(motion, tmp_path / "bag", **kwargs)
        assert err.value.argument == argument
    assert list(tmp_path.iterdir()) == []
    write_bag(motion, tmp_path / "bag", rate=50.0)
    with pytest.raises(InvalidArgumentError) as err:
        write_bag(motion, tmp_path / "bag")
    assert err.value.argument == "bag" and "exists" in err.value.message


def test_goal_numbers_read_back_as_floats(motion, tmp_path: Path) -> None:
    """PyYAML (what ros2's command line uses) reads every number of the goal as a float or an int."""
    yaml = pytest.importorskip("yaml", reason="PyYAML reads the goal back")
    from repik.export import joint_trajectory, write_ros2_goal

    goal = yaml.safe_load(write_ros2_goal(motion, tmp_path / "goal.yaml", rate=20.0).read_text())
    points = goal["trajectory"]["points"]
    values = [v for p in points for k in ("positions", "velocities", "accelerations") for v in p[k]]
    assert all(isinstance(v, float) for v in values)
    assert all(isinstance(p["time_from_start"]["nanosec"], int) for p in points)
    assert goal["trajectory"]["joint_names"] == ["joint1", "joint2", "joint3"]
    samples = joint_trajectory(motion, rate=20.0)
    np.testing.assert_allclose(np.array([p["positions"] for p in points]), samples.positions, rtol=1e-11, atol=1e-12)


def test_the_table_of_robots_known_by_name() -> None:
    panda = KNOWN_RATES["panda"]
    assert panda.acceleration == (15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0) and "Franka" in panda.source
    assert "ur5" not in KNOWN_RATES  # no published acceleration limits: left out
    assert known_rates("panda", panda.joint_names) is panda
    assert known_rates("panda", panda.joint_names[:6]) is None  # another chain of the same robot
    assert known_rates("ur5") is None and known_rates(None) is None
    np.testing.assert_allclose(
        ready_configuration(panda.joint_names, name="panda"), np.deg2rad([0, -45, 0, -135, 0, 90, 45])
    )
    assert ready_configuration(("a", "b"), name="panda") is None


def test_a_robot_loaded_by_name_takes_the_table(panda_files: tuple[Path, Path, Path], tmp_path: Path) -> None:
    """The command's limits for a robot known by name whose URDF has no acceleration limits (example-robot-data's
    Panda; ``--robot NAME`` is how the command names such a robot)."""
    from repik.cli._motion import Limits, Timing
    from repik.cli.options import Problem
    from repik.cli.trajectory import resolved_limits
    from repik.robots import UrdfArm

    urdf, _, _ = panda_files
    arm = UrdfArm(urdf, "panda_link8")
    assert np.all(np.isinf(arm.acceleration_limits))
    problem = Problem(urdf=str(urdf), tip="panda_link8")
    with pytest.raises(InvalidArgumentError) as err:  # by path: no name, no table, no default
        resolved_limits(arm, problem, Limits(), Timing())
    assert err.value.argument == "--amax"
    problem.robot = "panda"  # type: ignore[attr-defined]
    limits = resolved_limits(arm, problem, Limits(), Timing())
    assert limits["amax"] == list(KNOWN_RATES["panda"].acceleration) and "Franka" in limits["table"]
    assert resolved_limits(arm, problem, Limits(torque_limits=True), Timing())["torque_limits"]


@pytest.mark.slow
def test_trajectory_command_on_the_example_robot_data_panda(
    panda_files: tuple[Path, Path, Path], capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """The solve options (--srdf: its ready state is the home) and the ROS 2 outputs, from the command line."""
    yaml = pytest.importorskip("yaml", reason="PyYAML reads the goal back")
    from rosbags.highlevel import AnyReader

    from repik.cli import main

    urdf, srdf, _ = panda_files
    goal, bag = tmp_path / "goal.yaml", tmp_path / "bag"
    args = [
        "trajectory", "--urdf", str(urdf), "--srdf", str(srdf), "--tip", "panda_link8",
        "--circle3d", "0.244994032,0.125567559,0.649305357,0,0,1,0.1", "--q-init", "20,-30,0,-115,0,80,45",
        "--amax", "15,7.5,10,12.5,15,20,20", "--cycles", "2", "--ros2-goal", str(goal), "--bag", str(bag),
        "--bag-storage", "sqlite3", "--rate", "25", "--json",
    ]  # fmt: skip
    code = main(args)
    out, err = capsys.readouterr()
    assert code == 0, err
    payload = json.loads(out)
    names = [s["name"] for s in payload["motion"]["segments"]]
    assert names == ["approach", "ramp-up", "cycle 1", "cycle 2", "ramp-down", "return"]
    np.testing.assert_allclose(payload["motion"]["home"], [0.0, -0.785398, 0.0, -2.35619, 0.0, 1.5707, 0.785398])
    assert payload["ros2_goal_fits_one_argument"] is True
    points = yaml.safe_load(goal.read_text())["trajectory"]["points"]
    with AnyReader([bag]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert counts == {"/joint_trajectory_controller/joint_trajectory": 1, "/joint_states": len(points)}
    code = main([*args[:13], "--home", "0,-45,0,-135,0,90,45,0"])  # eight values for seven joints
    assert code == 2 and capsys.readouterr().err.startswith("repik: error: --home: ")
