"""Spatial loops (x, y, z), optionally with an orientation (pose tasks) or a tool direction (tool-axis tasks)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik._validation import MAX_MAGNITUDE, as_float_array, positive_float
from repik.errors import InvalidArgumentError
from repik.loops.base import closed_knots, csv_message, read_csv_table
from repik.loops.directions import check_arcs, great_circle, unit_directions

if TYPE_CHECKING:
    from scipy.interpolate import CubicSpline
    from scipy.spatial.transform import Slerp

FloatArray = NDArray[np.float64]


# -- spatial loops (x, y, z), optionally with an orientation for pose tasks ------------------------------
def rpy_matrix(roll: float, pitch: float, yaw: float, *, degrees: bool = False) -> FloatArray:
    """Rotation matrix of URDF roll-pitch-yaw angles (fixed axes x, y, z): ``Rz(yaw) Ry(pitch) Rx(roll)``.

    Parameters
    ----------
    roll : float
        About x.
    pitch : float
        About y.
    yaw : float
        About z.
    degrees : bool
        The angles are in degrees (default radians).

    Returns
    -------
    ndarray
        The rotation matrix ``(3, 3)``.
    """
    from scipy.spatial.transform import Rotation  # lazy: scipy.spatial costs 0.6 s to import
    return Rotation.from_euler("xyz", [roll, pitch, yaw], degrees=degrees).as_matrix()


def _rotation_matrices(value: object, name: str) -> FloatArray:
    """A rotation (``scipy.spatial.transform.Rotation`` or a ``(3, 3)`` matrix) or several ``(K, 3, 3)``, checked
    to be proper rotations and returned as read-only matrices."""
    from scipy.spatial.transform import Rotation  # lazy: scipy.spatial costs 0.6 s to import
    if isinstance(value, Rotation):
        mats = value.as_matrix()
    else:
        mats = as_float_array(value, name, min_ndim=2)
        if mats.shape[-2:] != (3, 3) or mats.ndim > 3:
            raise InvalidArgumentError(name, f"expected a rotation matrix (3, 3) or (K, 3, 3), got shape {mats.shape}")
        err = np.abs(mats @ np.swapaxes(mats, -1, -2) - np.eye(3)).max()
        if err > 1e-6 or np.any(np.linalg.det(mats) <= 0):
            raise InvalidArgumentError(name, f"is not a rotation matrix (|R R^T - I| = {err:.2g} or det R <= 0)")
        mats = Rotation.from_matrix(mats).as_matrix()  # the nearest exact rotation
    mats = np.array(mats, dtype=np.float64)
    mats.setflags(write=False)
    return mats


def _flat_s(s: ArrayLike) -> tuple[FloatArray, tuple[int, ...]]:
    """``s`` reduced to ``[0, 1]`` (1 stays 1), flattened; and its shape."""
    s = np.asarray(s, dtype=np.float64)
    flat = np.mod(s.ravel(), 1.0)
    flat[s.ravel() == 1.0] = 1.0
    return flat, s.shape


@dataclass(frozen=True)
class Circle3D:
    """Circle in space: ``x(s) = c + R (cos(2 pi s) u + sin(2 pi s) (n x u))``, counter-clockwise about the unit
    ``normal`` n (right-hand rule); with ``normal = (0, 0, 1)`` it is the planar :class:`Circle` at height
    ``c_z``. ``u`` is the base frame's x axis projected onto the circle's plane (its y axis when the normal is
    along x), so ``x(0) = c + R u``.

    ``orientation`` (a ``scipy.spatial.transform.Rotation`` or a rotation matrix), when given, is held constant
    and appended row by row (9 numbers) for a pose task of :class:`~repik.urdf.UrdfArm`: ``dim`` is then 12.

    ``tool_direction`` (three numbers, normalised), when given, is held constant and appended for a tool-axis
    task (:class:`repik.tasks.ToolAxis`): ``dim`` is then 6. Without it a tool-axis task holds the tool axis of
    the entry configuration.

    Parameters
    ----------
    center : tuple of float
        Centre ``c``, base frame.
    normal : tuple of float
        The plane's normal ``n`` (normalised here).
    radius : float
        Radius ``R``, positive.
    orientation : Rotation or array_like, optional
        A constant tool orientation for a pose task.
    tool_direction : tuple of float, optional
        A constant tool direction for a tool-axis task.
    """

    center: tuple[float, float, float]
    normal: tuple[float, float, float]
    radius: float
    orientation: FloatArray | None = None
    tool_direction: tuple[float, float, float] | None = None
    _u: FloatArray = field(init=False, repr=False, compare=False)
    _v: FloatArray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        c = as_float_array(self.center, "center", last_dim=3, max_abs=MAX_MAGNITUDE)
        nv = as_float_array(self.normal, "normal", last_dim=3, max_abs=MAX_MAGNITUDE)
        if c.ndim != 1:
            raise InvalidArgumentError("center", f"expected (x, y, z), got shape {c.shape}")
        if nv.ndim != 1:
            raise InvalidArgumentError("normal", f"expected (nx, ny, nz), got shape {nv.shape}")
        norm = float(np.linalg.norm(nv))
        if norm < 1e-12:
            raise InvalidArgumentError("normal", f"must be a non-zero vector, got {nv.tolist()}")
        nv = nv / norm
        u = np.array([1.0, 0.0, 0.0]) - nv[0] * nv
        if np.linalg.norm(u) < 1e-6:
            u = np.array([0.0, 1.0, 0.0]) - nv[1] * nv
        u /= np.linalg.norm(u)
        u -= (u @ nv) * nv  # second Gram-Schmidt pass: exact orthogonality when the normal is nearly along x
        u /= np.linalg.norm(u)
        v = np.cross(nv, u)
        object.__setattr__(self, "center", (float(c[0]), float(c[1]), float(c[2])))
        object.__setattr__(self, "normal", (float(nv[0]), float(nv[1]), float(nv[2])))
        radius = positive_float(self.radius, "radius")
        if radius > MAX_MAGNITUDE:
            raise InvalidArgumentError("radius", f"must be at most {MAX_MAGNITUDE:g}, got {radius:g}")
        object.__setattr__(self, "radius", radius)
        if self.orientation is not None:
            o = _rotation_matrices(self.orientation, "orientation")
            if o.shape != (3, 3):
                raise InvalidArgumentError("orientation", f"expected one rotation (3, 3), got shape {o.shape}")
            object.__setattr__(self, "orientation", o)
        if self.tool_direction is not None:
            if self.orientation is not None:
                raise InvalidArgumentError("tool_direction", "give an orientation (pose) or a tool direction, not both")
            t, _ = unit_directions(self.tool_direction, "tool_direction")
            if t.shape != (3,):
                raise InvalidArgumentError("tool_direction", f"expected one direction (3,), got shape {t.shape}")
            object.__setattr__(self, "tool_direction", (float(t[0]), float(t[1]), float(t[2])))
        object.__setattr__(self, "_u", u)
        object.__setattr__(self, "_v", v)

    @property
    def dim(self) -> int:
        return 12 if self.orientation is not None else 6 if self.tool_direction is not None else 3

    @property
    def start_direction(self) -> FloatArray:
        """``u``: ``x(0) = center + radius * u``."""
        return self._u.copy()

    def __call__(self, s: ArrayLike) -> FloatArray:
        s = np.asarray(s, dtype=np.float64)
        ang = 2.0 * np.pi * s[..., None]
        x = np.asarray(self.center) + self.radius * (np.cos(ang) * self._u + np.sin(ang) * self._v)
        if self.tool_direction is not None:
            return np.concatenate([x, np.broadcast_to(self.tool_direction, s.shape + (3,))], axis=-1)
        if self.orientation is None:
            return x
        rot = np.broadcast_to(self.orientation.reshape(9), s.shape + (9,))
        return np.concatenate([x, rot], axis=-1)


@dataclass(frozen=True)
class Spline3D:
    """Closed curve through 3D ``waypoints`` ``(K, 3)``; the first waypoint is ``x(0)``, and the curve closes
    back to it. ``s`` is the normalised chord length of the closed polygon: waypoint ``k`` is reached at
    ``knots[k]``. ``interpolation="spline"``: periodic cubic spline (``scipy.interpolate.CubicSpline``,
    continuous to the second derivative across ``s = 0``); ``"linear"``: the closed polyline.

    ``orientations``: ``None``; one rotation (``scipy.spatial.transform.Rotation`` or a ``(3, 3)`` matrix), held
    constant; or ``K`` rotations (``(K, 3, 3)`` or a ``Rotation`` of length K), one per waypoint, interpolated
    along the loop by spherical linear interpolation (``Slerp``, the shorter arc between waypoints). With an
    orientation each sample appends the rotation matrix row by row (``dim`` 12), the pose representation of
    :class:`~repik.urdf.UrdfArm`.

    ``directions``: ``None``; one tool direction ``(3,)``, held; or one per waypoint ``(K, 3)``, interpolated along
    the shorter great circle between waypoints (a tool-axis task, :class:`repik.tasks.ToolAxis`: ``dim`` 6). Each
    is normalised; :attr:`normalised_directions` lists the waypoints (from 0) whose direction was not of unit
    length. Orientations and directions exclude each other.

    Parameters
    ----------
    waypoints : array_like
        ``(K, 3)``, at least 3 distinct points.
    orientations : Rotation or array_like, optional
        One rotation, or one per waypoint.
    directions : array_like, optional
        One tool direction ``(3,)``, or one per waypoint ``(K, 3)``.
    interpolation : {"spline", "linear"}
        Periodic cubic spline or closed polyline.
    """

    waypoints: FloatArray
    orientations: FloatArray | None = None
    interpolation: str = "spline"
    directions: FloatArray | None = None
    normalised_directions: tuple[int, ...] = field(init=False, default=(), repr=False, compare=False)
    _knots: FloatArray = field(init=False, repr=False, compare=False)
    _spline: CubicSpline | None = field(init=False, repr=False, compare=False)
    _slerp: Slerp | None = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        from scipy.spatial.transform import Rotation, Slerp  # lazy: scipy.spatial costs 0.6 s to import
        w = as_float_array(self.waypoints, "waypoints", min_ndim=2, max_abs=MAX_MAGNITUDE)
        if w.ndim != 2 or w.shape[1] != 3:
            raise InvalidArgumentError("waypoints", f"expected shape (K, 3), got {w.shape}")
        explicitly_closed = w.shape[0] > 1 and np.allclose(w[-1], w[0])
        if explicitly_closed:
            w = w[:-1]
        if w.shape[0] < 3:
            closed_note = " distinct ones (the last waypoint repeats the first)" if explicitly_closed else ""
            raise InvalidArgumentError(
                "waypoints", f"a closed loop needs at least 3 waypoints, got {w.shape[0]}{closed_note}"
            )
        if self.interpolation not in ("spline", "linear"):
            raise InvalidArgumentError("interpolation", f"expected 'spline' or 'linear', got {self.interpolation!r}")
        closed = np.vstack([w, w[:1]])
        knots = closed_knots(w)
        slerp = None
        orient = None
        if self.orientations is not None:
            orient = _rotation_matrices(self.orientations, "orientations")
            if orient.ndim == 3:
                if orient.shape[0] == len(w) + 1 and explicitly_closed:
                    orient = orient[:-1]
                if orient.shape[0] == 1:
                    orient = orient[0]
                elif orient.shape[0] != len(w):
                    raise InvalidArgumentError(
                        "orientations", f"expected one rotation or one per waypoint ({len(w)}), got {orient.shape[0]}"
                    )
            if orient.ndim == 3:
                keys = Rotation.from_matrix(np.concatenate([orient, orient[:1]]))
                slerp = Slerp(knots, keys)
        self._set_directions(len(w), explicitly_closed)
        closed.setflags(write=False)
        knots.setflags(write=False)
        object.__setattr__(self, "waypoints", closed)
        object.__setattr__(self, "orientations", orient)
        object.__setattr__(self, "_knots", knots)
        from scipy.interpolate import CubicSpline  # lazy: scipy.interpolate costs 0.4 s to import

        spline = CubicSpline(knots, closed, bc_type="periodic", axis=0) if self.interpolation == "spline" else None
        object.__setattr__(self, "_spline", spline)
        object.__setattr__(self, "_slerp", slerp)

    def _set_directions(self, k: int, explicitly_closed: bool) -> None:
        changed: tuple[int, ...] = ()
        if self.directions is not None:
            if self.orientations is not None:
                raise InvalidArgumentError("directions", "give orientations (pose) or tool directions, not both")
            t, changed = unit_directions(self.directions, "directions")
            if t.ndim == 2:
                if t.shape[0] == k + 1 and explicitly_closed:
                    t = t[:-1]
                if t.shape[0] == 1:
                    t = t[0]
                elif t.shape[0] != k:
                    raise InvalidArgumentError(
                        "directions", f"expected one direction or one per waypoint ({k}), got {t.shape[0]}"
                    )
                else:
                    check_arcs(t, "directions")
            object.__setattr__(self, "directions", t)
        object.__setattr__(self, "normalised_directions", changed)

    @property
    def dim(self) -> int:
        return 12 if self.orientations is not None else 6 if self.directions is not None else 3

    @property
    def knots(self) -> FloatArray:
        """``s`` of each waypoint ``(K + 1,)``, from 0 to 1 (the last is the first waypoint again)."""
        return self._knots

    def __call__(self, s: ArrayLike) -> FloatArray:
        flat, shape = _flat_s(s)
        if self._spline is not None:
            x = self._spline(flat)
        else:
            x = np.stack([np.interp(flat, self._knots, self.waypoints[:, k]) for k in range(3)], axis=-1)
        if self.orientations is not None:
            if self._slerp is not None:
                rot = self._slerp(flat).as_matrix().reshape(-1, 9)
            else:
                rot = np.broadcast_to(self.orientations.reshape(9), (flat.size, 9))
            x = np.concatenate([x, rot], axis=-1)
        elif self.directions is not None:
            if self.directions.ndim == 2:
                t = great_circle(self.directions, self._knots, flat)
            else:
                t = np.broadcast_to(self.directions, (flat.size, 3))
            x = np.concatenate([x, t], axis=-1)
        return x.reshape(shape + (x.shape[-1],))

    @classmethod
    def from_csv(cls, path: str | Path, *, interpolation: str = "spline", directions: bool = False) -> Spline3D:
        """Waypoints from CSV: columns ``x,y,z``, then optionally ``roll_deg,pitch_deg,yaw_deg`` (URDF roll-pitch-yaw
        in degrees, one orientation per waypoint) or ``ax,ay,az`` (a tool direction per waypoint, normalised). A
        header row naming them is optional; without one the columns are read in this order, 3 or 6 of them, the
        last three taken as directions when ``directions`` is true (a tool-axis task) and as roll-pitch-yaw
        otherwise. The first row is ``x(0)``."""
        from scipy.spatial.transform import Rotation  # lazy: scipy.spatial costs 0.6 s to import
        path = Path(path)
        header, data = read_csv_table(path)
        rpy_names = ("roll_deg", "pitch_deg", "yaw_deg")
        dir_names = ("ax", "ay", "az")
        if header is not None:
            pos, rpy, dirs = _csv_columns(path, header, data, rpy_names, dir_names)
        else:
            if data.shape[1] not in (3, 6):
                raise InvalidArgumentError(
                    "loop_csv",
                    f"{path}: expected columns x,y,z[,roll_deg,pitch_deg,yaw_deg] or x,y,z,ax,ay,az, "
                    f"got {data.shape[1]}",
                )
            pos = data[:, :3]
            extra = data[:, 3:] if data.shape[1] == 6 else None
            rpy, dirs = (None, extra) if directions else (extra, None)
        orient = None if rpy is None else Rotation.from_euler("xyz", rpy, degrees=True).as_matrix()
        try:
            return cls(pos, orient, interpolation=interpolation, directions=dirs)
        except InvalidArgumentError as exc:
            if exc.argument == "interpolation":
                raise
            raise InvalidArgumentError("loop_csv", f"{path}: {csv_message(exc)}") from None


def _csv_columns(
    path: Path, header: list[str], data: FloatArray, rpy_names: tuple[str, ...], dir_names: tuple[str, ...]
) -> tuple[FloatArray, FloatArray | None, FloatArray | None]:
    """Positions, roll-pitch-yaw and directions of a CSV with a header (errors name ``loop_csv``)."""
    missing = [c for c in ("x", "y", "z") if c not in header]
    if missing:
        raise InvalidArgumentError(
            "loop_csv", f"{path}: the header {','.join(header)} lacks column(s) {', '.join(missing)}"
        )
    unknown = [c for c in header if c not in ("x", "y", "z", *rpy_names, *dir_names)]
    if unknown:
        raise InvalidArgumentError(
            "loop_csv",
            f"{path}: unknown column(s) {', '.join(unknown)} in the header; "
            "expected x,y,z[,roll_deg,pitch_deg,yaw_deg] or x,y,z,ax,ay,az",
        )
    groups = []
    for names, what in ((rpy_names, "orientation"), (dir_names, "a tool direction")):
        found = [c for c in names if c in header]
        if found and len(found) != 3:
            lacking = [c for c in names if c not in header]
            raise InvalidArgumentError(
                "loop_csv", f"{path}: {what} needs all of {','.join(names)} (lacks {', '.join(lacking)})"
            )
        groups.append(data[:, [header.index(c) for c in names]] if found else None)
    if groups[0] is not None and groups[1] is not None:
        raise InvalidArgumentError("loop_csv", f"{path}: give roll_deg,pitch_deg,yaw_deg or ax,ay,az, not both")
    pos = data[:, [header.index(c) for c in ("x", "y", "z")]]
    return pos, groups[0], groups[1]
