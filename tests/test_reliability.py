"""Reliability as a user meets it: a kill or a stop signal during a rewrite leaves the old file or the complete
new one; closed, full and broken standard outputs and full disks are one line; inputs accepted in silence
before (a URDF acceleration, a tip named twice, a path off its loop, --orientation on a position task) are
refused or resolved; what the help, the reasons and the 3-D page show."""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from repik import InvalidArgumentError, solve
from repik.cli import main
from repik.constraints.collision import SelfCollision
from repik.loops import Circle
from repik.robots import PlanarArm, UrdfArm
from repik.robots.urdf import packaged_urdf
from repik.trajectory import time_parametrize

ARM = PlanarArm((1.0, 1.0, 1.0, 1.0))
LOOP = Circle((2.5, 0.5), 1.25)
A = ["--arm", "1,1,1,1", "--circle", "2.5,0.5,1.25", "--q-init", "28.3,-6.7,-21.6,-20"]
#: a trajectory whose CSV is about 80 MB (20,000 samples a second over the motion: ramps and a cycle of about 4.8 s)
UNIT = ["--vmax", "1", "--amax", "1"]  # the planar arm has no rate limits of its own
BIG = ["trajectory", *A, *UNIT, "--rate", "20000"]
SRC = str(Path(__file__).parents[1] / "src")


def repik(args: list[str], **kwargs: object) -> subprocess.Popen[str]:
    env = {**os.environ, "PYTHONPATH": SRC}
    return subprocess.Popen(  # type: ignore[call-overload]
        [sys.executable, "-c", "import sys; from repik.cli import main; sys.exit(main())", *args],
        env=env, text=True, **kwargs,
    )  # fmt: skip


def run(capsys: pytest.CaptureFixture[str], args: list[str]) -> tuple[int, str, str]:
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


