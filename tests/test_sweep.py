"""Running a study into SQLite: rows equal the algorithm's, resume, SIGKILL and Ctrl-C safety,
the single-writer rules, Dask, and the summaries of Table 3.

The study is small (a 3-link arm, two radii, two families, 10 entries in chunks of 2, points = 90) so that
the suite stays fast; every run uses one numba thread (the rows do not depend on it: see
test_rows_do_not_depend_on_the_numba_threads), the Dask workers too.
"""

from __future__ import annotations

import json
import os
import random
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from repik import InvalidArgumentError, solve_many
from repik.cli import main
from repik.entry import check_configurations, check_paths
from repik.loops import Circle
from repik.robots import PlanarArm
from repik.studies.compute import RESULT_COLUMNS, ChunkResult, compute_chunk
from repik.studies.parse import parse_study
from repik.studies.results import read_rows, read_summary
from repik.studies.runner import run_sweep
from repik.studies.store import open_database

STUDY = """
[study]
name = "sweep-test"

[[arms]]
links = [1, 1, 1]

[[loops]]
circle = { center = [1.5, 0.5], radius = [0.5, 0.7] }

[entries]
samples = 10
seed = 3
chunk_size = 2

[method]
families = ["linear", "diagonal-quadratic"]
points = 90
"""
CELLS, CHUNKS, ROWS = 4, 20, 40

#: everything of a row but its timing (``seconds``), which differs from run to run
COMPARED = [c for c in RESULT_COLUMNS if c != "seconds"]


def rows_of(db: Path) -> dict[tuple[str, int], dict[str, Any]]:
    out: dict[tuple[str, int], dict[str, Any]] = {}
    with sqlite3.connect(db) as conn:
        for r in conn.execute(f"SELECT {', '.join(COMPARED)} FROM results"):
            row = dict(zip(COMPARED, r, strict=True))
            key = (row["cell_key"], row["entry_index"])
            assert key not in out, f"duplicate row {key}"
            out[key] = row
    return out


def assert_same_rows(a: dict[tuple[str, int], dict[str, Any]], b: dict[tuple[str, int], dict[str, Any]]) -> None:
    assert a.keys() == b.keys()
    for key in a:
        ra, rb = a[key], b[key]
        for col in COMPARED:
            if col in ("length_deg", "closure_deg") and ra[col] is not None and rb[col] is not None:
                assert ra[col] == pytest.approx(rb[col], rel=0, abs=1e-9), (key, col)
            else:
                assert ra[col] == rb[col], (key, col, ra[col], rb[col])


def assert_consistent(db: Path) -> int:
    """No partial chunk, no row without its chunk, no duplicate; returns the number of finished chunks."""
    with sqlite3.connect(db) as conn:
        assert conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        chunks = dict(conn.execute("SELECT chunk_key, entries FROM chunks"))
        counts = dict(conn.execute("SELECT chunk_key, COUNT(*) FROM results GROUP BY chunk_key"))
        assert counts == chunks, "a chunk is recorded without all its rows, or rows without their chunk"
        total, distinct = conn.execute(
            "SELECT COUNT(*), COUNT(DISTINCT cell_key || ':' || entry_index) FROM results"
        ).fetchone()
        assert total == distinct
    return len(chunks)


@pytest.fixture(scope="module", autouse=True)
def one_numba_thread() -> Any:
    """In-process runs with one numba thread: on the shared 2-core machine the spinning OpenMP threads of a
    parallel kernel make each small chunk much slower (the rows are the same, see
    test_rows_do_not_depend_on_the_numba_threads and the subprocess runs compared with the reference)."""
    import numba

    before = numba.get_num_threads()
    numba.set_num_threads(1)
    yield
    numba.set_num_threads(before)


@pytest.fixture(scope="module")
def study_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("study") / "sweep-test.toml"
    path.write_text(STUDY)
    return path


@pytest.fixture(scope="module")
def reference(study_file: Path) -> Path:
    """An uninterrupted local run."""
    db = study_file.with_name("reference.db")
    report = run_sweep(study_file, db)
    assert report.complete and not report.interrupted
    assert (report.cells, report.chunks_total, report.entries_total) == (CELLS, CHUNKS, ROWS)
    return db


def repik_command() -> list[str]:
    """The installed ``repik`` script beside this interpreter, else the same entry point through ``-c``."""
    script = Path(sys.executable).with_name("repik")
    if script.exists():
        return [str(script)]
    return [sys.executable, "-c", "import sys; from repik.cli import main; sys.exit(main(sys.argv[1:]))"]


