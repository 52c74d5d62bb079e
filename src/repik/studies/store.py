"""The study database: an embedded SQLite file with one writer, checked on every open.

Tables: ``study`` (the study file, its canonical form and hash: a database holds one study), ``cells`` (the
plan: parameters, generated candidates, entries and chunks per cell), ``chunks`` (finished chunks) and
``results`` (one row per entry and cell, i.e. per entry and family).

The writer (:func:`open_database`) holds an exclusive lock on ``DB.lock`` while it is open and removes the
file when it closes; the database is in WAL mode with ``synchronous=FULL``, so a process killed at any
moment loses at most the chunks in flight, and a chunk is either wholly in the database or not at all
(:meth:`StudyDatabase.commit_chunk`); primary keys make a duplicate row impossible. Every open runs SQLite's
``PRAGMA quick_check`` and compares the rows with the finished chunks: a damaged file is bad input (naming
the database), never read as results nor resumed. :func:`probe_database` does the same checks without
writing anything, so that a sweep can refuse a database before it starts.
"""

from __future__ import annotations

import contextlib
import errno
import json
import math
import os
import shutil
import sqlite3
from collections.abc import Iterator
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from repik.errors import InvalidArgumentError
from repik.studies.compute import RESULT_COLUMNS, ChunkResult
from repik.studies.lock import WriterLock, held_by_another, lock_path
from repik.studies.spec import Plan, Study

__all__ = [
    "SCHEMA",
    "SCHEMA_VERSION",
    "StudyDatabase",
    "connect_read",
    "open_database",
    "probe_database",
    "reading",
]

SCHEMA_VERSION = 1

SCHEMA = """
CREATE TABLE IF NOT EXISTS study (
    id INTEGER PRIMARY KEY CHECK (id = 1),
    name TEXT NOT NULL,
    hash TEXT NOT NULL,
    source TEXT NOT NULL,
    canonical TEXT NOT NULL,
    families TEXT NOT NULL,
    repik_version TEXT NOT NULL,
    schema_version INTEGER NOT NULL,
    created_utc TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS cells (
    cell_key TEXT PRIMARY KEY,
    cell_index INTEGER NOT NULL UNIQUE,
    group_key TEXT NOT NULL,
    params TEXT NOT NULL,
    family TEXT NOT NULL,
    radius REAL,
    generated INTEGER NOT NULL,
    entries INTEGER NOT NULL,
    chunks INTEGER NOT NULL
);
CREATE TABLE IF NOT EXISTS chunks (
    chunk_key TEXT PRIMARY KEY,
    cell_key TEXT NOT NULL REFERENCES cells (cell_key),
    chunk_index INTEGER NOT NULL,
    entries INTEGER NOT NULL,
    seconds REAL NOT NULL,
    cpu_seconds REAL NOT NULL,
    worker TEXT NOT NULL,
    finished_utc TEXT NOT NULL,
    UNIQUE (cell_key, chunk_index)
);
CREATE TABLE IF NOT EXISTS results (
    cell_key TEXT NOT NULL REFERENCES cells (cell_key),
    entry_index INTEGER NOT NULL,
    chunk_key TEXT NOT NULL REFERENCES chunks (chunk_key),
    group_key TEXT NOT NULL,
    cell_index INTEGER NOT NULL,
    arm_links TEXT NOT NULL,
    task TEXT NOT NULL,
    loop_kind TEXT NOT NULL,
    loop_params TEXT NOT NULL,
    radius REAL,
    family TEXT NOT NULL,
    points INTEGER NOT NULL,
    region_size INTEGER NOT NULL,
    delta_deg REAL NOT NULL,
    max_iterations INTEGER NOT NULL,
    q_init_deg TEXT NOT NULL,
    q_init_rad TEXT NOT NULL,
    accepted INTEGER NOT NULL,
    accept_reason TEXT NOT NULL,
    status TEXT NOT NULL,
    reason TEXT NOT NULL,
    passed INTEGER NOT NULL,
    length_deg REAL,
    closure_deg REAL,
    iterations INTEGER NOT NULL,
    coefficients TEXT,
    seconds REAL NOT NULL,
    PRIMARY KEY (cell_key, entry_index)
);
CREATE INDEX IF NOT EXISTS results_chunk ON results (chunk_key);
CREATE INDEX IF NOT EXISTS results_group ON results (group_key, entry_index);
"""

TABLES = frozenset({"study", "cells", "chunks", "results"})
SQLITE_MAGIC = b"SQLite format 3\x00"


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def _version() -> str:
    from repik import __version__

    return __version__


