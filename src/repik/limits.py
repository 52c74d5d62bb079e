"""Memory estimates checked before anything large is allocated.

Every size a caller chooses (loop samples, grid cells, random samples, region size, batch, iteration caps) is
turned into an estimate of the bytes the computation will hold at once, and compared with a limit *before* the
arrays exist: an oversized request is an :class:`~repik.InvalidArgumentError` naming the argument, the value
and the estimate, not a ``MemoryError`` half-way through (or the operating system killing the process).

The limit is ``REPIK_MEMORY_LIMIT`` (bytes, or with a ``K``/``M``/``G``/``T`` suffix, e.g. ``2G``) when that
environment variable is set, else half of the physical memory, at most 8 GiB. The estimates are deliberately
generous (a few times the largest arrays): they are a guard against requests that cannot fit, not a budget.
"""

from __future__ import annotations

import math
import os

from repik.errors import InvalidArgumentError

__all__ = [
    "MEMORY_LIMIT_ENV",
    "check_bytes",
    "check_grid",
    "check_gridpoints",
    "check_history",
    "check_model_dofs",
    "check_optimal",
    "check_region",
    "check_samples",
    "check_timed_samples",
    "check_tracking",
    "check_view_frames",
    "check_workers",
    "grid_cells",
    "memory_limit",
    "tracking_batch_limit",
]

MEMORY_LIMIT_ENV = "REPIK_MEMORY_LIMIT"
#: default ceiling of the limit
DEFAULT_MAX = 8 * 2**30
_SUFFIX = {"": 1, "B": 1, "K": 2**10, "M": 2**20, "G": 2**30, "T": 2**40}
_F8 = 8  # bytes of a float64


