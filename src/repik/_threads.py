"""Batches of compiled work in threads: numba kernels that release the GIL (``nogil=True``), each called on a
range of a batch, the ranges handed to a pool of threads as they become free.

repik's kernels were numba ``parallel=True`` kernels; their parallel loops cost the compiler several seconds each on
a first run (numba's parallel transform and the thread-pool code, per kernel), for work that plain threads share
as well: each kernel here is one serial loop over ``start <= k < stop``, compiled once, used for one item and for
a batch of thousands.
"""

from __future__ import annotations

import threading
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numba as nb
import numba.core.config as numba_config

from repik._kernel_cache import compiled_call

__all__ = ["run_chunks"]

_POOL: list[ThreadPoolExecutor] = []
_POOL_LOCK = threading.Lock()


def _pool() -> ThreadPoolExecutor:
    """The threads of the batches (numba's thread count, ``NUMBA_NUM_THREADS``), started on first use."""
    with _POOL_LOCK:
        if not _POOL:
            most = int(getattr(numba_config, "NUMBA_NUM_THREADS", 1))  # numba's ceiling for set_num_threads
            _POOL.append(ThreadPoolExecutor(max_workers=max(1, most), thread_name_prefix="repik"))
        return _POOL[0]


def run_chunks(
    kernel: Any, args: tuple[Any, ...], count: int, *, chunk: int | None = None, serial: bool = False
) -> None:
    """``kernel(*args, start, stop)`` over consecutive ranges that cover ``0 <= k < count``.

    ``chunk`` items a call (default: the batch in one even share per thread; small chunks balance work that
    varies from item to item, e.g. entries that fail early); ``serial`` runs every range in this thread. The
    first range runs in this thread before any other starts (it compiles the kernel when it is not cached, and
    says so once, see :func:`repik._kernel_cache.compiled_call`)."""
    if count <= 0:
        return
    threads = 1 if serial else min(nb.get_num_threads(), count)
    size = chunk if chunk is not None else -(-count // threads)
    size = max(1, min(size, count))
    compiled_call(kernel, *args, 0, size)
    if size >= count:
        return
    starts = iter(range(size, count, size))
    lock = threading.Lock()

    def work() -> None:
        while True:
            with lock:
                start = next(starts, None)
            if start is None:
                return
            kernel(*args, start, min(start + size, count))

    if threads <= 1:
        work()
        return
    for future in [_pool().submit(work) for _ in range(threads)]:
        future.result()
