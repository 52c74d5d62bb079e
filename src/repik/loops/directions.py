"""Tool directions carried by spatial loops (the targets of a tool-axis task): checked unit vectors, held or one
per waypoint, interpolated along great circles (``scipy.spatial.geometric_slerp``)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik._validation import as_float_array
from repik.errors import InvalidArgumentError

__all__ = ["UNIT_TOL", "check_arcs", "great_circle", "unit_directions"]

FloatArray = NDArray[np.float64]

#: a direction whose length differs from 1 by more than this was normalised (and is reported as such)
UNIT_TOL = 1e-9


def unit_directions(value: ArrayLike, name: str) -> tuple[FloatArray, tuple[int, ...]]:
    """Directions ``(3,)`` or ``(K, 3)`` normalised, and the indices of those that were not unit length (within
    :data:`UNIT_TOL`). A zero, NaN or infinite direction is refused naming ``name`` (and the row)."""
    v = as_float_array(value, name, min_ndim=1)
    if v.shape[-1:] != (3,) or v.ndim > 2:
        raise InvalidArgumentError(name, f"expected a direction (3,) or one per waypoint (K, 3), got shape {v.shape}")
    rows = v.reshape(-1, 3)
    bad = np.flatnonzero(~np.all(np.isfinite(rows), axis=-1))
    if bad.size:
        raise InvalidArgumentError(name, f"direction {int(bad[0]) + 1} is not finite: {rows[bad[0]].tolist()}")
    norm = np.linalg.norm(rows, axis=-1)
    zero = np.flatnonzero(norm < 1e-12)
    if zero.size:
        raise InvalidArgumentError(name, f"direction {int(zero[0]) + 1} is zero: a tool direction needs a length")
    changed = tuple(int(i) for i in np.flatnonzero(np.abs(norm - 1.0) > UNIT_TOL))
    out = (rows / norm[:, None]).reshape(v.shape)
    out.setflags(write=False)
    return out, changed


def great_circle(directions: FloatArray, knots: FloatArray, s: FloatArray, name: str = "directions") -> FloatArray:
    """Directions at ``s`` ``(S,)`` in ``[0, 1]`` on the closed loop through unit ``directions`` ``(K, 3)`` reached at
    ``knots[:K]`` (``knots[K] = 1`` closes back to the first): the shorter great-circle arc between consecutive
    directions, at constant angular rate in ``s`` within each arc."""
    from scipy.spatial import geometric_slerp  # lazy: scipy.spatial costs 0.6 s to import
    closed = np.vstack([directions, directions[:1]])
    seg = np.clip(np.searchsorted(knots, s, side="right") - 1, 0, len(knots) - 2)
    out = np.empty((s.size, 3))
    for k in np.unique(seg):
        ids = np.flatnonzero(seg == k)
        a, b = closed[k], closed[k + 1]
        span = knots[k + 1] - knots[k]
        t = np.clip((s[ids] - knots[k]) / span, 0.0, 1.0) if span > 0 else np.zeros(ids.size)
        if np.dot(a, b) > 1.0 - 1e-15:
            out[ids] = a
            continue
        if np.dot(a, b) < -1.0 + 1e-9:
            raise InvalidArgumentError(
                name, f"directions {k + 1} and {(k + 1) % len(directions) + 1} are opposite: no unique great circle"
            )
        out[ids] = geometric_slerp(a, b, t)
    return out / np.linalg.norm(out, axis=-1, keepdims=True)


def check_arcs(directions: FloatArray, name: str) -> None:
    """Refuse consecutive (cyclically) directions that are opposite (no unique great circle between them)."""
    closed = np.vstack([directions, directions[:1]])
    dots = np.sum(closed[:-1] * closed[1:], axis=-1)
    bad = np.flatnonzero(dots < -1.0 + 1e-9)
    if bad.size:
        k = int(bad[0])
        raise InvalidArgumentError(
            name, f"directions {k + 1} and {(k + 1) % len(directions) + 1} are opposite: no unique great circle"
        )