def sweep_process(study: Path, db: Path, *extra: str, **kw: Any) -> subprocess.Popen[str]:
    env = dict(os.environ, NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1")
    return subprocess.Popen(
        [*repik_command(), "sweep", str(study), "--db", str(db), *extra],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kw,
    )


def chunks_done(db: Path) -> int:
    if not db.exists():
        return 0
    try:
        with sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5) as conn:
            return int(conn.execute("SELECT COUNT(*) FROM chunks").fetchone()[0])
    except sqlite3.OperationalError:  # the schema is not there yet
        return 0


def wait_for_commit(proc: subprocess.Popen[str], db: Path, above: int, *, timeout: float = 180.0) -> None:
    t0 = time.monotonic()
    while chunks_done(db) <= above and proc.poll() is None:
        assert time.monotonic() - t0 < timeout, "no chunk was committed"
        time.sleep(0.02)


# -- the rows are the algorithm's ----------------------------------------------------------------------------
@pytest.mark.slow
def test_rows_equal_solve_many_and_acceptability(reference: Path) -> None:
    """Each row is the algorithm of section 4 on that entry, with the acceptability checks of Table 3."""
    rows = read_rows(reference)
    assert len(rows) == ROWS
    arm = PlanarArm((1.0, 1.0, 1.0))
    by_cell: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        by_cell.setdefault(r["cell_key"], []).append(r)
    assert len(by_cell) == CELLS
    for cell_rows in by_cell.values():
        r0 = cell_rows[0]
        assert [r["entry_index"] for r in cell_rows] == list(range(len(cell_rows)))
        loop = Circle(tuple(json.loads(r0["loop_params"])["center"]), r0["radius"])
        q = np.array([json.loads(r["q_init_rad"]) for r in cell_rows])  # exact (JSON keeps every bit)
        np.testing.assert_allclose(np.deg2rad([json.loads(r["q_init_deg"]) for r in cell_rows]), q, atol=1e-14)
        np.testing.assert_allclose(arm.fk(q), np.broadcast_to(loop(0.0), (len(q), 2)), atol=1e-9)
        accepted, _ = check_configurations(arm, q)
        assert [bool(r["accepted"]) for r in cell_rows] == accepted.tolist()
        res = solve_many(
            arm, loop, q[accepted], family=r0["family"], points=90, region_size=100, delta=np.deg2rad(1e-3)
        )
        ok_path, _ = check_paths(arm, res.track.path)
        acc_rows = [r for r in cell_rows if r["accepted"]]
        for j, r in enumerate(acc_rows):
            passed = bool(res.ok[j] and ok_path[j])
            assert bool(r["passed"]) == passed
            assert r["status"] == ("ok" if passed else ("rejected" if res.ok[j] else res.status[j]))
            if res.ok[j]:
                assert r["length_deg"] == pytest.approx(res.length_deg[j], rel=0, abs=1e-9)
                assert r["closure_deg"] == pytest.approx(res.closure_deg[j], rel=0, abs=1e-9)
                assert r["closure_deg"] < 1e-6 * 180 / np.pi
                coeffs = np.array(json.loads(r["coefficients"]), dtype=float)
                np.testing.assert_allclose(coeffs, res.augmentation.coefficients[j], rtol=0, atol=1e-12)
            else:
                assert r["length_deg"] is None and r["reason"]
            assert r["iterations"] == res.iterations[j]
        assert all(r["status"] == "rejected" and r["reason"] for r in cell_rows if not r["accepted"])
    assert any(r["passed"] for r in rows)


@pytest.mark.slow
def test_families_of_a_geometry_run_on_the_same_entries(reference: Path) -> None:
    rows = read_rows(reference)
    by_group: dict[tuple[str, int], set[str]] = {}
    fams: dict[tuple[str, int], set[str]] = {}
    for r in rows:
        by_group.setdefault((r["group_key"], r["entry_index"]), set()).add(r["q_init_deg"])
        fams.setdefault((r["group_key"], r["entry_index"]), set()).add(r["family"])
    assert len(by_group) == ROWS // 2
    assert all(len(v) == 1 for v in by_group.values())
    assert all(v == {"linear", "diagonal-quadratic"} for v in fams.values())


