"""Bounding capsules of collision shapes, and batched exact distances between segments, points and boxes.

A capsule (the points within ``radius`` of a segment ``a``–``b``) is the broad phase of the collision check: a robot
link is long and round, so a capsule that contains its convex hull is far tighter than a bounding sphere, and the
distance between two capsules (the distance between their segments, less both radii) is a lower bound on the
distance between the bodies inside them. The same holds between a capsule and a sphere, box or capsule obstacle.
Those distances are exact and closed-form, computed here by compiled (numba) loops over any batch shape; only the
pairs whose bound cannot decide reach coal's exact GJK/EPA query.

The capsule of a shape is fitted once, in the shape's own frame, to points whose convex hull contains the shape: a
convex mesh's vertices; a box's corners; any other shape's local bounding box. Spheres, capsules, cylinders and
cones need no fit (the capsule of their axis and radius contains them). For each of six candidate axes (the
principal axes of the points and the frame's axes) the axis line is placed where it minimises the largest distance
of a point from it, the radius is that largest distance, and the segment is the shortest that covers every point;
the capsule of least volume is kept. Each capsule contains its points by construction (checked), so the bound it
gives never exceeds the true distance.
"""

from __future__ import annotations

import math
from typing import Any

import numba as nb
import numpy as np
from numpy.typing import NDArray

import repik._kernel_cache  # noqa: F401  (chooses numba's cache folder before any kernel is defined)
from repik._kernel_cache import compiled_call

__all__ = [
    "Capsule",
    "bounding_capsule",
    "box_corners",
    "point_segment_distance",
    "segment_box_distance",
    "segment_distance",
    "shape_capsule",
    "shape_support",
]

FloatArray = NDArray[np.float64]

class Capsule(tuple[FloatArray, FloatArray, float]):
    """``(a, b, radius)``: the points within ``radius`` of the segment ``a``–``b`` (``a == b``: a sphere)."""

    __slots__ = ()

    def __new__(cls, a: Any, b: Any, radius: float) -> Capsule:
        return super().__new__(cls, (np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64), float(radius)))

    @property
    def a(self) -> FloatArray:
        return self[0]

    @property
    def b(self) -> FloatArray:
        return self[1]

    @property
    def radius(self) -> float:
        return self[2]

    @property
    def volume(self) -> float:
        r = self.radius
        return float(np.pi * r * r * np.linalg.norm(self.b - self.a) + 4.0 / 3.0 * np.pi * r**3)

    def contains(self, points: FloatArray, margin: float = 0.0, tol: float = 1e-9) -> bool:
        """Whether every ball of radius ``margin`` about ``points`` ``(N, 3)`` lies inside."""
        d = point_segment_distance(points, self.a, self.b)
        return bool(np.all(d + margin <= self.radius + tol))


