"""``repik optimal`` and ``repik compare``: JSON contracts, tables, plots, exit codes."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from repik import optimal_loop, solve, track_drift_compensated, track_pinv
from repik.cli import main
from repik.loops import Circle
from repik.robots import PlanarArm

ARM3 = ("--arm", "1,1,1", "--circle", "1.5,0.5,0.9")
Q3 = "51,-34,-52"


def run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, Any, str]:
    code = main(list(args))
    out = capsys.readouterr()
    try:
        payload = json.loads(out.out)
    except json.JSONDecodeError:
        payload = out.out
    return code, payload, out.err


# -- repik optimal ---------------------------------------------------------------------------------------
def test_optimal_json_contract(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path_csv = tmp_path / "loop.csv"
    code, p, _ = run(capsys, "optimal", *ARM3, "--q-init", Q3, "--points", "60", "--json", "--path-csv", str(path_csv))
    assert code == 0
    for key in ("length_deg", "q_init_deg", "closure_deg", "max_tracking_error", "optimality"):
        assert key in p
    assert p["status"] == "ok" and p["method"] == "optimal" and p["points"] == 60
    assert p["closure_deg"] <= 1e-9 and p["max_tracking_error"] <= 1e-9 and p["optimality"] <= 1e-9
    assert p["acceptable"] is True
    api = optimal_loop(PlanarArm((1.0,) * 3), Circle((1.5, 0.5), 0.9), points=60, starts=np.deg2rad([51, -34, -52]))
    assert p["length_deg"] == pytest.approx(api.length_deg, abs=1e-10)
    np.testing.assert_allclose(p["q_init_deg"], np.rad2deg(api.q_init), atol=1e-10)
    assert p["start"]["initial_length_deg"] >= p["length_deg"]
    assert len(p["starts"]) == 2
    # the written loop: 61 samples, first = last, on the circle
    rows = list(csv.reader(path_csv.read_text().splitlines()))
    assert rows[0] == ["s", "q1_deg", "q2_deg", "q3_deg"]
    q = np.deg2rad(np.array([[float(v) for v in r[1:]] for r in rows[1:]]))
    assert q.shape == (61, 3) and np.array_equal(q[0], q[-1])
    s = np.array([float(r[0]) for r in rows[1:]])
    x = np.stack([1.5 + 0.9 * np.cos(2 * np.pi * s), 0.5 + 0.9 * np.sin(2 * np.pi * s)], axis=-1)
    assert np.abs(PlanarArm((1.0,) * 3).fk(q) - x).max() < 1e-9


@pytest.mark.slow
def test_optimal_default_search_and_table(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    png = tmp_path / "opt.png"
    code, out, _ = run(capsys, "optimal", *ARM3, "--points", "40", "--search-entries", "6", "--plot", str(png))
    # the shortest loop of this circle brings links 1 and 3 into contact between two samples (the optimum is not
    # optimised against self-collision, only checked): the motion between samples is checked since this round
    assert code == 1 and "self_collision" in out and "between samples" in out
    assert "loop length [deg]" in out and "optimality" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_optimal_fix_entry(capsys: pytest.CaptureFixture[str]) -> None:
    code, p, _ = run(capsys, "optimal", *ARM3, "--q-init", Q3, "--points", "40", "--fix-entry", "--json")
    assert code == 0 and p["fix_entry"] is True
    np.testing.assert_allclose(p["q_init_deg"], [51.2, -34.1, -52.2], atol=0.1)  # the projected entry


def test_optimal_unfinished_run_exits_1_with_json(capsys: pytest.CaptureFixture[str]) -> None:
    code, p, _ = run(capsys, "optimal", *ARM3, "--q-init", Q3, "--points", "40", "--max-iterations", "1", "--json")
    assert code == 1
    assert p["status"] == "max_iterations" and p["optimality"] > 1e-9
    assert p["length_deg"] < p["start"]["initial_length_deg"]


# -- repik compare ---------------------------------------------------------------------------------------
@pytest.mark.slow
def test_compare_json_rows_and_plot(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    png = tmp_path / "cmp.png"
    code, p, _ = run(
        capsys, "compare", *ARM3, "--q-init", Q3, "--points", "60", "--gain", "0,10",
        "--families", "linear,diagonal-quadratic", "--search-entries", "4", "--json", "--plot", str(png),
    )  # fmt: skip
    assert code == 0
    inputs = p["inputs"]
    assert inputs["arm"] == [1.0, 1.0, 1.0] and inputs["circle"] == [1.5, 0.5, 0.9] and inputs["points"] == 60
    assert inputs["gains"] == [0.0, 10.0] and inputs["families"] == ["linear", "diagonal-quadratic"]
    labels = [r["label"] for r in p["methods"]]
    assert labels == [
        "pinv (eq. 4)",
        "drift compensation k=0",
        "drift compensation k=10",
        "augmented linear",
        "augmented diagonal-quadratic",
        "optimal, entry fixed",
        "optimal, free entry",
    ]
    rows = {r["label"]: r for r in p["methods"]}
    for r in p["methods"]:
        assert r["status"] == "ok"
        for key in ("length_deg", "closure_deg", "max_joint_step_deg", "max_tracking_error", "time_s"):
            assert np.isfinite(r[key]), (r["label"], key)
        assert 0 < r["max_joint_step_deg"] < 10
    # each row is what the library gives for the same entry and samples
    arm, loop, q0 = PlanarArm((1.0,) * 3), Circle((1.5, 0.5), 0.9), np.deg2rad([51, -34, -52])
    assert rows["pinv (eq. 4)"]["length_deg"] == pytest.approx(track_pinv(arm, loop, q0, points=60).length_deg)
    assert rows["drift compensation k=0"]["length_deg"] == pytest.approx(rows["pinv (eq. 4)"]["length_deg"])
    dc = track_drift_compensated(arm, loop, q0, gain=10.0, points=60)
    assert rows["drift compensation k=10"]["closure_deg"] == pytest.approx(dc.closure_deg)
    assert rows["augmented linear"]["length_deg"] == pytest.approx(solve(arm, loop, q0, points=60).length_deg)
    # the yardsticks: closed, and never longer than the closed loops they start from
    fixed, free = rows["optimal, entry fixed"], rows["optimal, free entry"]
    assert fixed["closure_deg"] <= 1e-9 and free["closure_deg"] <= 1e-9
    np.testing.assert_allclose(fixed["q_init_deg"], rows["augmented linear"]["q_init_deg"], atol=1e-9)
    assert fixed["length_deg"] <= min(rows[f"augmented {f}"]["length_deg"] for f in inputs["families"])
    assert free["length_deg"] <= fixed["length_deg"]
    assert rows["drift compensation k=10"]["closure_deg"] < rows["pinv (eq. 4)"]["closure_deg"]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p["plot"] == str(png)


@pytest.mark.slow
def test_compare_table_and_default_entry(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(
        capsys, "compare", *ARM3, "--points", "40", "--families", "linear", "--search-entries", "16"
    )  # fmt: skip
    assert code == 0
    for text in ("pinv (eq. 4)", "drift compensation k=10", "augmented linear", "optimal, free entry", "[deg]"):
        assert text in out
    assert "random entries (seed 0)" in out


@pytest.mark.slow
def test_compare_on_a_urdf_arm(capsys: pytest.CaptureFixture[str]) -> None:
    """The 7-joint Panda on a spatial circle through its ready pose (position task, redundancy 4)."""
    from repik.loops import Circle3D
    from repik.robots.urdf import UrdfArm, packaged_urdf

    q_ready = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.78])
    x0 = UrdfArm(packaged_urdf("panda"), "panda_link8").fk(q_ready)
    center = x0 - 0.1 * Circle3D((0, 0, 0), (0.0, 1.0, 1.0), 0.1).start_direction
    spec = ",".join(f"{v:.15g}" for v in (*center, 0.0, 1.0, 1.0, 0.1))
    q_deg = ",".join(f"{v:.12g}" for v in np.rad2deg(q_ready))
    code, p, _ = run(
        capsys, "compare", "--urdf", "panda", "--tip", "panda_link8", "--circle3d", spec, f"--q-init={q_deg}",
        "--points", "60", "--families", "linear", "--search-entries", "4", "--json",
    )  # fmt: skip
    assert code == 0
    rows = {r["label"]: r for r in p["methods"]}
    assert all(r["status"] == "ok" and r["acceptable"] for r in p["methods"])
    fixed, free = rows["optimal, entry fixed"], rows["optimal, free entry"]
    assert free["length_deg"] <= fixed["length_deg"] <= rows["augmented linear"]["length_deg"]
    assert fixed["max_tracking_error"] <= 1e-9 and free["max_tracking_error"] <= 1e-9
    assert p["inputs"]["urdf"] == "panda" and p["inputs"]["arm"] is None


# -- bad input -------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("args", "option"),
    [
        (("compare", *ARM3, "--q-init", Q3, "--gain", "-1"), "--gain"),
        (("compare", *ARM3, "--q-init", Q3, "--gain", "fast"), "--gain"),
        (("compare", *ARM3, "--q-init", Q3, "--families", "cubic"), "--families"),
        (("compare", *ARM3, "--q-init", "1,2"), "--q-init"),
        (("compare", *ARM3, "--q-init", "0,0,0"), "--q-init"),  # does not reach x(0)
        (("compare", *ARM3, "--points", "2"), "--points"),
        (("compare", "--circle", "1.5,0.5,0.9"), "--arm"),
        (("optimal", *ARM3, "--starts", "0"), "--starts"),
        (("optimal", *ARM3, "--search-entries", "-1"), "--search-entries"),
        (("optimal", *ARM3, "--search-entries", "0"), "--search-entries"),
        (("optimal", *ARM3, "--gtol", "0"), "--gtol"),
        (("optimal", *ARM3, "--q-init", "0,0,0"), "--q-init"),
        (("optimal", "--arm", "1,1,1", "--circle", "9,9,1"), "--circle"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(
    capsys: pytest.CaptureFixture[str], args: tuple[str, ...], option: str
) -> None:
    code, _, err = run(capsys, *args)
    assert code == 2
    assert err.startswith(f"repik: error: {option}")
    assert err.count("\n") == 1
