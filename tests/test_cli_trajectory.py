"""``repik trajectory``: JSON contract, CSV and plot of the whole motion, exit codes 0 / 1 / 2, options checked
before any work (and no file written then)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from repik import solve, time_parametrize
from repik.cli import main
from repik.loops import Circle
from repik.robots import PlanarArm

UNIT = ["--vmax", "1", "--amax", "1"]  # a planar arm has no rate limits of its own
BASE = ["trajectory", "--arm", "1,1,1", "--circle", "1.5,0.5,0.9", "--q-init", "51,-34,-52", "--points", "120", *UNIT]
REQUIRED = {"status", "cycle_time_s", "peak_velocity_ratio", "peak_acceleration_ratio", "max_task_error", "length_deg"}


def run(capsys: pytest.CaptureFixture[str], args: list[str]) -> tuple[int, str, str]:
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


def test_json_csv_and_plot(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    csv, png = tmp_path / "cycle.csv", tmp_path / "cycle.png"
    code, out, err = run(capsys, [*BASE, "--csv", str(csv), "--plot", str(png), "--json"])
    assert code == 0 and err == ""
    payload = json.loads(out)
    assert REQUIRED <= set(payload)
    assert payload["status"] == "ok" and payload["mode"] == "time-optimal"
    assert len(payload["peak_velocity_ratio"]) == len(payload["peak_acceleration_ratio"]) == 3
    assert max(payload["peak_velocity_ratio"] + payload["peak_acceleration_ratio"]) == pytest.approx(1.0, abs=1e-3)
    assert payload["max_task_error"] < 1e-6
    assert payload["velocity_limit_source"] == "user"
    # the Python API gives the same cycle
    arm, loop = PlanarArm((1.0, 1.0, 1.0)), Circle((1.5, 0.5), 0.9)
    res = solve(arm, loop, np.deg2rad([51.0, -34.0, -52.0]), points=120)
    traj = time_parametrize(arm, res, loop=loop, vmax=1.0, amax=1.0)
    assert payload["cycle_time_s"] == pytest.approx(traj.cycle_time_s, rel=1e-12)
    assert payload["length_deg"] == pytest.approx(res.length_deg, rel=1e-12)
    motion = payload["motion"]  # no home for a planar arm: from rest at the entry, one cycle, to rest there
    assert [s["name"] for s in motion["segments"]] == ["ramp-up", "cycle 1", "ramp-down"]
    assert motion["cycle_time_s"] >= traj.cycle_time_s * (1 - 1e-12)
    lines = csv.read_text().splitlines()
    assert lines[0] == "t,segment," + ",".join(f"{p}_joint{j}" for p in ("q", "qd", "qdd") for j in (1, 2, 3))
    rows = [line.split(",") for line in lines[1:]]
    assert {r[1] for r in rows} == {"ramp-up", "cycle 1", "ramp-down"}
    table = np.array([[float(r[0])] + [float(v) for v in r[2:]] for r in rows])
    assert table[0, 0] == 0.0 and table[-1, 0] == pytest.approx(motion["duration_s"], rel=1e-12)
    assert np.all(np.diff(table[:, 0]) > 0)
    np.testing.assert_allclose(table[[0, -1], 1:4], [res.path[0], res.path[0]], atol=1e-12)  # at the entry
    np.testing.assert_allclose(table[[0, -1], 4:7], 0.0, atol=1e-12)  # at rest
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_limits_and_table(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, [*BASE, "--vmax", "2", "--amax", "3,4,5"])
    assert code == 0
    assert "cycle time [s]" in out and "joint3" in out
    code, out, _ = run(capsys, [*BASE, "--vmax", "2", "--amax", "3,4,5", "--json"])
    payload = json.loads(out)
    assert payload["vmax"] == [2.0, 2.0, 2.0] and payload["amax"] == [3.0, 4.0, 5.0]
    assert payload["velocity_limit_source"] == "user"


def test_constant_tool_speed(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, [*BASE, "--tool-speed", "0.2", "--json"])
    assert code == 0
    payload = json.loads(out)
    assert payload["mode"] == "constant-tool-speed"
    assert payload["cycle_time_s"] == pytest.approx(2 * np.pi * 0.9 / 0.2, rel=1e-3)
    code, out, err = run(capsys, [*BASE, "--tool-speed", "50"])
    assert code == 2 and out == ""
    assert err.startswith("repik: error: --tool-speed: joint 'joint") and "highest feasible" in err
    assert err.count("\n") == 1 and "Traceback" not in err


@pytest.mark.parametrize(
    ("extra", "option"),
    [
        (["--vmax", "1,2"], "--vmax"),
        (["--amax", "1,x,2"], "--amax"),
        (["--amax", "0"], "--amax"),
        (["--tool-speed", "-1"], "--tool-speed"),
        (["--tool-speed", "1", "--max-tool-speed", "2"], "--max-tool-speed"),
        (["--gridpoints", "3"], "--gridpoints"),
        (["--rate", "0"], "--rate"),
        (["--rate", "-5"], "--rate"),
        (["--rate", "fast"], "--rate"),
        (["--cycles", "0"], "--cycles"),
        (["--home", "0,0"], "--home"),
        (["--home", "0,170,170"], "--home"),  # in self-collision (links 1 and 3 cross)
        (["--ros2-goal", "goal.json"], "--ros2-goal"),
        (["--ros2-goal", "/nonexistent-dir/goal.yaml"], "--ros2-goal"),
        (["--bag", "/nonexistent-dir/bag"], "--bag"),
        (["--bag-storage", "sqlite3"], "--bag"),
        (["--bag", "bagdir", "--bag-storage", "rosbag1"], "--bag-storage"),
        (["--bag", "bagdir", "--topic", "no-slash"], "--topic"),
        (["--bag", "bagdir", "--start-time", "-1"], "--start-time"),
        (["--torque-limits"], "--torque-limits"),
        (["--method", "newton"], "--method"),
        (["--csv", "/nonexistent-dir/cycle.csv"], "--csv"),
        (["--csv", "cycle.txt"], "--csv"),
        (["--plot", "cycle.pdf"], "--plot"),
    ],
)
def test_bad_input_is_one_line_exit_2(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch, extra: list[str], option: str
) -> None:
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, [*BASE, *extra])
    assert code == 2 and out == ""
    assert err.startswith(f"repik: error: {option}: ") and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []  # no file, not even a temporary one


def test_a_robot_without_rate_limits_needs_them(capsys: pytest.CaptureFixture[str]) -> None:
    """No silent default: the planar arm has no rate limits, and the error names the option to give."""
    base = BASE[:-2]
    code, _, err = run(capsys, base)  # --vmax given, --amax not
    assert code == 2 and err.startswith("repik: error: --amax: ") and "any joint" in err


def test_output_paths_are_checked_before_work(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import repik.cli.trajectory as command

    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError("the loop was solved before the output paths were checked")

    monkeypatch.setattr(command, "solve", refuse)
    code, _, err = run(capsys, [*BASE, "--csv", str(tmp_path), "--json"])
    assert code == 2 and "--csv" in err and "directory" in err
    (tmp_path / "bag").mkdir()
    code, _, err = run(capsys, [*BASE, "--bag", str(tmp_path / "bag")])
    assert code == 2 and err.startswith("repik: error: --bag: ") and "exists" in err
    code, _, err = run(capsys, [*BASE, "--vmax", "1,1,1,1"])
    assert code == 2 and err.startswith("repik: error: --vmax: ")


def test_a_loop_that_does_not_close_is_a_failed_run(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    csv = tmp_path / "cycle.csv"
    code, out, err = run(capsys, [*BASE, "--method", "pinv", "--csv", str(csv), "--json"])
    assert code == 1 and err == ""
    payload = json.loads(out)
    assert payload["status"] == "not_closed" and "does not close" in payload["reason"]
    assert payload["cycle_time_s"] is None and payload["solve"]["method"] == "pinv"
    assert not csv.exists()


def test_packaged_panda_at_a_constant_tool_speed_with_ramps(capsys: pytest.CaptureFixture[str]) -> None:
    """0.4 m/s on a 0.1 m circle keeps joint 2 at 0.999 of its acceleration limit. The ramps into and out of
    that cycle used to be timed by toppra under ever tighter limits, which never got below toppra's own
    tolerance (the velocity 1 + 3e-9 times its limit between two gridpoints): exit 1. Now they scale the cycle's
    path velocity profile and meet it with continuous accelerations, within every limit."""
    args = ["trajectory", "--urdf", "panda", "--tip", "panda_link8", "--circle3d",
            "0.206890567,0,0.590282052,0,0,1,0.1", "--q-init", "0,-45,0,-135,0,90,45", "--tool-speed", "0.4",
            "--json"]  # fmt: skip
    code, out, err = run(capsys, args)
    assert code == 0, err
    payload = json.loads(out)
    assert payload["status"] == "ok" and payload["mode"] == "constant-tool-speed"
    motion = payload["motion"]
    assert [s["name"] for s in motion["segments"]][1:3] == ["ramp-up", "cycle 1"]
    assert max(max(motion["peak_velocity_ratio"]), max(motion["peak_acceleration_ratio"])) <= 1.0 + 1e-6
    assert payload["tool_speed_range"] == pytest.approx([0.4, 0.4], rel=1e-6)
    assert payload["cycle_time_s"] == pytest.approx(2 * np.pi * 0.1 / 0.4, rel=1e-6)


def test_torque_limits_refused_for_a_urdf_without_inertias(capsys: pytest.CaptureFixture[str]) -> None:
    """The packaged Panda's URDF has no <inertial> elements: every joint torque would be zero and any law within
    the efforts, so --torque-limits is refused (exit 2, one line, the option named), not silently met."""
    code, out, err = run(capsys, ["trajectory", "--urdf", "panda", "--tip", "panda_link8", "--circle3d",
                                  "0.206890567,0,0.590282052,0,0,1,0.1", "--q-init", "0,-45,0,-135,0,90,45",
                                  "--torque-limits"])  # fmt: skip
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "--torque-limits" in err and "inertias" in err


def test_a_home_a_hair_from_the_entry_is_still_approached(
    panda_files: tuple[Path, Path, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    """The Panda by name from its SRDF's ready state, entry the ready pose typed in degrees (1e-4 rad away):
    toppra's solver finds no law on so short a line under torque limits; the closed-form law on the line, slowed
    for the torques, moves the arm there (before, the run failed with timing_failed)."""

    code, out, err = run(capsys, ["trajectory", "--robot", "panda", "--circle3d", "0.206890567,0,0.590282052,0,0,1,0.1",
                                  "--q-init", "0,-45,0,-135,0,90,45", "--torque-limits",
                                  "--amax", "150,75,100,125,150,200,200", "--json"])  # fmt: skip
    assert code == 0, err
    payload = json.loads(out)
    motion = payload["motion"]
    names = [seg["name"] for seg in motion["segments"]]
    assert names[0] == "approach" and names[-1] == "return" and motion["status"] == "ok"
    assert 0.0 < motion["segments"][0]["end_s"] < 0.1
    assert max(motion["peak_velocity_ratio"]) <= 1.0 + 1e-6 and max(motion["peak_acceleration_ratio"]) <= 1.0 + 1e-6
    assert max(motion["peak_torque_ratio"]) <= 1.0 + 1e-6
