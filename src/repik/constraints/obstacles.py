"""Obstacles in the robot's base frame (metres): spheres, boxes, capsules and half-spaces (a floor, a wall) for
spatial arms, circles for planar ones; from Python or from a TOML file::

    [[sphere]]
    center = [0.5, 0.0, 0.3]
    radius = 0.05
    [[box]]
    center = [0.5, 0.0, -0.01]
    size = [1.0, 1.0, 0.02]      # full extents; optional rpy_deg = [r, p, y]
    [[capsule]]
    a = [0.3, 0.3, 0.0]
    b = [0.3, 0.3, 0.6]
    radius = 0.04
    [[halfspace]]                # the solid below the plane normal . x = offset (normal: unit, outward)
    normal = [0.0, 0.0, 1.0]
    offset = -0.02
    [[circle]]                   # planar arms
    center = [1.0, 0.5]
    radius = 0.2

Each entry may carry a ``name`` (default ``sphere 1``, ``box 1``...). Unknown keys are an error naming them.

A half-space is unbounded: the bodies fixed to the robot's base (its base link, standing on its mounting
surface, and the links rigidly joined to it) ignore it; the bodies the chain moves must keep out of it.
:meth:`HalfSpace.floor` is the mounting surface, the plane ``z = Z`` of the base frame.
"""

from __future__ import annotations

import os
import tomllib
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from repik._validation import read_input_text
from repik.errors import InvalidArgumentError

__all__ = ["Box", "Capsule", "Circle", "HalfSpace", "Obstacle", "Sphere", "load_obstacles", "parse_obstacles"]

FloatArray = NDArray[np.float64]

#: most obstacles one file or list may give (every link is checked against each, at every sample)
MAX_OBSTACLES = 10_000
#: largest obstacle file read (bytes)
MAX_OBSTACLE_BYTES = 16 * 2**20


def _vec(v: Any, size: int, what: str, argument: str) -> tuple[float, ...]:
    try:
        a = np.asarray(v, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidArgumentError(argument, f"{what}: expected {size} numbers, got {v!r}") from None
    if a.shape != (size,) or not np.all(np.isfinite(a)):
        raise InvalidArgumentError(argument, f"{what}: expected {size} finite numbers, got {v!r}")
    return tuple(float(x) for x in a)


def _positive(v: Any, what: str, argument: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)):
        raise InvalidArgumentError(argument, f"{what}: expected a number, got {v!r}")
    if not np.isfinite(v) or v <= 0:
        raise InvalidArgumentError(argument, f"{what}: must be positive, got {v!r}")
    return float(v)


@dataclass(frozen=True)
class Sphere:
    """A ball of ``radius`` about ``center`` (base frame, metres).

    Parameters
    ----------
    center : tuple of float
        Centre ``(x, y, z)``.
    radius : float
        Radius, positive.
    name : str
        Its name in reports and statuses.

    Examples
    --------
    >>> from repik.constraints import Sphere
    >>> Sphere((0.4, 0.0, 0.3), 0.05, name="ball").radius
    0.05
    """

    center: tuple[float, float, float]
    radius: float
    name: str = "sphere"
    kind: str = field(default="sphere", init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _vec(self.center, 3, f"{self.name}: center", "obstacles"))
        object.__setattr__(self, "radius", _positive(self.radius, f"{self.name}: radius", "obstacles"))


@dataclass(frozen=True)
class Box:
    """A box of full extents ``size`` about ``center``, turned by ``rpy_deg``.

    Parameters
    ----------
    center : tuple of float
        Centre ``(x, y, z)``, base frame, metres.
    size : tuple of float
        Full extents along the box's own axes, metres, positive.
    rpy_deg : tuple of float
        Roll, pitch, yaw in degrees about the base frame's fixed x, y, z axes, as in a URDF ``origin``.
    name : str
        Its name in reports and statuses.
    """

    center: tuple[float, float, float]
    size: tuple[float, float, float]
    rpy_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    name: str = "box"
    kind: str = field(default="box", init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _vec(self.center, 3, f"{self.name}: center", "obstacles"))
        size = _vec(self.size, 3, f"{self.name}: size", "obstacles")
        for v in size:
            _positive(v, f"{self.name}: size", "obstacles")
        object.__setattr__(self, "size", size)
        object.__setattr__(self, "rpy_deg", _vec(self.rpy_deg, 3, f"{self.name}: rpy_deg", "obstacles"))

    @property
    def rotation(self) -> FloatArray:
        from scipy.spatial.transform import Rotation  # lazy: scipy.spatial costs 0.6 s to import
        return Rotation.from_euler("xyz", self.rpy_deg, degrees=True).as_matrix()


