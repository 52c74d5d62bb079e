"""Memory estimates of a study, checked when it is parsed: a size that cannot fit is bad input, found before
any allocation, any work or any file is written.

Three moments of a sweep allocate in proportion to the study's numbers:

* **sampling** the entries of one geometry: ``samples`` random draws projected by Newton, or the paper's grid
  of ``ceil(360 / grid_step_deg) ** f`` points (``f`` = n - 2 free joints, n - 3 for a pose task), two elbow
  branches each;
* **computing one chunk**: the algorithm on ``chunk_size`` entries at once, with arrays of ``points + 1``
  samples and ``region_size`` region points a joint and an entry;
* **the plan**: every geometry's entries, and one small object a chunk and a cell.

The bytes per unit below were measured with :mod:`tracemalloc` (numpy's allocations) on planar arms of 3 to
7 links for every family, and rounded up (the estimates are upper bounds within a factor of about 2).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from repik.errors import InvalidArgumentError
from repik.limits import memory_limit
from repik.studies.spec import ArmSpec, EntrySpec

__all__ = ["check_study_size", "chunk_bytes", "format_bytes", "grid_candidates"]


#: bytes a random draw and joint (draws, Newton projection, deduplication)
RANDOM_BYTES_PER_JOINT = 128
#: bytes a grid candidate and joint (grid, both branches, deduplication)
GRID_BYTES_PER_JOINT = 40
#: bytes of the plan for each chunk and for each cell (Python objects, keys)
CHUNK_OBJECT_BYTES = 1024
CELL_OBJECT_BYTES = 4096

_UNITS = ("B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB", "ZiB", "YiB")


def format_bytes(size: float) -> str:
    """``3.3e14`` -> ``"302 TiB"`` (binary units, three significant digits)."""
    value = float(size)
    if not math.isfinite(value):
        return "more than 1e+308 B"
    for unit in _UNITS:
        if value < 1024.0 or unit == _UNITS[-1]:
            return f"{value:.3g} {unit}"
        value /= 1024.0
    raise AssertionError("unreachable")  # pragma: no cover


def free_joints(arm: ArmSpec) -> int:
    """Joints on the grid (the last two, three for a pose task, are solved in closed form)."""
    return len(arm.links) - (2 if arm.task == "position" else 3)


def grid_candidates(arm: ArmSpec, step_deg: float) -> float:
    """Candidates of the paper's grid: ``ceil(360 / step) ** free`` points, two elbow branches each (``inf``
    beyond the floats)."""
    try:
        return 2.0 * float(math.ceil(360.0 / step_deg)) ** free_joints(arm)
    except OverflowError:
        return math.inf


def _count(value: float) -> str:
    return f"{value:.3g}" if math.isfinite(value) else "more than 1e+308"


def max_entries(arm: ArmSpec, entries: EntrySpec) -> float:
    """The most entry configurations a geometry of ``arm`` can have (before unreachable ones are dropped)."""
    if entries.method == "grid":
        return grid_candidates(arm, entries.grid_step_deg)
    return float(entries.samples)


def chunk_bytes(n: int, entries: float, *, points: int, region_size: int) -> float:
    """Bytes of one chunk of ``entries`` entries of an ``n``-joint arm (tracks of ``points + 1`` samples,
    Jacobians and fit over ``region_size`` region points)."""
    per_entry = 64.0 * n * (n + 1) * (points + 1) + 192.0 * n * n * region_size
    return entries * per_entry


def _limit_text(limit: float) -> str:
    return f"the limit is {format_bytes(limit)}"


def _check_sampling(arms: Sequence[ArmSpec], entries: EntrySpec, limit: float) -> None:
    for i, arm in enumerate(arms):
        n = len(arm.links)
        if entries.method == "grid":
            count = grid_candidates(arm, entries.grid_step_deg)
            need = count * GRID_BYTES_PER_JOINT * n
            if need > limit:
                raise InvalidArgumentError(
                    "entries.grid_step_deg",
                    f"{entries.grid_step_deg:g} deg would make {_count(count)} grid candidates for arms[{i}] "
                    f"({n} links, {free_joints(arm)} joints on the grid), about {format_bytes(need)} to sample "
                    f"({_limit_text(limit)}): give a larger step",
                )
        else:
            need = entries.samples * RANDOM_BYTES_PER_JOINT * n
            if need > limit:
                raise InvalidArgumentError(
                    "entries.samples",
                    f"{entries.samples} draws for arms[{i}] ({n} links) would need about {format_bytes(need)} "
                    f"to sample ({_limit_text(limit)}): give fewer samples",
                )


def _check_chunk(arms: Sequence[ArmSpec], entries: EntrySpec, method: dict[str, Any], limit: float) -> None:
    points, region = max(method["points"]), max(method["region_size"])
    for i, arm in enumerate(arms):
        n = len(arm.links)
        k = min(float(entries.chunk_size), max_entries(arm, entries))
        one_points = chunk_bytes(n, 1, points=points, region_size=1)
        one_region = chunk_bytes(n, 1, points=0, region_size=region)
        if max(one_points, one_region) > limit:
            field, value, what, advice = (
                ("method.points", points, "steps", "give fewer points")
                if one_points >= one_region
                else ("method.region_size", region, "region points", "give a smaller region_size")
            )
            raise InvalidArgumentError(
                field,
                f"{value} {what} would need about {format_bytes(max(one_points, one_region))} for a single entry "
                f"of arms[{i}] ({n} links) ({_limit_text(limit)}): {advice}",
            )
        need = chunk_bytes(n, k, points=points, region_size=region)
        if need > limit:
            raise InvalidArgumentError(
                "entries.chunk_size",
                f"chunks of {k:.0f} entries of arms[{i}] ({n} links) with {points} steps and {region} region "
                f"points would need about {format_bytes(need)} each ({_limit_text(limit)}): give a smaller "
                "chunk_size, or fewer points",
            )


def _check_plan(arms: Sequence[ArmSpec], loops: int, entries: EntrySpec, method: dict[str, Any], limit: float) -> None:
    settings = len(method["points"]) * len(method["region_size"]) * len(method["delta_deg"])
    per_geometry_cells = settings * len(method["families"])
    cells = len(arms) * loops * per_geometry_cells
    stored = sum(max_entries(a, entries) * len(a.links) * 8.0 for a in arms) * loops
    chunks = sum(math.ceil(max_entries(a, entries) / entries.chunk_size) for a in arms) * loops * per_geometry_cells
    need = stored + chunks * CHUNK_OBJECT_BYTES + cells * CELL_OBJECT_BYTES
    if need <= limit:
        return
    if chunks * CHUNK_OBJECT_BYTES >= max(stored, cells * CELL_OBJECT_BYTES):
        raise InvalidArgumentError(
            "entries.chunk_size",
            f"chunks of {entries.chunk_size} entries make {_count(chunks)} chunks over {cells} cells, about "
            f"{format_bytes(need)} to plan ({_limit_text(limit)}): give a larger chunk_size",
        )
    most = _count(max(max_entries(a, entries) for a in arms))
    raise InvalidArgumentError(
        "STUDY",
        f"{cells} cells (arms x loops x sweeps x families) with up to {most} "
        f"entries each would need about {format_bytes(need)} to plan ({_limit_text(limit)}): "
        "split the study or sample fewer entries",
    )


def check_study_size(
    arms: Sequence[ArmSpec],
    loops: int,
    entries: EntrySpec,
    method: dict[str, Any],
    *,
    limit: float | None = None,
) -> None:
    """Refuse a study whose sampling, chunks or plan would need more than ``limit`` bytes (default: the
    library's memory limit, :func:`repik.limits.memory_limit`, which ``REPIK_MEMORY_LIMIT`` sets); the error
    names the field to change and the estimate. ``loops`` counts the loop instances (after expanding the sweeps),
    ``method`` holds the parsed lists ``points``, ``region_size``, ``delta_deg`` and ``families``."""
    if limit is None:
        limit = memory_limit()
    _check_sampling(arms, entries, limit)
    _check_chunk(arms, entries, method, limit)
    _check_plan(arms, loops, entries, method, limit)
