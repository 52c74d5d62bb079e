"""Throughput of ``repik sweep --dask local``: 2 workers against 1 worker on the same study.

The study: the 4-link pendulum, circles centred at (2.5, 0.5) with R = 0.5, 0.75, 1.0, 1.25 (the first
simulation of section 5), ``--samples`` random entries per radius, both families of Table 3, 360 steps, in
chunks of ``--chunk`` entries. For each worker count a fresh ``LocalCluster(n_workers=k, threads_per_worker=1,
processes=True)`` is started with ``NUMBA_NUM_THREADS=1`` and ``OMP_NUM_THREADS=1`` in the workers (else the
numba kernels of every worker use every core and oversubscribe them), every worker is warmed up (imports and
the compiled kernels loaded from numba's cache), then the study runs into a new database; throughput is
entries (rows) per second of the sweep itself, cluster start excluded. The runs are paired (1 worker, then 2)
and repeated; the speed-up is given best against best and as the median of the pairs. The rows of all runs
are checked to be equal. ``--local`` adds the in-process backend (numba threads over each chunk) for comparison.

Usage::

    .venv/bin/python benchmarks/dask_scaling.py [--samples 40] [--chunk 10] [--repeat 3] [--local] [--json FILE]

The target is a speed-up of at least 1.6 with 2 workers on the 2-core machine. The table also
gives, per run, how busy the workers were (sum of the chunks' compute time over the sweep's wall time) and the
CPU time a chunk got over its wall time: on a machine shared with other processes the second figure drops
below 1 and explains a speed-up below 2.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sqlite3
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from rich.console import Console
from rich.table import Table

STUDY = """
[study]
name = "dask-scaling"

[[arms]]
links = [1, 1, 1, 1]

[[loops]]
circle = {{ center = [2.5, 0.5], radius = [0.5, 0.75, 1.0, 1.25] }}

[entries]
samples = {samples}
seed = 0
chunk_size = {chunk}

[method]
families = ["linear", "diagonal-quadratic"]
"""


def _warm_up() -> int:
    """Run a tiny chunk on a worker: imports, numba's cached kernels, the numpy path of the quadratic family."""
    from repik.studies import parse_study
    from repik.studies.compute import compute_chunk

    plan = parse_study(STUDY.format(samples=2, chunk=2).replace("radius = [0.5, 0.75, 1.0, 1.25]", "radius = 0.5"))
    for chunk in plan.plan().chunks:
        compute_chunk(chunk)
    return os.getpid()


def _chunk_seconds(db: Path) -> tuple[float, float]:
    """Sums of the chunks' wall and CPU compute time (measured on the workers)."""
    with sqlite3.connect(db) as conn:
        wall, cpu = conn.execute("SELECT SUM(seconds), SUM(cpu_seconds) FROM chunks").fetchone()
    return float(wall), float(cpu)


def _rows(db: Path) -> dict[tuple[str, int], tuple[Any, ...]]:
    with sqlite3.connect(db) as conn:
        return {
            (r[0], r[1]): r[2:]
            for r in conn.execute("SELECT cell_key, entry_index, status, length_deg, coefficients FROM results")
        }


def _pin_threads(cpu: int) -> int:
    """Pin every thread of this process to one CPU (Linux); returns the number of threads pinned."""
    tids = [int(t) for t in os.listdir("/proc/self/task")]
    for tid in tids:
        os.sched_setaffinity(tid, {cpu})
    return len(tids)


def _unpin_threads() -> None:
    for tid in (int(t) for t in os.listdir("/proc/self/task")):
        os.sched_setaffinity(tid, set(range(os.cpu_count() or 1)))


def run_dask(study_text: str, workers: int, folder: Path, tag: str, *, pin: bool = False) -> dict[str, Any]:
    from distributed import Client, LocalCluster

    from repik.studies import parse_study, run_sweep
    from repik.studies.dask_backend import WORKER_ENV

    study = parse_study(study_text)
    t_start = time.perf_counter()
    with (
        LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            silence_logs=40,
            env=WORKER_ENV,
        ) as cluster,
        Client(cluster) as client,
    ):
        started = time.perf_counter() - t_start
        client.run(_warm_up)
        threads = {w: i["numba_threads"] for w, i in client.run(_numba_threads).items()}
        if pin:  # the worker on CPU 0, this driver (scheduler, client, writer) on CPU 1
            client.run(_pin_threads, 0)
            _pin_threads(1)
        db = folder / f"{tag}.db"
        load_before = os.getloadavg()
        try:
            report = run_sweep(study, db, client=client)
        finally:
            if pin:
                _unpin_threads()
        load_after = os.getloadavg()
    return {
        "backend": f"dask local, {workers} worker(s)" + (", pinned to one CPU" if pin else ""),
        "workers": workers,
        "numba_threads_per_worker": sorted(set(threads.values())),
        "cluster_start_s": started,
        "entries": report.entries_run,
        "chunks": report.chunks_run,
        "seconds": report.seconds,
        "entries_per_second": report.entries_per_second,
        "busy_workers": _chunk_seconds(db)[0] / report.seconds,
        "cpu_share": _chunk_seconds(db)[1] / _chunk_seconds(db)[0],
        "load_before": load_before,
        "load_after": load_after,
        "db": db,
    }


def _numba_threads() -> dict[str, int]:
    import numba

    return {"numba_threads": int(numba.config.NUMBA_NUM_THREADS)}


