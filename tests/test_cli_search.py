"""``repik search`` and ``repik reproduce`` from the command line."""

from __future__ import annotations

import json

import pytest

from repik.cli import main


def run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.slow
def test_search_five_links_default_settings(capsys: pytest.CaptureFixture[str]) -> None:
    """Acceptance: best.length_deg <= 139 (the paper's best) with the default settings."""
    code, out, _ = run(capsys, "search", "--arm", "1,1,1,1,1", "--circle", "1.5,0.5,0.9", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["best"]["length_deg"] <= 139.0
    assert data["best"]["closure_deg"] <= 1e-8
    assert data["worst"]["length_deg"] >= data["best"]["length_deg"]
    assert data["generated"] >= data["accepted"] >= data["passed"] > 0
    assert len(data["best"]["q_init_deg"]) == 5


@pytest.mark.slow
def test_search_small_run_json_and_plot(capsys: pytest.CaptureFixture[str], tmp_path) -> None:
    png = tmp_path / "search.png"
    code, out, _ = run(
        capsys,
        "search",
        "--arm",
        "1,1,1",
        "--circle",
        "1.5,0.5,0.9",
        "--samples",
        "30",
        "--refine",
        "1",
        "--points",
        "120",
        "--json",
        "--plot",
        str(png),
    )
    assert code == 0
    data = json.loads(out)
    assert set(data) >= {"best", "worst", "generated", "accepted", "passed"}
    assert set(data["best"]) >= {"length_deg", "q_init_deg", "closure_deg"}
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_search_grid_method_and_table(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(
        capsys,
        "search",
        "--arm",
        "1,1,1",
        "--circle",
        "1.5,0.5,0.9",
        "--method",
        "grid",
        "--grid-step",
        "10",
        "--refine",
        "0",
        "--points",
        "120",
    )
    assert code == 0
    assert "generated / accepted / passed" in out
    assert "72 /" in out  # 36 grid values x 2 elbow branches


@pytest.mark.slow
def test_search_on_a_urdf_pendulum(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(
        capsys,
        "search",
        "--urdf",
        "pendulum3",
        "--tip",
        "tip",
        "--axes",
        "xy",
        "--circle",
        "1.5,0.5,0.9",
        "--samples",
        "12",
        "--refine",
        "0",
        "--points",
        "90",
        "--json",
    )
    assert code in (0, 1)
    data = json.loads(out)
    assert data["generated"] == 12


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--samples", "0"], "--samples"),
        (["--family", "cubic"], "--family"),
        (["--method", "spiral"], "--method"),
        (["--refine", "-1"], "--refine"),
    ],
)
def test_search_bad_input_is_one_line_exit_2(capsys: pytest.CaptureFixture[str], args: list[str], needle: str) -> None:
    code, _, err = run(capsys, "search", "--arm", "1,1,1", "--circle", "1.5,0.5,0.9", *args)
    assert code == 2
    assert needle in err
    assert len(err.strip().splitlines()) == 1
    assert "Traceback" not in err


def test_search_loop_out_of_reach_at_s0(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "search", "--arm", "1,1,1", "--circle", "3.5,0.5,0.4")
    assert code == 2
    assert "workspace" in err and len(err.strip().splitlines()) == 1


@pytest.mark.slow
def test_reproduce_table1_acceptance(capsys: pytest.CaptureFixture[str], tmp_path) -> None:
    """Acceptance: shortest loops no longer than 239, 171, 139 deg; longest >= 1.3 x shortest for n = 4, 5. For
    n = 3 the longest loop free of self-collision is 1.19 x the shortest since the motion between samples is
    checked (links 1 and 3 of the longer loops cross between samples): >= 1.15 x."""
    code, out, _ = run(capsys, "reproduce", "table1", "--out", str(tmp_path), "--json")
    assert code == 0
    rows = {r["n"]: r for r in json.loads(out)["table1"]["rows"]}
    for n, bound in ((3, 239.0), (4, 171.0), (5, 139.0)):
        assert rows[n]["shortest_length_deg"] <= bound
        assert rows[n]["longest_length_deg"] >= (1.15 if n == 3 else 1.3) * rows[n]["shortest_length_deg"]
    assert (tmp_path / "table1.md").exists() and (tmp_path / "table1.csv").exists()


@pytest.mark.slow
def test_reproduce_table2_matches_the_paper(capsys: pytest.CaptureFixture[str], tmp_path) -> None:
    code, out, _ = run(capsys, "reproduce", "table2", "--out", str(tmp_path), "--samples", "20", "--json")
    assert code == 0
    rows = {r["n"]: r for r in json.loads(out)["table2"]["rows"]}
    assert abs(rows[3]["length_deg"] / 238.1 - 1) < 0.01
    assert abs(rows[4]["length_deg"] / 170.4 - 1) < 0.01
    for got, want in zip(rows[3]["q1_deg"], (56, -45.2, -41.7), strict=True):
        assert abs(got - want) < 1.0


@pytest.mark.slow
def test_reproduce_fig2_covers_the_radii_and_is_nearly_linear(capsys: pytest.CaptureFixture[str], tmp_path) -> None:
    code, out, _ = run(capsys, "reproduce", "fig2", "--out", str(tmp_path), "--samples", "30", "--json")
    assert code == 0
    fig2 = json.loads(out)["fig2"]
    radii = fig2["radii"]
    assert radii[0] == pytest.approx(0.25)
    assert fig2["reach_limit"] - radii[-1] < 0.02  # up to the reach limit of the whole circle
    assert fig2["slope_deg_per_unit"] > 0
    assert fig2["r_squared"] > 0.95
    assert (tmp_path / "fig2.png").read_bytes()[:4] == b"\x89PNG"


def test_reproduce_rejects_unknown_target_and_zero_samples(capsys: pytest.CaptureFixture[str], tmp_path) -> None:
    code, _, err = run(capsys, "reproduce", "table9", "--out", str(tmp_path))
    assert code == 2 and "table9" in err
    code, _, err = run(capsys, "reproduce", "table1", "--out", str(tmp_path), "--samples", "0")
    assert code == 2 and "--samples" in err


@pytest.mark.slow
def test_search_on_cycle_time_reports_both_objectives(capsys: pytest.CaptureFixture[str]) -> None:
    args = ["search", "--arm", "1,1,1", "--circle", "1.5,0.5,0.9", "--samples", "60", "--refine", "2"]
    unit = ["--vmax", "1", "--amax", "1"]  # a planar arm has no rate limits of its own
    code, out, _ = run(capsys, *args, "--points", "180", "--objective", "cycle-time", *unit, "--json")
    assert code == 0
    data = json.loads(out)
    assert data["objective"] == "cycle-time"
    best, shortest = data["best"], data["shortest"]
    assert best["cycle_time_s"] < shortest["cycle_time_s"] and shortest["length_deg"] < best["length_deg"]
    code, out, _ = run(capsys, *args, "--points", "180", *unit)
    assert code == 0 and "best loop: cycle time [s]" in out and "objective" in out
    code, out, _ = run(capsys, *args, "--points", "180", "--json")  # no limits: the loops are not timed
    assert code == 0 and json.loads(out)["best"]["cycle_time_s"] is None
    code, _, err = run(capsys, *args, "--objective", "cycle-time")
    assert code == 2 and err.startswith("repik: error: --vmax: ")


@pytest.mark.parametrize(
    ("extra", "option"), [(["--objective", "speed"], "--objective"), (["--vmax", "1,2"], "--vmax")]
)
def test_search_bad_objective_or_limits(capsys: pytest.CaptureFixture[str], extra: list[str], option: str) -> None:
    code, out, err = run(capsys, "search", "--arm", "1,1,1", "--circle", "1.5,0.5,0.9", *extra)
    assert code == 2 and out == "" and err.startswith(f"repik: error: {option}: ")


def test_search_compare_optimal_and_sampling_in_the_json(capsys: pytest.CaptureFixture[str]) -> None:
    """--compare-optimal: the best loop against the optima through its entry and with a free entry; the JSON
    says how the entries were drawn."""
    args = ["search", "--arm", "1,1,1,1", "--circle", "1.5,0.5,0.9", "--samples", "12", "--refine", "0"]
    code, out, _ = run(capsys, *args, "--points", "90", "--compare-optimal", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["sampling"] == {"method": "projection", "candidates": 12, "draws": 12}  # no limits: plain draws
    opt = data["optimum"]
    assert opt["search_length_deg"] == pytest.approx(data["best"]["length_deg"])
    for key in ("entry_fixed", "free_entry"):
        assert opt[key]["length_deg"] <= data["best"]["length_deg"] + 1e-6
        assert opt[key]["search_above_percent"] >= -1e-6
    assert opt["free_entry"]["length_deg"] <= opt["entry_fixed"]["length_deg"] + 1e-6