def memory_limit() -> int:
    """The byte limit of one computation (see the module docstring)."""
    text = os.environ.get(MEMORY_LIMIT_ENV, "").strip()
    if text:
        unit = text[-1].upper() if text[-1].isalpha() else ""
        try:
            value = float(text[: len(text) - len(unit)] if unit else text) * _SUFFIX[unit]
        except (KeyError, ValueError):
            raise InvalidArgumentError(
                MEMORY_LIMIT_ENV, f"expected a number of bytes such as 2000000000 or 2G, got {text!r}"
            ) from None
        if not math.isfinite(value) or value <= 0:
            raise InvalidArgumentError(MEMORY_LIMIT_ENV, f"must be a positive size, got {text!r}")
        return int(value)
    try:
        physical = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):  # pragma: no cover - platforms without sysconf
        physical = 2 * DEFAULT_MAX
    return int(min(DEFAULT_MAX, physical // 2))


def _size(nbytes: float) -> str:
    for unit, scale in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if nbytes >= scale:
            return f"{nbytes / scale:.3g} {unit}"
    return f"{nbytes:.0f} bytes"


def check_bytes(argument: str, value: object, *, count: float, what: str, nbytes: float) -> None:
    """Raise when ``nbytes`` exceeds the limit: "``value`` would make ``count`` ``what`` (about X; limit Y)"."""
    limit = memory_limit()
    if math.isfinite(nbytes) and nbytes <= limit:
        return
    shown = f"{value:g}" if isinstance(value, (int, float)) and not isinstance(value, bool) else str(value)
    raise InvalidArgumentError(
        argument,
        f"{shown} would make {count:.3g} {what}, "
        f"{'about ' + _size(nbytes) if math.isfinite(nbytes) else 'an unbounded amount'} of memory; "
        f"the limit is {_size(limit)} "
        f"(set {MEMORY_LIMIT_ENV} to change it)",
    )


def check_tracking(argument: str, value: object, *, batch: int, samples: int, n: int, d: int) -> None:
    """Trackers and the region algorithm: paths ``(batch, samples, n)`` (the current and the best one, their
    forward kinematics and steps)."""
    count = float(batch) * float(samples)
    nbytes = batch * _tracking_per_entry(samples, n, d) + float(samples) * d * _F8 * 4
    check_bytes(argument, value, count=count, what="tracked configurations", nbytes=nbytes)


def _tracking_per_entry(samples: int, n: int, d: int) -> float:
    return float(samples) * _F8 * (4 * n + 3 * d + 8)


def _region_per_entry(region: int, n: int, r: int, features: int) -> float:
    return float(region) * _F8 * (3 * n + 3 * r * n + 2 * r * r * features + 8)


def tracking_batch_limit(
    *, samples: int, n: int, d: int, region: int = 0, r: int = 0, features: int = 0, iterations: int = 0
) -> int:
    """The largest batch whose tracking (and, when given, region and iteration records) fits the limit, at least 1."""
    per_entry = max(
        _tracking_per_entry(samples, n, d),
        _region_per_entry(region, n, r, features),
        float(iterations) * _F8 * 6,
    )
    return max(1, int((memory_limit() - float(samples) * d * _F8 * 4) // per_entry))


def check_history(argument: str, value: object, *, batch: int, iterations: int) -> None:
    """Per-entry records of at most ``iterations`` passes of the region algorithm."""
    count = float(batch) * float(iterations)
    check_bytes(argument, value, count=count, what="iteration records", nbytes=count * _F8 * 6)


def check_samples(argument: str, value: object, *, count: int, n: int, m: int) -> None:
    """Random configurations projected onto ``x(0)`` (configurations, Jacobians and Newton temporaries)."""
    nbytes = float(count) * _F8 * (8 * n + 3 * m * n + 8)
    check_bytes(argument, value, count=count, what="random configurations", nbytes=nbytes)


def grid_cells(step_deg: float, free: int) -> float:
    """Grid points of ``free`` joints over ``[-180, 180)`` with ``step_deg`` (as a float: it may not fit an int)."""
    if free <= 0:
        return 1.0
    per_axis = math.ceil(360.0 / step_deg - 1e-9) if step_deg > 0 else math.inf
    try:
        return float(per_axis) ** free
    except OverflowError:
        return math.inf


def check_grid(argument: str, value: object, *, step_deg: float, free: int, n: int) -> None:
    """The grid of entry candidates: its points, both elbow branches and the deduplication."""
    cells = grid_cells(step_deg, free)
    nbytes = cells * _F8 * (4 * free + 6 * n + 16)
    check_bytes(argument, value, count=cells, what="grid cells", nbytes=nbytes)


def check_region(argument: str, value: object, *, batch: int, region: int, n: int, r: int, features: int) -> None:
    """The region of Step 7: ``region`` configurations per entry, their null-space rows and the fit."""
    count = float(batch) * float(region)
    nbytes = batch * _region_per_entry(region, n, r, features)
    check_bytes(argument, value, count=count, what="region configurations", nbytes=nbytes)


def check_optimal(argument: str, value: object, *, samples: int, n: int, r: int) -> None:
    """The direct transcription of the shortest loop: per sample its configuration, Jacobian, null-space rows,
    curvature and the banded Hessian (bandwidth ``3 r``)."""
    per = _F8 * (30 * n * n + 20 * n + 12 * r * r + 16)
    check_bytes(argument, value, count=samples, what="loop samples", nbytes=float(samples) * per)


def check_timed_samples(
    argument: str, value: object, *, duration_s: float, rate: float, n: int, cycles: int = 1, at_least: bool = False
) -> None:
    """The samples of a timed cycle: ``rate`` per second over ``cycles`` cycles of ``duration_s`` seconds
    (``at_least``: a lower bound of the duration, before the time law exists), each its time,
    ``q``, ``qd``, ``qdd`` and their checks; an infinite duration (a zero rate limit) is refused too."""
    count = float(rate) * float(duration_s) * float(cycles)
    nbytes = count * _F8 * (12 * n + 16) if math.isfinite(count) else math.inf
    what = (
        f"samples ({cycles} cycle(s) of {'at least ' if at_least else ''}{duration_s:.4g} s at {rate:g} a second)"
        if math.isfinite(duration_s)
        else "samples (the cycle time is infinite: a rate limit is zero or too small)"
    )
    check_bytes(argument, value, count=count, what=what, nbytes=nbytes)


def check_gridpoints(argument: str, value: object, *, gridpoints: int, n: int) -> None:
    """toppra's grid: per gridpoint the path's derivatives, the constraint rows of every joint (velocity and
    acceleration) and the controllable sets."""
    nbytes = float(gridpoints) * _F8 * (40 * n + 64)
    check_bytes(argument, value, count=gridpoints, what="time-law gridpoints", nbytes=nbytes)


#: bytes per frame of a page or an animation (placements of every body, their encoding, the drawing)
_FRAME_BYTES = 16 * 2**10


def check_view_frames(argument: str, value: object, *, cycles: int, points: int, frames_per_pass: float) -> None:
    """A page or an animation of ``cycles`` passes of a loop of ``points`` samples: the chained paths (of up to
    64 joints) and ``frames_per_pass`` frames a pass."""
    count = float(cycles) * float(frames_per_pass)
    nbytes = float(cycles) * (float(points + 1) * _F8 * 64 * 4 + float(frames_per_pass) * _FRAME_BYTES)
    check_bytes(argument, value, count=count, what="frames", nbytes=nbytes)


def check_model_dofs(argument: str, value: object, *, dofs: int) -> None:
    """A Pinocchio model of ``dofs`` degrees of freedom: its data (``createData``) holds per joint matrices of
    every degree of freedom, about 64 ``dofs^3`` bytes (measured: 300 revolute joints take 1.7 GiB, 700 take
    21 GiB), two of them at once."""
    nbytes = 128.0 * float(dofs) ** 3 + 2**20
    check_bytes(argument, value, count=dofs, what="degrees of freedom in the robot's model", nbytes=nbytes)


#: local worker processes a CPU may have, and the memory one takes (a Python with numpy, numba and Pinocchio)
WORKERS_PER_CPU = 4
WORKER_BYTES = 512 * 2**20


def check_workers(workers: int, argument: str = "workers") -> None:
    """Local worker processes: at most :data:`WORKERS_PER_CPU` a CPU of this machine, and their memory
    within the limit."""
    cpus = os.cpu_count() or 1
    if workers > WORKERS_PER_CPU * cpus:
        raise InvalidArgumentError(
            argument, f"{workers} worker processes on a machine with {cpus} CPUs; at most {WORKERS_PER_CPU * cpus}"
        )
    check_bytes(argument, workers, count=workers, what="worker processes", nbytes=float(workers) * WORKER_BYTES)
