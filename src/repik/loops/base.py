"""Closed task-space loops x(s), s in [0, 1] (the X-loop of eq. 2): the protocol, sampling, CSV tables.

A loop maps an array of ``s`` of any shape to task coordinates ``(..., d)``; ``x(0) == x(1)``.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik._validation import MAX_INPUT_BYTES, finite_float, positive_int, read_input_text
from repik.errors import InvalidArgumentError
from repik.limits import check_tracking

FloatArray = NDArray[np.float64]


@runtime_checkable
class Loop(Protocol):
    """A closed path in the task space parametrised by ``s`` in ``[0, 1]``."""

    @property
    def dim(self) -> int: ...

    def __call__(self, s: ArrayLike) -> FloatArray: ...


@dataclass(frozen=True)
class Held:
    """``loop`` with a constant ``tail`` appended to every sample: the orientation or tool direction of an entry
    configuration held along a loop that gives positions only (see :func:`repik.task.complete_loop`).

    Parameters
    ----------
    loop : Loop
        The loop of positions.
    tail : tuple of float
        The constant coordinates appended.
    what : str
        What the tail is, for reports.
    """

    loop: Loop
    tail: tuple[float, ...]
    what: str = "held"

    @property
    def dim(self) -> int:
        return int(self.loop.dim) + len(self.tail)

    def __call__(self, s: ArrayLike) -> FloatArray:
        x = np.asarray(self.loop(s), dtype=np.float64)
        return np.concatenate([x, np.broadcast_to(np.asarray(self.tail), x.shape[:-1] + (len(self.tail),))], axis=-1)


#: largest CSV file read as a loop (bytes); a longer one, a FIFO or a device is rejected before it is read
MAX_CSV_BYTES = MAX_INPUT_BYTES


def read_csv_table(path: Path) -> tuple[list[str] | None, FloatArray]:
    """Numeric CSV of waypoints: ``(header or None, data (K, columns))``; blank lines skipped, a first row that
    is not numeric taken as the header (lower-cased, a UTF-8 byte-order mark dropped); errors name ``loop_csv``
    and say which row is wrong (rows counted in the file, from 1).

    Parameters
    ----------
    path : Path
        The CSV file.

    Returns
    -------
    header : list of str or None
        The column names, when the first row is not numeric.
    data : ndarray
        The rows ``(K, columns)``.

    Raises
    ------
    InvalidArgumentError
        Naming ``loop_csv`` for a missing, oversized or malformed file.
    """
    text = read_input_text(path, "loop_csv", what="loop CSV", max_bytes=MAX_CSV_BYTES)
    if "\x00" in text:
        raise InvalidArgumentError("loop_csv", f"{path} is not a text file (it contains NUL bytes)")
    try:
        numbered = [(i + 1, r) for i, r in enumerate(csv.reader(text.splitlines()))]
    except csv.Error as exc:
        raise InvalidArgumentError("loop_csv", f"{path} is not a valid CSV file ({exc})") from None
    rows = [(i, [c.strip() for c in r]) for i, r in numbered if r and any(c.strip() for c in r)]
    if not rows:
        raise InvalidArgumentError("loop_csv", f"{path} has no rows")
    header = None
    try:
        [float(c) for c in rows[0][1]]
    except ValueError:
        header = [c.lower() for c in rows[0][1]]
        if any(c == "" for c in header) or len(set(header)) != len(header):
            raise InvalidArgumentError(
                "loop_csv", f"{path}: the header {','.join(header)} has an empty or repeated column name"
            ) from None
        rows = rows[1:]
    if not rows:
        raise InvalidArgumentError("loop_csv", f"{path} has a header but no waypoints")
    width = len(header) if header is not None else len(rows[0][1])
    for line, r in rows:
        if len(r) != width:
            expected = f"the header's {width}" if header is not None else f"the first row's {width}"
            raise InvalidArgumentError("loop_csv", f"{path}: row {line} has {len(r)} column(s), {expected}")
    data = np.empty((len(rows), width), dtype=np.float64)
    for k, (line, r) in enumerate(rows):
        try:
            data[k] = [float(c) for c in r]
        except ValueError:
            shown = ",".join(r)[:60]
            raise InvalidArgumentError("loop_csv", f"{path}: row {line} is not numeric ({shown!r})") from None
        if not np.all(np.isfinite(data[k])):
            raise InvalidArgumentError("loop_csv", f"{path}: row {line} has a NaN or infinite value")
    return header, data


def csv_message(exc: InvalidArgumentError) -> str:
    """A loop constructor's error in the words of a CSV file (its rows are the waypoints)."""
    if exc.argument == "waypoints":
        return exc.message
    if exc.argument == "orientations":
        return f"the orientation column(s): {exc.message}"
    if exc.argument == "directions":
        return f"the direction columns ax,ay,az: {exc.message}"
    return f"{exc.argument}: {exc.message}"