def run_local(study_text: str, folder: Path, tag: str) -> dict[str, Any]:
    import numba

    from repik.studies import parse_study, run_sweep

    _warm_up()
    db = folder / f"{tag}.db"
    load_before = os.getloadavg()
    report = run_sweep(parse_study(study_text), db)
    return {
        "backend": f"local (in process, {numba.get_num_threads()} numba threads)",
        "workers": 1,
        "numba_threads_per_worker": [numba.get_num_threads()],
        "cluster_start_s": 0.0,
        "entries": report.entries_run,
        "chunks": report.chunks_run,
        "seconds": report.seconds,
        "entries_per_second": report.entries_per_second,
        "busy_workers": _chunk_seconds(db)[0] / report.seconds,
        "cpu_share": _chunk_seconds(db)[1] / _chunk_seconds(db)[0],
        "load_before": load_before,
        "load_after": os.getloadavg(),
        "db": db,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--samples", type=int, default=40, help="random entries per radius (default 40)")
    parser.add_argument("--chunk", type=int, default=10, help="entries per chunk (default 10)")
    parser.add_argument("--repeat", type=int, default=3, help="paired runs (1 then 2 workers); default 3")
    parser.add_argument("--local", action="store_true", help="also time the in-process backend")
    parser.add_argument(
        "--pin",
        action="store_true",
        help="also time 1 worker pinned to CPU 0 (driver on CPU 1): the baseline without migrations (Linux)",
    )
    parser.add_argument("--json", type=Path, default=None, help="write the figures to this JSON file")
    args = parser.parse_args(argv)
    study_text = STUDY.format(samples=args.samples, chunk=args.chunk)
    console = Console(width=140)
    results: list[dict[str, Any]] = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        best: dict[int, dict[str, Any]] = {}
        ratios: list[float] = []
        pinned_ratios: list[float] = []
        dbs: list[Path] = []
        for rep in range(args.repeat):
            pair = {}
            for workers in (1, 2) + ((0,) if args.pin else ()):
                r = run_dask(study_text, max(workers, 1), folder, f"w{workers}-{rep}", pin=workers == 0)
                pair[workers] = r
                dbs.append(r["db"])
                console.print(
                    f"repeat {rep + 1}, {r['backend']}: {r['entries']} entries in {r['seconds']:.1f} s "
                    f"({r['entries_per_second']:.2f}/s), CPU/wall a chunk {r['cpu_share']:.2f}, "
                    f"load {r['load_before'][0]:.2f}"
                )
                if workers not in best or r["entries_per_second"] > best[workers]["entries_per_second"]:
                    best[workers] = r
            ratios.append(pair[2]["entries_per_second"] / pair[1]["entries_per_second"])
            if args.pin:
                pinned_ratios.append(pair[2]["entries_per_second"] / pair[0]["entries_per_second"])
        results = [best[1], best[2]] + ([best[0]] if args.pin else [])
        if args.local:
            results.append(run_local(study_text, folder, "local"))
            dbs.append(results[-1]["db"])
        reference = _rows(dbs[0])
        same = all(_rows(db) == reference for db in dbs[1:])
        for r in results:
            r["db"] = str(r["db"])
    speedup = best[2]["entries_per_second"] / best[1]["entries_per_second"]
    median = float(np.median(ratios))
    table = Table(title="repik sweep --dask local: throughput (entries per second)", title_justify="left")
    cols = ("backend", "entries", "seconds", "entries/s", "busy workers", "CPU/wall a chunk", "numba threads", "load")
    for col in cols:
        table.add_column(col)
    for r in results:
        table.add_row(
            r["backend"],
            str(r["entries"]),
            f"{r['seconds']:.2f}",
            f"{r['entries_per_second']:.2f}",
            f"{r['busy_workers']:.2f}",
            f"{r['cpu_share']:.2f}",
            str(r["numba_threads_per_worker"]),
            f"{r['load_before'][0]:.2f} → {r['load_after'][0]:.2f}",
        )
    console.print(table)
    console.print(
        f"speed-up 2 workers / 1 worker: [bold]{speedup:.2f}x[/bold] best against best, {median:.2f}x median of the"
        f" {len(ratios)} paired runs {[round(x, 2) for x in ratios]} (target >= 1.6); rows equal: {same}"
    )
    if args.pin:
        pinned = best[2]["entries_per_second"] / best[0]["entries_per_second"]
        console.print(
            f"against 1 pinned worker: [bold]{pinned:.2f}x[/bold] best against best, "
            f"{float(np.median(pinned_ratios)):.2f}x median {[round(x, 2) for x in pinned_ratios]}"
        )
    console.print(
        "busy workers = sum of the chunks' compute time / wall time of the sweep; CPU/wall a chunk < 1 (one numba"
        " thread) means the worker shared its core with other processes; load = 1-minute load average"
        " before -> after"
    )
    payload = {
        "machine": {"cpus": os.cpu_count(), "python": sys.version.split()[0], "platform": platform.platform()},
        "samples": args.samples,
        "chunk": args.chunk,
        "runs": results,
        "speedup": speedup,
        "speedup_median_of_pairs": median,
        "paired_speedups": ratios,
        "paired_speedups_against_pinned": pinned_ratios,
        "rows_equal": same,
    }
    if args.json is not None:
        args.json.write_text(json.dumps(payload, indent=2))
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
