"""The tool-axis task: position and the direction of one tool axis, the spin about it free (m = 5)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik.errors import InvalidArgumentError
from repik.tasks.base import DIRECTION_NAMES, POSITION_NAMES, ROT_AXIS, Task, spec

FloatArray = NDArray[np.float64]


# -- tool axis -------------------------------------------------------------------------------------------
_AXIS_WORDS = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}


def unit_direction(value: Any, argument: str) -> FloatArray:
    """A direction ``(3,)`` from ``"x"``, ``"-z"``... or three numbers, normalised.

    Parameters
    ----------
    value : str or array_like
        The direction.
    argument : str
        The argument errors name.

    Returns
    -------
    ndarray
        The unit direction ``(3,)``.

    Raises
    ------
    InvalidArgumentError
        Naming ``argument`` for zero, NaN or infinite components, or an unknown word.
    """
    if isinstance(value, str):
        word = value.strip().lower()
        sign = -1.0 if word.startswith("-") else 1.0
        word = word.lstrip("+-")
        if word in _AXIS_WORDS:
            return sign * np.array(_AXIS_WORDS[word])
        raise InvalidArgumentError(argument, f"expected x, y, z (optionally signed) or three numbers, got {value!r}")
    try:
        v = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidArgumentError(argument, f"expected three numbers, got {value!r}") from None
    if v.shape != (3,):
        raise InvalidArgumentError(argument, f"expected three numbers, got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise InvalidArgumentError(argument, f"must be finite, got {v.tolist()}")
    norm = float(np.linalg.norm(v))
    if norm < 1e-12:
        raise InvalidArgumentError(argument, f"must not be zero, got {v.tolist()}")
    return v / norm


def cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """``a x b`` over the last axis of ``(..., 3)`` arrays (broadcast), written out: ``np.cross`` spends most of
    its time moving axes on the small stacks a continuation or a Newton step passes."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def tangent_basis(z: FloatArray) -> tuple[FloatArray, FloatArray]:
    """An orthonormal basis ``(b1, b2)`` of the plane normal to unit vectors ``z`` ``(..., 3)``: ``b1`` from the
    coordinate axis least aligned with ``z`` (the first of equals), ``b2 = z x b1``. The compiled kernels make
    the same choice."""
    k = np.argmin(np.abs(z), axis=-1)
    e = np.zeros_like(z)
    np.put_along_axis(e, k[..., None], 1.0, axis=-1)
    zk = np.take_along_axis(z, k[..., None], axis=-1)
    b1 = e - zk * z
    b1 = b1 / np.linalg.norm(b1, axis=-1, keepdims=True)
    return b1, cross(z, b1)


def axis_residual(t: FloatArray, z: FloatArray) -> FloatArray:
    """The two-row residual of target directions ``t`` seen from tool axes ``z`` (both unit, ``(..., 3)``): see
    the module docstring."""
    b1, b2 = tangent_basis(z)
    e = np.stack([np.sum(b1 * t, axis=-1), np.sum(b2 * t, axis=-1)], axis=-1)
    s = np.linalg.norm(e, axis=-1)
    back = np.sum(z * t, axis=-1) < 0.0
    scale = np.where(back, (2.0 - s) / np.maximum(s, 1e-300), 1.0)
    e = e * scale[..., None]
    antipode = back & (s == 0.0)
    if np.any(antipode):
        e[antipode] = (2.0, 0.0)
    return e


def axis_angle_deg(t: ArrayLike, z: ArrayLike) -> FloatArray:
    """Angle in degrees between directions ``t`` and ``z`` ``(..., 3)`` (``atan2`` of the cross and the dot
    product: accurate near 0).

    Parameters
    ----------
    t : array_like
        Directions ``(..., 3)``.
    z : array_like
        Directions ``(..., 3)``.

    Returns
    -------
    ndarray
        Angles ``(...)`` degrees.
    """
    t = np.asarray(t, dtype=np.float64)
    z = np.asarray(z, dtype=np.float64)
    return np.rad2deg(np.arctan2(np.linalg.norm(cross(t, z), axis=-1), np.sum(t * z, axis=-1)))


