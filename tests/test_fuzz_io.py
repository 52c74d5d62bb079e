"""Files complete or absent, sizes bounded before work, inputs that never end, streams that fail: families of
inputs (hypothesis) and the CLI contract (one line on stderr, exit 2 naming the option as typed, nothing
written). The subprocess cases (signals, SIGKILL, closed pipes) are in tests/test_reliability.py."""

from __future__ import annotations

import os
import stat
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from repik import InvalidArgumentError, solve
from repik._atomic import atomic_path, atomic_write, check_target
from repik._validation import read_input
from repik.cli import main
from repik.constraints.obstacles import MAX_OBSTACLES, parse_obstacles
from repik.limits import (
    MEMORY_LIMIT_ENV,
    check_gridpoints,
    check_model_dofs,
    check_timed_samples,
    check_view_frames,
    memory_limit,
)
from repik.loops import Circle, Polyline, degenerate_reason
from repik.robots import PlanarArm
from repik.robots.urdf_model import MAX_JOINTS, check_joints
from repik.trajectory import time_parametrize

FUZZ = settings(max_examples=40, database=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
ARM = PlanarArm((1.0, 1.0, 1.0, 1.0))
LOOP = Circle((2.5, 0.5), 1.25)
A = ["--arm", "1,1,1,1", "--circle", "2.5,0.5,1.25", "--q-init", "28.3,-6.7,-21.6,-20"]


def run(capsys: pytest.CaptureFixture[str], args: list[str]) -> tuple[int, str, str]:
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


def one_line(err: str, option: str) -> None:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"repik: error: {option}"), err
    assert "Traceback" not in err


@pytest.fixture(scope="module")
def closed_path() -> np.ndarray:
    res = solve(ARM, LOOP, np.deg2rad([28.3, -6.7, -21.6, -20.0]), points=60)
    assert res.ok, res.reason
    return np.asarray(res.path)


# -- files complete or absent ---------------------------------------------------------------------------------
@settings(FUZZ)
@given(old=st.binary(max_size=2000), new=st.binary(max_size=2000), fail_at=st.integers(-1, 3))
def test_atomic_write_leaves_the_old_file_or_the_whole_new_one(
    tmp_path: Path, old: bytes, new: bytes, fail_at: int
) -> None:
    """Written in pieces, failing after piece ``fail_at`` (-1: never): the target is the old bytes or the new
    ones, and no temporary file is left."""
    target = tmp_path / "out.csv"
    target.write_bytes(old)
    pieces = [new[i::4] for i in range(4)]
    try:
        with atomic_write(target, "wb") as fh:
            for i, piece in enumerate(pieces):
                fh.write(piece)
                if i == fail_at:
                    raise RuntimeError("stopped")
    except RuntimeError:
        assert target.read_bytes() == old
    else:
        assert target.read_bytes() == b"".join(pieces)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.csv"]


def test_atomic_path_keeps_the_mode_and_a_symbolic_link(tmp_path: Path) -> None:
    real = tmp_path / "real.png"
    real.write_bytes(b"old")
    real.chmod(0o640)
    link = tmp_path / "link.png"
    link.symlink_to(real)
    with atomic_path(link) as tmp:
        assert tmp.parent == tmp_path and tmp.suffix == ".png"  # writers that pick a format by suffix
        tmp.write_bytes(b"new")
    assert link.is_symlink() and real.read_bytes() == b"new"
    assert stat.S_IMODE(real.stat().st_mode) == 0o640


def test_a_failed_write_names_the_target_not_the_temporary_file(tmp_path: Path) -> None:
    target = tmp_path / "a.html"
    with pytest.raises(OSError) as info, atomic_write(target) as fh:
        fh.write("x")
        raise OSError(28, "No space left on device")
    assert info.value.filename == str(target) and not target.exists()
    assert list(tmp_path.iterdir()) == []


