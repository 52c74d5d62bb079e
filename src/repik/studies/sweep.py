"""Running a study (:mod:`repik.study`) into an embedded SQLite database, and reading its results.

* :func:`run_sweep`: every pending chunk of the study's plan is computed (here, or on a Dask distributed
  cluster) and committed by a single writer, the chunk's rows and its record in ``chunks`` in one
  transaction. Rerunning resumes: finished chunks are skipped. The database is in WAL mode with
  ``synchronous=FULL``, so a process killed at any moment (SIGKILL included) loses at most the chunks in
  flight, and a chunk is either wholly in the database or not at all; primary keys make a duplicate row
  impossible. Ctrl-C stops after committing what had finished.
* :func:`compute_chunk`: one chunk's rows (acceptability at the entry, the algorithm of section 4 by
  :func:`repik.solve_many`, acceptability along the loop); a pure function of the chunk, run by the
  Dask workers, whose results therefore equal a local run's.
* :func:`read_summary` / :func:`export_results` / :func:`plot_results`: per cell the best and worst loops
  and the counts of Table 3 (generated, accepted, passed), the differences between families
  ``Delta = len(family 2) - len(family 1)`` on the entries that passed with both, CSV and Parquet exports,
  and the plots (shortest loop length against the radius, histograms of Delta).

Tables: ``study`` (the study file, its canonical form and hash: a database holds one study), ``cells`` (the
plan: parameters, generated candidates, entries and chunks per cell), ``chunks`` (finished chunks) and
``results`` (one row per entry and cell, i.e. per entry and family).
"""

from __future__ import annotations

import contextlib
import csv
import json
import logging
import math
import os
import secrets
import signal
import socket
import sqlite3
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from repik.errors import InvalidArgumentError
from repik.studies.spec import Chunk, Plan, Study, load_study