@dataclass(frozen=True)
class ToolAxis(Task):
    """Position of the tool centre point and the direction of the tool frame's ``axis`` (``"z"``, ``"x"``,
    ``"y"``, signed, or a vector in the tool frame): a rotationally symmetric tool whose spin is free, m = 5.
    A sample holds ``x, y, z`` then the unit direction ``ax, ay, az`` (base frame).

    Parameters
    ----------
    axis : str or array_like
        The tool axis in the tool frame: ``"z"``, ``"-x"``, ... or three numbers (normalised).

    Examples
    --------
    >>> from repik.tasks import ToolAxis
    >>> ToolAxis("-x").axis == (-1.0, 0.0, 0.0)
    True
    """

    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    name: ClassVar[str] = "tool-axis"

    def __init__(self, axis: Any = "z") -> None:
        a = unit_direction(axis, "tool_axis")
        object.__setattr__(self, "axis", (float(a[0]), float(a[1]), float(a[2])))

    @property
    def position_axes(self) -> tuple[int, ...]:
        return (0, 1, 2)

    @property
    def axes(self) -> str:
        return f"xyz,axis({self.axis_text})"

    @property
    def axis_text(self) -> str:
        for word, v in _AXIS_WORDS.items():
            if np.allclose(self.axis, v, atol=0.0):
                return word
            if np.allclose(self.axis, -np.array(v), atol=0.0):
                return f"-{word}"
        return ",".join(f"{c:.6g}" for c in self.axis)

    @property
    def m(self) -> int:
        return 5

    @property
    def coordinates(self) -> tuple[str, ...]:
        return POSITION_NAMES + DIRECTION_NAMES

    @property
    def error_coordinates(self) -> tuple[str, ...]:
        return (*POSITION_NAMES, "axis_1", "axis_2")

    def describe(self) -> str:
        return f"tool axis: position x, y, z and the direction of the tool's {self.axis_text} axis, spin free (m = 5)"

    def to_dict(self) -> dict[str, Any]:
        return {**super().to_dict(), "tool_axis": list(self.axis)}

    def values(self, p: FloatArray, R: FloatArray | None, q: FloatArray) -> FloatArray:
        assert R is not None
        return np.concatenate([p, R @ np.asarray(self.axis)], axis=-1)

    def direction(self, R: FloatArray) -> FloatArray:
        """The tool axis ``(..., 3)`` in the base frame at tip rotations ``R`` ``(..., 3, 3)``."""
        return R @ np.asarray(self.axis)

    def _rotation_residual(self, xt: FloatArray, xc: FloatArray) -> FloatArray:
        return axis_residual(xt, xc)

    @property
    def selected_rows(self) -> tuple[int, ...] | None:
        return None

    def rows(self, J6: FloatArray, R: FloatArray | None) -> FloatArray:
        assert R is not None
        z = self.direction(R)
        omega = np.swapaxes(J6[..., 3:, :], -1, -2)  # (..., n, 3)
        zdot = cross(omega, z[..., None, :])  # the axis' velocity per joint, omega_i x z
        b1, b2 = tangent_basis(z)
        dir_rows = np.stack([np.einsum("...nk,...k->...n", zdot, b1), np.einsum("...nk,...k->...n", zdot, b2)], -2)
        return np.concatenate([J6[..., :3, :], dir_rows], axis=-2)

    def kernel_spec(self, n: int) -> tuple[Any, ...]:
        return spec((0, 1, 2), ROT_AXIS, 0.0, np.zeros(n), (0, 1, 2, 3, 4), self.axis)

    def sample_errors(self, x_target: ArrayLike, x: ArrayLike) -> dict[str, FloatArray]:
        out = super().sample_errors(x_target, x)
        xt, xc = np.asarray(x_target, float), np.asarray(x, float)
        out["tool_axis_error_deg"] = axis_angle_deg(xt[..., 3:6], xc[..., 3:6])
        return out

    def __repr__(self) -> str:
        text = self.axis_text
        return f"ToolAxis({text!r})" if "," not in text else f"ToolAxis({self.axis})"