def _bad_target(tmp_path: Path, kind: str, suffix: str = ".csv") -> Path:
    """A directory, a dangling symbolic link, a link to the device /dev/full, or a FIFO, named ``kind.SUFFIX``."""
    p = tmp_path / f"{kind}{suffix}"
    if kind == "folder":
        p.mkdir()
    elif kind == "dangling":
        p.symlink_to(tmp_path / "missing" / f"x{suffix}")
    elif kind == "full":
        p.symlink_to("/dev/full")
    else:
        os.mkfifo(p)
    return p


@pytest.mark.parametrize("kind", ["folder", "dangling", "full", "fifo"])
def test_check_target_refuses_what_is_not_a_regular_file(tmp_path: Path, kind: str) -> None:
    with pytest.raises(InvalidArgumentError) as info:
        check_target(_bad_target(tmp_path, kind), "out")
    assert info.value.argument == "out"


@pytest.mark.parametrize("kind", ["folder", "dangling", "full", "fifo"])
@pytest.mark.parametrize(
    ("command", "option", "suffix"),
    [("trajectory", "--csv", ".csv"), ("trajectory", "--plot", ".png"), ("solve", "--plot", ".png"),
     ("solve", "--html", ".html"), ("solve", "--animate", ".gif")],
)  # fmt: skip
def test_cli_output_paths_checked_as_paths_before_work(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, kind: str, command: str, option: str, suffix: str
) -> None:
    target = _bad_target(tmp_path, kind, suffix)
    before = sorted(tmp_path.iterdir())
    code, out, err = run(capsys, [command, *A, option, str(target)])
    assert code == 2 and out == ""
    one_line(err, option)
    assert sorted(tmp_path.iterdir()) == before


# -- streams and memory ---------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("error", "words"),
    [(OSError(28, "No space left on device"), "the disk is full"), (BrokenPipeError(32, "Broken pipe"), "Broken pipe"),
     (MemoryError(), "out of memory")],
)  # fmt: skip
def test_failures_while_running_are_one_line(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, error: BaseException, words: str
) -> None:
    """A full disk or a closed pipe (exit 1) and an allocation refused although the estimate fit (exit 2)."""
    import repik.cli.solve as solve_module

    def fail(*args: object, **kwargs: object) -> None:
        raise error

    monkeypatch.setattr(solve_module, "solve", fail)
    monkeypatch.setattr("repik.cli.quiet_stdout", lambda: None)
    code, _, err = run(capsys, ["solve", *A])
    assert code == (2 if isinstance(error, MemoryError) else 1)
    assert len(err.strip().splitlines()) == 1 and words in err and "Traceback" not in err


@pytest.mark.parametrize("signum", ["SIGTERM", "SIGINT"])
def test_a_stop_signal_in_any_command_is_one_line(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, signum: str
) -> None:
    import signal

    import repik.cli.solve as solve_module

    def stopped(*args: object, **kwargs: object) -> None:
        signal.raise_signal(getattr(signal, signum))

    monkeypatch.setattr(solve_module, "solve", stopped)
    code, _, err = run(capsys, ["solve", *A])
    assert code == 128 + getattr(signal, signum)
    assert err.strip() == ("repik: interrupted" if signum == "SIGINT" else "repik: stopped by SIGTERM")
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # restored after the command


# -- sizes bounded before work --------------------------------------------------------------------------------
@settings(FUZZ, max_examples=80)
@given(
    rate=st.floats(1e-3, 1e15),
    duration=st.one_of(st.floats(1e-6, 1e15), st.just(float("inf"))),
    n=st.integers(1, 40),
    cycles=st.integers(1, 10**6),
)
def test_timed_samples_refused_exactly_above_the_limit(
    monkeypatch: pytest.MonkeyPatch, rate: float, duration: float, n: int, cycles: int
) -> None:
    monkeypatch.setenv(MEMORY_LIMIT_ENV, "64M")
    nbytes = rate * duration * cycles * 8 * (12 * n + 16)
    if nbytes > memory_limit():
        with pytest.raises(InvalidArgumentError, match=MEMORY_LIMIT_ENV):
            check_timed_samples("sample_rate", rate, duration_s=duration, rate=rate, n=n, cycles=cycles)
    else:
        check_timed_samples("sample_rate", rate, duration_s=duration, rate=rate, n=n, cycles=cycles)


