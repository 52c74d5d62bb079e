"""Task spaces: the protocol every task implements, coordinate names, and the parsing of axes text."""

from __future__ import annotations

import re
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik.errors import InvalidArgumentError

FloatArray = NDArray[np.float64]

POSITION_NAMES = ("x", "y", "z")
ROTATION_NAMES = ("rx", "ry", "rz")
ROTATION_FLAT_NAMES = tuple(f"r{i}{j}" for i in range(1, 4) for j in range(1, 4))
DIRECTION_NAMES = ("ax", "ay", "az")

#: the names :func:`as_task` reads (CLI ``--task`` and JSON)
TASK_NAMES = ("position", "pose", "planar-pose", "tool-axis")

#: how the compiled kernels read a task's rotation part (:meth:`Task.kernel_spec`)
ROT_NONE, ROT_ANGLE, ROT_AXIS, ROT_FULL = 0, 1, 2, 3

#: an axis of a planar-pose task must be this close to parallel to every revolute joint axis
PARALLEL_TOL = 1e-9


# -- coordinates -----------------------------------------------------------------------------------------
def parse_axes(axes: str) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """``"xy,rz"`` -> position indices ``(0, 1)`` and rotation indices ``(2,)`` (canonical order x, y, z).

    Tokens are ``x``, ``y``, ``z``, ``rx``, ``ry``, ``rz``, written together or separated by commas or spaces
    (``"xyz,rxryrz"``, ``"x y rz"``); each at most once.

    Parameters
    ----------
    axes : str
        The coordinates.

    Returns
    -------
    position : tuple of int
        Indices of the position coordinates (x = 0, y = 1, z = 2).
    rotation : tuple of int
        Indices of the rotation coordinates.

    Raises
    ------
    InvalidArgumentError
        Naming ``axes`` for an empty or unknown token, or one given twice.

    Examples
    --------
    >>> from repik.tasks import parse_axes
    >>> parse_axes("xy,rz")
    ((0, 1), (2,))
    """
    if not isinstance(axes, str) or not axes.strip():
        raise InvalidArgumentError("axes", f"expected task coordinates such as 'xy', 'xy,rz' or 'xyz', got {axes!r}")
    tokens: list[str] = []
    for chunk in re.split(r"[\s,]+", axes.strip().lower()):
        if not chunk:
            continue
        if not re.fullmatch(r"(r?[xyz])+", chunk):
            raise InvalidArgumentError("axes", f"cannot read {chunk!r} in {axes!r}: use x, y, z, rx, ry, rz")
        tokens += re.findall(r"r?[xyz]", chunk)
    dup = sorted({t for t in tokens if tokens.count(t) > 1})
    if dup:
        raise InvalidArgumentError("axes", f"{', '.join(dup)} given more than once in {axes!r}")
    pos = tuple(i for i, a in enumerate(POSITION_NAMES) if a in tokens)
    rot = tuple(i for i, a in enumerate(ROTATION_NAMES) if a in tokens)
    return pos, rot


def axes_text(pos: tuple[int, ...], rot: tuple[int, ...]) -> str:
    """The canonical text of position and rotation indices, e.g. ``"xy,rz"``."""
    parts = ["".join(POSITION_NAMES[i] for i in pos), "".join(ROTATION_NAMES[i] for i in rot)]
    return ",".join(p for p in parts if p)


def position_axes_of(axes: Any, argument: str = "axes") -> tuple[int, ...]:
    pos, rot = parse_axes(axes)
    if rot:
        raise InvalidArgumentError(argument, f"{axes!r} keeps rotation axes: a position part takes x, y, z only")
    if not pos:
        raise InvalidArgumentError(argument, f"{axes!r} keeps no position axis")
    return pos


@dataclass(frozen=True)
class ChainGeometry:
    """What a task may need to know of its robot, at ``q = 0`` (base frame): whether each joint turns, the joint
    axes ``(n, 3)`` and the tip frame's rotation ``(3, 3)``; the joint names (for messages).

    Attributes
    ----------
    revolute : ndarray
        Booleans ``(n,)``: which joints turn.
    axes : ndarray
        The joint axes ``(n, 3)``, base frame.
    tip_rotation : ndarray
        The tip frame's rotation ``(3, 3)``.
    joint_names : tuple of str
        The joints' names.
    """

    revolute: NDArray[np.bool_]
    axes: FloatArray
    tip_rotation: FloatArray
    joint_names: tuple[str, ...]

    @property
    def n(self) -> int:
        return int(self.revolute.shape[0])