def wait_for_temporary(folder: Path, name: str, proc: subprocess.Popen[str], timeout: float = 600.0) -> None:
    """Until the rewrite of ``name`` has begun (its temporary file exists and grows)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        tmp = [p for p in folder.glob(f".{name}.*") if p.stat().st_size > 0]
        if tmp:
            return
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.02)
    raise AssertionError("the rewrite never began")


@pytest.fixture(scope="module")
def old_csv(tmp_path_factory: pytest.TempPathFactory) -> bytes:
    """A complete CSV of the same command at a lower rate: what must survive a stopped rewrite."""
    folder = tmp_path_factory.mktemp("old")
    proc = repik(["trajectory", *A, *UNIT, "--rate", "200", "--csv", str(folder / "t.csv")],
                 stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)  # fmt: skip
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err
    return (folder / "t.csv").read_bytes()


# -- a stopped rewrite ----------------------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("how", ["SIGKILL", "SIGTERM", "SIGINT"])
def test_stopped_rewrite_of_a_large_csv_leaves_the_old_file(tmp_path: Path, old_csv: bytes, how: str) -> None:
    """Acceptance: a kill (or a stop signal) while ``--csv`` rewrites a 25 MB file: the file is the old one,
    SIGTERM/SIGINT say so in one line (exit 143/130) and leave no temporary file."""
    target = tmp_path / "t.csv"
    target.write_bytes(old_csv)
    proc = repik([*BIG, "--csv", str(target)], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    wait_for_temporary(tmp_path, "t.csv", proc)
    proc.send_signal(getattr(signal, how))
    _, err = proc.communicate(timeout=120)
    assert target.read_bytes() == old_csv
    if how == "SIGKILL":
        assert proc.returncode == -signal.SIGKILL
    else:
        assert proc.returncode == 128 + getattr(signal, how)
        assert err.strip() == ("repik: interrupted" if how == "SIGINT" else "repik: stopped by SIGTERM")
        assert sorted(p.name for p in tmp_path.iterdir()) == ["t.csv"]


@pytest.mark.slow
def test_a_complete_rewrite_replaces_the_file(tmp_path: Path, old_csv: bytes) -> None:
    target = tmp_path / "t.csv"
    target.write_bytes(old_csv)
    proc = repik([*BIG, "--csv", str(target)], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, err = proc.communicate(timeout=900)
    assert proc.returncode == 0, err
    data = np.loadtxt(target, delimiter=",", skiprows=1, usecols=[0, *range(2, 14)])  # column 1: the segment
    assert data.shape[1] == 13 and len(data) > 20000 * 4 * 3  # ramp-up, a cycle of about 4.8 s, ramp-down at 20 kHz
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.csv"]


# -- standard output ------------------------------------------------------------------------------------------
FAST = ["solve", *A, "--method", "pinv", "--points", "24", "--json"]


def test_a_full_stdout_is_one_line() -> None:
    with open("/dev/full", "w") as full:
        proc = repik(FAST, stdout=full, stderr=subprocess.PIPE)
        _, err = proc.communicate(timeout=600)
    assert proc.returncode == 1
    assert (
        err.strip() == "repik: error: cannot write to the standard output: the disk is full (No space left on device)"
    )


def test_a_closed_stdout_is_one_line_before_work() -> None:
    proc = repik(FAST, stdout=subprocess.PIPE, stderr=subprocess.PIPE, preexec_fn=lambda: os.close(1))
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 2 and err.strip().startswith("repik: error: the standard output is closed")


def test_a_broken_pipe_is_one_line() -> None:
    read, write = os.pipe()
    os.close(read)  # nobody reads: the first write fails with EPIPE
    try:
        proc = repik(FAST, stdout=write, stderr=subprocess.PIPE)
        _, err = proc.communicate(timeout=600)
    finally:
        os.close(write)
    assert proc.returncode == 1
    assert err.strip() == "repik: error: cannot write to the standard output: Broken pipe"


# -- full disks -----------------------------------------------------------------------------------------------
@contextlib.contextmanager
def small_disk(folder: Path, size: str = "256k") -> Iterator[Path]:
    """A tmpfs of ``size`` mounted on ``folder`` (root only; the test is skipped elsewhere)."""
    folder.mkdir()
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("mounting a small tmpfs needs root")
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(folder)], capture_output=True)
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {done.stderr.decode().strip()}")
    try:
        yield folder
    finally:
        subprocess.run(["umount", str(folder)], check=False)


def fill(folder: Path) -> None:
    with contextlib.suppress(OSError), open(folder / "fill", "wb") as fh:
        while True:
            fh.write(b"\0" * 4096)


def test_writes_on_a_full_disk_are_one_line_and_leave_nothing(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    with small_disk(tmp_path / "disk") as disk:
        (disk / "t.csv").write_bytes(b"old")
        fill(disk)
        code, _, err = run(capsys, ["trajectory", *A, *UNIT, "--rate", "200", "--csv", str(disk / "t.csv")])
        assert (
            code == 1 and err.strip() == f"repik: error: {disk / 't.csv'}: the disk is full (No space left on device)"
        )
        assert (disk / "t.csv").read_bytes() == b"old" and sorted(p.name for p in disk.iterdir()) == ["fill", "t.csv"]


def test_results_on_a_full_disk_says_so(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """The intact store on a full disk (SQLite cannot create its WAL index): "the disk is full", not "damaged"."""
    study = tmp_path / "mini.toml"
    study.write_text(
        '[study]\nname = "mini"\n[[arms]]\nlinks = [1, 1, 1, 1]\n[[loops]]\ncircle = { center = [2.5, 0.5], '
        'radius = 1.0 }\n[entries]\nsamples = 2\nseed = 0\n[method]\nfamilies = ["linear"]\npoints = 40\n'
    )
    assert run(capsys, ["sweep", str(study), "--db", str(tmp_path / "mini.db")])[0] == 0
    with small_disk(tmp_path / "disk") as disk:
        shutil.copy(tmp_path / "mini.db", disk / "mini.db")
        fill(disk)
        code, _, err = run(capsys, ["results", str(disk / "mini.db")])
        assert code == 1 and "the disk is full" in err and "damaged" not in err
        assert len(err.strip().splitlines()) == 1


def test_sqlite_errors_that_say_nothing_of_the_file(tmp_path: Path) -> None:
    import sqlite3

    from repik.studies import store

    def error(code: int) -> sqlite3.DatabaseError:
        exc = sqlite3.OperationalError("some failure")
        exc.sqlite_errorcode = code  # type: ignore[attr-defined]
        return exc

    p = tmp_path / "x.db"
    assert isinstance(store._sqlite_failure(p, error(13)), OSError)  # SQLITE_FULL
    assert "damaged" in str(store._sqlite_failure(p, error(11)))  # SQLITE_CORRUPT
    assert "damaged" in str(store._sqlite_failure(p, error(26)))  # SQLITE_NOTADB
    for code in (5, 8, 10, 14, 4874):  # busy, read-only, I/O (with the disk not full), cannot open
        assert "damaged" not in str(store._sqlite_failure(p, error(code)))


# -- accepted in silence before -------------------------------------------------------------------------------
def _urdf(acceleration: str) -> str:
    limit = f'<limit lower="-3" upper="3" effort="1" velocity="1" acceleration="{acceleration}"/>'
    plain = '<limit lower="-3" upper="3" effort="1" velocity="1"/>'
    joints = "".join(
        f'<joint name="j{i}" type="revolute"><parent link="l{i}"/><child link="l{i + 1}"/>'
        f'<origin xyz="{0 if i == 0 else 1} 0 0"/><axis xyz="0 0 1"/>{limit if i == 1 else plain}</joint>'
        for i in range(3)
    )
    links = "".join(f'<link name="l{i}"/>' for i in range(4))
    return f'<robot name="r">{links}{joints}</robot>'


@settings(max_examples=40, database=None)
@given(
    text=st.one_of(
        st.sampled_from(["", " ", "abc", "0", "-0", "-1", "nan", "inf", "-inf", "1e400", "1,2", "0x10", "fast"]),
        st.floats(max_value=0.0).map(repr),
    )
)
def test_a_urdf_acceleration_that_is_not_a_positive_number(text: str) -> None:
    with pytest.raises(InvalidArgumentError) as info:
        UrdfArm.from_xml(_urdf(text), "l3", axes="xy")
    assert info.value.argument == "path" and "'j1'" in info.value.message and "acceleration" in info.value.message


@settings(max_examples=20, database=None)
@given(value=st.floats(1e-6, 1e6))
def test_a_positive_urdf_acceleration_is_read(value: float) -> None:
    arm = UrdfArm.from_xml(_urdf(repr(value)), "l3", axes="xy")
    assert arm.acceleration_limits[1] == value and np.isinf(arm.acceleration_limits[0])


def test_a_tip_named_by_a_link_and_a_joint_is_the_link() -> None:
    joints = "".join(
        f'<joint name="{name}" type="continuous"><parent link="l{i}"/><child link="l{i + 1}"/>'
        f'<origin xyz="{0 if i == 0 else 1} 0 0"/><axis xyz="0 0 1"/></joint>'
        for i, name in enumerate(["j0", "l3", "j2"])
    )
    links = "".join(f'<link name="l{i}"/>' for i in range(4))
    arm = UrdfArm.from_xml(f'<robot name="r">{links}{joints}</robot>', "l3", axes="xy")
    assert arm.n == 3 and arm.joint_names == ("j0", "l3", "j2")
    np.testing.assert_allclose(arm.fk(np.zeros(3)), [2.0, 0.0], atol=1e-12)


@pytest.fixture(scope="module")
def solved() -> object:
    res = solve(ARM, LOOP, np.deg2rad([28.3, -6.7, -21.6, -20.0]), points=60)
    assert res.ok
    return res


@settings(max_examples=20, database=None, suppress_health_check=list(HealthCheck))
@given(shift=st.tuples(st.floats(-1, 1), st.floats(-1, 1)).filter(lambda t: np.hypot(*t) > 0.01))
def test_time_parametrize_refuses_a_loop_its_path_does_not_trace(solved: object, shift: tuple[float, float]) -> None:
    other = Circle((2.5 + shift[0], 0.5 + shift[1]), 1.25)
    traj = time_parametrize(ARM, solved, loop=other, vmax=1.0, amax=1.0)
    assert traj.status == "timing_failed" and "does not trace the loop" in traj.reason
    assert time_parametrize(ARM, solved, loop=LOOP, vmax=1.0, amax=1.0).ok


@pytest.mark.parametrize(
    "args",
    [["--arm", "1,1,1,1", "--circle", "2.5,0.5,1.25", "--orientation", "10"],
     ["--urdf", "pendulum4", "--tip", "tip", "--axes", "xy", "--circle", "2.5,0.5,1.25", "--orientation", "10"]],
)  # fmt: skip
def test_orientation_on_a_position_task(capsys: pytest.CaptureFixture[str], args: list[str]) -> None:
    code, _, err = run(capsys, ["solve", *args, "--q-init", "28.3,-6.7,-21.6,-20"])
    assert code == 2 and err.strip().startswith("repik: error: --orientation: only a pose task")


# -- what users see -------------------------------------------------------------------------------------------
def _options_with_brackets() -> list[tuple[str, str, str]]:
    import typer.main

    from repik.cli import app

    group = typer.main.get_group(app)
    out = []
    for name, cmd in group.commands.items():
        for param in cmd.params:
            text = getattr(param, "help", None) or ""
            if "[" in text:
                out.append((name, param.opts[0], text))
    return out


@pytest.mark.parametrize(("command", "option", "text"), _options_with_brackets())
def test_help_shows_brackets(capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch,
                             command: str, option: str, text: str) -> None:  # fmt: skip
    """Every option's help as typed, brackets included ([[sphere]] is not a rich tag to swallow)."""
    from rich.markup import render

    monkeypatch.setenv("COLUMNS", "400")
    assert main([command, "--help"]) == 0
    shown = " ".join(capsys.readouterr().out.split())
    assert " ".join(render(text).plain.split()) in shown
    assert "[[sphere]]" in shown or "sphere" not in text


