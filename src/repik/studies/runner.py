"""Running a study into its database: :func:`run_sweep`, resumable and safe to stop.

Every pending chunk of the study's plan is computed (here, or on a Dask distributed cluster) and committed by
this process alone, the chunk's rows and its record in one transaction (:mod:`repik.studies.store`).
Rerunning resumes: finished chunks are skipped. SIGINT (Ctrl-C) and SIGTERM (what batch schedulers send)
stop the sweep the same way: a commit under way completes, every chunk that had finished is committed, and
the report says ``interrupted``. Bad input (the study, the options, the database, the scheduler) is refused
before anything is written: the database is created only once the plan is made.
"""

from __future__ import annotations

import contextlib
import signal
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from repik.errors import InvalidArgumentError
from repik.limits import check_workers
from repik.studies import dask_backend
from repik.studies.compute import ChunkResult, compute_chunk
from repik.studies.parse import load_study
from repik.studies.spec import Chunk, Plan, Study
from repik.studies.store import StudyDatabase, open_database, probe_database

__all__ = ["STOP_SIGNALS", "SweepInterrupted", "SweepReport", "run_sweep", "stop_signals"]

#: signals that stop a sweep after committing what had finished
STOP_SIGNALS = ("SIGINT", "SIGTERM")


class SweepInterrupted(KeyboardInterrupt):
    """A stop signal received by a running sweep before its first commit.

    Parameters
    ----------
    signal_name : str
        ``"SIGINT"`` or ``"SIGTERM"``.

    Attributes
    ----------
    signal_name : str
        As given.
    """

    def __init__(self, signal_name: str) -> None:
        super().__init__(signal_name)
        self.signal_name = signal_name

    @property
    def signal_number(self) -> int:
        """The signal's number (``signal.SIGINT``, ``signal.SIGTERM``), e.g. for the exit code 128 + number."""
        return int(getattr(signal, self.signal_name))


class _Stopper:
    """Turns the stop signals into :class:`SweepInterrupted`, or holds them while a commit is under way."""

    def __init__(self) -> None:
        self._deferring = False
        self._caught: list[str] = []

    def handle(self, signum: int, frame: Any) -> None:
        name = signal.Signals(signum).name
        if self._deferring:
            self._caught.append(name)
            return
        raise SweepInterrupted(name)

    @contextlib.contextmanager
    def deferred(self) -> Iterator[None]:
        """Hold a stop signal until the block (a commit) is done, then raise it."""
        self._deferring = True
        try:
            yield
        finally:
            self._deferring = False
            if self._caught:
                name = self._caught[0]
                self._caught.clear()
                raise SweepInterrupted(name)


@contextlib.contextmanager
def stop_signals() -> Iterator[_Stopper]:
    """Install the handlers of :data:`STOP_SIGNALS` for the block (main thread only: elsewhere, signals stay
    as they are and the deferral does nothing); the previous handlers are restored after it."""
    stopper = _Stopper()
    if threading.current_thread() is not threading.main_thread():
        yield stopper
        return
    previous = {name: signal.signal(getattr(signal, name), stopper.handle) for name in STOP_SIGNALS}
    try:
        yield stopper
    finally:
        for name, handler in previous.items():
            signal.signal(getattr(signal, name), handler)


@dataclass(frozen=True)
class SweepReport:
    """Outcome of :func:`run_sweep`. ``entries_done``/``chunks_done`` count the whole database;
    ``stopped_by`` names the signal that interrupted the run (not part of :meth:`as_dict`).

    Attributes
    ----------
    db : str
        The database.
    study : str
        The study's name.
    backend : str
        Where the chunks ran (``here``, ``dask local (2 workers)``, a scheduler).
    workers : int
        Workers used.
    cells : int
        Cells of the study.
    chunks_total : int
        Chunks of the study.
    chunks_before : int
        Chunks already in the database when the run started.
    chunks_run : int
        Chunks committed by this run.
    entries_total : int
        Entries of the study.
    entries_done : int
        Entries in the database now.
    entries_run : int
        Entries committed by this run.
    seconds : float
        Wall time of this run.
    interrupted : bool
        Whether a stop signal ended it.
    stopped_by : str or None
        The signal, when one did.
    """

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
    stopped_by: str | None = None

    @property
    def chunks_done(self) -> int:
        """Chunks in the database now: those before this run and those it committed."""
        return self.chunks_before + self.chunks_run

    @property
    def complete(self) -> bool:
        """Whether every chunk of the study is in the database."""
        return self.chunks_done == self.chunks_total

    @property
    def entries_per_second(self) -> float:
        """Entries committed by this run per second of its wall time (NaN for a run of no time)."""
        return self.entries_run / self.seconds if self.seconds > 0 else float("nan")

    def as_dict(self) -> dict[str, Any]:
        """The report as plain values, the JSON of ``repik sweep --json``: its fields (but ``stopped_by``) and
        properties."""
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


def _check_options(dask: str | None, workers: Any, max_chunks: Any) -> None:
    if workers is not None and dask != "local":
        raise InvalidArgumentError("workers", "is for dask='local' (a LocalCluster started here)")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise InvalidArgumentError("workers", f"must be at least 1, got {workers!r}")
    if workers is not None:
        check_workers(workers)
    if max_chunks is not None and (isinstance(max_chunks, bool) or int(max_chunks) < 0):
        raise InvalidArgumentError("max_chunks", f"must be non-negative, got {max_chunks!r}")
    if dask is not None and (not isinstance(dask, str) or not dask.strip()):
        raise InvalidArgumentError("dask", f"expected 'local' or a scheduler address (tcp://host:8786), got {dask!r}")


