"""Malformed and extreme input, one row per case: the CLI exits 2 with one line naming the option (nothing
written), the API raises InvalidArgumentError naming the argument; sizes are refused by their memory estimate
before anything is allocated."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from repik import InvalidArgumentError, optimal_loop, solve, solve_many, track_pinv
from repik.cli import main
from repik.compare import compare
from repik.entry import search
from repik.families import FAMILIES
from repik.limits import MEMORY_LIMIT_ENV, check_bytes, grid_cells, memory_limit, tracking_batch_limit
from repik.loops import Circle, Ellipse, Polyline
from repik.robots import PlanarArm, UrdfArm
from repik.robots.urdf import packaged_urdf

A = ["--arm", "1,1,1", "--circle", "1.5,0.5,0.9"]
Q = ["--q-init", "51,-34,-52"]
PANDA = ["--urdf", "panda", "--tip", "panda_link8", "--q-init", "0,0,0,-90,0,90,45"]
ARM = PlanarArm((1.0, 1.0, 1.0))
LOOP = Circle((1.5, 0.5), 0.9)
Q0 = np.deg2rad([51.0, -34.0, -52.0])

CSV = {
    "hdr2col.csv": b"x,y,orientation_deg\n1,0\n0,1\n-1,0\n",
    "binary.csv": bytes(range(256)) * 2,
    "nul.csv": b"2.4,0.5\x00\n1.5,1.4\n0.6,0.5\n",
    "one.csv": b"2.4,0.5\n",
    "closed3.csv": b"2.4,0.5\n1.5,1.4\n2.4,0.5\n",
    "hdr3.csv": b"x,y\n2.4,0.5,1\n1.5,1.4,1\n0.6,0.5,1\n",
    "unknown.csv": b"x,y,w\n2.4,0.5,1\n1.5,1.4,1\n0.6,0.5,1\n",
    "nan.csv": b"2.4,0.5\nnan,1.4\n0.6,0.5\n",
    "spatial2.csv": b"x,y,z\n0.3,0,0.5\n0.3,0.1,0.5\n",
    "bom.csv": b"\xef\xbb\xbfx,y\n2.4,0.5\n1.5,1.4\n0.6,0.5\n1.5,-0.4\n",
}

#: (argv, the start of the error line after "repik: error: ")
CLI_ERRORS = [
    # sizes refused by their estimate (names the option, the value and the estimate)
    (["search", *A, "--method", "grid", "--grid-step", "1e-6", "--points", "36"], "--grid-step: 1e-06 would make"),
    (["search", "--arm", "1,1,1,1,1", "--circle", "2.5,0.5,1", "--method", "grid", "--grid-step", "0.01"],
     "--grid-step: 0.01 would make 4.67e+13 grid cells"),
    (["solve", *A, *Q, "--points", "10000000000"], "--points: 1e+10 would make"),
    (["search", *A, "--points", "10000000000"], "--points: 1e+10 would make"),
    (["optimal", *A, "--points", "10000000000"], "--points: 1e+10 would make"),
    (["compare", *A, "--points", "10000000000"], "--points: 1e+10 would make"),
    (["search", *A, "--samples", "10000000000"], "--samples: 1e+10 would make"),
    (["optimal", *A, "--search-entries", "10000000000"], "--search-entries: 1e+10 would make"),
    (["solve", *A, *Q, "--max-iterations", "10000000000"], "--max-iterations: 1e+10 would make"),
    (["solve", *A, *Q, "--region-size", "10000000000"], "--region-size: 1e+10 would make"),
    # seeds
    (["search", *A, "--seed", "-1"], "--seed: must be at least 0"),
    (["optimal", *A, "--seed", "-1"], "--seed: must be at least 0"),
    (["compare", *A, "--seed", "-1"], "--seed: must be at least 0"),
    # output paths, checked before the work
    (["solve", *A, *Q, "--plot", "/nonexistent/p.png"], "--plot: the directory /nonexistent does not exist"),
    (["solve", *A, *Q, "--plot", "out.xyz"], "--plot: expected a file name ending in .png"),
    (["search", *A, "--plot", "/nonexistent/p.png"], "--plot: the directory"),
    (["optimal", *A, "--plot", "out.xyz"], "--plot: expected a file name ending in .png"),
    (["compare", *A, "--plot", "/nonexistent/p.png"], "--plot: the directory"),
    (["demo", "--plot", "out.xyz"], "--plot: expected a file name ending in .png"),
    (["demo", "--plot", "/nonexistent/p.png"], "--plot: the directory"),
    (["optimal", *A, "--path-csv", "/nonexistent/p.csv"], "--path-csv: the directory"),
    (["optimal", *A, "--path-csv", "p.txt"], "--path-csv: expected a file name ending in .csv"),
    (["solve", *A, *Q, "--plot", "/tmp"], "--plot: /tmp is a directory"),
    (["solve", *A, *Q, "--plot", "outnoext"], "--plot: expected a file name ending in .png, got outnoext"),
    # CSV loops
    (["solve", "--arm", "1,1,1", "--loop-csv", "hdr2col.csv", *Q], "--loop-csv: hdr2col.csv: row 2 has 2 column(s)"),
    (["solve", "--arm", "1,1,1", "--loop-csv", "binary.csv", *Q], "--loop-csv: binary.csv is not a UTF-8 text file"),
    (["solve", "--arm", "1,1,1", "--loop-csv", "nul.csv", *Q], "--loop-csv: nul.csv is not a text file"),
    (["solve", "--arm", "1,1,1", "--loop-csv", "one.csv", *Q],
     "--loop-csv: one.csv: a closed polyline needs at least 3 waypoints, got 1"),
    (["solve", "--arm", "1,1,1", "--loop-csv", "closed3.csv", *Q],
     "--loop-csv: closed3.csv: a closed polyline needs at least 3 waypoints, got 2 distinct ones"),
    (["solve", "--arm", "1,1,1", "--loop-csv", "hdr3.csv", *Q], "--loop-csv: hdr3.csv: row 2 has 3 column(s)"),
    (["solve", "--arm", "1,1,1", "--loop-csv", "unknown.csv", *Q], "--loop-csv: unknown.csv: unknown column(s) w"),
    (["solve", "--arm", "1,1,1", "--loop-csv", "nan.csv", *Q], "--loop-csv: nan.csv: row 2 has a NaN"),
    (["solve", "--arm", "1,1,1", "--loop-csv", ".", *Q], "--loop-csv: . is a directory"),
    (["solve", *PANDA, "--loop-csv", "spatial2.csv"],
     "--loop-csv: spatial2.csv: a closed loop needs at least 3 waypoints, got 2"),
    # one parser for comma lists
    (["solve", "--arm", "1,,1,1", "--circle", "1.5,0.5,0.9", *Q], "--arm: field 2 of '1,,1,1' is empty"),
    (["solve", "--arm", "1,1,1", "--circle", "1.5,,0.5,0.9", *Q], "--circle: field 2 of '1.5,,0.5,0.9' is empty"),
    (["solve", *A, "--q-init", "51,,-34,-52"], "--q-init: field 2 of '51,,-34,-52' is empty"),
    (["solve", *A, "--q-init", "51,-34,nan"], "--q-init: field 3 of '51,-34,nan' is not a finite number"),
    (["solve", *A, "--q-init", "51,-34"], "--q-init: expected 3 numbers, got 2"),
    (["compare", *A, *Q, "--gain", "0.5,,1"], "--gain: field 2 of '0.5,,1' is empty"),
    (["compare", *A, *Q, "--families", "linear,,harmonic"], "--families: field 2 of 'linear,,harmonic' is empty"),
    (["solve", "--arm", "1,1,1", "--circle", "1.5,0.5,0.9,", *Q], "--circle: field 4 of '1.5,0.5,0.9,' is empty"),
    # joint limits, units and names in messages
    (["search", *A, "--joint-limit", "nan"], "--joint-limit: must be a positive finite number of degrees, got nan"),
    (["search", *A, "--joint-limit", "-5"], "--joint-limit: must be a positive finite number of degrees"),
    (["solve", *A, *Q, "--delta", "-1"], "--delta: must be a non-negative number of degrees, got -1"),
    (["solve", *A, *Q, "--delta", "nan"], "--delta: must be a non-negative number of degrees, got nan"),
    (["solve", "--arm", "1,1,1", "--task", "pose", "--circle", "1.5,0.5,0.9", "--orientation", "nan", *Q],
     "--orientation: must be finite"),
    (["solve", "--urdf", "panda", "--tip", "panda_link8", "--circle3d", "0.3,0,0.5,0,0,0,0.1",
      "--q-init", "0,0,0,-90,0,90,45"], "--circle3d: the normal NX,NY,NZ must not be zero"),
    (["solve", "--urdf", "panda", "--tip", "panda_link8", "--circle3d", "0.3,0,0.5,0,0,1e300,0.1",
      "--q-init", "0,0,0,-90,0,90,45"], "--circle3d: the normal NX,NY,NZ has a value of magnitude"),
    (["search", *A, "--method", "grid", "--grid-step", "0"], "--grid-step: must be positive"),
    (["search", *A, "--family", "cubic"], "--family: unknown family 'cubic'; choose one of"),
    (["solve", *A, *Q, "--family", "all"], "--family: unknown family 'all'"),
    # magnitudes that overflow
    (["solve", "--arm", "1e300,1,1", "--circle", "1.5,0.5,0.9", *Q], "--arm: has a value of magnitude 1e+300"),
    (["solve", "--arm", "1,1,1", "--circle", "1e300,0.5,0.9", *Q], "--circle: the centre CX,CY has a value of"),
    (["reproduce", "fig2", "--seed", "-1", "--out", "rep"], "--seed: must be at least 0"),
    (["reproduce", "fig2", "--samples", "100000000000", "--out", "rep"], "--samples: 1e+11 would make"),
    # usage
    ([], "no command given"),
]  # fmt: skip


@pytest.fixture
def workdir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    for name, data in CSV.items():
        (tmp_path / name).write_bytes(data)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    capsys.readouterr()
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize(("argv", "message"), CLI_ERRORS, ids=lambda v: " ".join(v)[:60] if isinstance(v, list) else "")
def test_cli_bad_input_is_one_line_and_writes_nothing(argv, message, workdir, capsys) -> None:  # type: ignore[no-untyped-def]
    before = sorted(p.name for p in workdir.iterdir())
    code, _, err = run(argv, capsys)
    assert code == 2
    lines = err.strip("\n").split("\n")
    assert len(lines) == 1, err
    assert lines[0].startswith(f"repik: error: {message}"), lines[0]
    assert sorted(p.name for p in workdir.iterdir()) == before


def test_cli_bom_csv_is_read(workdir, capsys) -> None:  # type: ignore[no-untyped-def]
    code, out, err = run(["solve", "--arm", "1,1,1", "--loop-csv", "bom.csv", *Q, "--points", "36", "--json"], capsys)
    assert code in (0, 1), err
    assert json.loads(out)["points"] == 36


def test_cli_keeps_the_given_entry_when_singular_at_the_start(workdir, capsys) -> None:  # type: ignore[no-untyped-def]
    for method in ("augmented", "pinv"):
        argv = ["solve", "--arm", "1,1,1", "--circle", "2.5,0,0.5", "--q-init", "0,0,0", "--json", "--method", method,
                "--points", "36", "--plot", f"{method}.png"]  # fmt: skip
        code, out, _ = run(argv, capsys)
        payload = json.loads(out)
        assert code == 1 and payload["status"].startswith("singular")
        assert payload["q_init_deg"] == [0.0, 0.0, 0.0]
        assert (workdir / f"{method}.png").stat().st_size > 0  # the picture of a run with no path: the loop alone


# -- URDF -------------------------------------------------------------------------------------------------------
PENDULUM = packaged_urdf("pendulum3").read_text()
LIMITED = PENDULUM.replace('type="continuous"', 'type="revolute"')


@pytest.mark.parametrize(
    ("xml", "message"),
    [
        (PENDULUM.replace('xyz="0 0 1"', 'xyz="0 0 0"', 2), "joint 'joint1' has a zero axis"),
        (PENDULUM.replace('<axis xyz="0 0 1"/>', '<axis xyz="0 nan 1"/>', 1), "joint 'joint1' has axis xyz='0 nan 1'"),
        (LIMITED.replace('<axis xyz="0 0 1"/>', '<axis xyz="0 0 1"/><limit lower="1" upper="-1" effort="1" '
                         'velocity="1"/>'), "joint 'joint1' has lower limit 1 above its upper limit -1"),
        (LIMITED.replace('<axis xyz="0 0 1"/>', '<axis xyz="0 0 1"/><limit lower="nan" upper="1" effort="1" '
                         'velocity="1"/>'), "joint 'joint1' has lower='nan'"),
        (PENDULUM.replace('xyz="1 0 0"', 'xyz="1e300 0 0"', 1), "joint 'joint2' has origin xyz='1e300 0 0'"),
    ],
    ids=["zero-axis", "nan-axis", "inverted-limits", "nan-limit", "huge-origin"],
)  # fmt: skip
def test_urdf_rejects_unusable_joints(xml: str, message: str, tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(InvalidArgumentError, match=message) as info:
        UrdfArm.from_xml(xml, "tip", axes="xy")
    assert info.value.argument == "path"
    path = tmp_path / "robot.urdf"
    path.write_text(xml)
    argv = ["solve", "--urdf", str(path), "--tip", "tip", "--axes", "xy", "--circle", "1.5,0.5,0.9", *Q]
    code, _, err = run(argv, capsys)
    assert code == 2 and err.startswith("repik: error: --urdf: ") and message in err


# -- the public API ---------------------------------------------------------------------------------------------
API_ERRORS = [
    (lambda: track_pinv(ARM, LOOP, Q0, points=10**10), "points"),
    (lambda: solve(ARM, LOOP, Q0, max_iterations=10**10), "max_iterations"),
    (lambda: solve(ARM, LOOP, Q0, region_size=10**10), "region_size"),
    (lambda: search(ARM, LOOP, samples=10**11), "samples"),
    (lambda: search(ARM, LOOP, method="grid", grid_step_deg=1e-6), "grid_step_deg"),
    (lambda: search(ARM, LOOP, seed=1.5), "seed"),
    (lambda: search(ARM, LOOP, seed=-1), "seed"),
    (lambda: search(ARM, LOOP, joint_limits=(np.nan, 1.0)), "joint_limits"),
    (lambda: search(ARM, LOOP, joint_limits=(1.0, -1.0)), "joint_limits"),
    (lambda: search(ARM, LOOP, family="cubic"), "family"),
    (lambda: optimal_loop(ARM, LOOP, seed=1.5), "seed"),
    (lambda: optimal_loop(ARM, LOOP, seed=-1), "seed"),
    (lambda: optimal_loop(ARM, LOOP, points=10**10), "points"),
    (lambda: compare(ARM, LOOP, seed=-1), "seed"),
    (lambda: compare(ARM, LOOP, Q0, gains=["x"]), "gain"),
    (lambda: solve(ARM, LOOP, [[0.1, 0.2], [0.3]]), "q_init"),
    (lambda: solve(ARM, LOOP, [0.1, [0.2, 0.3], 0.4]), "q_init"),
    (lambda: solve_many(ARM, LOOP, [[0.1, 0.2, 0.3], [0.3]]), "q_inits"),
    (lambda: solve(None, LOOP, Q0), "robot"),
    (lambda: solve_many("arm", LOOP, [Q0]), "robot"),
    (lambda: track_pinv(None, LOOP, Q0), "robot"),
    (lambda: solve(ARM, None, Q0), "loop"),
    (lambda: track_pinv(ARM, LOOP, np.zeros((0, 3))), "q_init"),
    (lambda: solve_many(ARM, LOOP, np.zeros((0, 3))), "q_inits"),
    (lambda: Ellipse((0, 0), (1, 2), angle="x"), "angle"),
    (lambda: Ellipse((0, 0), (1, 2), angle=np.nan), "angle"),
    (lambda: Ellipse([[0, 0], [1, 1]], (1, 2)), "center"),
    (lambda: Ellipse((0, 0), [[1, 2], [1, 2]]), "semi_axes"),
    (lambda: Circle([[0, 0], [1, 1]], 1.0), "center"),
    (lambda: Circle((0, 0), 1.0, orientation="x"), "orientation"),
    (lambda: Circle((0, 0), 1e300), "radius"),
    (lambda: Circle((0, 0), "1"), "radius"),
    (lambda: Polyline([[0, 0], [1, 1], [0, 0]]), "waypoints"),
    (lambda: Polyline([[0, 0], [1, 1], [0.5, 0]], orientations=[0.0, "x", 1.0]), "orientations"),
    (lambda: PlanarArm((1e300, 1.0, 1.0)), "link_lengths"),
    (lambda: PlanarArm(None), "link_lengths"),
]


@pytest.mark.parametrize(("call", "argument"), API_ERRORS, ids=[a for _, a in API_ERRORS])
def test_api_bad_arguments_raise_invalid_argument_error(call, argument) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(InvalidArgumentError) as info:
        call()
    assert info.value.argument == argument, info.value


def test_one_behaviour_for_empty_batches() -> None:
    for call in (track_pinv, solve_many):
        with pytest.raises(InvalidArgumentError, match="is empty"):
            call(ARM, LOOP, np.zeros((0, 3)), points=12)


def test_polyline_closed_explicitly_keeps_its_waypoints() -> None:
    square = [[2.4, 0.5], [1.5, 1.4], [0.6, 0.5], [1.5, -0.4]]
    a, b = Polyline(square), Polyline([*square, square[0]])
    s = np.linspace(0.0, 1.0, 17)
    np.testing.assert_allclose(a(s), b(s))


# -- the memory guard -------------------------------------------------------------------------------------------
def test_memory_limit_from_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(MEMORY_LIMIT_ENV, "2G")
    assert memory_limit() == 2 * 2**30
    monkeypatch.setenv(MEMORY_LIMIT_ENV, "1500")
    assert memory_limit() == 1500
    for bad in ("x", "-1G", "0", "nan", "2Q"):
        monkeypatch.setenv(MEMORY_LIMIT_ENV, bad)
        with pytest.raises(InvalidArgumentError) as info:
            memory_limit()
        assert info.value.argument == MEMORY_LIMIT_ENV
    monkeypatch.delenv(MEMORY_LIMIT_ENV)
    assert 0 < memory_limit() <= 8 * 2**30


def test_estimates_name_the_argument_the_value_and_the_size(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(MEMORY_LIMIT_ENV, "1M")
    check_bytes("points", 10, count=10, what="samples", nbytes=2**20)  # at the limit: fine
    with pytest.raises(InvalidArgumentError, match=r"^points: 11 would make 11 samples, about 1 MiB") as info:
        check_bytes("points", 11, count=11, what="samples", nbytes=2**20 + 1)
    assert info.value.argument == "points"
    assert grid_cells(30.0, 2) == 144.0 and grid_cells(1e-300, 3) > 1e300
    assert tracking_batch_limit(samples=361, n=3, d=2) >= 1


def test_search_chunks_shrink_to_fit_the_limit(monkeypatch: pytest.MonkeyPatch) -> None:
    """Under a small limit the candidates are evaluated in smaller chunks, with the same result."""
    full = search(ARM, LOOP, samples=30, refine=0, points=36)
    monkeypatch.setenv(MEMORY_LIMIT_ENV, "256K")
    assert tracking_batch_limit(samples=37, n=3, d=2, region=100, r=1, features=3, iterations=30) < 30
    small = search(ARM, LOOP, samples=30, refine=0, points=36)
    np.testing.assert_array_equal(full.lengths, small.lengths)


# -- the entry search choosing the family -----------------------------------------------------------------------
def test_search_family_all_keeps_the_shortest_family_per_entry() -> None:
    kwargs = {"samples": 8, "refine": 0, "points": 36, "seed": 3}
    every = search(ARM, LOOP, family="all", **kwargs)
    each = np.stack([search(ARM, LOOP, family=f, **kwargs).lengths for f in FAMILIES])
    expected = np.where(np.all(np.isnan(each), axis=0), np.nan, np.nanmin(np.where(np.isnan(each), np.inf, each), 0))
    np.testing.assert_allclose(every.lengths, expected)
    assert every.best is not None and every.best.length == pytest.approx(np.nanmin(expected))
    assert every.best.family in FAMILIES


@pytest.mark.slow
def test_cli_search_family_all_reports_the_family(workdir, capsys) -> None:  # type: ignore[no-untyped-def]
    argv = ["search", *A, "--family", "all", "--points", "36", "--samples", "30", "--refine", "0", "--json"]
    code, out, err = run(argv, capsys)
    assert code == 0, err
    assert json.loads(out)["best"]["family"] in FAMILIES