@dataclass(frozen=True)
class Capsule:
    """The points within ``radius`` of the segment ``a``-``b`` (base frame, metres).

    Parameters
    ----------
    a : tuple of float
        One end of the axis ``(x, y, z)``.
    b : tuple of float
        The other end.
    radius : float
        Radius, positive.
    name : str
        Its name in reports and statuses.
    """

    a: tuple[float, float, float]
    b: tuple[float, float, float]
    radius: float
    name: str = "capsule"
    kind: str = field(default="capsule", init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "a", _vec(self.a, 3, f"{self.name}: a", "obstacles"))
        object.__setattr__(self, "b", _vec(self.b, 3, f"{self.name}: b", "obstacles"))
        object.__setattr__(self, "radius", _positive(self.radius, f"{self.name}: radius", "obstacles"))

    @property
    def length(self) -> float:
        return float(np.linalg.norm(np.subtract(self.b, self.a)))

    @property
    def rotation(self) -> FloatArray:
        """A rotation whose z axis runs from ``a`` to ``b`` (identity for a zero-length capsule)."""
        from scipy.spatial.transform import Rotation  # lazy: scipy.spatial costs 0.6 s to import
        d = np.subtract(self.b, self.a)
        norm = np.linalg.norm(d)
        if norm == 0:
            return np.eye(3)
        z = d / norm
        rot = Rotation.align_vectors([z], [[0.0, 0.0, 1.0]])[0]
        return rot.as_matrix()


@dataclass(frozen=True)
class Circle:
    """A disc of ``radius`` about ``center`` in the plane of a planar arm (its two task coordinates).

    Parameters
    ----------
    center : tuple of float
        Centre ``(x, y)``.
    radius : float
        Radius, positive.
    name : str
        Its name in reports and statuses.
    """

    center: tuple[float, float]
    radius: float
    name: str = "circle"
    kind: str = field(default="circle", init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _vec(self.center, 2, f"{self.name}: center", "obstacles"))
        object.__setattr__(self, "radius", _positive(self.radius, f"{self.name}: radius", "obstacles"))


@dataclass(frozen=True)
class HalfSpace:
    """The solid ``normal . x <= offset`` (base frame, metres): everything on the far side of a plane whose
    ``normal`` (normalised here) points out of the solid, into the free space. Bodies fixed to the robot's base
    ignore it (module docstring).

    Parameters
    ----------
    normal : tuple of float
        The plane's normal, pointing into the free space (normalised here).
    offset : float
        ``normal . x`` on the plane, metres (divided by the normal's length given).
    name : str
        Its name in reports and statuses.
    """

    normal: tuple[float, float, float]
    offset: float = 0.0
    name: str = "halfspace"
    kind: str = field(default="halfspace", init=False, repr=False)

    def __post_init__(self) -> None:
        n = np.asarray(_vec(self.normal, 3, f"{self.name}: normal", "obstacles"))
        norm = float(np.linalg.norm(n))
        if not norm > 1e-9:
            raise InvalidArgumentError("obstacles", f"{self.name}: normal must not be zero, got {self.normal!r}")
        object.__setattr__(self, "normal", tuple(float(x) for x in n / norm))
        if isinstance(self.offset, bool) or not isinstance(self.offset, (int, float, np.floating, np.integer)):
            raise InvalidArgumentError("obstacles", f"{self.name}: offset: expected a number, got {self.offset!r}")
        if not np.isfinite(self.offset):
            raise InvalidArgumentError("obstacles", f"{self.name}: offset must be finite, got {self.offset!r}")
        object.__setattr__(self, "offset", float(self.offset) / norm)

    @classmethod
    def floor(cls, z: float = 0.0, name: str = "floor") -> HalfSpace:
        """The mounting surface: everything below the plane ``z`` of the base frame.

        Parameters
        ----------
        z : float
            Height of the plane in the base frame, metres.
        name : str
            Its name in reports and statuses.

        Returns
        -------
        HalfSpace
            The floor.
        """
        return cls((0.0, 0.0, 1.0), z, name=name)


Obstacle = Sphere | Box | Capsule | HalfSpace | Circle
"""Any obstacle shape: :class:`Sphere`, :class:`Box`, :class:`Capsule`, :class:`HalfSpace` or :class:`Circle`."""

_KINDS: dict[str, tuple[type, tuple[str, ...], tuple[str, ...]]] = {
    # kind: (class, required keys, optional keys)
    "sphere": (Sphere, ("center", "radius"), ("name",)),
    "box": (Box, ("center", "size"), ("rpy_deg", "name")),
    "capsule": (Capsule, ("a", "b", "radius"), ("name",)),
    "halfspace": (HalfSpace, ("normal",), ("offset", "name")),
    "circle": (Circle, ("center", "radius"), ("name",)),
}