def _pending(plan: Plan, done: set[str], max_chunks: int | None) -> list[Chunk]:
    """Chunks not in the database, round-robin over the cells (chunk 0 of every cell, then chunk 1, ...):
    cells differ in cost (radius, family), so mixing them keeps the time-left estimate honest and the last
    chunks of a cluster balanced."""
    pending = sorted((c for c in plan.chunks if c.key not in done), key=lambda c: (c.index, c.cell.index))
    return pending if max_chunks is None else pending[: int(max_chunks)]


@dataclass
class _Run:
    """The state of one run: what was committed, and how it ended."""

    database: StudyDatabase
    plan: Plan
    entries_before: int
    progress: Callable[[int, int], None] | None
    stopper: Any
    chunks: int = 0
    entries: int = 0

    def commit(self, result: ChunkResult) -> None:
        with self.stopper.deferred():  # a stop signal here waits for the commit, and for it to be counted
            self.database.commit_chunk(result)
            self.chunks += 1
            self.entries += len(result.rows)
        if self.progress is not None:
            self.progress(self.entries_before + self.entries, self.plan.entries)


def _execute(run: _Run, pending: list[Chunk], client: Any, n_workers: int) -> str | None:
    """Compute and commit ``pending``; returns the name of the signal that stopped it, if one did."""
    if run.progress is not None:
        run.progress(run.entries_before, run.plan.entries)
    try:
        if client is None:
            for chunk in pending:
                run.commit(compute_chunk(chunk))
        else:
            dask_backend.run_chunks(client, pending, run.commit, max(1, n_workers))
    except SweepInterrupted as exc:
        return exc.signal_name
    except KeyboardInterrupt:
        return "SIGINT"
    return None


def _sweep_into(
    database: StudyDatabase,
    plan: Plan,
    *,
    client: Any,
    n_workers: int,
    max_chunks: int | None,
    progress: Callable[[int, int], None] | None,
    stopper: Any,
) -> tuple[_Run, int, float, str | None]:
    database.register(plan)
    done = database.done_chunks()
    pending = _pending(plan, done, max_chunks)
    entries_before = sum(len(c) for c in plan.chunks if c.key in done)
    run = _Run(database, plan, entries_before, progress, stopper)
    t0 = time.perf_counter()
    stopped_by = _execute(run, pending, client, n_workers)
    seconds = time.perf_counter() - t0
    database.check_integrity()  # a store that lost rows is never reported complete
    return run, len(done), seconds, stopped_by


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
    for the first worker to join). SIGINT (KeyboardInterrupt) and SIGTERM stop after committing what had
    finished; the report says ``interrupted`` and ``stopped_by``. Rerunning resumes.

    Bad input (the study, the options, the database, the scheduler) raises :class:`InvalidArgumentError`
    before anything is written. A stop signal before the first chunk raises :class:`SweepInterrupted`.

    Parameters
    ----------
    study : Study or str or Path
        The study, or its TOML file.
    db : str or Path
        The SQLite database (created when missing; a database of another study is refused).
    dask : str, optional
        ``None``: here; ``"local"``: a ``LocalCluster``; else a scheduler address.
    workers : int, optional
        Workers of ``dask="local"`` (default: one a CPU).
    client : distributed.Client, optional
        An existing client, in place of ``dask``.
    max_chunks : int, optional
        Stop after that many chunks.
    progress : callable, optional
        ``progress(entries_done, entries_total)``.
    connect_timeout : float
        Seconds allowed for the connection to a scheduler.

    Returns
    -------
    SweepReport
        What ran and what the database holds now.

    Raises
    ------
    InvalidArgumentError
        For bad input, named, before anything is written.
    SweepInterrupted
        For a stop signal before the first chunk.
    """
    if not isinstance(study, Study):
        study = load_study(study)
    _check_options(dask, workers, max_chunks)
    probe_database(db, study=study)
    owned: tuple[Any, Any] = (None, None)
    with stop_signals() as stopper:
        try:
            if client is None and dask is not None:
                owned = dask_backend.connect(dask, workers, timeout=connect_timeout)
                client = owned[0]
            n_workers = 1 if client is None else dask_backend.check_workers(client)
            plan = study.plan()
            database = open_database(db, study=study)
            try:
                run, before, seconds, stopped_by = _sweep_into(
                    database, plan, client=client, n_workers=n_workers, max_chunks=max_chunks, progress=progress,
                    stopper=stopper,
                )  # fmt: skip
            finally:
                database.close()
        finally:
            if owned[0] is not None:
                dask_backend.close(*owned)
    if client is None:
        backend = "local"
    else:
        backend = f"dask {dask}" if dask is not None else f"dask {client.scheduler.address}"
    return SweepReport(
        db=str(db),
        study=study.name,
        backend=backend,
        workers=n_workers,
        cells=len(plan.cells),
        chunks_total=len(plan.chunks),
        chunks_before=before,
        chunks_run=run.chunks,
        entries_total=plan.entries,
        entries_done=run.entries_before + run.entries,
        entries_run=run.entries,
        seconds=seconds,
        interrupted=stopped_by is not None,
        stopped_by=stopped_by,
    )