def test_compute_chunk_is_a_pure_function_of_the_chunk(study_file: Path) -> None:
    from repik.studies.parse import load_study

    chunk = load_study(study_file).plan().chunks[3]
    a, b = compute_chunk(chunk), compute_chunk(chunk)
    strip = [r[:-1] for r in a.rows], [r[:-1] for r in b.rows]
    assert strip[0] == strip[1]
    assert len(a.rows) == len(chunk) and len(a.rows[0]) == len(RESULT_COLUMNS)


# -- resume, duplicates, single writer -----------------------------------------------------------------------
@pytest.mark.slow
def test_resume_after_max_chunks_does_nothing_twice(study_file: Path, reference: Path, tmp_path: Path) -> None:
    db = tmp_path / "resume.db"
    first = run_sweep(study_file, db, max_chunks=7)
    assert (first.chunks_run, first.complete) == (7, False)
    assert assert_consistent(db) == 7
    second = run_sweep(study_file, db)
    assert (second.chunks_before, second.chunks_run, second.complete) == (7, CHUNKS - 7, True)
    third = run_sweep(study_file, db)
    assert (third.chunks_run, third.entries_run, third.complete) == (0, 0, True)
    assert assert_consistent(db) == CHUNKS
    assert_same_rows(rows_of(db), rows_of(reference))


def test_duplicates_are_impossible(study_file: Path, tmp_path: Path) -> None:
    db = tmp_path / "dup.db"
    run_sweep(study_file, db, max_chunks=1)
    with open_database(db) as database:
        key = next(iter(database.done_chunks()))
        cell_key, chunk_index = database.conn.execute(
            "SELECT cell_key, chunk_index FROM chunks WHERE chunk_key = ?", (key,)
        ).fetchone()
        rows = [
            tuple(r)
            for r in database.conn.execute(
                f"SELECT {', '.join(RESULT_COLUMNS)} FROM results WHERE chunk_key = ?", (key,)
            )
        ]
        again = ChunkResult(key, cell_key, chunk_index, rows, 0.0, "test")
        with pytest.raises(sqlite3.IntegrityError):
            database.commit_chunk(again)
        # the same rows under another chunk key: the primary key (cell, entry) refuses them
        other = ChunkResult("another-key", cell_key, chunk_index + 100, rows, 0.0, "test")
        with pytest.raises(sqlite3.IntegrityError):
            database.commit_chunk(other)
    assert assert_consistent(db) == 1


def test_a_second_writer_is_refused(study_file: Path, tmp_path: Path) -> None:
    db = tmp_path / "locked.db"
    with open_database(db), pytest.raises(InvalidArgumentError, match="another repik sweep") as exc:
        run_sweep(study_file, db)
    assert exc.value.argument == "db"
    assert chunks_done(db) == 0


def test_another_study_against_the_same_db_is_an_error(study_file: Path, tmp_path: Path) -> None:
    db = tmp_path / "one.db"
    run_sweep(study_file, db, max_chunks=1)
    changed = parse_study(STUDY.replace("seed = 3", "seed = 4"))
    with pytest.raises(InvalidArgumentError, match="holds study 'sweep-test'") as exc:
        run_sweep(changed, db)
    assert exc.value.argument == "db"
    # comments and layout do not change the study
    same = parse_study("# a comment\n" + STUDY.replace("points = 90", "points   =   90  # S"))
    assert run_sweep(same, db, max_chunks=1).chunks_before == 1


@pytest.mark.parametrize("case", ["directory", "missing-folder", "parent-is-file", "not-sqlite", "foreign-sqlite"])
def test_unusable_db_paths(study_file: Path, tmp_path: Path, case: str) -> None:
    if case == "directory":
        db = tmp_path
    elif case == "missing-folder":
        db = tmp_path / "no" / "such" / "x.db"
    elif case == "parent-is-file":
        (tmp_path / "file").write_text("x")
        db = tmp_path / "file" / "x.db"
    elif case == "not-sqlite":
        db = tmp_path / "x.db"
        db.write_text("this is not a database, " * 100)
    else:
        db = tmp_path / "x.db"
        with sqlite3.connect(db) as conn:
            conn.execute("CREATE TABLE other (a INTEGER)")
    with pytest.raises(InvalidArgumentError) as exc:
        run_sweep(study_file, db)
    assert exc.value.argument == "db"