#: SQLite's primary result codes of a file that is not a sound database (the others: the disk, the OS, locks)
_SQLITE_DAMAGED = {11, 26}  # SQLITE_CORRUPT, SQLITE_NOTADB
_SQLITE_FULL = 13
#: SQLITE_IOERR, SQLITE_CANTOPEN: on a full disk, SQLite often says this (it cannot grow its WAL index)
_SQLITE_IO = {10, 14}
#: free bytes below which a disk counts as full (SQLite's WAL index needs 32 KiB)
_FULL_BELOW = 2**20


def _disk_full(p: Path) -> bool:
    try:
        return shutil.disk_usage(p.resolve().parent).free < _FULL_BELOW
    except OSError:
        return False



def _sqlite_failure(p: Path, exc: sqlite3.DatabaseError) -> Exception:
    """What a SQLite error on ``p`` means: a damaged file, a full disk (an ``OSError``, as a failed write is),
    or another failure to use the file (I/O, permissions, locks), which says nothing about its contents."""
    code = getattr(exc, "sqlite_errorcode", None)
    primary = None if code is None else int(code) & 0xFF
    if primary == _SQLITE_FULL or (primary in _SQLITE_IO and _disk_full(p)):
        return OSError(errno.ENOSPC, "No space left on device", str(p))
    if primary is None or primary in _SQLITE_DAMAGED:
        return _damaged(p, f"SQLite: {exc}")
    return InvalidArgumentError("db", f"cannot use {p} (SQLite: {exc}), which says nothing of its contents")


# -- checks on open ------------------------------------------------------------------------------------------
def _damaged(p: Path, why: str) -> InvalidArgumentError:
    return InvalidArgumentError(
        "db",
        f"{p} is damaged ({why}): its results cannot be trusted; move it away and run repik sweep again to "
        f"compute the study into a new database (sqlite3 {p.name} .recover may save what is left)",
    )


def _is_sqlite_file(p: Path) -> bool:
    try:
        with p.open("rb") as fh:
            head = fh.read(len(SQLITE_MAGIC))
    except OSError:
        return False
    return head in (SQLITE_MAGIC, b"")


