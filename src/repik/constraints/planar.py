"""Distances of a planar chain's links (segments between joint points), to each other and to circles."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["circle_distances", "segment_distances"]

FloatArray = NDArray[np.float64]


def _point_segment(pt: FloatArray, s0: FloatArray, s1: FloatArray) -> FloatArray:
    d = s1 - s0
    t = np.clip(np.sum((pt - s0) * d, axis=-1) / np.maximum(np.sum(d * d, axis=-1), 1e-300), 0.0, 1.0)
    return np.linalg.norm(pt - (s0 + t[..., None] * d), axis=-1)


def segment_distances(p: ArrayLike) -> tuple[FloatArray, NDArray[np.intp]]:
    """Distances between non-adjacent links of planar chains with joint points ``p`` ``(..., n + 1, 2)``.

    Returns ``(..., P)`` distances (0 where two links cross) and the ``(P, 2)`` link index pairs ``(i, j)``,
    ``j >= i + 2`` (0-based).
    """
    p = np.asarray(p, dtype=np.float64)
    n = p.shape[-2] - 1
    pairs = np.array([(i, j) for i in range(n) for j in range(i + 2, n)], dtype=np.intp).reshape(-1, 2)
    if len(pairs) == 0:
        return np.zeros(p.shape[:-2] + (0,)), pairs
    a0, a1 = p[..., pairs[:, 0], :], p[..., pairs[:, 0] + 1, :]
    b0, b1 = p[..., pairs[:, 1], :], p[..., pairs[:, 1] + 1, :]

    def cross(u: FloatArray, v: FloatArray) -> FloatArray:
        return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]

    da, db = a1 - a0, b1 - b0
    d1, d2 = cross(da, b0 - a0), cross(da, b1 - a0)
    d3, d4 = cross(db, a0 - b0), cross(db, a1 - b0)
    crossing = (d1 * d2 < 0) & (d3 * d4 < 0)
    dist = np.minimum.reduce(
        [_point_segment(a0, b0, b1), _point_segment(a1, b0, b1), _point_segment(b0, a0, a1), _point_segment(b1, a0, a1)]
    )
    return np.where(crossing, 0.0, dist), pairs


def circle_distances(p: ArrayLike, centers: ArrayLike, radii: ArrayLike) -> FloatArray:
    """Signed distances from every link of chains ``p`` ``(..., n + 1, 2)`` to circles ``(C, 2)``, ``(C,)``:
    ``(..., n, C)``, negative when a link enters a disc (by how deep its closest point lies)."""
    p = np.asarray(p, dtype=np.float64)
    c = np.asarray(centers, dtype=np.float64).reshape(-1, 2)
    r = np.asarray(radii, dtype=np.float64).reshape(-1)
    s0 = p[..., :-1, None, :]
    s1 = p[..., 1:, None, :]
    return _point_segment(c, s0, s1) - r
