"""Tasks on the tip frame's position and orientation: :class:`Position`, :class:`Pose`, :class:`PlanarPose`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik.errors import InvalidArgumentError
from repik.tasks.base import (
    PARALLEL_TOL,
    POSITION_NAMES,
    ROT_ANGLE,
    ROT_FULL,
    ROTATION_FLAT_NAMES,
    ROTATION_NAMES,
    ChainGeometry,
    Task,
    axes_text,
    parse_axes,
    position_axes_of,
    spec,
)

FloatArray = NDArray[np.float64]


# -- position --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _PositionPart(Task):
    """A task whose position part is a subset ``axes`` of ``"xyz"`` (kept as its canonical text)."""

    axes_: str = "xyz"

    def __init__(self, axes: str = "xyz") -> None:
        pos = position_axes_of(axes)
        object.__setattr__(self, "axes_", axes_text(pos, ()))

    @property
    def position_axes(self) -> tuple[int, ...]:
        return parse_axes(self.axes_)[0]


@dataclass(frozen=True, init=False)
class Position(_PositionPart):
    """The tip's position coordinates ``axes`` (any subset of ``"xyz"``, e.g. ``"xy"`` for a planar arm).

    Parameters
    ----------
    axes : str
        The coordinates kept.
    """

    name: ClassVar[str] = "position"
    needs_rotation: ClassVar[bool] = False

    def __init__(self, axes: str = "xyz") -> None:  # the position part's (checked axes), named for the reference
        super().__init__(axes)

    @property
    def m(self) -> int:
        return len(self.position_axes)

    @property
    def coordinates(self) -> tuple[str, ...]:
        return tuple(POSITION_NAMES[i] for i in self.position_axes)

    @property
    def error_coordinates(self) -> tuple[str, ...]:
        return self.coordinates

    def describe(self) -> str:
        return f"position {', '.join(self.coordinates)} (m = {self.m})"

    def values(self, p: FloatArray, R: FloatArray | None, q: FloatArray) -> FloatArray:
        return p[..., list(self.position_axes)]

    def __repr__(self) -> str:
        return f"Position({self.axes_!r})"


# -- full pose -------------------------------------------------------------------------------------------
@dataclass(frozen=True, init=False)
class Pose(_PositionPart):
    """Position (``axes``, default all three) and the full orientation of the tip; a sample holds the position
    then the rotation matrix row by row (``d = m + 6``).

    Parameters
    ----------
    axes : str
        The position coordinates kept.
    """

    name: ClassVar[str] = "pose"

    @property
    def rotation_axes(self) -> tuple[int, ...]:
        return (0, 1, 2)

    def __init__(self, axes: str = "xyz") -> None:  # the position part's (checked axes), named for the reference
        super().__init__(axes)

    @property
    def axes(self) -> str:
        return axes_text(self.position_axes, (0, 1, 2))

    @property
    def m(self) -> int:
        return len(self.position_axes) + 3

    @property
    def coordinates(self) -> tuple[str, ...]:
        return tuple(POSITION_NAMES[i] for i in self.position_axes) + ROTATION_FLAT_NAMES

    @property
    def error_coordinates(self) -> tuple[str, ...]:
        return tuple(POSITION_NAMES[i] for i in self.position_axes) + ROTATION_NAMES

    def describe(self) -> str:
        pos = ", ".join(POSITION_NAMES[i] for i in self.position_axes)
        return f"pose: position {pos} and orientation (m = {self.m})"

    def values(self, p: FloatArray, R: FloatArray | None, q: FloatArray) -> FloatArray:
        assert R is not None
        return np.concatenate([p[..., list(self.position_axes)], R.reshape(R.shape[:-2] + (9,))], axis=-1)

    def _rotation_residual(self, xt: FloatArray, xc: FloatArray) -> FloatArray:
        from scipy.spatial.transform import Rotation  # lazy: scipy.spatial costs 0.6 s to import
        Rt = xt.reshape(xt.shape[:-1] + (3, 3))
        Rc = xc.reshape(xc.shape[:-1] + (3, 3))
        M = Rt @ np.swapaxes(Rc, -1, -2)
        return Rotation.from_matrix(M.reshape(-1, 3, 3)).as_rotvec().reshape(M.shape[:-2] + (3,))

    def kernel_spec(self, n: int) -> tuple[Any, ...]:
        rows = tuple(self.position_axes) + (3, 4, 5)
        return spec(self.position_axes, ROT_FULL, 0.0, np.zeros(n), rows, np.zeros(3))

    def sample_errors(self, x_target: ArrayLike, x: ArrayLike) -> dict[str, FloatArray]:
        out = super().sample_errors(x_target, x)
        k = len(self.position_axes)
        rv = self._rotation_residual(np.asarray(x_target, float)[..., k:], np.asarray(x, float)[..., k:])
        out["orientation_error_deg"] = np.rad2deg(np.linalg.norm(rv, axis=-1))
        return out

    def __repr__(self) -> str:
        return "Pose()" if self.axes_ == "xyz" else f"Pose({self.axes_!r})"


# -- planar pose -----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PlanarPose(Task):
    """Position in a plane (``axes``, default ``"xy"``) and the absolute angle of the tip about ``about`` (default
    the plane's normal): the pose task of a planar pendulum (eq. 40, ``q_1 + ... + q_n``). Every revolute joint
    of the robot must turn about ``about``; the angle is ``angle0 + sum_i s_i q_i`` (unwrapped, ``s_i = +-1``
    by the sense of joint i's axis), compared wrapped to ``[-pi, pi)``.

    Parameters
    ----------
    axes : str
        The two position coordinates.
    about : str, optional
        The rotation axis, ``"x"``, ``"y"`` or ``"z"`` (default: the plane's normal).
    angle0 : float
        The angle at ``q = 0``, radians.
    signs : tuple of float, optional
        The sense ``+-1`` of each joint's axis (set when the task is bound to a robot).
    """

    axes_: str = "xy"
    about: int = 2
    angle0: float = 0.0
    signs: tuple[float, ...] | None = None
    name: ClassVar[str] = "planar-pose"
    needs_rotation: ClassVar[bool] = False

    def __init__(self, axes: str = "xy", about: str | None = None, *, angle0: float = 0.0,
                 signs: tuple[float, ...] | None = None) -> None:  # fmt: skip
        pos = position_axes_of(axes)
        if about is None:
            if len(pos) != 2:
                raise InvalidArgumentError("task", f"a planar pose on {axes!r} needs about='rx', 'ry' or 'rz'")
            k = 3 - sum(pos)
        else:
            p2, rot = parse_axes(about if str(about).startswith("r") else f"r{about}")
            if p2 or len(rot) != 1:
                raise InvalidArgumentError("task", f"about: expected one of rx, ry, rz, got {about!r}")
            k = rot[0]
        object.__setattr__(self, "axes_", axes_text(pos, ()))
        object.__setattr__(self, "about", k)
        object.__setattr__(self, "angle0", float(angle0))
        object.__setattr__(self, "signs", None if signs is None else tuple(float(s) for s in signs))

    @property
    def position_axes(self) -> tuple[int, ...]:
        return parse_axes(self.axes_)[0]

    @property
    def rotation_axes(self) -> tuple[int, ...]:
        return (self.about,)

    @property
    def axes(self) -> str:
        return axes_text(self.position_axes, (self.about,))

    @property
    def m(self) -> int:
        return len(self.position_axes) + 1

    @property
    def coordinates(self) -> tuple[str, ...]:
        return tuple(POSITION_NAMES[i] for i in self.position_axes) + (ROTATION_NAMES[self.about],)

    @property
    def error_coordinates(self) -> tuple[str, ...]:
        return self.coordinates

    def describe(self) -> str:
        pos = ", ".join(POSITION_NAMES[i] for i in self.position_axes)
        return f"planar pose: position {pos} and the angle about {POSITION_NAMES[self.about]} (m = {self.m})"

    def bind(self, geometry: ChainGeometry) -> PlanarPose:
        k = self.about
        zs = geometry.axes
        rev = geometry.revolute
        bad = np.flatnonzero(rev & (np.abs(zs[:, k]) < 1.0 - PARALLEL_TOL))
        if bad.size:
            i = int(bad[0])
            raise InvalidArgumentError(
                "axes",
                f"{ROTATION_NAMES[k]} alone needs every revolute joint to turn about {POSITION_NAMES[k]}, but "
                f"{geometry.joint_names[i]!r} turns about {np.array2string(zs[i], precision=3)} at q = 0: use rxryrz",
            )
        R0 = geometry.tip_rotation
        c, b = (k + 1) % 3, (k + 2) % 3
        if np.hypot(R0[c, c], R0[b, c]) < 1e-6:
            raise InvalidArgumentError(
                "axes", f"the tip frame's {POSITION_NAMES[c]} axis is parallel to {POSITION_NAMES[k]}: no angle"
            )
        angle0 = float(np.arctan2(R0[b, c], R0[c, c]))
        signs = tuple(float(s) for s in np.where(rev, np.sign(zs[:, k]), 0.0))
        return PlanarPose(self.axes_, ROTATION_NAMES[k], angle0=angle0, signs=signs)

    def _signs(self, n: int) -> FloatArray:
        if self.signs is None:
            raise InvalidArgumentError("task", "a planar pose must be bound to its robot first (Task.bind)")
        if len(self.signs) != n:
            raise InvalidArgumentError("task", f"bound to a robot of {len(self.signs)} joints, not {n}")
        return np.asarray(self.signs, dtype=np.float64)

    def values(self, p: FloatArray, R: FloatArray | None, q: FloatArray) -> FloatArray:
        angle = self.angle0 + q @ self._signs(q.shape[-1])
        return np.concatenate([p[..., list(self.position_axes)], angle[..., None]], axis=-1)

    def _rotation_residual(self, xt: FloatArray, xc: FloatArray) -> FloatArray:
        return (xt - xc + np.pi) % (2.0 * np.pi) - np.pi

    def kernel_spec(self, n: int) -> tuple[Any, ...]:
        rows = tuple(self.position_axes) + (3 + self.about,)
        return spec(self.position_axes, ROT_ANGLE, self.angle0, self._signs(n), rows, np.zeros(3))

    def sample_errors(self, x_target: ArrayLike, x: ArrayLike) -> dict[str, FloatArray]:
        out = super().sample_errors(x_target, x)
        k = len(self.position_axes)
        d = self._rotation_residual(np.asarray(x_target, float)[..., k], np.asarray(x, float)[..., k])
        out["orientation_error_deg"] = np.rad2deg(np.abs(d))
        return out

    def __repr__(self) -> str:
        return f"PlanarPose({self.axes_!r}, about={ROTATION_NAMES[self.about]!r})"
