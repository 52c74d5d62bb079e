"""``repik sweep`` and ``repik results``: JSON contracts, exports, plots, errors before any work, exit codes."""

from __future__ import annotations

import csv
import json
import os
import signal
import sqlite3
from pathlib import Path
from typing import Any

import pytest

from repik.cli import main

STUDY = """
[study]
name = "cli-test"

[[arms]]
links = [1, 1, 1]

[[loops]]
circle = { center = [1.5, 0.5], radius = [0.4, 0.6] }

[entries]
samples = 4
seed = 1
chunk_size = 2

[method]
families = ["linear", "diagonal-quadratic"]
points = 60
"""
ROWS = 2 * 2 * 4


@pytest.fixture(scope="module", autouse=True)
def one_numba_thread() -> Any:
    """One numba thread (see tests/test_sweep.py): same rows, much faster on the shared 2-core machine."""
    import numba

    before = numba.get_num_threads()
    numba.set_num_threads(1)
    yield
    numba.set_num_threads(before)


def run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, Any, str]:
    code = main(list(args))
    out = capsys.readouterr()
    try:
        payload = json.loads(out.out)
    except json.JSONDecodeError:
        payload = out.out
    return code, payload, out.err


@pytest.fixture(scope="module")
def finished(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, dict[str, Any]]:
    folder = tmp_path_factory.mktemp("cli")
    study = folder / "cli-test.toml"
    study.write_text(STUDY)
    db = folder / "cli-test.db"
    code = main(["sweep", str(study), "--db", str(db), "--json"])
    assert code == 0
    return study, db, {}


