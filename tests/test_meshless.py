"""URDFs whose meshes are not at hand: the kinematics, the limits and every command run with
``--no-collision-check``; without it, a missing mesh is one line naming the mesh and both ways out."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

import repik
import repik.robots
from repik.cli import main
from repik.robots.geometry import CollisionGeometry, MissingGeometryError

IIWA = Path(__file__).parent / "data" / "iiwa14_meshes_absent.urdf"
MESH = "package://iiwa_description/meshes/iiwa14/collision/link_0.stl"
ROBOT = ["--urdf", str(IIWA), "--tip", "iiwa_link_ee", "--circle3d", "0.5,0,0.6,0,0,1,0.1", "--points", "90"]
Q = ["--q-init", "0,30,0,-60,0,60,0"]
COMMANDS = {
    "solve": ["solve", *ROBOT, *Q],
    "search": ["search", *ROBOT, "--samples", "12", "--refine", "0"],
    # the URDF has no acceleration limits, and none are published for it in repik's table: --amax given
    "trajectory": ["trajectory", *ROBOT, *Q, "--gridpoints", "200", "--rate", "50", "--amax", "10"],
}


def run(capsys: pytest.CaptureFixture[str], args: list[str]) -> tuple[int, str, str]:
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


def test_the_kinematics_and_limits_load_without_the_meshes() -> None:
    arm = repik.robots.UrdfArm(IIWA, "iiwa_link_ee")
    assert arm.n == 7
    np.testing.assert_allclose(arm.fk(np.zeros(7)), [0.0, 0.0, 1.306], atol=1e-12)  # 0.36 + 0.42 + 0.40 + 0.126
    assert np.rad2deg(arm.joint_limits[1][0]) == pytest.approx(170.0, abs=1e-4)
    with pytest.raises(MissingGeometryError) as info:
        CollisionGeometry(arm)
    assert info.value.mesh == MESH and info.value.argument == "package_dir"


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_every_command_runs_with_no_collision_check(capsys: pytest.CaptureFixture[str], command: str) -> None:
    code, out, err = run(capsys, [*COMMANDS[command], "--no-collision-check", "--json"])
    payload = json.loads(out)
    assert code == 0, err
    assert (payload["best"] is not None) if command == "search" else payload["status"] == "ok"


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_a_missing_mesh_is_one_line_with_both_ways_out(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, command: str
) -> None:
    extra = ["--csv", str(tmp_path / "c.csv")] if command == "trajectory" else []
    code, out, err = run(capsys, [*COMMANDS[command], *extra])
    assert code == 2 and out == "" and err.count("\n") == 1
    assert err.startswith("repik: error: --urdf: ") and MESH in err
    assert "--package-dir" in err and "--no-collision-check" in err
    assert list(tmp_path.iterdir()) == []  # before any work: no file


def test_the_obstacles_still_need_the_meshes(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    obstacles = tmp_path / "o.toml"
    obstacles.write_text("[[sphere]]\ncenter = [0.5, 0.5, 0.5]\nradius = 0.05\n")
    pkg = tmp_path / "pkgs"
    pkg.mkdir()
    code, _, err = run(
        capsys, [*COMMANDS["solve"], "--no-collision-check", "--obstacles", str(obstacles), "--package-dir", str(pkg)]
    )
    assert code == 2 and err.count("\n") == 1 and err.startswith("repik: error: --package-dir: ")
    assert MESH in err and "the obstacles need it" in err


def test_example_robot_data_panda_with_its_meshes_out_of_reach(
    panda_files: tuple[Path, Path, Path],
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """The Panda of example-robot-data, its URDF copied where no mesh package is found."""

    urdf, _, _ = panda_files
    copy = tmp_path / "panda.urdf"
    shutil.copy(urdf, copy)
    args = ["solve", "--urdf", str(copy), "--tip", "panda_hand_tcp", "--circle3d", "0.307,-0.15,0.437,1,0,0,0.15",
            "--q-init", "0,-45,0,-135,0,90,45", "--points", "90"]  # fmt: skip
    code, _, err = run(capsys, args)
    assert code == 2 and "package://example-robot-data/robots/panda_description/meshes" in err
    assert "--no-collision-check" in err
    code, out, _ = run(capsys, [*args, "--no-collision-check", "--json"])
    assert code == 0 and json.loads(out)["status"] == "ok"
