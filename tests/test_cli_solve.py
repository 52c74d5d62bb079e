"""``repik solve`` and ``repik demo``: the command-line contract.

JSON keys, exit codes 0 / 1 / 2, one-line errors without a traceback, --loop-csv, --task pose, --plot, the rich
table, and agreement with the Python API.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from repik import solve, track_pinv
from repik.cli import main
from repik.loops import Circle, Polyline
from repik.robots import PlanarArm
from repik.task import project_to_task

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
REQUIRED_KEYS = {
    "status",
    "length_deg",
    "closure_deg",
    "q_init_deg",
    "q_end_deg",
    "iterations",
    "max_tracking_error",
    "coefficients",
}
BASE = ["solve", "--arm", "1,1,1", "--circle", "1.5,0.5,0.9", "--q-init", "51.3,-34.3,-52"]


def run(capsys: pytest.CaptureFixture[str], args: list[str]) -> tuple[int, str, str]:
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


def run_json(capsys: pytest.CaptureFixture[str], args: list[str]) -> tuple[int, dict[str, object]]:
    code, out, err = run(capsys, [*args, "--json"])
    assert err == "", err
    return code, json.loads(out)


def degrees(q: np.ndarray) -> str:
    return ",".join(f"{v:.9f}" for v in np.rad2deg(q))


def entry(arm: PlanarArm, x0: np.ndarray, guess: list[float]) -> np.ndarray:
    q, ok = project_to_task(arm, np.array(guess), x0)
    assert bool(ok)
    return q


# -- the JSON contract ----------------------------------------------------------------------------------------
def test_augmented_json_contract(capsys: pytest.CaptureFixture[str]) -> None:
    code, payload = run_json(capsys, [*BASE, "--points", "90"])
    assert code == 0
    assert REQUIRED_KEYS <= set(payload)
    assert payload["status"] == "ok"
    assert isinstance(payload["iterations"], int) and payload["iterations"] >= 2
    assert payload["closure_deg"] <= 1e-8  # type: ignore[operator]
    assert payload["max_tracking_error"] < 1e-10  # type: ignore[operator]
    coeffs = np.array(payload["coefficients"])
    assert coeffs.shape == (1, 3)
    arm, loop = PlanarArm((1.0, 1.0, 1.0)), Circle((1.5, 0.5), 0.9)
    q_init = np.deg2rad(payload["q_init_deg"])  # type: ignore[arg-type]
    assert np.linalg.norm(arm.fk(q_init) - loop(0.0)) < 1e-9  # reported after the projection
    assert np.max(np.abs(np.array(payload["q_init_deg"]) - [51.3, -34.3, -52.0])) > 1e-3  # type: ignore[operator]
    np.testing.assert_allclose(payload["q_end_deg"], payload["q_init_deg"], atol=1e-8)  # type: ignore[arg-type]
    # the same numbers as the Python API
    api = solve(arm, loop, np.deg2rad([51.3, -34.3, -52.0]), points=90)
    assert payload["length_deg"] == pytest.approx(api.length_deg, rel=1e-12)  # type: ignore[union-attr]
    np.testing.assert_allclose(coeffs, api.augmentation.coefficients, atol=1e-12)  # type: ignore[union-attr]
    assert payload["iterations"] == api.iterations  # type: ignore[union-attr]


def test_pinv_json_contract(capsys: pytest.CaptureFixture[str]) -> None:
    code, payload = run_json(capsys, [*BASE, "--method", "pinv", "--points", "90"])
    assert code == 0
    assert REQUIRED_KEYS <= set(payload)
    assert payload["status"] == "ok"
    arm = PlanarArm((1.0, 1.0, 1.0))
    api = track_pinv(arm, Circle((1.5, 0.5), 0.9), np.deg2rad([51.3, -34.3, -52.0]), points=90)
    assert payload["length_deg"] == pytest.approx(api.length_deg, rel=1e-12)
    assert payload["closure_deg"] == pytest.approx(api.closure_deg, rel=1e-9)
    np.testing.assert_allclose(payload["q_end_deg"], np.rad2deg(api.q_end), atol=1e-9)  # type: ignore[arg-type]
    assert payload["coefficients"] == []


@pytest.mark.parametrize("method", ["augmented", "pinv"])
def test_failed_run_exits_1_with_the_json(capsys: pytest.CaptureFixture[str], method: str) -> None:
    """Three samples along the circle: each step is a jump of more than the bound."""
    code, payload = run_json(capsys, [*BASE, "--method", method, "--points", "3"])
    assert code == 1
    assert REQUIRED_KEYS <= set(payload)
    assert payload["status"] != "ok"
    assert "s = " in str(payload["reason"])
    assert payload["length_deg"] is None and payload["closure_deg"] is None


@pytest.mark.parametrize("method", ["augmented", "pinv"])
def test_failed_run_still_reports_the_projected_q_init(capsys: pytest.CaptureFixture[str], method: str) -> None:
    """§8: q_init_deg is the entry after projection; a failed run prints its JSON, the entry included."""
    code, payload = run_json(capsys, [*BASE, "--method", method, "--points", "3"])
    assert code == 1
    arm, loop = PlanarArm((1.0,) * 3), Circle((1.5, 0.5), 0.9)
    projected = np.rad2deg(track_pinv(arm, loop, np.deg2rad([51.3, -34.3, -52.0]), points=90).q_init)
    assert None not in payload["q_init_deg"], payload["q_init_deg"]  # type: ignore[operator]
    np.testing.assert_allclose(payload["q_init_deg"], projected, atol=1e-9)  # type: ignore[arg-type]


# -- bad input: exit 2, one line on stderr, no traceback ---------------------------------------------------------
BAD_INPUT = {
    "unknown-family": ([*BASE, "--family", "cubic"], ["--family"]),
    "q-init-count": (["solve", "--arm", "1,1,1", "--circle", "1.5,0.5,0.9", "--q-init", "51.3,-34.3"], ["--q-init"]),
    "arm-not-numeric": (
        ["solve", "--arm", "1,a,1", "--circle", "1.5,0.5,0.9", "--q-init", "51.3,-34.3,-52"],
        ["--arm"],
    ),
    "arm-non-positive": (
        ["solve", "--arm", "1,0,1", "--circle", "1.5,0.5,0.9", "--q-init", "51.3,-34.3,-52"],
        ["--arm"],
    ),
    "no-loop": (["solve", "--arm", "1,1,1", "--q-init", "51.3,-34.3,-52"], ["--circle", "--loop-csv"]),
    "two-loops": ([*BASE, "--loop-csv", "square.csv"], ["--circle", "--loop-csv"]),
    "out-of-reach": (["solve", "--arm", "1,1,1", "--circle", "3.5,0.5,0.9", "--q-init", "51.3,-34.3,-52"], ["loop"]),
    "q-init-far": (["solve", "--arm", "1,1,1", "--circle", "1.5,0.5,0.9", "--q-init", "0,0,0"], ["q-init", "q_init"]),
    "missing-csv": (["solve", "--arm", "1,1,1", "--loop-csv", "no/such/file.csv", "--q-init", "0,0,0"], ["file.csv"]),
    "radius": (["solve", "--arm", "1,1,1", "--circle", "1.5,0.5,-1", "--q-init", "51.3,-34.3,-52"], ["--circle"]),
    "circle-count": (["solve", "--arm", "1,1,1", "--circle", "1.5,0.5", "--q-init", "51.3,-34.3,-52"], ["--circle"]),
    "method": ([*BASE, "--method", "jacobian-transpose"], ["--method"]),
    "task": ([*BASE, "--task", "orientation"], ["--task"]),
    "pose-without-orientation": (
        ["solve", "--arm", "1,1,1,1", "--task", "pose", "--circle", "1.8,0.6,0.5", "--q-init", "0,0,0,0"],
        ["--orientation"],
    ),
    "unknown-option": ([*BASE, "--bogus"], ["--bogus"]),
    "points-not-an-integer": ([*BASE, "--points", "many"], ["--points"]),
    "points-too-few": ([*BASE, "--points", "2"], ["points"]),
}


@pytest.mark.parametrize("case", sorted(BAD_INPUT))
def test_bad_input_exits_2_with_one_line(capsys: pytest.CaptureFixture[str], case: str) -> None:
    args, names = BAD_INPUT[case]
    code, out, err = run(capsys, args)
    assert code == 2, (out, err)
    assert out == ""
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("repik: error:")
    assert any(name in lines[0] for name in names), lines[0]


def test_no_arguments_prints_the_usage(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, [])
    assert "Usage" in out and "solve" in out
    assert code in (0, 2)
    assert "Traceback" not in err
    # no empty error line: either nothing on stderr or a message that says something
    for line in err.strip().splitlines():
        assert line.split("error:", 1)[-1].strip(), err


@pytest.mark.slow
def test_the_script_exits_2_without_a_traceback() -> None:
    """The same through a real process (the console script calls main and exits with its code)."""
    code = "import sys; from repik.cli import main; sys.exit(main())"
    for args in ([*BASE, "--family", "cubic"], [*BASE, "--bogus"]):
        proc = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, timeout=120)
        assert proc.returncode == 2, proc.stderr
        assert "Traceback" not in proc.stderr
        assert len(proc.stderr.strip().splitlines()) == 1


# -- loops from CSV, pose task ---------------------------------------------------------------------------------
SQUARE = [(2.0, 0.0), (2.0, 1.0), (1.0, 1.0), (1.0, 0.0)]


def test_loop_csv_square(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    csv = tmp_path / "square.csv"
    csv.write_text("x,y\n" + "\n".join(f"{x},{y}" for x, y in SQUARE) + "\n")
    arm = PlanarArm((1.0, 1.0, 1.0))
    q0 = entry(arm, np.array(SQUARE[0]), [0.5, -0.5, -0.5])
    args = ["solve", "--arm", "1,1,1", "--loop-csv", str(csv), "--q-init", degrees(q0), "--points", "120"]
    code, payload = run_json(capsys, args)
    assert code == 0, payload.get("reason")
    assert payload["closure_deg"] <= 1e-8  # type: ignore[operator]
    np.testing.assert_allclose(arm.fk(np.deg2rad(payload["q_init_deg"])), SQUARE[0], atol=1e-9)  # type: ignore[arg-type]
    q_given = np.deg2rad([float(v) for v in degrees(q0).split(",")])  # what the command line received
    api = solve(arm, Polyline(np.array(SQUARE)), q_given, points=120)
    assert payload["length_deg"] == pytest.approx(api.length_deg, rel=1e-12)  # type: ignore[union-attr]
    code, pinv = run_json(capsys, [*args, "--method", "pinv"])
    assert code == 0 and pinv["status"] == "ok"


def test_pose_task_with_orientation(capsys: pytest.CaptureFixture[str]) -> None:
    arm = PlanarArm((1.0, 1.0, 1.0, 1.0), task="pose")
    orientation_deg = 12.0
    loop = Circle((1.8, 0.6), 0.5, orientation=math.radians(orientation_deg))
    q0 = entry(arm, loop(0.0), [0.5, -0.3, -0.3, 0.3])
    args = ["solve", "--arm", "1,1,1,1", "--task", "pose", "--orientation", str(orientation_deg)]
    args += ["--circle", "1.8,0.6,0.5", "--q-init", degrees(q0), "--points", "90"]
    for method in ("augmented", "pinv"):
        code, payload = run_json(capsys, [*args, "--method", method])
        assert code == 0, payload.get("reason")
        for key in ("q_init_deg", "q_end_deg"):
            total = float(np.sum(payload[key]))  # type: ignore[arg-type]
            assert math.cos(math.radians(total - orientation_deg)) == pytest.approx(1.0, abs=1e-12)
        if method == "augmented":
            assert np.array(payload["coefficients"]).shape == (1, 4)
            assert payload["closure_deg"] <= 1e-8  # type: ignore[operator]


def test_pose_task_with_an_orientation_column(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    csv = tmp_path / "pose.csv"
    csv.write_text("x,y,orientation_deg\n" + "\n".join(f"{x},{y},-20" for x, y in SQUARE) + "\n")
    arm = PlanarArm((1.0, 1.0, 1.0, 1.0), task="pose")
    q0 = entry(arm, np.array([*SQUARE[0], math.radians(-20.0)]), [0.5, -0.3, -0.3, 0.3])
    args = ["solve", "--arm", "1,1,1,1", "--task", "pose", "--loop-csv", str(csv), "--q-init", degrees(q0)]
    code, payload = run_json(capsys, [*args, "--points", "120"])
    assert code == 0, payload.get("reason")
    assert math.cos(math.radians(float(np.sum(payload["q_end_deg"])) + 20.0)) == pytest.approx(1.0, abs=1e-12)  # type: ignore[arg-type]


# -- pictures and the readable table ---------------------------------------------------------------------------
@pytest.mark.parametrize("method", ["augmented", "pinv"])
def test_plot_writes_a_png(capsys: pytest.CaptureFixture[str], tmp_path: Path, method: str) -> None:
    png = tmp_path / f"{method}.png"
    code, payload = run_json(capsys, [*BASE, "--method", method, "--points", "60", "--plot", str(png)])
    assert code == 0 and payload["status"] == "ok"
    assert png.read_bytes()[:8] == PNG_SIGNATURE
    assert png.stat().st_size > 5000


def test_table_output_without_json(capsys: pytest.CaptureFixture[str]) -> None:
    code, payload = run_json(capsys, [*BASE, "--points", "60"])
    code_table, out, err = run(capsys, [*BASE, "--points", "60"])
    assert code == code_table == 0
    assert err == ""
    with pytest.raises(json.JSONDecodeError):
        json.loads(out)
    for label in ("status", "q_init", "q_end", "loop length", "closure", "iterations"):
        assert label in out
    assert "ok" in out
    assert f"{payload['length_deg']:.3f}" in out
    assert "k3(q) =" in out  # the fitted augmenting function, as in eq. (42)


def test_demo_writes_the_picture(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    png = tmp_path / "demo.png"
    code, out, err = run(capsys, ["demo", "--plot", str(png)])
    assert code == 0, err
    assert png.read_bytes()[:8] == PNG_SIGNATURE
    assert "242.3" in out  # the paper's figure, printed beside ours
    assert "k3(q)" in out and "k4(q)" in out
    # the demo's loop is the algorithm's: 4 links, circle (2.5, 0.5), R = 1.25, the shortest entry
    api = solve(PlanarArm((1.0,) * 4), Circle((2.5, 0.5), 1.25), np.deg2rad([28.3, -6.7, -21.6, -20.0]))
    assert f"{api.length_deg:.2f}" in out  # type: ignore[union-attr]
    assert abs(api.length_deg - 242.3) / 242.3 < 0.015  # type: ignore[union-attr]


@pytest.mark.slow
def test_the_cli_needs_only_the_core_dependencies() -> None:
    """``make demo`` installs repik without the test extras: importing the CLI must not need click (typer >= 0.2x
    vendors it; click came only through dask), dask, pyarrow, or load the heavy libraries eagerly."""
    import subprocess
    import sys

    code = (
        "import sys, repik.cli\n"
        "heavy = [m for m in ('click', 'dask', 'distributed', 'pyarrow') if m in sys.modules]\n"
        "print(','.join(heavy))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == ""