# -- killed and interrupted ----------------------------------------------------------------------------------
@pytest.mark.slow
def test_sigkill_at_five_random_moments_then_resume(study_file: Path, reference: Path, tmp_path: Path) -> None:
    """Acceptance: SIGKILL at five random moments (fixed seed), each time after at least one new commit and
    a random delay of 0 to 2 mean chunk times (so the kill lands anywhere in the computing or committing of
    a chunk, and the study is not finished before the fifth kill); the
    database stays consistent after every kill, and the resumed run has exactly the rows of an uninterrupted
    run: same keys, no duplicates, same lengths."""
    db = tmp_path / "killed.db"
    with sqlite3.connect(reference) as conn:  # the mean time of a chunk scales the delays to this machine
        tau = float(conn.execute("SELECT AVG(seconds) FROM chunks").fetchone()[0])
    rng = random.Random(20240607)
    history = []
    for _ in range(5):
        before = chunks_done(db)
        proc = sweep_process(study_file, db)
        wait_for_commit(proc, db, before)
        time.sleep(rng.uniform(0.0, 2.0) * tau)
        alive = proc.poll() is None
        if alive:
            proc.send_signal(signal.SIGKILL)
        _, err = proc.communicate(timeout=60)
        assert alive or proc.returncode == 0, err
        done = assert_consistent(db)
        history.append((alive, proc.returncode, before, done))
    kills = [h for h in history if h[0]]
    assert len(kills) == 5, f"the study finished before a kill: {history}"
    assert all(rc == -signal.SIGKILL for _, rc, _, _ in kills)
    assert all(done > before for _, _, before, done in history)
    assert history[-1][3] < CHUNKS
    final = sweep_process(study_file, db, "--json")
    out, err = final.communicate(timeout=300)
    assert final.returncode == 0, err
    report = json.loads(out)
    assert report["complete"] and report["chunks_before"] == history[-1][3]
    assert assert_consistent(db) == CHUNKS
    assert_same_rows(rows_of(db), rows_of(reference))


