"""Constraints applied by the trackers, the algorithm, the search and the studies: which ones hold for a
robot (its own joint limits unless the list brings a :class:`JointLimits`), the entry test, and a tracker
result with the first violation of each closed loop as its status."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from repik.constraints.base import Constraint, check_all, is_constraint, scalar_value
from repik.constraints.limits import JointLimits
from repik.errors import InvalidArgumentError
from repik.status import Status

if TYPE_CHECKING:  # the trackers import this module: no import of repik.tracking at run time
    from repik.tracking.result import TrackResult

__all__ = ["apply_constraints", "check_entries", "resolve_constraints"]


def resolve_constraints(robot: Any, constraints: Iterable[Constraint] | Constraint | None) -> tuple[Constraint, ...]:
    """The constraints a run checks: ``constraints`` plus the robot's own joint limits, unless the list holds a
    :class:`JointLimits` (which then replaces them) or the robot has none."""
    if constraints is None:
        items: tuple[Any, ...] = ()
    elif is_constraint(constraints):
        items = (constraints,)
    else:
        try:
            items = tuple(constraints)
        except TypeError:
            raise InvalidArgumentError("constraints", f"expected a list of constraints, got {constraints!r}") from None
    for c in items:
        if not is_constraint(c):
            raise InvalidArgumentError(
                "constraints", f"expected constraint objects (JointLimits, SelfCollision, Obstacles), got {c!r}"
            )
        if getattr(c, "robot", robot) is not robot and getattr(c.robot, "n", robot.n) != robot.n:  # type: ignore[attr-defined]
            raise InvalidArgumentError("constraints", f"{c!r} belongs to a robot with another number of joints")
    if not any(isinstance(c, JointLimits) for c in items) and getattr(robot, "joint_limits", None) is not None:
        limits = JointLimits.of(robot)
        if np.any(np.isfinite(limits.lower)) or np.any(np.isfinite(limits.upper)):
            items = (limits, *items)
    return items


def check_entries(constraints: Iterable[Constraint], q: ArrayLike, *, argument: str = "q_init") -> None:
    """An entry outside the joint limits is a bad argument: :class:`~repik.InvalidArgumentError` naming
    ``argument`` and the joint."""
    for c in constraints:
        if isinstance(c, JointLimits):
            c.check_entry(q, argument=argument)


def apply_constraints(track: TrackResult, constraints: Iterable[Constraint]) -> TrackResult:
    """``track`` with each closed loop checked: the first violation becomes its status, ``reason`` and
    ``failed_sample``; the clearances (``min_clearance_m``, the self and obstacle ones apart with their bodies)
    and ``unchecked`` filled in for every run."""
    items = tuple(constraints)
    if not items:
        return track
    v = check_all(items, track.path)
    a = v.arrays()
    ok = np.asarray(track.ok)
    broke = ok & (a["status"] != Status.OK)
    status = np.asarray(track.status, dtype=object).copy()
    reason = np.asarray(track.reason, dtype=object).copy()
    failed = np.asarray(track.failed_sample, dtype=np.int64).copy()
    status[broke] = np.array([Status(s) for s in a["status"][broke]], dtype=object)
    reason[broke] = a["reason"][broke]
    failed[broke] = a["sample"][broke]
    return dataclasses.replace(
        track,
        status=_unwrap(status),
        reason=_unwrap(reason),
        failed_sample=_unwrap(failed),
        min_clearance_m=_unwrap(a["min_clearance"]),
        unchecked=v.note,
        **v.clearances(),
    )


def _unwrap(v: Any) -> Any:
    return scalar_value(np.asarray(v)) if isinstance(v, np.ndarray) else v