def _axis_fit(points: FloatArray, u: FloatArray, margin: float) -> Capsule:
    """The capsule of axis ``u`` about ``points``, its axis line placed to minimise the largest distance."""
    from scipy.optimize import minimize

    u = u / np.linalg.norm(u)
    e1 = np.cross(u, [1.0, 0.0, 0.0])
    if np.linalg.norm(e1) < 0.5:
        e1 = np.cross(u, [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(u, e1)
    plane = points @ np.stack([e1, e2], axis=1)  # (N, 2) projections across the axis

    def worst(c: FloatArray) -> float:
        return float(np.max(np.linalg.norm(plane - c, axis=1)))

    c0 = 0.5 * (plane.min(axis=0) + plane.max(axis=0))
    if len(points) > 1:
        c = minimize(worst, c0, method="Nelder-Mead", options={"xatol": 1e-5, "fatol": 1e-7}).x
        c = c if worst(c) <= worst(c0) else c0
    else:
        c = c0
    rho = np.linalg.norm(plane - c, axis=1)
    radius = float(np.max(rho)) + margin
    t = points @ u
    reach = np.sqrt(np.maximum((radius - margin) ** 2 - rho**2, 0.0))
    # a point beyond an end is covered when that end reaches within ``reach`` of its axial position
    lo, hi = float(np.min(t + reach)), float(np.max(t - reach))
    lo, hi = min(lo, hi), max(lo, hi)  # lo > hi: any end point between them covers all (a sphere would do)
    base = c[0] * e1 + c[1] * e2
    return Capsule(base + lo * u, base + hi * u, radius)


def bounding_capsule(points: Any, margin: float = 0.0) -> Capsule:
    """A small capsule containing the balls of radius ``margin`` about ``points`` ``(N, 3)`` (module docstring)."""
    points = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3)
    if len(points) == 1:
        return Capsule(points[0], points[0], margin)
    from repik import _fit_cache

    k = _fit_cache.key(points.tobytes(), repr(float(margin)))
    found = _fit_cache.lookup("capsules", k)
    if found is not None and len(found) == 7:  # fitted by an earlier run (the same points and margin)
        return Capsule(np.array(found[:3]), np.array(found[3:6]), found[6])
    best = _fitted(points, margin)
    _fit_cache.store("capsules", k, [*best.a, *best.b, best.radius])
    return best


def _fitted(points: FloatArray, margin: float) -> Capsule:
    """:func:`bounding_capsule` of two or more points, fitted."""
    centred = points - points.mean(axis=0)
    axes = [*np.linalg.svd(centred, full_matrices=False)[2], *np.eye(3)]
    best = None
    for u in axes:
        cap = _axis_fit(points, np.asarray(u, dtype=np.float64), margin)
        if best is None or cap.volume < best.volume:
            best = cap
    assert best is not None
    if not best.contains(points, margin):  # rounding in the fit: widen by what is missing
        excess = float(np.max(point_segment_distance(points, best.a, best.b) + margin - best.radius))
        best = Capsule(best.a, best.b, best.radius + max(excess, 0.0) + 1e-9)
    return best


def box_corners(half: Any) -> FloatArray:
    """The eight corners ``(8, 3)`` of the box ``|x_i| <= half_i``."""
    hx, hy, hz = np.asarray(half, dtype=np.float64)
    return np.array([[sx * hx, sy * hy, sz * hz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])


def _aabb_corners(shape: Any) -> FloatArray:
    """The eight corners of the coal ``shape``'s local bounding box."""
    shape.computeLocalAABB()
    lo, hi = np.asarray(shape.aabb_local.min_), np.asarray(shape.aabb_local.max_)
    return box_corners(0.5 * (hi - lo)) + 0.5 * (hi + lo)


def shape_capsule(shape: Any) -> Capsule:
    """A capsule containing the coal collision ``shape``, in the shape's frame (module docstring)."""
    import coal

    if isinstance(shape, coal.Sphere):
        return Capsule(np.zeros(3), np.zeros(3), shape.radius)
    if isinstance(shape, coal.Capsule):
        h = shape.halfLength
        return Capsule([0.0, 0.0, -h], [0.0, 0.0, h], shape.radius)
    if isinstance(shape, (coal.Cylinder, coal.Cone)):  # inside the capsule of its axis and radius
        h = shape.halfLength
        return Capsule([0.0, 0.0, -h], [0.0, 0.0, h], shape.radius)
    if isinstance(shape, coal.Box):
        return bounding_capsule(box_corners(shape.halfSide))
    if hasattr(shape, "points") and callable(shape.points):
        pts = np.asarray(shape.points(), dtype=np.float64).reshape(-1, 3)
        if len(pts):
            return bounding_capsule(pts)
    if hasattr(shape, "vertices") and callable(shape.vertices):
        pts = np.asarray(shape.vertices(), dtype=np.float64).reshape(-1, 3)
        if len(pts):
            return bounding_capsule(pts)
    return bounding_capsule(_aabb_corners(shape))


def shape_support(shape: Any) -> tuple[FloatArray, float]:
    """Points ``(V, 3)`` and a radius, in the frame of the coal ``shape``, whose balls' convex hull contains the
    shape (exactly: a convex mesh's vertices, a box's corners, a sphere's centre or a capsule's axis with its
    radius; a cylinder or cone its axis with its radius, anything else its local bounding box): its support in a
    direction ``n`` is at most ``max(points @ n) + radius``."""
    import coal

    if isinstance(shape, (coal.Sphere, coal.Capsule, coal.Cylinder, coal.Cone)):
        cap = shape_capsule(shape)
        return np.stack([cap.a, cap.b]), cap.radius
    if isinstance(shape, coal.Box):
        return box_corners(shape.halfSide), 0.0
    if hasattr(shape, "points") and callable(shape.points):
        pts = np.asarray(shape.points(), dtype=np.float64).reshape(-1, 3)
        if len(pts):
            return pts, 0.0
    return _aabb_corners(shape), 0.0


def _flat(*arrays: Any) -> tuple[tuple[int, ...], list[FloatArray]]:
    """The broadcast batch shape of ``(..., 3)`` arrays and the arrays as contiguous ``(K, 3)`` rows."""
    arrays = np.broadcast_arrays(*(np.asarray(x, dtype=np.float64) for x in arrays))
    shape = arrays[0].shape[:-1]
    return shape, [np.ascontiguousarray(x.reshape(-1, 3)) for x in arrays]


def point_segment_distance(p: Any, a: Any, b: Any) -> FloatArray:
    """Distances between points ``p`` and segments ``a``–``b`` (``(..., 3)``, broadcast)."""
    shape, (p, a, b) = _flat(p, a, b)
    return compiled_call(_segment_distances, p, p, a, b).reshape(shape)


def segment_distance(p1: Any, q1: Any, p2: Any, q2: Any) -> FloatArray:
    """Distances between segments ``p1``–``q1`` and ``p2``–``q2`` (``(..., 3)``, broadcast; a segment may be a
    point)."""
    shape, flat = _flat(p1, q1, p2, q2)
    return compiled_call(_segment_distances, *flat).reshape(shape)


def segment_box_distance(a: Any, b: Any, half: Any) -> FloatArray:
    """Distances between segments ``a``–``b`` (``(..., 3)``, in the box's frame) and the box ``|x_i| <= half_i``
    (0 where they meet)."""
    shape, flat = _flat(a, b, half)
    return compiled_call(_segment_box_distances, *flat).reshape(shape)


@nb.njit(cache=True, inline="always")
def _clip01(x):  # pragma: no cover - compiled
    return 0.0 if x < 0.0 else (1.0 if x > 1.0 else x)


@nb.njit(cache=True, inline="always")
def _sq(w0, w1, w2, u0, u1, u2, v0, v1, v2, s, t):  # pragma: no cover - compiled
    x, y, z = w0 + s * u0 - t * v0, w1 + s * u1 - t * v1, w2 + s * u2 - t * v2
    return x * x + y * y + z * z


@nb.njit(cache=True)
def seg_dist(w0, w1, w2, u0, u1, u2, v0, v1, v2):  # pragma: no cover - compiled
    """Distance between the segments ``p1 + s u`` and ``p2 + t v`` (``s, t`` in [0, 1]), ``w = p1 - p2``, all
    as scalars (what compiled loops over many segments call: no array is made or passed): the clamped minimiser
    of the squared distance over the unit square of the two parameters (the first from the free minimiser,
    clamped; the second from it, clamped; the first again from the second), a point for a segment handled apart.
    For nearly parallel segments (angle below about 1e-3 rad), where that minimiser is ill-conditioned, the four
    end points' nearest points on the other segment are candidates too: for parallel segments one of them is
    the minimum."""
    a = u0 * u0 + u1 * u1 + u2 * u2
    e = v0 * v0 + v1 * v1 + v2 * v2
    b = u0 * v0 + u1 * v1 + u2 * v2
    c = u0 * w0 + u1 * w1 + u2 * w2
    f = v0 * w0 + v1 * w1 + v2 * w2
    if a <= 0.0 and e <= 0.0:
        return math.sqrt(_sq(w0, w1, w2, u0, u1, u2, v0, v1, v2, 0.0, 0.0))
    if a <= 0.0:
        return math.sqrt(_sq(w0, w1, w2, u0, u1, u2, v0, v1, v2, 0.0, _clip01(f / e)))
    if e <= 0.0:
        return math.sqrt(_sq(w0, w1, w2, u0, u1, u2, v0, v1, v2, _clip01(-c / a), 0.0))
    denom = a * e - b * b
    s = _clip01((b * f - c * e) / denom) if denom > 0.0 else 0.0
    t = (b * s + f) / e
    if t < 0.0:
        t, s = 0.0, _clip01(-c / a)
    elif t > 1.0:
        t, s = 1.0, _clip01((b - c) / a)
    best = _sq(w0, w1, w2, u0, u1, u2, v0, v1, v2, s, t)
    if denom <= 1e-6 * a * e:  # nearly parallel: the end points' nearest points too
        best = min(best, _sq(w0, w1, w2, u0, u1, u2, v0, v1, v2, 0.0, _clip01(f / e)))
        best = min(best, _sq(w0, w1, w2, u0, u1, u2, v0, v1, v2, 1.0, _clip01((b + f) / e)))
        best = min(best, _sq(w0, w1, w2, u0, u1, u2, v0, v1, v2, _clip01(-c / a), 0.0))
        best = min(best, _sq(w0, w1, w2, u0, u1, u2, v0, v1, v2, _clip01((b - c) / a), 1.0))
    return math.sqrt(best)


@nb.njit(cache=True, inline="always")
def seg_seg(p1, q1, p2, q2):  # pragma: no cover - compiled
    """Distance between the segments ``p1``–``q1`` and ``p2``–``q2`` (3-vectors; :func:`seg_dist`)."""
    return seg_dist(
        p1[0] - p2[0], p1[1] - p2[1], p1[2] - p2[2],
        q1[0] - p1[0], q1[1] - p1[1], q1[2] - p1[2],
        q2[0] - p2[0], q2[1] - p2[1], q2[2] - p2[2],
    )  # fmt: skip


@nb.njit(cache=True, inline="always")
def _box_gap(a, d, h, t):  # pragma: no cover - compiled
    sq = 0.0
    for i in range(3):
        x = abs(a[i] + t * d[i]) - h[i]
        if x > 0.0:
            sq += x * x
    return sq


@nb.njit(cache=True, inline="always")
def seg_box(a, b, h, knots, d):  # pragma: no cover - compiled
    """Distance between the segment ``a``–``b`` and the box ``|x_i| <= h_i`` (3-vectors, the box's frame);
    ``knots`` (8) and ``d`` (3) are scratch space. The squared distance along the segment is convex and
    piecewise quadratic, its pieces split where a coordinate crosses a face plane: the least of each piece's
    minimiser, clamped to the piece, is the exact minimum."""
    n = 2
    knots[0], knots[1] = 0.0, 1.0
    for i in range(3):
        d[i] = b[i] - a[i]
        if d[i] != 0.0:
            for sign in (1.0, -1.0):
                t = (sign * h[i] - a[i]) / d[i]
                if 0.0 < t < 1.0:
                    knots[n] = t
                    n += 1
    for i in range(1, n):  # insertion sort of at most 8 knots
        x = knots[i]
        j = i - 1
        while j >= 0 and knots[j] > x:
            knots[j + 1] = knots[j]
            j -= 1
        knots[j + 1] = x
    best = min(_box_gap(a, d, h, 0.0), _box_gap(a, d, h, 1.0))
    for p in range(n - 1):
        lo, hi = knots[p], knots[p + 1]
        mid = 0.5 * (lo + hi)
        num = den = 0.0
        for i in range(3):
            x = a[i] + mid * d[i]
            if x > h[i]:
                num += (a[i] - h[i]) * d[i]
                den += d[i] * d[i]
            elif x < -h[i]:
                num += (a[i] + h[i]) * d[i]
                den += d[i] * d[i]
        t = -num / den if den > 0.0 else mid
        t = lo if t < lo else (hi if t > hi else t)
        best = min(best, _box_gap(a, d, h, t), _box_gap(a, d, h, lo))
    return math.sqrt(best)


@nb.njit(cache=True)
def _segment_distances(P1, Q1, P2, Q2):  # pragma: no cover - compiled
    out = np.empty(P1.shape[0])
    for k in range(P1.shape[0]):
        out[k] = seg_seg(P1[k], Q1[k], P2[k], Q2[k])
    return out


@nb.njit(cache=True)
def _segment_box_distances(A, B, H):  # pragma: no cover - compiled
    out = np.empty(A.shape[0])
    knots, d = np.empty(8), np.empty(3)
    for k in range(A.shape[0]):
        out[k] = seg_box(A[k], B[k], H[k], knots, d)
    return out