def _tables(conn: sqlite3.Connection, p: Path) -> set[str]:
    try:
        return {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
    except sqlite3.DatabaseError as exc:
        if _is_sqlite_file(p):
            raise _sqlite_failure(p, exc) from None
        raise InvalidArgumentError("db", f"{p} is not a SQLite database ({exc})") from None


def check_integrity(conn: sqlite3.Connection, p: Path) -> None:
    """``PRAGMA quick_check`` (pages, b-trees, record formats), then every finished chunk has all its rows and
    no row is without its chunk; a failure is reported as a damaged database (naming ``db``)."""
    try:
        problems = [str(r[0]) for r in conn.execute("PRAGMA quick_check(5)")]
        if problems != ["ok"]:
            first = " ".join(problems[0].split())
            raise _damaged(p, f"SQLite quick_check: {first[:120]}")
        tables = _tables(conn, p)
        if {"chunks", "results"} <= tables:
            rows, recorded = conn.execute(
                "SELECT (SELECT COUNT(*) FROM results), (SELECT COALESCE(SUM(entries), 0) FROM chunks)"
            ).fetchone()
            if rows != recorded:
                raise _damaged(p, f"{rows} result rows where the finished chunks record {recorded}")
    except sqlite3.DatabaseError as exc:
        raise _sqlite_failure(p, exc) from None


def _connect_existing(p: Path) -> sqlite3.Connection:
    """A connection to an existing file (never created here) that only reads. Read-write where the file
    allows it (SQLite falls back to read-only where it does not): the WAL files a connection needs are then
    removed when the last one closes, where a read-only connection to a WAL database leaves them behind."""
    return sqlite3.connect(f"{p.resolve().as_uri()}?mode=rw", uri=True, timeout=30.0)


def _check_stored_study(conn: sqlite3.Connection, p: Path, study: Study | None) -> None:
    """The schema version this repik writes, and (given ``study``) the same study: a database holds one."""
    row = conn.execute("SELECT name, hash, schema_version FROM study WHERE id = 1").fetchone()
    if row is None:
        return
    if int(row[2]) != SCHEMA_VERSION:
        raise InvalidArgumentError("db", f"{p} has schema version {row[2]}, this repik writes {SCHEMA_VERSION}")
    if study is not None and row[1] != study.hash:
        raise InvalidArgumentError(
            "db",
            f"{p} holds study {row[0]!r} (hash {row[1][:12]}), not this study file "
            f"({study.name!r}, hash {study.hash[:12]}): give another --db, or the study file it was made from",
        )


def _inspect_for_writing(conn: sqlite3.Connection, p: Path, study: Study | None) -> None:
    tables = _tables(conn, p)
    if tables and "study" not in tables:
        raise InvalidArgumentError("db", f"{p} is a SQLite database, but not a repik study database")
    check_integrity(conn, p)
    if "study" in tables:
        _check_stored_study(conn, p, study)


def _check_path(p: Path) -> bool:
    """Whether ``p`` exists; raises when it cannot be a database this process may write."""
    if p.is_dir():
        raise InvalidArgumentError("db", f"{p} is a directory")
    parent = p.parent if str(p.parent) else Path(".")
    if parent.exists() and not parent.is_dir():
        raise InvalidArgumentError("db", f"cannot create {p}: {parent} is not a folder")
    if not parent.is_dir():
        raise InvalidArgumentError("db", f"cannot create {p}: folder {parent} does not exist")
    existed = p.exists()
    if existed and not os.access(p, os.R_OK | os.W_OK):
        raise InvalidArgumentError("db", f"{p} is not writable")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InvalidArgumentError(
            "db", f"cannot {'write next to' if existed else 'create'} {p}: folder {parent} is not writable"
        )
    return existed


def probe_database(path: str | Path, *, study: Study | None = None) -> None:
    """Every check of :func:`open_database`, read-only: a path that cannot be written, a file that is not a
    study database, a damaged one, one locked by another sweep or holding another study raises
    :class:`InvalidArgumentError` naming ``db``; nothing is created."""
    p = Path(path)
    if not _check_path(p):
        return
    if held_by_another(p):
        raise InvalidArgumentError("db", f"{p} is being written by another repik sweep (lock {lock_path(p)})")
    if p.stat().st_size == 0:
        return
    conn = _connect_existing(p)
    try:
        _inspect_for_writing(conn, p, study)
    finally:
        conn.close()


# -- the writer ----------------------------------------------------------------------------------------------
def _remove_new(p: Path) -> None:
    """Remove a database this process created and could not set up (and its WAL files)."""
    for f in (p, p.with_name(p.name + "-wal"), p.with_name(p.name + "-shm")):
        with contextlib.suppress(OSError):
            f.unlink()


def _setup(conn: sqlite3.Connection, p: Path, study: Study | None, existed: bool) -> None:
    if existed:
        _inspect_for_writing(conn, p, study)
    mode = conn.execute("PRAGMA journal_mode = WAL").fetchone()[0]
    if str(mode).lower() != "wal":
        raise InvalidArgumentError("db", f"{p}: cannot use the WAL journal (got {mode!r})")
    conn.execute("PRAGMA synchronous = FULL")
    conn.execute("PRAGMA foreign_keys = ON")
    conn.executescript(SCHEMA)


def open_database(path: str | Path, *, study: Study | None = None) -> StudyDatabase:
    """Open (or create) a study database for writing: WAL journal, ``synchronous=FULL``, foreign keys.

    Raises :class:`InvalidArgumentError` naming ``db`` when the path cannot be written, is not a SQLite
    database, is another application's database, is damaged, is locked by another sweep, or holds another
    study (``study`` given). A database created here and refused is removed again.

    Parameters
    ----------
    path : str or Path
        The database file.
    study : Study, optional
        The study it must hold (or is created for).

    Returns
    -------
    StudyDatabase
        The open database.

    Raises
    ------
    InvalidArgumentError
        Naming ``db``, for the cases above.
    """
    p = Path(path)
    existed = _check_path(p)
    lock = WriterLock.acquire(p)
    try:
        conn = sqlite3.connect(p, isolation_level=None, timeout=30.0)
        try:
            _setup(conn, p, study, existed)
        except sqlite3.DatabaseError as exc:
            conn.close()
            if _is_sqlite_file(p) and existed:
                raise _sqlite_failure(p, exc) from None
            raise InvalidArgumentError("db", f"{p} is not a usable SQLite database ({exc})") from None
        except BaseException:
            conn.close()
            raise
    except BaseException:
        if not existed:
            _remove_new(p)
        if lock is not None:
            lock.release()
        raise
    return StudyDatabase(p, conn, lock)


class StudyDatabase:
    """The single writer of a study database (holds the lock ``DB.lock`` while open); from :func:`open_database`.

    Parameters
    ----------
    path : Path
        The database file.
    conn : sqlite3.Connection
        Its open connection.
    lock : WriterLock or None
        The writer's lock, released by :meth:`close`.
    """

    def __init__(self, path: Path, conn: sqlite3.Connection, lock: WriterLock | None) -> None:
        self.path = path
        self.conn = conn
        self._lock = lock

    def close(self) -> None:
        with contextlib.suppress(sqlite3.Error):
            self.conn.close()
        if self._lock is not None:
            self._lock.release()
            self._lock = None

    def __enter__(self) -> StudyDatabase:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def stored_hash(self) -> str | None:
        row = self.conn.execute("SELECT hash FROM study WHERE id = 1").fetchone()
        return None if row is None else str(row[0])

    def check_study(self, study: Study) -> None:
        """A database holds one study: a different study file is an error (naming ``db``)."""
        _check_stored_study(self.conn, self.path, study)

    def check_integrity(self) -> None:
        """The checks of every open, again (see :func:`check_integrity`)."""
        check_integrity(self.conn, self.path)

    def _insert_plan(self, plan: Plan) -> None:
        study = plan.study
        self.conn.execute(
            "INSERT OR IGNORE INTO study VALUES (1, ?, ?, ?, ?, ?, ?, ?, ?)",
            (
                study.name,
                study.hash,
                study.source,
                json.dumps(study.canonical, sort_keys=True),
                json.dumps(list(study.families)),
                _version(),
                SCHEMA_VERSION,
                _now(),
            ),
        )
        self.conn.executemany(
            "INSERT OR IGNORE INTO cells VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
            [
                (
                    cp.cell.key,
                    cp.cell.index,
                    cp.cell.group_key,
                    json.dumps(cp.cell.params(), sort_keys=True),
                    cp.cell.family,
                    cp.cell.loop.radius,
                    cp.generated,
                    cp.entries,
                    len(cp.chunks),
                )
                for cp in plan.cells
            ],
        )

    def register(self, plan: Plan) -> None:
        """Record the study and its cells (first run), or check that the plan is the recorded one."""
        self.check_study(plan.study)
        self.conn.execute("BEGIN IMMEDIATE")
        try:
            self._insert_plan(plan)
            self.conn.execute("COMMIT")
        except BaseException:
            self.conn.execute("ROLLBACK")
            raise
        stored = {
            r[0]: (r[1], r[2], r[3], r[4])
            for r in self.conn.execute("SELECT cell_key, cell_index, generated, entries, chunks FROM cells")
        }
        for cp in plan.cells:
            want = (cp.cell.index, cp.generated, cp.entries, len(cp.chunks))
            if stored.get(cp.cell.key) != want:
                raise InvalidArgumentError(
                    "db",
                    f"cell {cp.cell.index} ({cp.cell.describe()}) is recorded in {self.path} as "
                    f"(index, generated, entries, chunks) = {stored.get(cp.cell.key)}, but sampling now gives {want} "
                    "(another repik version?): give another --db",
                )

    def done_chunks(self) -> set[str]:
        return {r[0] for r in self.conn.execute("SELECT chunk_key FROM chunks")}

    def commit_chunk(self, result: ChunkResult) -> None:
        """One transaction: the chunk's record and all its rows, or nothing."""
        placeholders = ", ".join("?" * len(RESULT_COLUMNS))
        self.conn.execute("BEGIN IMMEDIATE")
        try:
            self.conn.execute(
                "INSERT INTO chunks VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
                (
                    result.chunk_key,
                    result.cell_key,
                    result.chunk_index,
                    len(result.rows),
                    result.seconds,
                    result.cpu_seconds if math.isfinite(result.cpu_seconds) else result.seconds,
                    result.worker,
                    _now(),
                ),
            )
            self.conn.executemany(
                f"INSERT INTO results ({', '.join(RESULT_COLUMNS)}) VALUES ({placeholders})", result.rows
            )
            self.conn.execute("COMMIT")
        except BaseException:
            with contextlib.suppress(sqlite3.Error):
                self.conn.execute("ROLLBACK")
            raise


# -- readers -------------------------------------------------------------------------------------------------
def connect_read(path: str | Path) -> sqlite3.Connection:
    """A read-only connection to a study database holding a study, checked as on every open; errors name
    ``db``."""
    p = Path(path)
    if p.is_dir():
        found = sorted(f.name for f in p.glob("*.db"))[:3]
        hint = f" (it holds {', '.join(found)})" if found else ""
        raise InvalidArgumentError(
            "db", f"{p} is a directory, not a study database: give the .db file written by repik sweep{hint}"
        )
    if not p.is_file():
        raise InvalidArgumentError("db", f"{p} does not exist (run repik sweep STUDY.toml --db {p} first)")
    conn = _connect_existing(p)
    try:
        if not TABLES <= _tables(conn, p):
            raise InvalidArgumentError("db", f"{p} is not a repik study database")
        check_integrity(conn, p)
        if conn.execute("SELECT COUNT(*) FROM study").fetchone()[0] == 0:
            raise InvalidArgumentError("db", f"{p} holds no study yet")
    except BaseException:
        conn.close()
        raise
    return conn


@contextlib.contextmanager
def reading(path: str | Path) -> Iterator[sqlite3.Connection]:
    """:func:`connect_read` for a block, closed after it; a damaged page met while reading is reported as
    on open (naming ``db``)."""
    conn = connect_read(path)
    try:
        yield conn
    except sqlite3.DatabaseError as exc:
        raise _sqlite_failure(Path(path), exc) from None
    finally:
        conn.close()