__all__ = [
    "RESULT_COLUMNS",
    "ChunkResult",
    "StudyDatabase",
    "SweepReport",
    "compute_chunk",
    "export_results",
    "open_database",
    "plot_results",
    "read_rows",
    "read_summary",
    "run_sweep",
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

#: columns of ``results``, in the order of :attr:`ChunkResult.rows`
RESULT_COLUMNS = (
    "cell_key",
    "entry_index",
    "chunk_key",
    "group_key",
    "cell_index",
    "arm_links",
    "task",
    "loop_kind",
    "loop_params",
    "radius",
    "family",
    "points",
    "region_size",
    "delta_deg",
    "max_iterations",
    "q_init_deg",
    "q_init_rad",
    "accepted",
    "accept_reason",
    "status",
    "reason",
    "passed",
    "length_deg",
    "closure_deg",
    "iterations",
    "coefficients",
    "seconds",
)

#: environment of the workers of ``--dask local``: one numba/BLAS thread a worker, else the compiled
#: kernels of every worker try to use every core and oversubscribe them
WORKER_ENV = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def _finite(v: float) -> float | None:
    return v if math.isfinite(v) else None


def _json(value: Any) -> str:
    """Compact JSON with NaN as null (coefficients of a failed fit, for instance)."""

    def clean(v: Any) -> Any:
        if isinstance(v, list):
            return [clean(x) for x in v]
        if isinstance(v, float) and not math.isfinite(v):
            return None
        return v

    return json.dumps(clean(value.tolist() if isinstance(value, np.ndarray) else value), separators=(",", ":"))


# -- the work ------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ChunkResult:
    """What a worker returns for a chunk: the ``results`` rows (tuples in :data:`RESULT_COLUMNS` order), the
    wall and CPU time of the computation (CPU below wall: the worker did not get a whole core)."""

    chunk_key: str
    cell_key: str
    chunk_index: int
    rows: list[tuple[Any, ...]] = field(repr=False)
    seconds: float
    worker: str
    cpu_seconds: float = float("nan")


def compute_chunk(chunk: Chunk) -> ChunkResult:
    """The rows of one chunk: for each entry configuration, acceptability at the entry (joint limits,
    self-collision), the algorithm of section 4 on the accepted ones (:func:`repik.solve_many`, batched),
    and acceptability along the whole loop; an accepted entry passes when its loop is closed and stays
    acceptable ("a conflict may appear somewhere along the loop")."""
    from repik.algorithm import solve_many
    from repik.entry import check_configurations, check_paths

    t0, c0 = time.perf_counter(), time.process_time()
    cell = chunk.cell
    robot = cell.arm.robot()
    q = np.asarray(chunk.q, dtype=np.float64)
    K = len(q)
    accepted, accept_reason = check_configurations(robot, q, self_collision=cell.self_collision)
    constraints = []
    if cell.obstacles:
        from repik.constraints import Obstacles

        constraints = [Obstacles(robot, cell.obstacles)]
        at_entry = constraints[0].check(q[:, None, :])
        hit = accepted & (np.asarray(at_entry.status).reshape(-1) != "ok")
        accepted = accepted & ~hit
        accept_reason = np.asarray(accept_reason, dtype=object).copy()
        accept_reason[hit] = np.asarray(at_entry.reason, dtype=object).reshape(-1)[hit]
    status = np.full(K, "rejected", dtype=object)
    reason = np.asarray(accept_reason, dtype=object).copy()
    length = np.full(K, np.nan)
    closure = np.full(K, np.nan)
    iterations = np.zeros(K, dtype=np.int64)
    coefficients: list[str | None] = [None] * K
    ids = np.flatnonzero(accepted)
    if ids.size:
        res = solve_many(robot, cell.loop.make(), q[ids], constraints=constraints, **cell.solve_options())
        st = np.asarray(res.status, dtype=object).copy()
        why = np.asarray(res.track.reason, dtype=object).reshape(-1).copy()
        ok_path, path_why = check_paths(robot, res.track.path, self_collision=cell.self_collision)
        conflict = res.ok & ~ok_path
        st[conflict] = "rejected"
        why[conflict] = path_why[conflict]
        status[ids] = st
        reason[ids] = why
        length[ids] = res.length_deg
        closure[ids] = res.closure_deg
        iterations[ids] = res.iterations
        for j, i in enumerate(ids):
            coefficients[i] = _json(res.augmentation.coefficients[j])
    seconds, cpu_seconds = time.perf_counter() - t0, time.process_time() - c0
    params = cell.params()
    loop_params = {k: v for k, v in params["loop"].items() if k != "kind"}
    common = (
        _json(list(cell.arm.links)),
        cell.arm.task,
        cell.loop.kind,
        _json(loop_params),
        cell.loop.radius,
        cell.family,
        cell.points,
        cell.region_size,
        cell.delta_deg,
        cell.max_iterations,
    )
    q_deg = np.rad2deg(q)
    rows = [
        (
            cell.key,
            chunk.start + k,
            chunk.key,
            cell.group_key,
            cell.index,
            *common,
            _json(q_deg[k]),
            _json(q[k]),
            int(accepted[k]),
            str(accept_reason[k]),
            str(status[k]),
            str(reason[k]),
            int(status[k] == "ok"),
            _finite(float(length[k])),
            _finite(float(closure[k])),
            int(iterations[k]),
            coefficients[k],
            seconds / K,
        )
        for k in range(K)
    ]
    return ChunkResult(
        chunk_key=chunk.key,
        cell_key=cell.key,
        chunk_index=chunk.index,
        rows=rows,
        seconds=seconds,
        worker=f"{socket.gethostname()}:{os.getpid()}",
        cpu_seconds=cpu_seconds,
    )


# -- the database --------------------------------------------------------------------------------------------
class StudyDatabase:
    """The single writer of a study database (holds an exclusive lock file ``DB.lock`` while open)."""

    def __init__(self, path: Path, conn: sqlite3.Connection, lock: Any) -> None:
        self.path = path
        self.conn = conn
        self._lock = lock

    def close(self) -> None:
        with contextlib.suppress(sqlite3.Error):
            self.conn.close()
        if self._lock is not None:
            self._lock.close()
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
        row = self.conn.execute("SELECT name, hash FROM study WHERE id = 1").fetchone()
        if row is not None and row[1] != study.hash:
            raise InvalidArgumentError(
                "db",
                f"{self.path} holds study {row[0]!r} (hash {row[1][:12]}), not this study file "
                f"({study.name!r}, hash {study.hash[:12]}): give another --db, or the study file it was made from",
            )

    def register(self, plan: Plan) -> None:
        """Record the study and its cells (first run), or check that the plan is the recorded one."""
        study = plan.study
        self.check_study(study)
        self.conn.execute("BEGIN IMMEDIATE")
        try:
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


def _version() -> str:
    from repik import __version__

    return __version__


def _lock(path: Path) -> Any:
    """An exclusive advisory lock on ``DB.lock`` (released by the OS when the process dies)."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX: no lock, the primary keys still forbid duplicates
        return None
    lock_path = path.with_name(path.name + ".lock")
    try:
        fh = open(lock_path, "a+")  # held for the lifetime of the database object
    except OSError as exc:
        raise InvalidArgumentError("db", f"cannot write next to {path}: {exc.strerror}") from None
    try:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        fh.close()
        raise InvalidArgumentError("db", f"{path} is being written by another repik sweep (lock {lock_path})") from None
    return fh


def open_database(path: str | Path, *, study: Study | None = None) -> StudyDatabase:
    """Open (or create) a study database for writing: WAL journal, ``synchronous=FULL``, foreign keys.

    Raises :class:`InvalidArgumentError` naming ``db`` when the path cannot be written, is not a SQLite
    database, is another application's database, is locked by another sweep, or holds another study.
    """
    p = Path(path)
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
    if not existed and not os.access(parent, os.W_OK | os.X_OK):
        raise InvalidArgumentError("db", f"cannot create {p}: folder {parent} is not writable")
    lock = _lock(p)
    try:
        conn = sqlite3.connect(p, isolation_level=None, timeout=30.0)
        try:
            if existed:
                tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
                if tables and "study" not in tables:
                    raise InvalidArgumentError("db", f"{p} is a SQLite database, but not a repik study database")
            mode = conn.execute("PRAGMA journal_mode = WAL").fetchone()[0]
            if str(mode).lower() != "wal":
                raise InvalidArgumentError("db", f"{p}: cannot use the WAL journal (got {mode!r})")
            conn.execute("PRAGMA synchronous = FULL")
            conn.execute("PRAGMA foreign_keys = ON")
            conn.executescript(SCHEMA)
            row = conn.execute("SELECT schema_version FROM study WHERE id = 1").fetchone()
            if row is not None and int(row[0]) != SCHEMA_VERSION:
                raise InvalidArgumentError("db", f"{p} has schema version {row[0]}, this repik writes {SCHEMA_VERSION}")
        except sqlite3.DatabaseError as exc:
            conn.close()
            raise InvalidArgumentError("db", f"{p} is not a usable SQLite database ({exc})") from None
        except InvalidArgumentError:
            conn.close()
            raise
    except BaseException:
        if lock is not None:
            lock.close()
        raise
    db = StudyDatabase(p, conn, lock)
    if study is not None:
        try:
            db.check_study(study)
        except InvalidArgumentError:
            db.close()
            raise
    return db


# -- the runner ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SweepReport:
    """Outcome of :func:`run_sweep`. ``entries_done``/``chunks_done`` count the whole database."""

    db: str
    study: str
    backend: str
    workers: int
    cells: int
    chunks_total: int
    chunks_before: int
    chunks_run: int
    entries_total: int
    entries_done: int
    entries_run: int
    seconds: float
    interrupted: bool

    @property
    def chunks_done(self) -> int:
        return self.chunks_before + self.chunks_run

    @property
    def complete(self) -> bool:
        return self.chunks_done == self.chunks_total

    @property
    def entries_per_second(self) -> float:
        return self.entries_run / self.seconds if self.seconds > 0 else float("nan")

    def as_dict(self) -> dict[str, Any]:
        return {
            "db": self.db,
            "study": self.study,
            "backend": self.backend,
            "workers": self.workers,
            "cells": self.cells,
            "chunks_total": self.chunks_total,
            "chunks_before": self.chunks_before,
            "chunks_run": self.chunks_run,
            "chunks_done": self.chunks_done,
            "entries_total": self.entries_total,
            "entries_done": self.entries_done,
            "entries_run": self.entries_run,
            "seconds": self.seconds,
            "entries_per_second": self.entries_per_second,
            "interrupted": self.interrupted,
            "complete": self.complete,
        }


@contextlib.contextmanager
def _sigint_deferred() -> Iterator[None]:
    """Hold a Ctrl-C until the block (a commit) is done, then raise it."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: caught.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if caught:
            raise KeyboardInterrupt


def _worker_info() -> dict[str, Any]:
    import numba

    from repik import __version__

    return {"repik": __version__, "numba_threads": int(numba.config.NUMBA_NUM_THREADS), "pid": os.getpid()}


def _connect(dask: str, workers: int | None, *, timeout: float = 20.0) -> tuple[Any, Any]:
    """A ``distributed.Client`` (and the ``LocalCluster`` it owns for ``dask="local"``)."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise InvalidArgumentError(
            "dask", "needs the distributed package: pip install 'repik[study]' (dask[distributed])"
        ) from None
    if dask == "local":
        n = workers if workers is not None else (os.cpu_count() or 1)
        if n < 1:
            raise InvalidArgumentError("workers", f"must be at least 1, got {n}")
        cluster = LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            silence_logs=logging.ERROR,
            env=WORKER_ENV,
        )
        return Client(cluster), cluster
    try:
        client = Client(dask, timeout=f"{timeout}s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise InvalidArgumentError("dask", f"cannot connect to the scheduler at {dask!r}: {exc}") from None
    try:
        client.wait_for_workers(1, timeout=3 * timeout)
    except TimeoutError:
        client.close()
        raise InvalidArgumentError(
            "dask", f"no worker joined the scheduler at {dask!r} within {3 * timeout:g} s"
        ) from None
    return client, None


def run_sweep(
    study: Study | str | Path,
    db: str | Path,
    *,
    dask: str | None = None,
    workers: int | None = None,
    client: Any = None,
    max_chunks: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    connect_timeout: float = 20.0,
) -> SweepReport:
    """Run every pending chunk of ``study`` into the database ``db`` (created when missing).

    ``dask=None`` computes here (the numba kernels run in parallel over each chunk); ``dask="local"``
    starts a ``LocalCluster`` of ``workers`` processes (default: one a CPU) with one thread each;
    any other string is the address of a running scheduler (``tcp://host:8786``); ``client`` is an
    existing ``distributed.Client``. Workers compute, this process alone writes. ``max_chunks`` stops
    after that many chunks. ``progress(entries_done, entries_total)`` is called at the start and after
    every commit. ``connect_timeout`` (seconds) bounds the connection to a scheduler (three times that
    for the first worker to join). Ctrl-C (KeyboardInterrupt) stops after committing what had finished; the report says
    ``interrupted``. Rerunning resumes.

    Bad input (the study, the database, the scheduler) raises :class:`InvalidArgumentError` before any work.
    """
    if not isinstance(study, Study):
        study = load_study(study)
    if workers is not None and dask != "local":
        raise InvalidArgumentError("workers", "is for dask='local' (a LocalCluster started here)")
    if max_chunks is not None and (isinstance(max_chunks, bool) or int(max_chunks) < 0):
        raise InvalidArgumentError("max_chunks", f"must be non-negative, got {max_chunks!r}")
    database = open_database(db, study=study)
    owned: tuple[Any, Any] = (None, None)
    try:
        if client is None and dask is not None:
            owned = _connect(dask, workers, timeout=connect_timeout)
            client = owned[0]
        if client is not None:
            info = client.run(_worker_info)
            mismatch = {w: i["repik"] for w, i in info.items() if i["repik"] != _version()}
            if mismatch:
                raise InvalidArgumentError(
                    "dask", f"workers run another repik version than this driver ({_version()}): {mismatch}"
                )
            n_workers = len(info)
            backend = f"dask {dask}" if dask is not None else f"dask {client.scheduler.address}"
        else:
            n_workers = 1
            backend = "local"
        plan = study.plan()
        database.register(plan)
        done = database.done_chunks()
        chunks = plan.chunks
        # round-robin over the cells (chunk 0 of every cell, then chunk 1, ...): cells differ in cost (radius,
        # family), so mixing them keeps the time-left estimate honest and the last chunks of a cluster balanced
        pending = sorted((c for c in chunks if c.key not in done), key=lambda c: (c.index, c.cell.index))
        if max_chunks is not None:
            pending = pending[: int(max_chunks)]
        entries_done = sum(len(c) for c in chunks if c.key in done)
        state = {"chunks": 0, "entries": 0}

        def commit(result: ChunkResult) -> None:
            with _sigint_deferred():  # a Ctrl-C here waits for the commit, and for it to be counted
                database.commit_chunk(result)
                state["chunks"] += 1
                state["entries"] += len(result.rows)
            if progress is not None:
                progress(entries_done + state["entries"], plan.entries)

        if progress is not None:
            progress(entries_done, plan.entries)
        t0 = time.perf_counter()
        interrupted = False
        try:
            if client is None:
                for chunk in pending:
                    commit(compute_chunk(chunk))
            else:
                interrupted = _run_dask(client, pending, commit, max(1, n_workers))
        except KeyboardInterrupt:
            interrupted = True
        seconds = time.perf_counter() - t0
        return SweepReport(
            db=str(db),
            study=study.name,
            backend=backend,
            workers=n_workers,
            cells=len(plan.cells),
            chunks_total=len(chunks),
            chunks_before=len(done),
            chunks_run=state["chunks"],
            entries_total=plan.entries,
            entries_done=entries_done + state["entries"],
            entries_run=state["entries"],
            seconds=seconds,
            interrupted=interrupted,
        )
    finally:
        database.close()
        if owned[0] is not None:
            _close_dask(*owned)


def _run_dask(client: Any, pending: list[Chunk], commit: Callable[[ChunkResult], None], workers: int) -> bool:
    """Submit ``pending`` with a bounded number in flight; commit each result as it arrives (this process is
    the only writer). Returns whether a Ctrl-C stopped it (after committing every finished chunk)."""
    from distributed import as_completed

    window = 2 * workers + 1
    todo = iter(pending)
    inflight: dict[Any, Chunk] = {}

    def submit(n: int) -> list[Any]:
        out = []
        for chunk in todo:
            # a readable key for the dashboard, unique to this submission (a rerun on the same client after
            # a Ctrl-C must not meet the cancelled task of the same chunk)
            key = f"repik-chunk-{chunk.key}-{secrets.token_hex(4)}"
            fut = client.submit(compute_chunk, chunk, key=key, pure=False)
            inflight[fut] = chunk
            out.append(fut)
            if len(out) == n:
                break
        return out

    queue = as_completed(submit(window))
    try:
        for fut in queue:
            commit(fut.result())
            del inflight[fut]
            for new in submit(1):
                queue.add(new)
    except KeyboardInterrupt:
        for fut in list(inflight):
            if fut.status == "finished":  # computed: commit it (one already committed is refused, harmlessly)
                with contextlib.suppress(Exception):
                    commit(fut.result(timeout=5))
        client.cancel(list(inflight))
        return True
    except BaseException:
        client.cancel(list(inflight))
        raise
    return False


def _close_dask(client: Any, cluster: Any) -> None:
    with contextlib.suppress(Exception):
        client.close()
    if cluster is not None:
        with contextlib.suppress(Exception):
            cluster.close()


# -- reading the results -------------------------------------------------------------------------------------
def _connect_read(path: str | Path) -> sqlite3.Connection:
    p = Path(path)
    if not p.is_file():
        raise InvalidArgumentError("db", f"{p} does not exist (run repik sweep STUDY.toml --db {p} first)")
    try:
        conn = sqlite3.connect(f"{p.resolve().as_uri()}?mode=ro", uri=True)
        tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
    except sqlite3.DatabaseError as exc:
        raise InvalidArgumentError("db", f"{p} is not a SQLite database ({exc})") from None
    if not {"study", "cells", "chunks", "results"} <= tables:
        conn.close()
        raise InvalidArgumentError("db", f"{p} is not a repik study database")
    if conn.execute("SELECT COUNT(*) FROM study").fetchone()[0] == 0:
        conn.close()
        raise InvalidArgumentError("db", f"{p} holds no study yet")
    return conn


def read_rows(db: str | Path) -> list[dict[str, Any]]:
    """Every row of ``results`` as a dict (JSON columns kept as text), ordered by cell and entry."""
    conn = _connect_read(db)
    try:
        cur = conn.execute(f"SELECT {', '.join(RESULT_COLUMNS)} FROM results ORDER BY cell_index, entry_index")
        return [dict(zip(RESULT_COLUMNS, r, strict=True)) for r in cur]
    finally:
        conn.close()


def _loop_summary(row: tuple[Any, ...] | None) -> dict[str, Any] | None:
    if row is None:
        return None
    return {"entry_index": row[0], "length_deg": row[1], "q_init_deg": json.loads(row[2]), "closure_deg": row[3]}


def read_summary(db: str | Path) -> dict[str, Any]:
    """Per cell: parameters, counts (generated, entries, rows, accepted, passed), the best and worst loops;
    per group of cells differing only in family: Delta = len(f) - len(first family) on the entries that passed
    with both (Table 3: Delta_min, Delta_max and the counts); and the state of the sweep."""
    conn = _connect_read(db)
    try:
        name, study_hash, families_json, version = conn.execute(
            "SELECT name, hash, families, repik_version FROM study WHERE id = 1"
        ).fetchone()
        families = json.loads(families_json)
        cells = []
        stats = {
            r[0]: r[1:]
            for r in conn.execute(
                "SELECT cell_key, COUNT(*), SUM(accepted), SUM(passed), AVG(CASE WHEN passed = 1 THEN length_deg END)"
                " FROM results GROUP BY cell_key"
            )
        }
        done = {r[0]: r[1] for r in conn.execute("SELECT cell_key, COUNT(*) FROM chunks GROUP BY cell_key")}
        for key, index, group, params_json, family, radius, generated, entries, n_chunks in conn.execute(
            "SELECT cell_key, cell_index, group_key, params, family, radius, generated, entries, chunks"
            " FROM cells ORDER BY cell_index"
        ):
            params = json.loads(params_json)
            rows, accepted, passed, mean = stats.get(key, (0, 0, 0, None))
            best = conn.execute(
                "SELECT entry_index, length_deg, q_init_deg, closure_deg FROM results"
                " WHERE cell_key = ? AND passed = 1 ORDER BY length_deg ASC, entry_index LIMIT 1",
                (key,),
            ).fetchone()
            worst = conn.execute(
                "SELECT entry_index, length_deg, q_init_deg, closure_deg FROM results"
                " WHERE cell_key = ? AND passed = 1 ORDER BY length_deg DESC, entry_index LIMIT 1",
                (key,),
            ).fetchone()
            b, w = _loop_summary(best), _loop_summary(worst)
            cells.append(
                {
                    "cell_index": index,
                    "cell_key": key,
                    "group_key": group,
                    "arm_links": params["arm"]["links"],
                    "task": params["arm"]["task"],
                    "loop": params["loop"],
                    "loop_kind": params["loop"]["kind"],
                    "radius": radius,
                    "family": family,
                    "points": params["points"],
                    "region_size": params["region_size"],
                    "delta_deg": params["delta_deg"],
                    "generated": generated,
                    "entries": entries,
                    "rows": int(rows or 0),
                    "chunks": n_chunks,
                    "chunks_done": int(done.get(key, 0)),
                    "accepted": int(accepted or 0),
                    "passed": int(passed or 0),
                    "best_length_deg": None if b is None else b["length_deg"],
                    "worst_length_deg": None if w is None else w["length_deg"],
                    "mean_length_deg": mean,
                    "best": b,
                    "worst": w,
                }
            )
        deltas = _deltas(conn, cells, families)
        n_rows = conn.execute("SELECT COUNT(*) FROM results").fetchone()[0]
        n_chunks_done = conn.execute("SELECT COUNT(*) FROM chunks").fetchone()[0]
    finally:
        conn.close()
    chunks_total = sum(c["chunks"] for c in cells)
    return {
        "study": name,
        "hash": study_hash,
        "repik_version": version,
        "families": families,
        "entries": int(n_rows),
        "entries_total": sum(c["entries"] for c in cells),
        "chunks_done": int(n_chunks_done),
        "chunks_total": chunks_total,
        "complete": n_chunks_done == chunks_total,
        "cells": cells,
        "deltas": deltas,
    }


def _deltas(conn: sqlite3.Connection, cells: list[dict[str, Any]], families: list[str]) -> list[dict[str, Any]]:
    """Table 3 for every group with two or more families: Delta = len(other) - len(first family)."""
    by_group: dict[str, dict[str, dict[str, Any]]] = {}
    for c in cells:
        by_group.setdefault(c["group_key"], {})[c["family"]] = c
    out = []
    for group, fams in by_group.items():
        present = [f for f in families if f in fams]
        if len(present) < 2:
            continue
        base = fams[present[0]]
        lengths: dict[str, dict[int, float]] = {}
        for f in present:
            lengths[f] = {
                int(i): float(v)
                for i, v in conn.execute(
                    "SELECT entry_index, length_deg FROM results WHERE cell_key = ? AND passed = 1",
                    (fams[f]["cell_key"],),
                )
            }
        for f in present[1:]:
            both = sorted(set(lengths[f]) & set(lengths[present[0]]))
            delta = np.array([lengths[f][i] - lengths[present[0]][i] for i in both])
            out.append(
                {
                    "group_key": group,
                    "arm_links": base["arm_links"],
                    "loop": base["loop"],
                    "radius": base["radius"],
                    "points": base["points"],
                    "region_size": base["region_size"],
                    "delta_deg": base["delta_deg"],
                    "families": [present[0], f],
                    "generated": base["generated"],
                    "accepted": base["accepted"],
                    "passed_both": len(both),
                    "delta_min_deg": float(delta.min()) if delta.size else None,
                    "delta_max_deg": float(delta.max()) if delta.size else None,
                    "delta_mean_deg": float(delta.mean()) if delta.size else None,
                    "delta_values_deg": delta.tolist(),
                }
            )
    return out


def _write_csv(path: Path, header: list[str], rows: list[list[Any]]) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows(["" if v is None else v for v in row] for row in rows)


def export_results(db: str | Path, out: str | Path, *, summary: dict[str, Any] | None = None) -> dict[str, Any]:
    """Write ``results.csv`` and ``results.parquet`` (every row), ``cells.csv`` (the summary per cell) and
    ``deltas.csv`` (Table 3) into ``out``. Returns ``{"files": [...], "skipped": [...]}``."""
    out = Path(out)
    summary = summary if summary is not None else read_summary(db)
    rows = read_rows(db)
    files: list[str] = []
    skipped: list[str] = []
    cols = list(RESULT_COLUMNS)
    _write_csv(out / "results.csv", cols, [[r[c] for c in cols] for r in rows])
    files.append(str(out / "results.csv"))
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        skipped.append("results.parquet: pyarrow is not installed (pip install 'repik[study]')")
    else:
        types = {
            "entry_index": pa.int64(),
            "cell_index": pa.int64(),
            "radius": pa.float64(),
            "points": pa.int64(),
            "region_size": pa.int64(),
            "delta_deg": pa.float64(),
            "max_iterations": pa.int64(),
            "accepted": pa.bool_(),
            "passed": pa.bool_(),
            "length_deg": pa.float64(),
            "closure_deg": pa.float64(),
            "iterations": pa.int64(),
            "seconds": pa.float64(),
        }
        schema = pa.schema([(c, types.get(c, pa.string())) for c in cols])
        data = {c: [r[c] for r in rows] for c in cols}
        for c in ("accepted", "passed"):
            data[c] = [bool(v) for v in data[c]]
        pq.write_table(pa.Table.from_pydict(data, schema=schema), out / "results.parquet")
        files.append(str(out / "results.parquet"))
    cell_cols = [
        "cell_index",
        "arm_links",
        "task",
        "loop_kind",
        "radius",
        "family",
        "points",
        "region_size",
        "delta_deg",
        "generated",
        "entries",
        "accepted",
        "passed",
        "best_length_deg",
        "worst_length_deg",
        "mean_length_deg",
        "best_q_init_deg",
        "worst_q_init_deg",
        "loop",
        "cell_key",
    ]

    def cell_value(c: dict[str, Any], k: str) -> Any:
        if k in ("best_q_init_deg", "worst_q_init_deg"):
            s = c[k.split("_", 1)[0]]
            return None if s is None else json.dumps(s["q_init_deg"])
        if k in ("arm_links", "loop"):
            return json.dumps(c[k])
        return c[k]

    _write_csv(out / "cells.csv", cell_cols, [[cell_value(c, k) for k in cell_cols] for c in summary["cells"]])
    files.append(str(out / "cells.csv"))
    if summary["deltas"]:
        dcols = ["families", "arm_links", "loop", "radius", "delta_min_deg", "delta_max_deg", "delta_mean_deg",
                 "generated", "accepted", "passed_both", "group_key"]  # fmt: skip
        _write_csv(
            out / "deltas.csv",
            dcols,
            [
                [json.dumps(d[k]) if k in ("families", "arm_links", "loop") else d[k] for k in dcols]
                for d in summary["deltas"]
            ],
        )
        files.append(str(out / "deltas.csv"))
    return {"files": files, "skipped": skipped}


def _series_label(c: dict[str, Any]) -> str:
    links = ",".join(f"{v:g}" for v in c["arm_links"])
    centre = c["loop"].get("center")
    where = f" c=({centre[0]:g}, {centre[1]:g})" if centre else ""
    orient = c["loop"].get("orientation_deg")
    where += f" φ={orient:g}°" if orient is not None else ""
    return f"arm ({links}){where} {c['family']}"


def plot_results(summary: dict[str, Any], out: str | Path) -> list[str]:
    """``length_vs_radius.png`` (shortest passed loop of each circle cell against R, one line per arm,
    centre and family; the relation of Fig. 2) and ``delta_histograms.png`` (Delta per group, Fig. 5)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from repik.plotting import plot_histogram

    out = Path(out)
    files: list[str] = []
    curves: dict[str, list[tuple[float, float]]] = {}
    for c in summary["cells"]:
        if c["radius"] is None or c["best_length_deg"] is None:
            continue
        # one curve per arm, centre, orientation, family and method settings
        label = _series_label(c)
        if len({(x["points"], x["region_size"], x["delta_deg"]) for x in summary["cells"]}) > 1:
            label += f" S={c['points']} N={c['region_size']} δ={c['delta_deg']:g}"
        curves.setdefault(label, []).append((c["radius"], c["best_length_deg"]))
    curves = {k: sorted(v) for k, v in curves.items()}
    if curves:
        fig, ax = plt.subplots(figsize=(6.4, 4.2))
        for label, pts in curves.items():
            r, length = zip(*pts, strict=True)
            ax.plot(r, length, "o-", lw=1.2, ms=4, label=label)
        ax.set_xlabel("circle radius R")
        ax.set_ylabel("shortest repeatable loop [deg]")
        ax.set_title(f"{summary['study']}: loop length against R", fontsize=10)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(out / "length_vs_radius.png", dpi=120)
        plt.close(fig)
        files.append(str(out / "length_vs_radius.png"))
    deltas = [d for d in summary["deltas"] if d["delta_values_deg"]]
    if deltas:
        cols = min(3, len(deltas))
        rows = math.ceil(len(deltas) / cols)
        fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.2 * rows), squeeze=False)
        for ax, d in zip(axes.ravel(), deltas, strict=False):
            links = ",".join(f"{v:g}" for v in d["arm_links"])
            radius = "" if d["radius"] is None else f" R={d['radius']:g}"
            plot_histogram(
                ax,
                d["delta_values_deg"],
                bins=20,
                title=f"n={len(d['arm_links'])} ({links}){radius}",
                xlabel=f"Δ = len({d['families'][1]}) − len({d['families'][0]}) [deg]",
            )
        for ax in axes.ravel()[len(deltas) :]:
            ax.axis("off")
        fig.tight_layout()
        fig.savefig(out / "delta_histograms.png", dpi=120)
        plt.close(fig)
        files.append(str(out / "delta_histograms.png"))
    return files
