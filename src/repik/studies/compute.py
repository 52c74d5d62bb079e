"""The work of a sweep: one chunk's rows of the ``results`` table, a pure function of the chunk.

:func:`compute_chunk` runs acceptability at the entry, the algorithm of section 4 (:func:`repik.solve_many`,
batched over the chunk's entries) and acceptability along the loop. It is what the Dask workers run, so their
rows equal a local run's.
"""

from __future__ import annotations

import json
import math
import os
import socket
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from repik.status import Status
from repik.studies.spec import Cell, Chunk

__all__ = ["REJECTED", "RESULT_COLUMNS", "ChunkResult", "compute_chunk", "to_json"]

#: status of an entry that violates a geometrical constraint (joint limits, self-collision), at the entry or
#: somewhere along its loop
REJECTED = "rejected"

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


def _finite(v: float) -> float | None:
    return v if math.isfinite(v) else None


def to_json(value: Any) -> str:
    """Compact JSON with NaN as null (coefficients of a failed fit, for instance)."""

    def clean(v: Any) -> Any:
        if isinstance(v, list):
            return [clean(x) for x in v]
        if isinstance(v, float) and not math.isfinite(v):
            return None
        return v

    return json.dumps(clean(value.tolist() if isinstance(value, np.ndarray) else value), separators=(",", ":"))


@dataclass(frozen=True)
class ChunkResult:
    """What a worker returns for a chunk: the ``results`` rows (tuples in :data:`RESULT_COLUMNS` order), the
    wall and CPU time of the computation (CPU below wall: the worker did not get a whole core).

    Attributes
    ----------
    chunk_key : str
        The chunk's key in the database.
    cell_key : str
        Its cell's key.
    chunk_index : int
        Its index within the cell.
    rows : list of tuple
        The ``results`` rows.
    seconds : float
        Wall time of the computation.
    worker : str
        Where it ran.
    cpu_seconds : float
        CPU time of the computation.
    """

    chunk_key: str
    cell_key: str
    chunk_index: int
    rows: list[tuple[Any, ...]] = field(repr=False)
    seconds: float
    worker: str
    cpu_seconds: float = float("nan")


@dataclass
class _Outcome:
    """Per entry of a chunk (arrays of length K): acceptability, then the algorithm's result."""

    accepted: np.ndarray
    accept_reason: np.ndarray
    status: np.ndarray
    reason: np.ndarray
    length: np.ndarray
    closure: np.ndarray
    iterations: np.ndarray
    coefficients: list[str | None]


def _run(cell: Cell, q: np.ndarray) -> _Outcome:
    """Acceptability at the entry, the algorithm on the accepted entries, acceptability along their loops."""
    from repik.algorithm import solve_many
    from repik.entry import check_configurations, check_paths

    robot = cell.arm.robot()
    K = len(q)
    accepted, accept_reason = check_configurations(robot, q, self_collision=cell.self_collision)
    constraints: list[Any] = []
    if cell.obstacles:  # circles: at the entry here, along the loops by solve_many (status collision)
        from repik.constraints import Obstacles

        constraints = [Obstacles(robot, cell.obstacles)]
        at_entry = constraints[0].check(q[:, None, :])
        hit = accepted & (np.asarray(at_entry.status, dtype=object).reshape(-1) != "ok")
        accepted = accepted & ~hit
        accept_reason = np.asarray(accept_reason, dtype=object).copy()
        accept_reason[hit] = np.asarray(at_entry.reason, dtype=object).reshape(-1)[hit]
    out = _Outcome(
        accepted=accepted,
        accept_reason=accept_reason,
        status=np.full(K, REJECTED, dtype=object),
        reason=np.asarray(accept_reason, dtype=object).copy(),
        length=np.full(K, np.nan),
        closure=np.full(K, np.nan),
        iterations=np.zeros(K, dtype=np.int64),
        coefficients=[None] * K,
    )
    ids = np.flatnonzero(accepted)
    if ids.size:
        res = solve_many(robot, cell.loop.make(), q[ids], constraints=constraints, **cell.solve_options())
        st = np.asarray(res.status, dtype=object).copy()
        why = np.asarray(res.track.reason, dtype=object).reshape(-1).copy()
        ok_path, path_why = check_paths(robot, res.track.path, self_collision=cell.self_collision)
        conflict = res.ok & ~ok_path
        st[conflict] = REJECTED
        why[conflict] = path_why[conflict]
        out.status[ids] = st
        out.reason[ids] = why
        out.length[ids] = res.length_deg
        out.closure[ids] = res.closure_deg
        out.iterations[ids] = res.iterations
        for j, i in enumerate(ids):
            out.coefficients[i] = to_json(res.augmentation.coefficients[j])
    return out


def _rows(chunk: Chunk, q: np.ndarray, out: _Outcome, seconds: float) -> list[tuple[Any, ...]]:
    """The chunk's ``results`` rows, in :data:`RESULT_COLUMNS` order."""
    cell = chunk.cell
    loop_params = {k: v for k, v in cell.params()["loop"].items() if k != "kind"}
    common = (
        to_json(list(cell.arm.links)),
        cell.arm.task,
        cell.loop.kind,
        to_json(loop_params),
        cell.loop.radius,
        cell.family,
        cell.points,
        cell.region_size,
        cell.delta_deg,
        cell.max_iterations,
    )
    q_deg = np.rad2deg(q)
    K = len(q)
    return [
        (
            cell.key,
            chunk.start + k,
            chunk.key,
            cell.group_key,
            cell.index,
            *common,
            to_json(q_deg[k]),
            to_json(q[k]),
            int(out.accepted[k]),
            str(out.accept_reason[k]),
            str(out.status[k]),
            str(out.reason[k]),
            int(out.status[k] == Status.OK),
            _finite(float(out.length[k])),
            _finite(float(out.closure[k])),
            int(out.iterations[k]),
            out.coefficients[k],
            seconds / K,
        )
        for k in range(K)
    ]


def compute_chunk(chunk: Chunk) -> ChunkResult:
    """The rows of one chunk: for each entry configuration, acceptability at the entry (joint limits,
    self-collision), the algorithm of section 4 on the accepted ones (:func:`repik.solve_many`, batched),
    and acceptability along the whole loop; an accepted entry passes when its loop is closed and stays
    acceptable ("a conflict may appear somewhere along the loop").

    Parameters
    ----------
    chunk : Chunk
        The cell and its entry configurations.

    Returns
    -------
    ChunkResult
        The rows and timings.
    """
    t0, c0 = time.perf_counter(), time.process_time()
    q = np.asarray(chunk.q, dtype=np.float64)
    out = _run(chunk.cell, q)
    seconds, cpu_seconds = time.perf_counter() - t0, time.process_time() - c0
    return ChunkResult(
        chunk_key=chunk.key,
        cell_key=chunk.cell.key,
        chunk_index=chunk.index,
        rows=_rows(chunk, q, out, seconds),
        seconds=seconds,
        worker=f"{socket.gethostname()}:{os.getpid()}",
        cpu_seconds=cpu_seconds,
    )