@settings(FUZZ, max_examples=60)
@given(
    case=st.one_of(
        st.tuples(st.just("vmax"), st.floats(1e-320, 1e-7)),
        st.tuples(st.just("tool_speed"), st.floats(1e-300, 1e-7)),
        st.tuples(st.just("max_tool_speed"), st.floats(1e-300, 1e-7)),
        st.tuples(st.just("sample_rate"), st.floats(1e10, 1e300)),
        st.tuples(st.just("gridpoints"), st.integers(10**9, 10**15)),
    )
)
def test_implied_sizes_of_a_timed_cycle_refused_before_toppra(closed_path: np.ndarray, case: tuple) -> None:
    """A tiny rate limit or tool speed (a cycle of years, or an infinite one), a huge rate or grid: refused
    naming the argument that makes it large, before the time law is computed."""
    argument, value = case
    with pytest.raises(InvalidArgumentError) as info:
        time_parametrize(ARM, closed_path, **{"vmax": 1.0, "amax": 1.0, argument: value})  # a planar arm: unit limits
    assert info.value.argument == argument and "memory" in info.value.message


@settings(FUZZ, max_examples=60)
@given(gridpoints=st.integers(8, 10**12), n=st.integers(1, 64))
def test_gridpoints_bound(monkeypatch: pytest.MonkeyPatch, gridpoints: int, n: int) -> None:
    monkeypatch.setenv(MEMORY_LIMIT_ENV, "16M")
    fits = gridpoints * 8 * (40 * n + 64) <= memory_limit()
    try:
        check_gridpoints("gridpoints", gridpoints, gridpoints=gridpoints, n=n)
    except InvalidArgumentError:
        assert not fits
    else:
        assert fits


@settings(FUZZ, max_examples=60)
@given(cycles=st.integers(1, 10**9), points=st.integers(3, 10**5))
def test_view_frames_bound(monkeypatch: pytest.MonkeyPatch, cycles: int, points: int) -> None:
    monkeypatch.setenv(MEMORY_LIMIT_ENV, "1G")
    nbytes = cycles * ((points + 1) * 8 * 64 * 4 + 180 * 16 * 2**10)
    try:
        check_view_frames("--cycles", cycles, cycles=cycles, points=points, frames_per_pass=180)
    except InvalidArgumentError:
        assert nbytes > memory_limit()
    else:
        assert nbytes <= memory_limit()


@pytest.mark.parametrize("cycles", ["100000000", "1000000000000"])
@pytest.mark.parametrize("view", [("--html", "a.html"), ("--animate", "a.gif")])
def test_cli_cycles_times_points_refused_before_work(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, cycles: str, view: tuple[str, str]
) -> None:
    code, _, err = run(capsys, ["solve", *A, view[0], str(tmp_path / view[1]), "--cycles", cycles])
    assert code == 2
    one_line(err, "--cycles")
    assert list(tmp_path.iterdir()) == []


def _chain(dofs: int, fixed: int = 0, kind: str = "revolute") -> ET.Element:
    joints = "".join(
        f'<joint name="j{i}" type="{kind if i < dofs else "fixed"}"><parent link="l{i}"/><child link="l{i + 1}"/>'
        f'<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
        for i in range(dofs + fixed)
    )
    links = "".join(f'<link name="l{i}"/>' for i in range(dofs + fixed + 1))
    return ET.fromstring(f'<robot name="r">{links}{joints}</robot>')


@settings(FUZZ, max_examples=40)
@given(dofs=st.integers(0, 2500), fixed=st.integers(0, 300), kind=st.sampled_from(["revolute", "floating"]))
def test_urdf_joints_bounded_before_pinocchio(
    monkeypatch: pytest.MonkeyPatch, dofs: int, fixed: int, kind: str
) -> None:
    """The joints and the degrees of freedom of a URDF are counted in the XML, before the model is built."""
    monkeypatch.setenv(MEMORY_LIMIT_ENV, "2G")
    nv = dofs * (6 if kind == "floating" else 1)
    refused = dofs + fixed > MAX_JOINTS or 128.0 * nv**3 + 2**20 > memory_limit()
    try:
        check_joints(_chain(dofs, fixed, kind), "r.urdf")
    except InvalidArgumentError as exc:
        assert refused and exc.argument == "path"
    else:
        assert not refused
    if dofs == 0:
        check_model_dofs("path", "r.urdf", dofs=0)