def test_planar_self_collision_says_which_links_cross() -> None:
    q = np.deg2rad([[0.0, 170.0, 170.0, 170.0], [0.0, 170.0, 170.0, 170.0]])
    v = SelfCollision(ARM).check(q)
    assert v.status == "self_collision"
    assert re.fullmatch(r"self-collision: link \d and link \d cross at s = \d\.\d{4} \(sample \d+\)", str(v.reason))


def test_the_page_frames_every_body_whole() -> None:
    """Every vertex of every mesh of the Panda, at every frame, lies in the box the camera frames."""
    from repik.viewer.bodies import robot_bodies
    from repik.viewer.html import _scene_box

    panda = UrdfArm(packaged_urdf("panda"), "panda_link8")
    qs = [np.deg2rad(np.array([[0, 0, 0, -90, 0, 90, 45], [90, 60, 0, -30, 90, 120, 0.0]]))]
    bodies = robot_bodies(panda, qs)
    lo, hi = _scene_box(bodies, [np.zeros(3)], [np.zeros((2, 3))], None, [], planar=False)
    for b in bodies[0]:
        for part in b.parts:
            local = part.vertices if part.kind == "mesh" and part.vertices is not None else np.zeros((1, 3))
            pts = np.einsum("fij,vj->fvi", b.poses[:, :3, :3] @ part.local[:3, :3], local)
            pts = pts + (b.poses[:, :3, :3] @ part.local[:3, 3] + b.poses[:, :3, 3])[:, None, :]
            assert np.all(pts >= lo - 1e-9) and np.all(pts <= hi + 1e-9), b.name


def test_views_play_at_the_real_cycle_time(monkeypatch: pytest.MonkeyPatch, tmp_path: Path, solved: object) -> None:
    from repik.cli.options import Views

    traj = time_parametrize(ARM, solved, vmax=1.0, amax=1.0)
    seen: dict[str, object] = {}

    def fake_html(robot: object, paths: list[np.ndarray], **kwargs: object) -> None:
        seen.update(kwargs, paths=paths)

    monkeypatch.setattr("repik.viewer.write_html", fake_html)
    views = Views(html=tmp_path / "a.html", animate=None, cycles=2)
    views.write(ARM, None, [("best", solved.path, None)], title="t", payload={}, timing=[traj])  # type: ignore[attr-defined]
    assert seen["duration"] == pytest.approx(2 * traj.cycle_time_s)
    q = seen["paths"][0]  # type: ignore[index]
    t = np.linspace(0.0, 2 * traj.cycle_time_s, len(q))
    np.testing.assert_allclose(q, traj.at(t)[0], atol=1e-12)  # along the time law, not uniform in s
    assert "real time" in str(seen["title"])