#: a loop whose samples span a second direction below this fraction of the first is a line (no area)
DEGENERATE_RATIO = 1e-9


def degenerate_reason(x: ArrayLike) -> str | None:
    """Why the loop of samples ``x`` ``(S, d)`` encloses no area: all its points on one line, as a collinear
    out-and-back is; ``None`` when it spans a plane (in its task coordinates), for a loop that stays at one
    point (the arm holds still: a trivial path, not a wrong one), and in a task space of one coordinate, where
    every loop goes out and back.

    Parameters
    ----------
    x : array_like
        The loop's samples ``(S, d)``.

    Returns
    -------
    str or None
        The reason, or ``None`` when the loop is not degenerate.
    """
    pts = np.asarray(x, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[-1] < 2:
        return None
    centred = pts - pts.mean(axis=0)
    sv = np.linalg.svd(centred, compute_uv=False)
    scale = max(1.0, float(np.max(np.abs(pts))))
    if sv.size == 0 or sv[0] <= 1e-12 * scale * np.sqrt(len(pts)):
        return None
    if sv.size < 2 or sv[1] <= DEGENERATE_RATIO * sv[0]:
        return "is degenerate: all its points lie on one line (it goes out and back, enclosing no area)"
    return None


def sample_loop(loop: Loop, points: int) -> FloatArray:
    """``points + 1`` equally spaced samples of a loop; the last is exactly the first.

    Parameters
    ----------
    loop : Loop
        The loop.
    points : int
        Equal steps in ``s`` (at least 3).

    Returns
    -------
    ndarray
        Samples ``(points + 1, d)``.

    Examples
    --------
    >>> import repik
    >>> repik.sample_loop(repik.Circle((1.5, 0.5), 0.9), 4).round(2).tolist()
    [[2.4, 0.5], [1.5, 1.4], [0.6, 0.5], [1.5, -0.4], [2.4, 0.5]]
    """
    points = positive_int(points, "points", minimum=3)
    check_tracking("points", points, batch=1, samples=points + 1, n=0, d=int(getattr(loop, "dim", 3)))
    x = np.asarray(loop(np.linspace(0.0, 1.0, points + 1)), dtype=np.float64)
    x[-1] = x[0]
    return x


def check_orientation(orientation: float | None) -> float | None:
    if orientation is None:
        return None
    return finite_float(orientation, "orientation")


def closed_knots(w: FloatArray) -> FloatArray:
    """Normalised arc-length knots ``(K + 1,)`` of the closed polygon through the distinct waypoints ``w``
    ``(K, d)`` (back to the first), from 0 to 1; two consecutive waypoints that coincide are an error naming
    ``waypoints``."""
    seg = np.linalg.norm(np.diff(np.vstack([w, w[:1]]), axis=0), axis=1)
    if np.any(seg <= 1e-12):
        k = int(np.argmax(seg <= 1e-12))
        raise InvalidArgumentError("waypoints", f"waypoints {k} and {(k + 1) % len(w)} coincide")
    knots = np.concatenate([[0.0], np.cumsum(seg)])
    return knots / knots[-1]