@pytest.mark.slow
def test_sweep_json_contract_and_default_db(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    study = tmp_path / "s.toml"
    study.write_text(STUDY)
    code, p, err = run(capsys, "sweep", str(study), "--max-chunks", "3", "--json")
    assert code == 0, err
    assert (tmp_path / "s.db").exists()  # the default database is STUDY.db
    for key in ("chunks_total", "chunks_run", "entries_total", "entries_done", "seconds", "complete", "interrupted"):
        assert key in p
    assert p["chunks_total"] == 8 and p["chunks_run"] == 3 and p["entries_done"] == 6 and not p["complete"]
    code, p, _ = run(capsys, "sweep", str(study), "--json")
    assert code == 0 and p["chunks_before"] == 3 and p["chunks_run"] == 5 and p["complete"]
    code, text, _ = run(capsys, "sweep", str(study))
    assert code == 0 and "8 / 8" in text and "0 this run" in text


@pytest.mark.slow
def test_results_json_contract(finished: tuple[Path, Path, dict[str, Any]], capsys: pytest.CaptureFixture[str]) -> None:
    _, db, _ = finished
    code, p, err = run(capsys, "results", str(db), "--json")
    assert code == 0, err
    assert p["entries"] == ROWS and p["complete"] and p["study"] == "cli-test"
    assert len(p["cells"]) == 4
    with sqlite3.connect(db) as conn:
        best = dict(
            conn.execute("SELECT cell_key, MIN(length_deg) FROM results WHERE passed = 1 GROUP BY cell_key").fetchall()
        )
    for c in p["cells"]:
        for key in ("arm_links", "loop", "radius", "family", "points", "region_size", "delta_deg"):
            assert key in c
        assert c["arm_links"] == [1.0, 1.0, 1.0] and c["points"] == 60
        assert c["best_length_deg"] == best.get(c["cell_key"])
        assert c["generated"] == 4 and c["accepted"] <= c["entries"] and c["passed"] <= c["accepted"]
    assert [c["radius"] for c in p["cells"]] == [0.4, 0.4, 0.6, 0.6]
    assert len(p["deltas"]) == 2 and "delta_values_deg" not in p["deltas"][0]
    for d in p["deltas"]:
        assert d["families"] == ["linear", "diagonal-quadratic"]
        if d["passed_both"]:
            assert d["delta_min_deg"] <= d["delta_max_deg"]


@pytest.mark.slow
def test_results_exports_and_plots(
    finished: tuple[Path, Path, dict[str, Any]], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _, db, _ = finished
    out = tmp_path / "out"
    code, p, err = run(capsys, "results", str(db), "--json", "--out", str(out))
    assert code == 0, err
    names = {Path(f).name for f in p["files"]}
    assert {"results.csv", "cells.csv", "deltas.csv", "length_vs_radius.png", "delta_histograms.png"} <= names
    with (out / "results.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == ROWS
    with sqlite3.connect(db) as conn:
        lengths = {(k, i): v for k, i, v in conn.execute("SELECT cell_key, entry_index, length_deg FROM results")}
    for r in rows:
        v = lengths[(r["cell_key"], int(r["entry_index"]))]
        assert (r["length_deg"] == "") if v is None else float(r["length_deg"]) == pytest.approx(v, rel=1e-15)
    pq = pytest.importorskip("pyarrow.parquet")
    assert "results.parquet" in names
    table = pq.read_table(out / "results.parquet")
    assert table.num_rows == ROWS
    as_dict = table.to_pydict()
    assert sorted(zip(as_dict["cell_key"], as_dict["entry_index"], strict=True)) == sorted(lengths)
    for k, i, v in zip(as_dict["cell_key"], as_dict["entry_index"], as_dict["length_deg"], strict=True):
        assert v == lengths[(k, i)]
    for png in ("length_vs_radius.png", "delta_histograms.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the text output names the files too
    code, text, _ = run(capsys, "results", str(db), "--out", str(out))
    assert code == 0 and "cli-test" in text and "results.parquet" in text and "Table 3" in text


@pytest.mark.parametrize(
    ("old", "new", "field"),
    [
        ("samples = 4", "sample = 4", "entries.sample"),
        ("radius = [0.4, 0.6]", "radius = []", "loops[0].circle.radius"),
        ("samples = 4", 'samples = "four"', "entries.samples"),
        ("radius = [0.4, 0.6]", "radius = [0.4, 2.5]", "loops[0].circle"),
    ],
)
def test_a_bad_study_fails_before_any_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], old: str, new: str, field: str
) -> None:
    study = tmp_path / "bad.toml"
    study.write_text(STUDY.replace(old, new))
    db = tmp_path / "bad.db"
    code, out, err = run(capsys, "sweep", str(study), "--db", str(db))
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"repik: error: {field}: ") and "bad.toml" in lines[0]
    assert "Traceback" not in err and out == ""
    assert not db.exists()


def test_an_unwritable_db_fails_before_any_work(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    study = tmp_path / "s.toml"
    study.write_text(STUDY)
    (tmp_path / "file").write_text("")
    for db in (tmp_path / "file" / "x.db", tmp_path / "missing" / "x.db", tmp_path):
        code, out, err = run(capsys, "sweep", str(study), "--db", str(db))
        assert code == 2 and out == ""
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("repik: error: --db: ")


def test_another_study_against_a_db_is_exit_2(
    finished: tuple[Path, Path, dict[str, Any]], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _, db, _ = finished
    other = tmp_path / "other.toml"
    other.write_text(STUDY.replace("seed = 1", "seed = 2"))
    code, _, err = run(capsys, "sweep", str(other), "--db", str(db))
    assert code == 2 and err.startswith("repik: error: --db: ") and "holds study 'cli-test'" in err


def test_bad_options(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    study = tmp_path / "s.toml"
    study.write_text(STUDY)
    code, _, err = run(capsys, "sweep", str(study), "--workers", "2")
    assert code == 2 and "--workers" in err
    code, _, err = run(capsys, "sweep", str(study), "--max-chunks", "-1")
    assert code == 2 and "--max-chunks" in err
    code, _, err = run(capsys, "sweep", str(tmp_path / "none.toml"))
    assert code == 2 and "STUDY" in err and "cannot read" in err
    assert not (tmp_path / "s.db").exists() and not (tmp_path / "none.db").exists()


def test_results_of_a_missing_or_foreign_db(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "results", str(tmp_path / "nope.db"))
    assert code == 2 and err.startswith("repik: error: DB: ") and "does not exist" in err
    with sqlite3.connect(tmp_path / "x.db") as conn:
        conn.execute("CREATE TABLE t (a)")
    code, _, err = run(capsys, "results", str(tmp_path / "x.db"), "--json")
    assert code == 2 and "not a repik study database" in err


@pytest.mark.slow
def test_ctrl_c_exits_130_with_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import repik.studies.runner

    study = tmp_path / "s.toml"
    study.write_text(STUDY)
    original = repik.studies.runner.compute_chunk
    calls = []

    def interrupted_on_the_third(chunk: Any) -> Any:
        calls.append(chunk.key)
        if len(calls) == 3:
            os.kill(os.getpid(), signal.SIGINT)
        return original(chunk)

    monkeypatch.setattr(repik.studies.runner, "compute_chunk", interrupted_on_the_third)
    code, out, err = run(capsys, "sweep", str(study), "--json")
    assert code == 130
    assert out["interrupted"] and out["chunks_run"] == 2 and not out["complete"]
    assert err.strip().splitlines() == [
        "repik: interrupted after committing 2 chunk(s) this run; rerun the same command to resume"
    ]
    monkeypatch.setattr(repik.studies.runner, "compute_chunk", original)
    code, out, _ = run(capsys, "sweep", str(study), "--json")
    assert code == 0 and out["chunks_before"] == 2 and out["complete"]


@pytest.mark.slow
def test_sweep_on_a_scheduler_address(
    finished: tuple[Path, Path, dict[str, Any]], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``--dask tcp://...``: a running scheduler (here an in-process cluster on localhost) gives the same rows."""
    distributed = pytest.importorskip("distributed")
    study, reference, _ = finished
    db = tmp_path / "address.db"
    with (
        distributed.LocalCluster(
            n_workers=1,
            threads_per_worker=2,
            processes=False,
            protocol="tcp",
            host="127.0.0.1",
            dashboard_address=None,
        ) as cluster,
        distributed.Client(cluster),
    ):
        code, p, err = run(capsys, "sweep", str(study), "--db", str(db), "--dask", cluster.scheduler_address, "--json")
    assert code == 0, err
    assert p["backend"] == f"dask {cluster.scheduler_address}" and p["complete"]
    query = "SELECT cell_key, entry_index, status, length_deg, coefficients FROM results ORDER BY 1, 2"
    with sqlite3.connect(db) as a, sqlite3.connect(reference) as b:
        assert a.execute(query).fetchall() == b.execute(query).fetchall()


# -- hardening: nothing written on bad input, damaged stores, directories ---------------------------------------
def _left_behind(folder: Path, db: Path) -> list[str]:
    """The database, its lock and its WAL files, where present."""
    names = [db.name, db.name + ".lock", db.name + "-wal", db.name + "-shm"]
    return [n for n in names if (folder / n).exists()]


@pytest.mark.parametrize(
    ("old", "new", "field", "words"),
    [
        (
            "samples = 4",
            'method = "grid"\ngrid_step_deg = 0.0001',
            "entries.grid_step_deg",
            "0.0001 deg would make 9.33e+19 grid candidates",
        ),
        ("points = 60", "points = 10000000000", "method.points", "10000000000 steps would need about"),
    ],
)
def test_a_study_too_big_fails_before_any_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], old: str, new: str, field: str, words: str
) -> None:
    study = tmp_path / "big.toml"
    study.write_text(STUDY.replace("links = [1, 1, 1]", "links = [1, 1, 1, 1, 1]").replace(old, new))
    code, out, err = run(capsys, "sweep", str(study), "--json")
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"repik: error: {field}: ") and words in lines[0]
    assert "iB" in lines[0] and "the limit is" in lines[0] and "big.toml" in lines[0]
    assert _left_behind(tmp_path, tmp_path / "big.db") == []


@pytest.mark.slow
def test_dask_errors_leave_nothing_behind(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """``--dask local --workers 0`` and an unreachable scheduler: exit 2, and no database nor lock file."""
    pytest.importorskip("distributed")
    import repik.studies.dask_backend

    study = tmp_path / "s.toml"
    study.write_text(STUDY)
    code, _, err = run(capsys, "sweep", str(study), "--dask", "local", "--workers", "0")
    assert code == 2 and err.strip().splitlines() == ["repik: error: --workers: must be at least 1, got 0"]
    assert _left_behind(tmp_path, tmp_path / "s.db") == []
    connect = repik.studies.dask_backend.connect  # the command line waits 20 s for a scheduler: 1 s here
    monkeypatch.setattr(repik.studies.dask_backend, "connect", lambda d, w, timeout: connect(d, w, timeout=1.0))
    code, out, err = run(capsys, "sweep", str(study), "--dask", "tcp://127.0.0.1:1", "--json")
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("repik: error: --dask: cannot connect to the scheduler")
    assert _left_behind(tmp_path, tmp_path / "s.db") == []


def test_a_damaged_db_is_exit_2_and_never_complete(
    finished: tuple[Path, Path, dict[str, Any]], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """8 KB of random bytes (fixed seed) written over the middle of a finished database: ``results`` and
    ``sweep`` say it is damaged and what to do (exit 2, one line), and leave the file as it was."""
    import random

    study, reference, _ = finished
    db = tmp_path / "damaged.db"
    data = bytearray(reference.read_bytes())
    assert len(data) >= 16384
    middle = len(data) // 2 - 4096
    data[middle : middle + 8192] = random.Random(8).randbytes(8192)
    db.write_bytes(bytes(data))
    for args in (
        ["results", str(db)],
        ["results", str(db), "--json"],
        ["sweep", str(study), "--db", str(db), "--json"],
    ):
        code, out, err = run(capsys, *args)
        assert code == 2 and out == "", args
        lines = err.strip().splitlines()
        option = "DB" if args[0] == "results" else "--db"
        assert len(lines) == 1 and lines[0].startswith(f"repik: error: {option}: {db} is damaged"), lines
        assert "move it away and run repik sweep again" in lines[0]
        assert db.read_bytes() == bytes(data)
        assert _left_behind(tmp_path, db) == ["damaged.db"]


def test_results_of_a_directory(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "results", str(tmp_path))
    assert code == 2
    assert err.strip().splitlines() == [
        f"repik: error: DB: {tmp_path} is a directory, not a study database: give the .db file written by repik sweep"
    ]
    (tmp_path / "a.db").write_bytes(b"")
    code, _, err = run(capsys, "results", str(tmp_path))
    assert code == 2 and "is a directory" in err and "(it holds a.db)" in err