def parse_obstacles(data: Any, *, where: str = "the obstacles", argument: str = "obstacles") -> tuple[Obstacle, ...]:
    """Obstacles from the parsed TOML mapping ``{"sphere": [{...}, ...], "box": [...], ...}``.

    Parameters
    ----------
    data : dict
        The mapping, one key per shape kind, each a table or a list of tables of that shape's fields.
    where : str
        What the mapping is, for messages (a file name, a study's table).
    argument : str
        The argument errors name.

    Returns
    -------
    tuple of Obstacle
        The shapes, in order.

    Raises
    ------
    InvalidArgumentError
        Naming ``argument`` for an unknown kind or field, or a bad value.

    Examples
    --------
    >>> from repik.constraints import parse_obstacles
    >>> parse_obstacles({"sphere": [{"center": [0.4, 0, 0.3], "radius": 0.05}]})[0].kind
    'sphere'
    """
    if not isinstance(data, dict):
        raise InvalidArgumentError(
            argument, f"{where}: expected tables [[sphere]], [[box]], [[capsule]], [[halfspace]], [[circle]]"
        )
    total = sum(len(v) if isinstance(v, list) else 1 for v in data.values())
    if total > MAX_OBSTACLES:
        raise InvalidArgumentError(
            argument, f"{where}: {total} obstacles; at most {MAX_OBSTACLES} are checked (merge small ones into boxes)"
        )
    out: list[Obstacle] = []
    for kind, entries in data.items():
        if kind not in _KINDS:
            raise InvalidArgumentError(
                argument, f"{where}: unknown key {kind!r} (expected {', '.join(repr(k) for k in _KINDS)})"
            )
        if isinstance(entries, dict):
            entries = [entries]
        if not isinstance(entries, list):
            raise InvalidArgumentError(argument, f"{where}: {kind!r} must be a list of tables ([[{kind}]])")
        cls, required, optional = _KINDS[kind]
        for i, entry in enumerate(entries):
            label = f"{kind} {i + 1}"
            if not isinstance(entry, dict):
                raise InvalidArgumentError(argument, f"{where}: {label} must be a table, got {entry!r}")
            unknown = [k for k in entry if k not in required + optional]
            if unknown:
                raise InvalidArgumentError(
                    argument,
                    f"{where}: {label}: unknown key {unknown[0]!r} (expected {', '.join(required + optional)})",
                )
            missing = [k for k in required if k not in entry]
            if missing:
                raise InvalidArgumentError(argument, f"{where}: {label}: missing key {missing[0]!r}")
            name = entry.get("name", label)
            if not isinstance(name, str) or not name:
                raise InvalidArgumentError(argument, f"{where}: {label}: name must be a non-empty string")
            kwargs = {k: entry[k] for k in required + optional if k in entry and k != "name"}
            try:
                out.append(cls(**kwargs, name=name))
            except InvalidArgumentError as exc:
                raise InvalidArgumentError(argument, f"{where}: {exc.message}") from None
    counts = Counter(o.name for o in out)
    dup = sorted(v for v, c in counts.items() if c > 1)
    if dup:
        raise InvalidArgumentError(argument, f"{where}: obstacle name {dup[0]!r} used more than once")
    return tuple(out)


def load_obstacles(path: str | os.PathLike[str], *, argument: str = "obstacles") -> tuple[Obstacle, ...]:
    """Obstacles from a TOML file of ``[[sphere]]``, ``[[box]]``, ``[[capsule]]`` and ``[[circle]]`` tables.

    Parameters
    ----------
    path : str or path-like
        The TOML file.
    argument : str
        The argument errors name (the command line's ``--obstacles``).

    Returns
    -------
    tuple of Obstacle
        The shapes, in the file's order.

    Raises
    ------
    InvalidArgumentError
        Naming ``argument`` for a missing or unreadable file, invalid TOML or a bad shape.
    """
    p = Path(path)
    text = read_input_text(p, argument, what="obstacle file", max_bytes=MAX_OBSTACLE_BYTES)
    headers = sum(1 for line in text.splitlines() if line.lstrip().startswith("[["))
    if headers > MAX_OBSTACLES:  # before the TOML is parsed (an upper bound of the entries)
        raise InvalidArgumentError(
            argument, f"{p}: {headers} obstacles; at most {MAX_OBSTACLES} are checked (merge small ones into boxes)"
        )
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InvalidArgumentError(argument, f"{p} is not valid TOML: {exc}") from None
    return parse_obstacles(data, where=str(p), argument=argument)
