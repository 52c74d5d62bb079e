"""The straight joint-space line of the approach and return (:class:`LinePath`), and the check of home."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik.constraints.apply import check_entries
from repik.constraints.base import check_all
from repik.errors import InvalidArgumentError

__all__ = ["APPROACH_STEP", "LinePath", "check_home"]

FloatArray = NDArray[np.float64]

#: the approach line is checked for collision at samples at most this far apart (largest joint step, rad)
APPROACH_STEP = np.deg2rad(0.5)


class LinePath:
    """The straight joint-space line ``q(s) = a + s (b - a)``, ``s`` in ``[0, 1]``, as a path for toppra.

    Parameters
    ----------
    a : array_like
        The start ``(n,)``, radians.
    b : array_like
        The end ``(n,)``, radians.

    Attributes
    ----------
    a : ndarray
        The start ``(n,)``.
    b : ndarray
        The end ``(n,)``.
    d : ndarray
        ``b - a``, the line's derivative ``q'(s)``.
    """

    def __init__(self, a: ArrayLike, b: ArrayLike) -> None:
        self.a = np.asarray(a, dtype=np.float64)
        self.b = np.asarray(b, dtype=np.float64)
        self.d = self.b - self.a

    @property
    def n(self) -> int:
        """The number of joints."""
        return int(self.a.shape[0])

    def __call__(self, s: ArrayLike, order: int = 0) -> FloatArray:
        """The line or one of its derivatives.

        Parameters
        ----------
        s : array_like
            Path parameters (any shape), clipped to ``[0, 1]``.
        order : int
            0: ``q(s)``; 1: ``q'(s) = b - a``; 2: ``q''(s) = 0``.

        Returns
        -------
        ndarray
            ``s.shape + (n,)``.
        """
        s = np.clip(np.asarray(s, dtype=np.float64), 0.0, 1.0)
        if order == 0:
            return self.a + s[..., None] * self.d
        return np.broadcast_to(self.d if order == 1 else np.zeros(self.n), s.shape + (self.n,)).copy()

    def samples(self, step: float = APPROACH_STEP) -> FloatArray:
        """Configurations along the line, at most ``step`` apart in every joint (both ends included).

        Parameters
        ----------
        step : float
            The largest joint step between two configurations, radians.

        Returns
        -------
        ndarray
            The configurations ``(K, n)``, from ``a`` to ``b``.
        """
        count = max(int(np.ceil(float(np.max(np.abs(self.d))) / step)), 1) + 1
        return self(np.linspace(0.0, 1.0, count))


def check_home(robot: Any, home: ArrayLike | None, constraints: tuple[Any, ...]) -> FloatArray | None:
    """``home`` as an array, checked to be within the joint limits and free of collision.

    Parameters
    ----------
    robot : Kinematics
        The arm.
    home : array_like or None
        Home ``(n,)`` radians, or ``None`` (no approach).
    constraints : tuple
        The resolved constraint objects (:func:`~repik.constraints.apply.resolve_constraints`).

    Returns
    -------
    ndarray or None
        Home ``(n,)``, or ``None``.

    Raises
    ------
    InvalidArgumentError
        Naming ``home`` for a wrong length, a value outside the joint limits or a configuration in collision.
    """
    if home is None:
        return None
    h = np.asarray(home, dtype=np.float64)
    if h.shape != (robot.n,) or not np.all(np.isfinite(h)):
        raise InvalidArgumentError("home", f"expected {robot.n} finite joint values, got shape {h.shape}")
    check_entries(constraints, h, argument="home")
    v = check_all(constraints, np.stack([h, h]))
    if str(v.status) != "ok":
        raise InvalidArgumentError("home", f"is not a valid configuration: {v.reason}")
    return h