def test_cli_urdf_with_too_many_joints(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    urdf = tmp_path / "long.urdf"
    urdf.write_text(ET.tostring(_chain(700), encoding="unicode"))
    code, _, err = run(capsys, ["solve", "--urdf", str(urdf), "--tip", "l700", "--circle3d", "0,0,0,0,0,1,0.1"])
    assert code == 2
    one_line(err, "--urdf")


@settings(FUZZ, max_examples=40)
@given(names=st.lists(st.sampled_from(["a", "b", "c", "d", "e", "f", "g"]), min_size=1, max_size=12))
def test_duplicate_obstacle_names(names: list[str]) -> None:
    data = {"sphere": [{"center": [float(i), 0.0, 0.0], "radius": 0.1, "name": n} for i, n in enumerate(names)]}
    dups = sorted({n for n in names if names.count(n) > 1})
    if dups:
        with pytest.raises(InvalidArgumentError, match=f"name {dups[0]!r} used more than once"):
            parse_obstacles(data)
    else:
        assert [o.name for o in parse_obstacles(data)] == names


@pytest.mark.parametrize("count", [MAX_OBSTACLES + 1, 100_000])
def test_too_many_obstacles_refused_before_they_are_built(count: int) -> None:
    data = {"sphere": [{"center": [0.0, 0.0, 0.0], "radius": 0.1}] * count}
    with pytest.raises(InvalidArgumentError, match=f"{count} obstacles"):
        parse_obstacles(data)


def test_many_distinct_obstacles_are_read() -> None:
    data = {"circle": [{"center": [float(i), 0.0], "radius": 0.1} for i in range(MAX_OBSTACLES)]}
    assert len(parse_obstacles(data)) == MAX_OBSTACLES


@pytest.mark.parametrize("workers", ["1000000", "100000"])
def test_dask_workers_against_the_machine(capsys: pytest.CaptureFixture[str], tmp_path: Path, workers: str) -> None:
    study = Path(__file__).parents[1] / "examples" / "radius-sweep.toml"
    db = tmp_path / "x.db"
    code, _, err = run(capsys, ["sweep", str(study), "--db", str(db), "--dask", "local", "--workers", workers])
    assert code == 2
    one_line(err, "--workers")
    assert not db.exists()


# -- inputs that never end ------------------------------------------------------------------------------------
def _endless(tmp_path: Path) -> dict[str, Path]:
    fifo = tmp_path / "loop.csv"
    os.mkfifo(fifo)
    link = tmp_path / "zero.csv"
    link.symlink_to("/dev/zero")
    return {"fifo": fifo, "zero": Path("/dev/zero"), "urandom": Path("/dev/urandom"), "link": link}


@pytest.mark.parametrize("kind", ["fifo", "zero", "urandom", "link"])
def test_loop_csv_that_never_ends(capsys: pytest.CaptureFixture[str], tmp_path: Path, kind: str) -> None:
    """Refused at once, unread (a FIFO without a writer would block an open or a read forever)."""
    code, _, err = run(capsys, ["solve", "--arm", "1,1,1,1", "--loop-csv", str(_endless(tmp_path)[kind]),
                                "--q-init", "0,0,0,0"])  # fmt: skip
    assert code == 2
    one_line(err, "--loop-csv")


@pytest.mark.parametrize("kind", ["fifo", "zero", "link"])
def test_study_csv_that_never_ends(capsys: pytest.CaptureFixture[str], tmp_path: Path, kind: str) -> None:
    csv = _endless(tmp_path)[kind]
    study = tmp_path / "s.toml"
    study.write_text(
        f'[study]\nname = "s"\n[[arms]]\nlinks = [1, 1, 1, 1]\n[[loops]]\npolyline = {{ csv = "{csv}" }}\n'
        '[entries]\nsamples = 2\n[method]\nfamilies = ["linear"]\n'
    )
    code, _, err = run(capsys, ["sweep", str(study), "--db", str(tmp_path / "s.db")])
    assert code == 2 and "repik: error:" in err and len(err.strip().splitlines()) == 1
    assert "is not read" in err and not (tmp_path / "s.db").exists()


@settings(FUZZ, max_examples=40)
@given(size=st.integers(0, 3000), bound=st.integers(1, 2000))
def test_read_input_bound(tmp_path_factory: pytest.TempPathFactory, size: int, bound: int) -> None:
    p = tmp_path_factory.mktemp("in") / "f.csv"
    p.write_bytes(b"1" * size)
    if size <= bound:
        assert read_input(p, "loop_csv", max_bytes=bound) == b"1" * size
    else:
        with pytest.raises(InvalidArgumentError, match="at most"):
            read_input(p, "loop_csv", max_bytes=bound)


def test_a_sparse_file_over_the_bound_is_not_read(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    big = tmp_path / "big.csv"
    with big.open("wb") as fh:
        fh.truncate(65 * 2**20)  # sparse: no time or disk spent
    code, _, err = run(capsys, ["solve", "--arm", "1,1,1,1", "--loop-csv", str(big), "--q-init", "0,0,0,0"])
    assert code == 2
    one_line(err, "--loop-csv")


# -- degenerate loops -----------------------------------------------------------------------------------------
@settings(FUZZ, max_examples=60)
@given(
    start=st.tuples(st.floats(-3, 3), st.floats(-3, 3)),
    angle=st.floats(0, 2 * np.pi),
    offsets=st.lists(st.floats(-2, 2), min_size=3, max_size=8),
)
def test_collinear_loops_are_degenerate(start: tuple[float, float], angle: float, offsets: list[float]) -> None:
    d = np.array([np.cos(angle), np.sin(angle)])
    pts = np.asarray(start) + np.asarray(offsets)[:, None] * d
    if np.ptp(offsets) < 1e-6:  # one point: the arm holds still (allowed)
        assert degenerate_reason(pts) is None
        return
    assert degenerate_reason(pts) is not None
    try:
        poly = Polyline(pts)
    except InvalidArgumentError:  # repeated waypoints: refused by the polyline itself
        return
    with pytest.raises(InvalidArgumentError) as info:
        solve(ARM, poly, np.zeros(4), points=24)
    assert info.value.argument == "loop" and "degenerate" in info.value.message


@settings(FUZZ, max_examples=40)
@given(pts=st.lists(st.tuples(st.floats(-3, 3), st.floats(-3, 3)), min_size=3, max_size=8))
def test_loops_with_area_are_not_degenerate(pts: list[tuple[float, float]]) -> None:
    arr = np.asarray(pts)
    sv = np.linalg.svd(arr - arr.mean(axis=0), compute_uv=False)
    if sv[0] > 1e-6 and sv[1] > 1e-6 * sv[0]:
        assert degenerate_reason(arr) is None


@pytest.mark.parametrize("rows", ["0,1\n1,1\n2,1\n", "0,0\n1,1\n2,2\n1,1\n", "0.5,1\n1.5,1\n2.5,1\n1.5,1\n"])
def test_cli_degenerate_loop_csv(capsys: pytest.CaptureFixture[str], tmp_path: Path, rows: str) -> None:
    csv = tmp_path / "line.csv"
    csv.write_text(rows)
    code, _, err = run(capsys, ["solve", "--arm", "1,1,1,1", "--loop-csv", str(csv), "--q-init", "0,0,0,0"])
    assert code == 2
    one_line(err, "--loop-csv")


@settings(FUZZ, max_examples=20)
@given(c=st.floats(-3, 3), w=st.floats(0.01, 2))
def test_a_task_space_of_one_coordinate_is_never_degenerate(c: float, w: float) -> None:
    """With one task coordinate every loop goes out and back (the paper's first example): not refused."""
    s = np.linspace(0.0, 1.0, 61)
    assert degenerate_reason((c + w * np.cos(2 * np.pi * s))[:, None]) is None
