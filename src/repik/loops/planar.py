"""Planar loops: circles (eq. 41), ellipses and closed polylines."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik._validation import MAX_MAGNITUDE, as_float_array, finite_float, positive_float
from repik.errors import InvalidArgumentError
from repik.loops.base import check_orientation, closed_knots, csv_message, read_csv_table

FloatArray = NDArray[np.float64]


def _point(value: object, name: str) -> FloatArray:
    """A planar point or pair ``(2,)``, finite and of a sane magnitude."""
    c = as_float_array(value, name, last_dim=2, max_abs=MAX_MAGNITUDE)
    if c.ndim != 1:
        raise InvalidArgumentError(name, f"expected two numbers, got shape {c.shape}")
    return c


def _length(value: object, name: str) -> float:
    v = positive_float(value, name)
    if v > MAX_MAGNITUDE:
        raise InvalidArgumentError(name, f"must be at most {MAX_MAGNITUDE:g}, got {v:g}")
    return v


def with_orientation(xy: list[FloatArray], s: FloatArray, orientation: float | None) -> FloatArray:
    """Task coordinates ``(..., 2)`` of a planar loop, or ``(..., 3)`` with its constant tip orientation."""
    cols = list(xy)
    if orientation is not None:
        cols.append(np.full_like(s, orientation))
    return np.stack(cols, axis=-1)


class _ConstantOrientation:
    """A planar loop whose tip orientation, when given, is constant: 2 task coordinates, or 3 with it."""

    orientation: float | None

    @property
    def dim(self) -> int:
        return 2 if self.orientation is None else 3


@dataclass(frozen=True)
class Circle(_ConstantOrientation):
    """Circle of eq. (41): ``x(s) = c + R (cos 2 pi s, sin 2 pi s)``, counter-clockwise from angle 0.

    Parameters
    ----------
    center : tuple of float
        Centre ``c = (x, y)``.
    radius : float
        Radius ``R``, positive.
    orientation : float, optional
        A constant tip orientation, radians, appended as a third coordinate for a pose task.

    Examples
    --------
    >>> import repik
    >>> repik.Circle(center=(1.5, 0.5), radius=0.9)(0.25).round(3).tolist()
    [1.5, 1.4]
    """

    center: tuple[float, float]
    radius: float
    orientation: float | None = None

    def __post_init__(self) -> None:
        c = _point(self.center, "center")
        object.__setattr__(self, "center", (float(c[0]), float(c[1])))
        object.__setattr__(self, "radius", _length(self.radius, "radius"))
        object.__setattr__(self, "orientation", check_orientation(self.orientation))

    def __call__(self, s: ArrayLike) -> FloatArray:
        s = np.asarray(s, dtype=np.float64)
        ang = 2.0 * np.pi * s
        xy = [self.center[0] + self.radius * np.cos(ang), self.center[1] + self.radius * np.sin(ang)]
        return with_orientation(xy, s, self.orientation)


@dataclass(frozen=True)
class Ellipse(_ConstantOrientation):
    """Ellipse with semi-axes ``(a, b)`` rotated by ``angle`` about its centre, starting on the end of the ``a``
    axis and running counter-clockwise.

    Parameters
    ----------
    center : tuple of float
        Centre ``(x, y)``.
    semi_axes : tuple of float
        ``(a, b)``, positive.
    angle : float
        Rotation of the ``a`` axis from the x axis, radians.
    orientation : float, optional
        A constant tip orientation, radians, appended as a third coordinate for a pose task.
    """

    center: tuple[float, float]
    semi_axes: tuple[float, float]
    angle: float = 0.0
    orientation: float | None = None

    def __post_init__(self) -> None:
        c = _point(self.center, "center")
        ax = _point(self.semi_axes, "semi_axes")
        if np.any(ax <= 0):
            raise InvalidArgumentError("semi_axes", f"must be positive, got {ax.tolist()}")
        object.__setattr__(self, "center", (float(c[0]), float(c[1])))
        object.__setattr__(self, "semi_axes", (float(ax[0]), float(ax[1])))
        object.__setattr__(self, "angle", finite_float(self.angle, "angle"))
        object.__setattr__(self, "orientation", check_orientation(self.orientation))

    def __call__(self, s: ArrayLike) -> FloatArray:
        s = np.asarray(s, dtype=np.float64)
        t = 2.0 * np.pi * s
        u, v = self.semi_axes[0] * np.cos(t), self.semi_axes[1] * np.sin(t)
        ca, sa = np.cos(self.angle), np.sin(self.angle)
        xy = [self.center[0] + ca * u - sa * v, self.center[1] + sa * u + ca * v]
        return with_orientation(xy, s, self.orientation)


@dataclass(frozen=True)
class Polyline:
    """Closed polyline through ``waypoints`` ``(K, p)`` (p = 2 or 3 positional coordinates), closed back to
    the first waypoint, which is ``x(0)``; parametrised by normalised arc length of the positions.

    ``orientations`` ``(K,)`` (radians), when given, are interpolated linearly along the loop (taking the
    shorter way round between waypoints) and appended as the last coordinate, for pose tasks.

    Parameters
    ----------
    waypoints : array_like
        ``(K, 2)`` or ``(K, 3)``, at least 3 distinct points; a last row equal to the first is dropped.
    orientations : array_like, optional
        Tip orientations ``(K,)`` radians, one per waypoint.
    """

    waypoints: FloatArray
    orientations: FloatArray | None = None
    _cum: FloatArray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        w = as_float_array(self.waypoints, "waypoints", min_ndim=2, max_abs=MAX_MAGNITUDE)
        if w.ndim != 2 or w.shape[1] not in (2, 3):
            raise InvalidArgumentError("waypoints", f"expected shape (K, 2) or (K, 3), got {w.shape}")
        if w.shape[0] < 3:
            raise InvalidArgumentError("waypoints", f"a closed polyline needs at least 3 waypoints, got {w.shape[0]}")
        explicit = bool(np.allclose(w[-1], w[0]))
        if explicit:
            w = w[:-1]  # already closed explicitly
            if w.shape[0] < 3:
                raise InvalidArgumentError(
                    "waypoints",
                    f"a closed polyline needs at least 3 waypoints, got {w.shape[0]} distinct ones "
                    "(the last waypoint repeats the first)",
                )
        closed = np.vstack([w, w[:1]])
        cum = closed_knots(w)
        if self.orientations is not None:
            o = as_float_array(self.orientations, "orientations")
            if o.ndim != 1 or o.shape[0] not in (len(w), len(w) + 1):
                raise InvalidArgumentError("orientations", f"expected one angle per waypoint ({len(w)}), got {o.shape}")
            o = o[: len(w)]
            # unwrap so that interpolation takes the shorter way round
            o_closed = np.unwrap(np.concatenate([o, o[:1]]))
            o_closed[-1] = o_closed[0] + np.round((o_closed[-1] - o_closed[0]) / (2 * np.pi)) * 2 * np.pi
            object.__setattr__(self, "orientations", o_closed)
        closed.setflags(write=False)
        object.__setattr__(self, "waypoints", closed)
        object.__setattr__(self, "_cum", cum)

    @property
    def dim(self) -> int:
        return self.waypoints.shape[1] + (self.orientations is not None)

    @property
    def perimeter(self) -> float:
        return float(np.linalg.norm(np.diff(self.waypoints, axis=0), axis=1).sum())

    def __call__(self, s: ArrayLike) -> FloatArray:
        s = np.asarray(s, dtype=np.float64)
        flat = np.mod(s.ravel(), 1.0)
        flat[s.ravel() == 1.0] = 1.0
        cols = [np.interp(flat, self._cum, self.waypoints[:, k]) for k in range(self.waypoints.shape[1])]
        if self.orientations is not None:
            cols.append(np.interp(flat, self._cum, self.orientations))
        return np.stack(cols, axis=-1).reshape(s.shape + (len(cols),))

    @classmethod
    def from_csv(cls, path: str | Path, *, orientation_column: str = "orientation_deg") -> Polyline:
        """Read waypoints from CSV: columns ``x,y`` (or ``x,y,z``) and optionally an orientation in degrees;
        a header row is allowed."""
        path = Path(path)
        header, data = read_csv_table(path)
        orient = None
        if header is not None:
            missing = [c for c in ("x", "y") if c not in header]
            if missing:
                raise InvalidArgumentError(
                    "loop_csv", f"{path}: the header {','.join(header)} lacks column(s) {', '.join(missing)}"
                )
            known = ("x", "y", "z", orientation_column)
            unknown = [c for c in header if c not in known]
            if unknown:
                raise InvalidArgumentError(
                    "loop_csv",
                    f"{path}: unknown column(s) {', '.join(unknown)} in the header; "
                    f"expected x,y[,z][,{orientation_column}]",
                )
            pos_cols = [header.index(c) for c in ("x", "y", "z") if c in header]
            if orientation_column in header:
                orient = np.deg2rad(data[:, header.index(orientation_column)])
        else:
            if data.shape[1] not in (2, 3):
                raise InvalidArgumentError(
                    "loop_csv", f"{path}: expected columns x,y[,{orientation_column}], got {data.shape[1]} column(s)"
                )
            pos_cols = [0, 1]
            if data.shape[1] == 3:
                orient = np.deg2rad(data[:, 2])
        try:
            return cls(data[:, pos_cols], orient)
        except InvalidArgumentError as exc:
            raise InvalidArgumentError("loop_csv", f"{path}: {csv_message(exc)}") from None
