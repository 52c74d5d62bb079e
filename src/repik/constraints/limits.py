"""Joint limits as a constraint: the robot's own (a URDF's ``<limit>``, a :class:`~repik.robots.PlanarArm`'s
``joint_limits``) or the user's, shrunk by a margin."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik.constraints.base import Violation, as_paths, s_of
from repik.errors import InvalidArgumentError

__all__ = ["JointLimits"]

FloatArray = NDArray[np.float64]


class JointLimits:
    """``lower <= q <= upper`` (radians for revolute joints, metres for prismatic ones), shrunk by ``margin``
    (a number or one per joint, in the joints' own units). ``names`` and ``prismatic`` describe the joints in
    messages (``amount`` in degrees or metres). Infinite bounds are unlimited joints.

    :meth:`of` takes them from a robot, with the user's ``lower``/``upper`` replacing the robot's.

    Parameters
    ----------
    lower : array_like
        Lower bounds ``(n,)``; ``-inf`` for none.
    upper : array_like
        Upper bounds ``(n,)``; ``inf`` for none.
    names : sequence of str, optional
        Joint names for messages (default ``joint 1``, ``joint 2``, ...).
    prismatic : array_like, optional
        Booleans ``(n,)``: which joints are prismatic (their amounts in metres, not degrees).
    margin : float or array_like
        Shrinks every interval by this much at both ends, in the joints' own units.

    Attributes
    ----------
    status : str
        ``"joint_limit"``: the status of a path that leaves the limits.
    lower : ndarray
        The lower bounds in use ``(n,)``: the given ones raised by ``margin``.
    upper : ndarray
        The upper bounds in use ``(n,)``: the given ones lowered by ``margin``.
    names : tuple of str
        The joints' names in messages.
    prismatic : ndarray
        Booleans ``(n,)``: the prismatic joints.
    margin : ndarray
        The margin of each joint ``(n,)``, in its own units.

    Raises
    ------
    InvalidArgumentError
        Naming ``lower``/``upper``/``margin`` for shapes that disagree or an empty interval.

    Examples
    --------
    >>> import numpy as np
    >>> from repik.constraints import JointLimits
    >>> limits = JointLimits(np.deg2rad([-170, -120, -170]), np.deg2rad([170, 120, 170]))
    >>> limits.status
    'joint_limit'
    """

    status = "joint_limit"

    def __init__(
        self,
        lower: ArrayLike,
        upper: ArrayLike,
        *,
        names: tuple[str, ...] | list[str] | None = None,
        prismatic: ArrayLike | None = None,
        margin: ArrayLike = 0.0,
    ) -> None:
        lo = _bounds(lower, "lower")
        hi = _bounds(upper, "upper")
        if lo.shape != hi.shape:
            raise InvalidArgumentError("upper", f"expected {lo.size} bounds like lower, got {hi.size}")
        n = lo.size
        m = _margin(margin, n)
        self.names = tuple(names) if names is not None else tuple(f"joint {i + 1}" for i in range(n))
        if len(self.names) != n:
            raise InvalidArgumentError("names", f"expected {n} joint names, got {len(self.names)}")
        self.prismatic = np.zeros(n, bool) if prismatic is None else np.broadcast_to(np.asarray(prismatic, bool), (n,))
        self.margin = m
        self.lower = lo + m
        self.upper = hi - m
        bad = np.flatnonzero(self.lower > self.upper)
        if bad.size:
            i = int(bad[0])
            what = "margin" if np.any(m > 0) and lo[i] <= hi[i] else "lower"
            raise InvalidArgumentError(
                what,
                f"{self.names[i]}: lower bound {self._text(lo[i], i)} above upper {self._text(hi[i], i)}"
                + (f" once shrunk by the margin {self._text(m[i], i)}" if what == "margin" else ""),
            )
        self.lower.setflags(write=False)
        self.upper.setflags(write=False)

    @classmethod
    def of(
        cls,
        robot: Any,
        *,
        lower: ArrayLike | None = None,
        upper: ArrayLike | None = None,
        margin: ArrayLike = 0.0,
    ) -> JointLimits:
        """The limits of ``robot`` (infinite where it has none), ``lower``/``upper`` ``(n,)`` replacing them."""
        n = int(robot.n)
        lim = getattr(robot, "joint_limits", None)
        lo, hi = (
            (np.full(n, -np.inf), np.full(n, np.inf))
            if lim is None
            else (np.broadcast_to(np.asarray(v, dtype=np.float64), (n,)).copy() for v in lim)
        )
        if lower is not None:
            lo = (
                np.broadcast_to(_bounds(lower, "lower"), (n,)).copy()
                if np.size(lower) in (1, n)
                else _wrong(lower, n, "lower")
            )
        if upper is not None:
            hi = (
                np.broadcast_to(_bounds(upper, "upper"), (n,)).copy()
                if np.size(upper) in (1, n)
                else _wrong(upper, n, "upper")
            )
        names = getattr(robot, "joint_names", None)
        types = getattr(robot, "joint_types", None)
        prismatic = None if types is None else [t == "prismatic" for t in types]
        return cls(lo, hi, names=names, prismatic=prismatic, margin=margin)

    @property
    def n(self) -> int:
        return self.lower.size

    @property
    def bounds(self) -> tuple[FloatArray, FloatArray]:
        """``(lower, upper)`` after the margin, for an optimiser's box constraints."""
        return self.lower, self.upper

    def __repr__(self) -> str:
        return f"JointLimits(n={self.n}, margin={self.margin.tolist()})"

    def _text(self, v: float, i: int) -> str:
        return f"{v:.4f} m" if self.prismatic[i] else f"{np.rad2deg(v):.2f} deg"

    def excess(self, q: ArrayLike) -> FloatArray:
        """How far each joint is outside its bounds, ``(..., n)`` (0 inside; NaN for non-finite values)."""
        q = np.asarray(q, dtype=np.float64)
        e = np.maximum(self.lower - q, q - self.upper)
        return np.where(np.isfinite(q), np.maximum(e, 0.0), np.nan)

    def within(self, q: ArrayLike) -> NDArray[np.bool_]:
        """Whether configurations ``(..., n)`` lie inside the bounds; False for a row with a non-finite value."""
        q = np.asarray(q, dtype=np.float64)
        if q.shape[-1:] != (self.n,):
            raise InvalidArgumentError("q", f"expected shape (..., {self.n}), got {q.shape}")
        return np.all(np.isfinite(q) & (q >= self.lower) & (q <= self.upper), axis=-1)

    def check_entry(self, q_init: ArrayLike, *, argument: str = "q_init") -> None:
        """Raise :class:`~repik.InvalidArgumentError` naming ``argument`` and the first joint of the first
        configuration ``(..., n)`` that lies outside the bounds."""
        q = np.asarray(q_init, dtype=np.float64)
        if q.shape[-1:] != (self.n,):
            raise InvalidArgumentError(argument, f"expected shape (..., {self.n}), got {q.shape}")
        flat = q.reshape(-1, self.n)
        e = self.excess(flat)
        bad = np.argwhere(e > 0)
        if bad.size:
            b, i = (int(v) for v in bad[0])
            where = f" (entry {b})" if flat.shape[0] > 1 else ""
            raise InvalidArgumentError(
                argument,
                f"{self.names[i]} = {self._text(flat[b, i], i)}{where} is outside its limits "
                f"[{self._text(self.lower[i], i)}, {self._text(self.upper[i], i)}] by {self._text(e[b, i], i)}",
            )

    def check(self, path: ArrayLike) -> Violation:
        """First sample where each path ``(..., S, n)`` leaves the bounds: the joint, its ``s`` and the joint's
        largest excess along the path (``amount``, radians or metres)."""
        p, batch = as_paths(path, self.n)
        B, S, _ = p.shape
        e = self.excess(p)  # (B, S, n)
        out_any = np.nan_to_num(e, nan=0.0) > 0  # (B, S, n)
        row_bad = np.asarray(out_any.any(axis=-1))
        status = np.full(B, "ok", dtype=object)
        reason = np.full(B, "", dtype=object)
        sample = np.full(B, -1, dtype=np.int64)
        s = np.full(B, np.nan)
        joint = np.full(B, "", dtype=object)
        amount = np.full(B, np.nan)
        for b in np.flatnonzero(row_bad.any(axis=-1)):
            k = int(np.argmax(row_bad[b]))
            i = int(np.argmax(out_any[b, k]))
            worst = float(np.nanmax(e[b, :, i]))
            status[b], sample[b], s[b], joint[b], amount[b] = self.status, k, s_of(k, S), self.names[i], worst
            side = "lower" if p[b, k, i] < self.lower[i] else "upper"
            bound = self.lower[i] if side == "lower" else self.upper[i]
            reason[b] = (
                f"{self.names[i]} leaves its {side} limit {self._text(bound, i)}"
                f" at s = {s[b]:.4f} (sample {k}), by {self._text(worst, i)} at most"
            )
        return Violation.from_arrays(
            batch,
            status=status,
            reason=reason,
            sample=sample,
            s=s,
            joint=joint,
            bodies=np.full(B, None, dtype=object),
            amount=amount,
            min_clearance=np.full(B, np.nan),
        )


def _bounds(v: ArrayLike, name: str) -> FloatArray:
    try:
        a = np.array(v, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise InvalidArgumentError(name, f"cannot be read as numbers ({exc})") from None
    if np.any(np.isnan(a)):
        raise InvalidArgumentError(name, "contains NaN")
    return a


def _wrong(v: ArrayLike, n: int, name: str) -> FloatArray:
    raise InvalidArgumentError(name, f"expected 1 or {n} bounds, got {np.size(v)}")


def _margin(margin: ArrayLike, n: int) -> FloatArray:
    try:
        m = np.broadcast_to(np.asarray(margin, dtype=np.float64), (n,)).copy()
    except (TypeError, ValueError):
        raise InvalidArgumentError("margin", f"expected a number or {n} numbers, got {margin!r}") from None
    if not np.all(np.isfinite(m)) or np.any(m < 0):
        raise InvalidArgumentError("margin", f"must be finite and non-negative, got {m.tolist()}")
    return m