# -- the protocol ----------------------------------------------------------------------------------------
class Task(ABC):
    """A task space (see the module docstring). Tasks are frozen records; :meth:`bind` returns the task checked
    against a robot (and, for tasks whose coordinates depend on the chain, completed by it)."""

    #: the task's name on the command line and in JSON
    name: ClassVar[str]
    #: whether :meth:`values` and :meth:`rows` read the tip rotation (a planar arm skips building it otherwise)
    needs_rotation: ClassVar[bool] = True

    @property
    @abstractmethod
    def position_axes(self) -> tuple[int, ...]:
        """Indices (0 = x, 1 = y, 2 = z) of the position coordinates, first in every sample."""

    @property
    @abstractmethod
    def m(self) -> int:
        """Task dimension: rows of the Jacobian and of the residual."""

    @property
    @abstractmethod
    def coordinates(self) -> tuple[str, ...]:
        """Names of the ``d`` numbers of one loop sample."""

    @property
    @abstractmethod
    def error_coordinates(self) -> tuple[str, ...]:
        """Names of the ``m`` rows of the residual and of the Jacobian."""

    @property
    def d(self) -> int:
        """Width of one loop sample."""
        return len(self.coordinates)

    @property
    def axes(self) -> str:
        """A short text of the coordinates, e.g. ``"xyz"``, ``"xy,rz"``, ``"xyz,rxryrz"``."""
        return "".join(POSITION_NAMES[i] for i in self.position_axes)

    @property
    def rotation_axes(self) -> tuple[int, ...]:
        """Rotation rows of the geometric Jacobian kept as they are (0 = rx, 1 = ry, 2 = rz)."""
        return ()

    @abstractmethod
    def describe(self) -> str:
        """One line for reports."""

    def to_dict(self) -> dict[str, Any]:
        """The task in JSON."""
        return {"name": self.name, "m": self.m, "coordinates": list(self.coordinates)}

    def bind(self, geometry: ChainGeometry) -> Task:
        """The task checked against a robot's chain; raises :class:`~repik.InvalidArgumentError` naming ``task``
        when the robot cannot perform it."""
        return self

    @abstractmethod
    def values(self, p: FloatArray, R: FloatArray | None, q: FloatArray) -> FloatArray:
        """The samples ``(..., d)`` of tip positions ``p`` ``(..., 3)``, rotations ``R`` ``(..., 3, 3)`` and
        configurations ``q`` ``(..., n)``."""

    def residual(self, x_target: ArrayLike, x: ArrayLike) -> FloatArray:
        """What Newton drives to zero, ``(..., m)``: the target sample ``x_target`` seen from ``x``."""
        xt = np.asarray(x_target, dtype=np.float64)
        xc = np.asarray(x, dtype=np.float64)
        k = len(self.position_axes)
        e_pos = xt[..., :k] - xc[..., :k]
        rest = self._rotation_residual(xt[..., k:], xc[..., k:])
        if rest is None:
            return e_pos
        lead = np.broadcast_shapes(e_pos.shape[:-1], rest.shape[:-1])
        e_pos = np.broadcast_to(e_pos, lead + e_pos.shape[-1:])
        rest = np.broadcast_to(rest, lead + rest.shape[-1:])
        return np.concatenate([e_pos, rest], axis=-1)

    def _rotation_residual(self, xt: FloatArray, xc: FloatArray) -> FloatArray | None:
        return None

    @property
    def selected_rows(self) -> tuple[int, ...] | None:
        """The rows of the geometric Jacobian that :meth:`rows` keeps as they are (``None`` for a task whose rows
        are computed from them, as the tool axis'): a robot may then build only those."""
        return tuple(self.position_axes) + tuple(3 + i for i in self.rotation_axes)

    def rows(self, J6: FloatArray, R: FloatArray | None) -> FloatArray:
        """The task's rows ``(..., m, n)`` of the geometric Jacobian ``J6`` ``(..., 6, n)`` at tip rotations
        ``R``: the derivative of the samples in the coordinates of :meth:`residual`."""
        keep = list(self.position_axes) + [3 + i for i in self.rotation_axes]
        return J6[..., keep, :]

    def kernel_spec(self, n: int) -> tuple[Any, ...]:
        """The arrays the compiled kernels read: position indices, rotation mode, angle offset and joint signs
        (planar pose), geometric-Jacobian rows, tool axis."""
        rows = tuple(self.position_axes) + tuple(3 + i for i in self.rotation_axes)
        return spec(self.position_axes, ROT_NONE, 0.0, np.zeros(n), rows, np.zeros(3))

    def sample_errors(self, x_target: ArrayLike, x: ArrayLike) -> dict[str, FloatArray]:
        """Errors of samples ``x`` against ``x_target`` in units a report states: ``position_error_m`` (the
        distance) and, for tasks with an orientation, ``orientation_error_deg`` or ``tool_axis_error_deg`` (the
        angle)."""
        xt = np.asarray(x_target, dtype=np.float64)
        xc = np.asarray(x, dtype=np.float64)
        k = len(self.position_axes)
        return {"position_error_m": np.linalg.norm(xt[..., :k] - xc[..., :k], axis=-1)}


def spec(pos: tuple[int, ...], mode: int, angle0: float, sign: ArrayLike, rows: tuple[int, ...], axis: ArrayLike):  # type: ignore[no-untyped-def]
    return (
        np.asarray(pos, dtype=np.int64),
        int(mode),
        float(angle0),
        np.ascontiguousarray(sign, dtype=np.float64),
        np.asarray(rows, dtype=np.int64),
        np.ascontiguousarray(axis, dtype=np.float64),
    )