@pytest.mark.slow
def test_ctrl_c_stops_after_committing_what_finished(
    study_file: Path, reference: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A real SIGINT while a chunk is being committed: the commit completes, then the sweep stops."""
    from repik.studies.store import StudyDatabase

    db = tmp_path / "interrupted.db"
    original = StudyDatabase.commit_chunk
    calls = []

    def commit_then_interrupted(self: StudyDatabase, result: ChunkResult) -> None:
        calls.append(result.chunk_key)
        if len(calls) == 3:
            os.kill(os.getpid(), signal.SIGINT)  # arrives in the middle of the commit
        original(self, result)

    monkeypatch.setattr(StudyDatabase, "commit_chunk", commit_then_interrupted)
    report = run_sweep(study_file, db)
    assert report.interrupted and not report.complete
    assert report.chunks_run == 3 and assert_consistent(db) == 3
    monkeypatch.setattr(StudyDatabase, "commit_chunk", original)
    # a SIGINT while a chunk is computed: that chunk is lost, the finished ones are kept
    seen = []

    def progress(done: int, total: int) -> None:
        seen.append(done)
        if len(seen) == 2:
            os.kill(os.getpid(), signal.SIGINT)

    report = run_sweep(study_file, db, progress=progress)
    assert report.interrupted and report.chunks_before == 3 and report.chunks_run == 1
    assert assert_consistent(db) == 4
    assert run_sweep(study_file, db).complete
    assert_same_rows(rows_of(db), rows_of(reference))


@pytest.mark.slow
def test_sigterm_stops_like_ctrl_c(study_file: Path, reference: Path, tmp_path: Path) -> None:
    """SIGTERM (what batch schedulers send) right after the first commit of a ``repik sweep`` process: the
    chunks that had finished are committed, the report says interrupted, one line says so, the exit code is
    128 + 15, the lock file is gone, and rerunning resumes to exactly the rows of an uninterrupted run."""
    db = tmp_path / "terminated.db"
    proc = sweep_process(study_file, db, "--json")
    wait_for_commit(proc, db, 0)
    assert proc.poll() is None, "the sweep finished before the signal"
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + signal.SIGTERM, err
    report = json.loads(out)
    assert report["interrupted"] and not report["complete"] and report["chunks_run"] >= 1
    assert err.strip().splitlines() == [
        f"repik: stopped by SIGTERM after committing {report['chunks_run']} chunk(s) this run; "
        "rerun the same command to resume"
    ]
    assert assert_consistent(db) == report["chunks_run"]
    assert not db.with_name(db.name + ".lock").exists()
    resumed = run_sweep(study_file, db)
    assert resumed.complete and resumed.chunks_before == report["chunks_run"]
    assert_same_rows(rows_of(db), rows_of(reference))


def test_signals_are_restored_after_a_sweep(study_file: Path, tmp_path: Path) -> None:
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    run_sweep(study_file, tmp_path / "x.db", max_chunks=1)
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before


@pytest.mark.slow
def test_rows_do_not_depend_on_the_numba_threads(study_file: Path) -> None:
    import numba

    from repik.studies.parse import load_study

    chunk = next(c for c in load_study(study_file).plan().chunks if c.cell.family == "linear")
    before = numba.get_num_threads()
    try:
        rows = []
        for threads in sorted({1, numba.config.NUMBA_NUM_THREADS}):
            numba.set_num_threads(threads)
            rows.append([r[:-1] for r in compute_chunk(chunk).rows])
    finally:
        numba.set_num_threads(before)
    assert all(r == rows[0] for r in rows)


# -- Dask ----------------------------------------------------------------------------------------------------
@pytest.mark.slow
def test_dask_local_two_workers_gives_the_local_rows(
    study_file: Path, reference: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("distributed")
    db = tmp_path / "dask.db"
    code = main(["sweep", str(study_file), "--db", str(db), "--dask", "local", "--workers", "2", "--json"])
    out = capsys.readouterr().out
    assert code == 0
    report = json.loads(out)
    assert report["workers"] == 2 and report["backend"] == "dask local" and report["complete"]
    assert assert_consistent(db) == CHUNKS
    assert_same_rows(rows_of(db), rows_of(reference))
    with sqlite3.connect(db) as conn:
        workers = {r[0] for r in conn.execute("SELECT worker FROM chunks")}
    assert len(workers) == 2 and str(os.getpid()) not in {w.split(":")[-1] for w in workers}


@pytest.mark.slow
def test_dask_client_ctrl_c_commits_the_finished_chunks(study_file: Path, reference: Path, tmp_path: Path) -> None:
    """An existing client (here an in-process cluster of threads); Ctrl-C after the first commit: every chunk
    that had finished is committed, none twice, and the resumed database is the reference."""
    distributed = pytest.importorskip("distributed")
    db = tmp_path / "dask-interrupted.db"
    seen = []

    def progress(done: int, total: int) -> None:
        seen.append(done)
        if len(seen) == 2:
            os.kill(os.getpid(), signal.SIGINT)

    with distributed.Client(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=None) as client:
        report = run_sweep(study_file, db, client=client, progress=progress)
    assert report.interrupted and report.chunks_run >= 1 and report.backend.startswith("dask")
    assert assert_consistent(db) == report.chunks_run < CHUNKS
    assert run_sweep(study_file, db).complete
    assert_same_rows(rows_of(db), rows_of(reference))


@pytest.mark.slow
def test_dask_unreachable_scheduler_is_bad_input(study_file: Path, tmp_path: Path) -> None:
    pytest.importorskip("distributed")
    with pytest.raises(InvalidArgumentError) as exc:
        run_sweep(study_file, tmp_path / "x.db", dask="tcp://127.0.0.1:9", connect_timeout=1.0)
    assert exc.value.argument == "dask"
    assert list(tmp_path.iterdir()) == []  # checked before writing: no database, no lock file
    with pytest.raises(InvalidArgumentError) as exc:
        run_sweep(study_file, tmp_path / "x.db", dask="local", workers=0)
    assert exc.value.argument == "workers" and list(tmp_path.iterdir()) == []


# -- reading the results -------------------------------------------------------------------------------------
@pytest.mark.slow
def test_summary_counts_best_worst_and_deltas(reference: Path) -> None:
    summary = read_summary(reference)
    rows = read_rows(reference)
    assert summary["entries"] == ROWS and summary["complete"]
    assert summary["families"] == ["linear", "diagonal-quadratic"]
    assert len(summary["cells"]) == CELLS
    for c in summary["cells"]:
        mine = [r for r in rows if r["cell_key"] == c["cell_key"]]
        passed = [r for r in mine if r["passed"]]
        assert c["generated"] == 10 and c["entries"] == len(mine) == c["rows"]
        assert c["accepted"] == sum(r["accepted"] for r in mine)
        assert c["passed"] == len(passed)
        if passed:
            assert c["best_length_deg"] == min(r["length_deg"] for r in passed)
            assert c["worst_length_deg"] == max(r["length_deg"] for r in passed)
            best = min(passed, key=lambda r: r["length_deg"])
            assert c["best"]["q_init_deg"] == json.loads(best["q_init_deg"])
    assert len(summary["deltas"]) == CELLS // 2
    for d in summary["deltas"]:
        lin = {r["entry_index"]: r for r in rows if r["group_key"] == d["group_key"] and r["family"] == "linear"}
        quad = {r["entry_index"]: r for r in rows if r["group_key"] == d["group_key"] and r["family"] != "linear"}
        both = [i for i in lin if lin[i]["passed"] and quad[i]["passed"]]
        delta = [quad[i]["length_deg"] - lin[i]["length_deg"] for i in sorted(both)]
        assert d["passed_both"] == len(both) and d["families"] == ["linear", "diagonal-quadratic"]
        assert d["delta_values_deg"] == pytest.approx(delta)
        if delta:
            assert d["delta_min_deg"] == pytest.approx(min(delta)) and d["delta_max_deg"] == pytest.approx(max(delta))


def test_summary_of_a_partial_study(study_file: Path, tmp_path: Path) -> None:
    db = tmp_path / "partial.db"
    run_sweep(study_file, db, max_chunks=3)
    summary = read_summary(db)
    assert summary["entries"] == 6 and not summary["complete"]
    assert summary["chunks_done"] == 3 and summary["chunks_total"] == CHUNKS
    assert sum(c["rows"] for c in summary["cells"]) == 6


def test_the_lock_file_lives_as_long_as_the_writer(study_file: Path, tmp_path: Path) -> None:
    db = tmp_path / "locked.db"
    lock = tmp_path / "locked.db.lock"
    with open_database(db):
        assert lock.exists()
    assert not lock.exists()
    run_sweep(study_file, db, max_chunks=1)
    assert not lock.exists()
    lock.write_text("")  # left by a writer that was killed: it does not block the next one
    assert run_sweep(study_file, db, max_chunks=1).chunks_before == 1
    assert not lock.exists()


def test_a_plan_that_fails_writes_nothing(tmp_path: Path) -> None:
    """A grid too coarse to reach x(0) is found when the plan is made: before the database is created."""
    study = parse_study(
        STUDY.replace("center = [1.5, 0.5], radius = [0.5, 0.7]", "center = [0.0, 2.7], radius = 0.2").replace(
            "samples = 10", 'method = "grid"\ngrid_step_deg = 170'
        )
    )
    with pytest.raises(InvalidArgumentError) as exc:
        run_sweep(study, tmp_path / "x.db")
    assert exc.value.argument == "entries.grid_step_deg"
    assert list(tmp_path.iterdir()) == []


def _damage(db: Path, seed: int) -> bytes:
    """8 KB of random bytes over the middle of the file; returns the damaged content."""
    data = bytearray(db.read_bytes())
    middle = len(data) // 2 - 4096
    data[middle : middle + 8192] = random.Random(seed).randbytes(8192)
    db.write_bytes(bytes(data))
    return bytes(data)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_damaged_db_is_refused_on_open(study_file: Path, reference: Path, tmp_path: Path, seed: int) -> None:
    db = tmp_path / "damaged.db"
    db.write_bytes(reference.read_bytes())
    data = _damage(db, seed)
    for call in (read_summary, read_rows, lambda p: run_sweep(study_file, p), open_database):
        with pytest.raises(InvalidArgumentError, match="is damaged") as exc:
            call(db)
        assert exc.value.argument == "db"
    assert db.read_bytes() == data and [p.name for p in tmp_path.iterdir()] == ["damaged.db"]


def test_rows_lost_without_their_chunk_are_damage(study_file: Path, reference: Path, tmp_path: Path) -> None:
    """Pages intact but rows missing (deleted by hand): the finished chunks no longer match their rows."""
    db = tmp_path / "lost.db"
    db.write_bytes(reference.read_bytes())
    with sqlite3.connect(db) as conn:
        conn.execute("DELETE FROM results WHERE entry_index = 0")
    with pytest.raises(InvalidArgumentError, match="result rows where the finished chunks record"):
        read_summary(db)
    with pytest.raises(InvalidArgumentError, match="is damaged"):
        run_sweep(study_file, db)


def test_reading_a_missing_or_foreign_db(tmp_path: Path) -> None:
    with pytest.raises(InvalidArgumentError, match="does not exist") as exc:
        read_summary(tmp_path / "nope.db")
    assert exc.value.argument == "db"
    with sqlite3.connect(tmp_path / "other.db") as conn:
        conn.execute("CREATE TABLE t (a)")
    with pytest.raises(InvalidArgumentError, match="not a repik study database"):
        read_summary(tmp_path / "other.db")
