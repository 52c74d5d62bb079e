"""Obstacles to draw, from generic shape descriptions: spheres, boxes, capsules and cylinders.

An obstacle is a mapping or an object with attributes (a dataclass of a constraints package, say):

* ``sphere``: ``center`` (2 or 3 numbers), ``radius``;
* ``box``: ``center``, ``size`` (full edge lengths) or ``half_extents``, optional ``rotation`` ``(3, 3)``;
* ``capsule`` / ``cylinder``: end points ``a`` and ``b`` (or ``p0``/``p1``, ``start``/``end``), ``radius``.

The kind is read from a ``kind``, ``type`` or ``shape`` entry, else from the class name (``SphereObstacle``
is a sphere). A planar obstacle (2 coordinates) lies in the plane z = 0. Positions are in the robot's base
frame, metres (or the planar arm's length unit).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from repik.errors import InvalidArgumentError
from repik.viewer.bodies import Part

__all__ = ["obstacle_parts"]

FloatArray = NDArray[np.float64]

OBSTACLE_COLOR = (0.90, 0.45, 0.10)
_KINDS = ("sphere", "box", "capsule", "cylinder")


def _get(ob: Any, *names: str) -> Any:
    for name in names:
        if isinstance(ob, Mapping):
            if name in ob:
                return ob[name]
        elif hasattr(ob, name):
            return getattr(ob, name)
    return None


def _kind(ob: Any, where: str) -> str:
    text = _get(ob, "kind", "type", "shape")
    if not isinstance(text, str):
        text = type(ob).__name__
    low = text.lower()
    for k in _KINDS:
        if k in low:
            return k
    raise InvalidArgumentError("obstacles", f"{where}: unknown shape {text!r}; expected one of {', '.join(_KINDS)}")


def _point(value: Any, where: str, name: str) -> FloatArray:
    try:
        p = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidArgumentError("obstacles", f"{where}: {name} is not a point ({value!r})") from None
    if p.size not in (2, 3) or not np.all(np.isfinite(p)):
        raise InvalidArgumentError("obstacles", f"{where}: {name} needs 2 or 3 finite numbers, got {value!r}")
    return np.append(p, 0.0) if p.size == 2 else p


def _positive(value: Any, where: str, name: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InvalidArgumentError("obstacles", f"{where}: {name} must be a number, got {value!r}") from None
    if not np.isfinite(v) or v <= 0:
        raise InvalidArgumentError("obstacles", f"{where}: {name} must be positive, got {value!r}")
    return v


def obstacle_parts(obstacles: Sequence[Any] | None, *, opacity: float = 0.55) -> list[Part]:
    """Each obstacle as one or a few :class:`~repik.viewer.bodies.Part` placed in the base frame (a capsule is
    a cylinder and two spheres); errors name ``obstacles`` and the obstacle's index."""
    if obstacles is None:
        return []
    if isinstance(obstacles, (str, bytes, Mapping)) or not isinstance(obstacles, Sequence):
        obstacles = [obstacles]
    parts: list[Part] = []
    for i, ob in enumerate(obstacles):
        where = f"obstacle {i}"
        if _get(ob, "kind") == "halfspace":  # unbounded (the floor): the scene's ground shows it
            continue
        kind = _kind(ob, where)
        color = tuple(_get(ob, "color") or OBSTACLE_COLOR)
        if kind == "sphere":
            c = _point(_get(ob, "center", "position"), where, "center")
            r = _positive(_get(ob, "radius"), where, "radius")
            parts.append(Part("sphere", color, local=_place(c), radius=r, opacity=opacity))  # type: ignore[arg-type]
        elif kind == "box":
            c = _point(_get(ob, "center", "position"), where, "center")
            size = _get(ob, "size", "lengths")
            if size is None and _get(ob, "half_extents", "halfSide") is not None:
                size = 2.0 * np.asarray(_get(ob, "half_extents", "halfSide"), dtype=np.float64)
            sz = np.asarray(size if size is not None else (), dtype=np.float64).reshape(-1)
            if sz.size == 2:
                sz = np.append(sz, min(sz))
            if sz.size != 3 or np.any(~np.isfinite(sz)) or np.any(sz <= 0):
                raise InvalidArgumentError("obstacles", f"{where}: a box needs a positive size (2 or 3 numbers)")
            rot = _get(ob, "rotation")
            R = np.eye(3) if rot is None else np.asarray(rot, dtype=np.float64).reshape(3, 3)
            parts.append(Part("box", color, local=_place(c, R), size=tuple(sz.tolist()), opacity=opacity))  # type: ignore[arg-type]
        else:
            a = _point(_get(ob, "a", "p0", "start"), where, "a")
            b = _point(_get(ob, "b", "p1", "end"), where, "b")
            r = _positive(_get(ob, "radius"), where, "radius")
            length = float(np.linalg.norm(b - a))
            parts.append(
                Part(
                    "cylinder",
                    color,
                    local=_place(0.5 * (a + b), _y_to(b - a)),
                    radius=r,
                    length=length,
                    opacity=opacity,
                )  # type: ignore[arg-type]
            )
            if kind == "capsule":
                for p in (a, b):
                    parts.append(Part("sphere", color, local=_place(p), radius=r, opacity=opacity))  # type: ignore[arg-type]
    return parts


def _place(p: FloatArray, R: FloatArray | None = None) -> FloatArray:
    T = np.eye(4)
    T[:3, 3] = p
    if R is not None:
        T[:3, :3] = R
    return T


def _y_to(d: FloatArray) -> FloatArray:
    """A rotation taking the y axis to the direction of ``d``."""
    n = float(np.linalg.norm(d))
    y = d / n if n > 0 else np.array([0.0, 1.0, 0.0])
    helper = np.array([0.0, 0.0, 1.0]) if abs(y[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    x = np.cross(y, helper)
    x /= np.linalg.norm(x)
    return np.stack([x, y, np.cross(x, y)], axis=-1)
