"""What every constraint offers: :class:`Constraint` checks a batch of joint paths and returns a
:class:`Violation` saying, for each path, whether and where it first breaks the constraint.

A path is ``(..., S, n)`` configurations along ``s = 0 .. 1`` (the trackers' ``path``). Rows that are not
finite (the NaN tail of a failed run) are skipped: a constraint speaks only about configurations that exist.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol, cast, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik.errors import InvalidArgumentError

__all__ = ["Constraint", "Violation", "as_paths", "check_all"]

FloatArray = NDArray[np.float64]

STATUS_OK = "ok"


def scalar_value(v: NDArray[Any]) -> Any:
    """A 0-d array as its Python value, any other array unchanged."""
    return v.item() if v.ndim == 0 else v


@dataclass(frozen=True)
class Violation:
    """The first violation of one constraint (or of a list of them, :func:`check_all`) along each path.

    Every field has the batch shape of the paths (a scalar for one path). ``status`` is ``"ok"`` or the
    constraint's status (``joint_limit``, ``self_collision``, ``collision``); ``sample`` (``-1`` when ok) and
    ``s`` (NaN) say where the path first leaves; ``joint`` names the joint (``""``) and ``bodies`` the two
    bodies (``None``) concerned; ``amount`` is how far beyond the limit (radians or metres) at its worst for
    that joint, or the penetration depth in metres; ``min_clearance`` is the smallest distance in metres
    between the bodies the constraint watches over the whole path (NaN when it measures no distance or
    nothing was checked). The clearances apart: ``min_self_clearance`` with ``self_clearance_bodies`` (the two
    bodies of the robot that have it) from a self-collision constraint, ``min_obstacle_clearance`` with
    ``obstacle_clearance_bodies`` (the body and the obstacle) from an obstacle constraint (NaN and ``None`` where
    no such constraint measured one); ``min_clearance`` is the smaller of the two. ``checked`` is False when the
    constraint could not look at all (a robot without collision geometry); ``note`` then says why.

    Attributes
    ----------
    status : str or ndarray
        ``"ok"`` or the constraint's status.
    reason : str or ndarray
        The violation in words, ``""`` when ok.
    sample : int or ndarray
        First sample that leaves the constraint, ``-1`` when ok.
    s : float or ndarray
        Its loop parameter, NaN when ok.
    joint : str or ndarray
        The joint concerned, ``""``.
    bodies : tuple or ndarray
        The two bodies concerned, ``None``.
    amount : float or ndarray
        How far beyond the limit at its worst (radians or metres), or the penetration depth (metres).
    min_clearance : float or ndarray
        Smallest distance between the watched bodies over the path, metres (NaN: none measured); the smaller of
        the two below.
    min_self_clearance : float or ndarray
        Smallest distance between two bodies of the robot, metres (NaN: no self-collision constraint measured).
    self_clearance_bodies : tuple or ndarray
        Those two bodies, ``None``.
    min_obstacle_clearance : float or ndarray
        Smallest distance between a body and an obstacle, metres (NaN: no obstacle constraint measured).
    obstacle_clearance_bodies : tuple or ndarray
        That body and that obstacle, ``None``.
    checked : bool
        False when the constraint could not look at all.
    note : str
        Why it could not.
    """

    status: Any
    reason: Any
    sample: Any
    s: Any
    joint: Any
    bodies: Any
    amount: Any
    min_clearance: Any
    min_self_clearance: Any = float("nan")
    self_clearance_bodies: Any = None
    min_obstacle_clearance: Any = float("nan")
    obstacle_clearance_bodies: Any = None
    checked: bool = True
    note: str = ""

    @property
    def ok(self) -> Any:
        st = np.asarray(self.status, dtype=object)
        return scalar_value(st == STATUS_OK)

    @classmethod
    def empty(cls, batch_shape: tuple[int, ...], *, checked: bool = True, note: str = "") -> Violation:
        """No violation anywhere (``min_clearance`` NaN)."""
        return cls.from_arrays(
            batch_shape,
            status=np.full(batch_shape, STATUS_OK, dtype=object),
            reason=np.full(batch_shape, "", dtype=object),
            sample=np.full(batch_shape, -1, dtype=np.int64),
            s=np.full(batch_shape, np.nan),
            joint=np.full(batch_shape, "", dtype=object),
            bodies=np.full(batch_shape, None, dtype=object),
            amount=np.full(batch_shape, np.nan),
            min_clearance=np.full(batch_shape, np.nan),
            checked=checked,
            note=note,
            **_no_clearances(batch_shape),
        )

    @classmethod
    def from_arrays(
        cls, batch_shape: tuple[int, ...], *, checked: bool = True, note: str = "", **arrays: Any
    ) -> Violation:
        """A violation from its fields as arrays (reshaped to ``batch_shape``; scalars for one path)."""
        return cls(
            **{k: scalar_value(np.asarray(v).reshape(batch_shape)) for k, v in arrays.items()},
            checked=checked,
            note=note,
        )

    def arrays(self) -> dict[str, NDArray[Any]]:
        """The batched fields as arrays (object arrays for the text fields)."""
        out = {}
        for name in ("status", "reason", "joint", "bodies", *BODY_FIELDS):
            v = getattr(self, name)
            a = np.empty(np.shape(v) if isinstance(v, np.ndarray) else (), dtype=object)
            a[...] = v if isinstance(v, np.ndarray) else _boxed(v)
            out[name] = a
        out["sample"] = np.asarray(self.sample, dtype=np.int64)
        shape = out["status"].shape
        for name in ("s", "amount", "min_clearance", *CLEARANCE_FIELDS):
            out[name] = np.broadcast_to(np.asarray(getattr(self, name), dtype=np.float64), shape)
        for name in BODY_FIELDS:
            if out[name].shape != shape:
                out[name] = np.full(shape, None, dtype=object)
        return out

    def clearances(self) -> dict[str, Any]:
        """The two clearances and their bodies, as a :class:`~repik.TrackResult` names them (``_m``: metres)."""
        a = self.arrays()
        return {
            "min_self_clearance_m": scalar_value(a["min_self_clearance"]),
            "self_clearance_bodies": scalar_value(a["self_clearance_bodies"]),
            "min_obstacle_clearance_m": scalar_value(a["min_obstacle_clearance"]),
            "obstacle_clearance_bodies": scalar_value(a["obstacle_clearance_bodies"]),
        }

    def __getitem__(self, index: Any) -> Violation:
        a = self.arrays()
        if a["status"].ndim == 0:
            raise IndexError("not a batch")
        vals = {k: _boxed(v[index]) if v.dtype == object and v[index].__class__ is not np.ndarray else v[index]
                for k, v in a.items()}  # fmt: skip
        shape = np.shape(vals["status"])
        return Violation.from_arrays(shape, checked=self.checked, note=self.note, **vals)


#: the clearances of a :class:`Violation` apart, and the fields naming their bodies
CLEARANCE_FIELDS = ("min_self_clearance", "min_obstacle_clearance")
BODY_FIELDS = ("self_clearance_bodies", "obstacle_clearance_bodies")

#: which clearance a constraint's own ``min_clearance`` is, by its status
CLEARANCE_OF = {"self_collision": "self", "collision": "obstacle"}


def _no_clearances(batch_shape: tuple[int, ...]) -> dict[str, Any]:
    out: dict[str, Any] = {k: np.full(batch_shape, np.nan) for k in CLEARANCE_FIELDS}
    out.update({k: np.full(batch_shape, None, dtype=object) for k in BODY_FIELDS})
    return out


def clearance_fields(status: str, clearance: Any, bodies: Any, batch_shape: tuple[int, ...]) -> dict[str, Any]:
    """The clearance fields of a :class:`Violation` of a constraint of ``status`` whose smallest distance is
    ``clearance`` between ``bodies``: self or obstacle (:data:`CLEARANCE_OF`), the other one NaN."""
    out = _no_clearances(batch_shape)
    kind = CLEARANCE_OF.get(status)
    if kind is not None:
        out[f"min_{kind}_clearance"] = np.asarray(clearance, dtype=np.float64).reshape(batch_shape)
        b = np.empty(batch_shape, dtype=object)
        b[...] = np.asarray(bodies, dtype=object).reshape(batch_shape) if np.ndim(bodies) else _boxed(bodies)
        out[f"{kind}_clearance_bodies"] = b
    return out


def _boxed(v: Any) -> Any:
    box = np.empty((), dtype=object)
    box[()] = v
    return box


@runtime_checkable
class Constraint(Protocol):
    """A condition on the configurations of a path: ``check(path (..., S, n)) -> Violation``.

    Any object with a ``status`` and such a ``check`` is one (:class:`JointLimits`, :class:`SelfCollision`,
    :class:`Obstacles`, or one of your own); the trackers, the search and the optimum take a list of them.

    Attributes
    ----------
    status : str
        The status a path that breaks it gets (``joint_limit``, ``self_collision``, ``collision``).
    """

    #: the status a path that breaks it gets (``joint_limit``, ``self_collision``, ``collision``)
    status: str

    def check(self, path: ArrayLike) -> Violation:
        """The first violation along each path.

        Parameters
        ----------
        path : array_like
            Joint paths ``(..., S, n)``, radians (metres for a prismatic joint).

        Returns
        -------
        Violation
            With the batch shape of ``path``: ``"ok"`` where the condition holds at every sample.
        """
        ...


def is_constraint(obj: Any) -> bool:
    """``isinstance(obj, Constraint)`` (a ``status`` and a callable ``check``), without the cost of a runtime
    protocol check (tens of microseconds, paid on every check of a path)."""
    return hasattr(obj, "status") and callable(getattr(obj, "check", None))


def as_paths(path: ArrayLike, n: int, *, argument: str = "path") -> tuple[FloatArray, tuple[int, ...]]:
    """``(..., S, n)`` -> flat ``(B, S, n)`` float array and the batch shape (NaN rows allowed)."""
    try:
        p = np.asarray(path, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidArgumentError(argument, f"cannot be read as an array of numbers ({exc})") from None
    if p.ndim < 2 or p.shape[-1] != n:
        raise InvalidArgumentError(argument, f"expected shape (..., S, {n}), got {p.shape}")
    batch = p.shape[:-2]
    return p.reshape((-1,) + p.shape[-2:]), batch


def s_of(sample: int, samples: int) -> float:
    return sample / max(samples - 1, 1)


def check_all(constraints: Iterable[Constraint] | Constraint | None, path: ArrayLike) -> Violation:
    """The earliest violation along each path over a list of constraints.

    The first in the list wins a tie at the same sample; ``min_clearance`` is the smallest over the constraints
    that measure one; the notes of constraints that could not check are joined.

    Parameters
    ----------
    constraints : Constraint or iterable of Constraint, optional
        What to check; ``None`` or empty: every path is ok.
    path : array_like
        Joint paths ``(..., S, n)`` radians.

    Returns
    -------
    Violation
        The earliest violation per path, with the batch shape of ``path``.
    """
    if constraints is None:
        items: Sequence[Constraint] = ()
    elif is_constraint(constraints):
        items = (cast(Constraint, constraints),)
    else:
        items = tuple(cast(Iterable[Constraint], constraints))  # is_constraint ruled out a single one
    for c in items:
        if not is_constraint(c):
            raise InvalidArgumentError("constraints", f"expected constraint objects with check(path), got {c!r}")
    p = np.asarray(path, dtype=np.float64)
    if p.ndim < 2:
        raise InvalidArgumentError("path", f"expected shape (..., S, n), got {p.shape}")
    batch = p.shape[:-2]
    if not items:
        return Violation.empty(batch)
    results = [c.check(p) for c in items]
    arrays = [r.arrays() for r in results]
    out = {k: v.copy() for k, v in arrays[0].items()}
    first = np.where(out["sample"] >= 0, out["sample"], np.iinfo(np.int64).max)
    for a in arrays[1:]:
        cand = np.where(a["sample"] >= 0, a["sample"], np.iinfo(np.int64).max)
        take = cand < first
        for k in ("status", "reason", "sample", "s", "joint", "bodies", "amount"):
            out[k] = np.where(take, a[k], out[k])
        first = np.minimum(first, cand)
        out["min_clearance"] = np.fmin(out["min_clearance"], a["min_clearance"])
        for k, names in zip(CLEARANCE_FIELDS, BODY_FIELDS, strict=True):
            closer = a[k] < out[k]
            closer |= np.isnan(out[k]) & ~np.isnan(a[k])
            out[k] = np.where(closer, a[k], out[k])
            out[names] = np.where(closer, a[names], out[names])
    notes = "; ".join(r.note for r in results if r.note)
    return Violation.from_arrays(batch, checked=all(r.checked for r in results), note=notes, **out)
