"""Closed task-space loops x(s), s in [0, 1] (the X-loop of eq. 2): the protocol, sampling, CSV tables.

A loop maps an array of ``s`` of any shape to task coordinates ``(..., d)``; ``x(0) == x(1)``.
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik._validation import positive_int
from repik.errors import InvalidArgumentError

FloatArray = NDArray[np.float64]


@runtime_checkable
class Loop(Protocol):
    """A closed path in the task space parametrised by ``s`` in ``[0, 1]``."""

    @property
    def dim(self) -> int: ...

    def __call__(self, s: ArrayLike) -> FloatArray: ...


def read_csv_table(path: Path) -> tuple[list[str] | None, FloatArray]:
    """Numeric CSV of waypoints: ``(header or None, data (K, columns))``; blank lines skipped, a first row that
    is not numeric taken as the header (lower-cased); errors name ``loop_csv``."""
    try:
        text = path.read_text()
    except OSError as exc:
        raise InvalidArgumentError("loop_csv", f"cannot read {path}: {exc.strerror}") from None
    rows = [r for r in csv.reader(text.splitlines()) if r and any(c.strip() for c in r)]
    if not rows:
        raise InvalidArgumentError("loop_csv", f"{path} has no rows")
    header = None
    try:
        [float(c) for c in rows[0]]
    except ValueError:
        header = [c.strip().lower() for c in rows[0]]
        rows = rows[1:]
    if not rows:
        raise InvalidArgumentError("loop_csv", f"{path} has a header but no waypoints")
    if any(len(r) != len(rows[0]) for r in rows):
        raise InvalidArgumentError("loop_csv", f"{path}: rows have different numbers of columns")
    try:
        data = np.array([[float(c) for c in r] for r in rows], dtype=np.float64).reshape(len(rows), -1)
    except ValueError as exc:
        raise InvalidArgumentError("loop_csv", f"{path}: a row is not numeric ({exc})") from None
    return header, data


def sample_loop(loop: Loop, points: int) -> FloatArray:
    """``points + 1`` equally spaced samples ``(points + 1, d)``; the last is exactly the first."""
    points = positive_int(points, "points", minimum=3)
    x = np.asarray(loop(np.linspace(0.0, 1.0, points + 1)), dtype=np.float64)
    x[-1] = x[0]
    return x


def check_orientation(orientation: float | None) -> float | None:
    if orientation is None:
        return None
    v = float(orientation)
    if not np.isfinite(v):
        raise InvalidArgumentError("orientation", f"must be finite, got {orientation!r}")
    return v

