"""The Dask distributed backend of a sweep: workers compute chunks, the driver alone writes.

:func:`connect` starts a ``LocalCluster`` (``dask="local"``) or joins a running scheduler;
:func:`check_workers` refuses workers that run another repik version; :func:`run_chunks` submits the pending
chunks with a bounded number in flight and hands each result to the driver's ``commit`` as it arrives.
"""

from __future__ import annotations

import contextlib
import logging
import os
import secrets
from collections.abc import Callable
from typing import Any

from repik.errors import InvalidArgumentError
from repik.studies.compute import ChunkResult, compute_chunk
from repik.studies.spec import Chunk

__all__ = ["WORKER_ENV", "check_workers", "close", "connect", "run_chunks", "worker_info"]

#: environment of the workers of ``--dask local``: one numba/BLAS thread a worker, else the compiled
#: kernels of every worker try to use every core and oversubscribe them
WORKER_ENV = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def _version() -> str:
    from repik import __version__

    return __version__


def worker_info() -> dict[str, Any]:
    """What a worker reports about itself (run on every worker by :func:`check_workers`)."""
    from numba.core import config

    # numba sets its configuration's attributes at run time, from the environment: none is declared
    threads = int(config.NUMBA_NUM_THREADS)  # pyright: ignore[reportAttributeAccessIssue]
    return {"repik": _version(), "numba_threads": threads, "pid": os.getpid()}


def _local_cluster(workers: int | None) -> tuple[Any, Any]:
    from distributed import Client, LocalCluster

    n = workers if workers is not None else (os.cpu_count() or 1)
    if n < 1:
        raise InvalidArgumentError("workers", f"must be at least 1, got {n}")
    cluster = LocalCluster(
        n_workers=n,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        # distributed annotates a str; None (documented) starts no dashboard, so no port is taken
        dashboard_address=None,  # pyright: ignore[reportArgumentType]
        silence_logs=logging.ERROR,
        env=WORKER_ENV,
    )
    return Client(cluster), cluster


def connect(dask: str, workers: int | None, *, timeout: float = 20.0) -> tuple[Any, Any]:
    """A ``distributed.Client`` (and the ``LocalCluster`` it owns for ``dask="local"``, else ``None``);
    ``timeout`` seconds for the scheduler to answer, three times that for the first worker to join."""
    try:
        from distributed import Client
    except ImportError:
        raise InvalidArgumentError(
            "dask", "needs the distributed package: pip install 'repik[study]' (dask[distributed])"
        ) from None
    if dask == "local":
        return _local_cluster(workers)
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


def check_workers(client: Any) -> int:
    """The number of workers, after checking that they all run this driver's repik version."""
    info = client.run(worker_info)
    mismatch = {w: i["repik"] for w, i in info.items() if i["repik"] != _version()}
    if mismatch:
        raise InvalidArgumentError(
            "dask", f"workers run another repik version than this driver ({_version()}): {mismatch}"
        )
    return len(info)


def close(client: Any, cluster: Any) -> None:
    """Close a client and the cluster it owns (errors while closing are ignored)."""
    with contextlib.suppress(Exception):
        client.close()
    if cluster is not None:
        with contextlib.suppress(Exception):
            cluster.close()


def run_chunks(client: Any, pending: list[Chunk], commit: Callable[[ChunkResult], None], workers: int) -> None:
    """Submit ``pending`` with at most ``2 * workers + 1`` in flight; ``commit`` each result as it arrives (the
    caller is the only writer). On an interrupt (KeyboardInterrupt, or a subclass for another signal),
    every chunk that had finished is committed, the others cancelled, and the interrupt raised again."""
    from distributed import as_completed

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

    queue = as_completed(submit(2 * workers + 1))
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
        raise
    except BaseException:
        client.cancel(list(inflight))
        raise
