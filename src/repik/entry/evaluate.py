"""Candidates of the entry search evaluated in batches: the full algorithm on each (every family with
``family="all"``), the constraints at the entry and along each loop, the objective (length or cycle time).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from repik.algorithm import BatchSolveResult, SolveResult, solve_many
from repik.constraints import JointLimits, SelfCollision, check_all
from repik.constraints.apply import resolve_constraints
from repik.families import FAMILIES
from repik.robots.base import Kinematics

FloatArray = NDArray[np.float64]


#: ``family=ALL_FAMILIES``: each candidate runs with every family and keeps its shortest acceptable loop
ALL_FAMILIES = "all"


class BestOfFamilies:
    """Per entry the run of the family whose loop is shortest (failed runs count as infinitely long), with the
    fields of a batch result that the search reads; ``result[i]`` is that entry's :class:`SolveResult`."""

    def __init__(self, batches: list[BatchSolveResult]) -> None:
        self.batches = batches
        self.winner = np.argmin(np.stack([np.where(b.ok, b.length, np.inf) for b in batches]), axis=0)

    def _take(self, values: list[Any]) -> NDArray[Any]:
        stacked = np.stack([np.asarray(v) for v in values])
        index = self.winner.reshape((1, -1) + (1,) * (stacked.ndim - 2))
        return np.take_along_axis(stacked, index, 0)[0]

    def __len__(self) -> int:
        return len(self.batches[0])

    def __getitem__(self, i: int) -> SolveResult:
        return self.batches[int(self.winner[i])][i]

    @property
    def ok(self) -> NDArray[np.bool_]:
        return self._take([b.ok for b in self.batches])

    @property
    def length(self) -> FloatArray:
        return self._take([b.length for b in self.batches])

    @property
    def status(self) -> NDArray[Any]:
        return self._take([np.asarray(b.status, dtype=object) for b in self.batches])

    @property
    def track(self) -> Any:
        from types import SimpleNamespace

        path = self._take([b.track.path for b in self.batches])
        reason = self._take([np.asarray(b.track.reason, dtype=object) for b in self.batches])
        return SimpleNamespace(path=path, reason=reason)


def solve_candidates(robot: Kinematics, loop: Any, q: FloatArray, family: Any, options: dict[str, Any]) -> Any:
    """:func:`solve_many` with ``family``; for ``"all"`` with every family, keeping the shortest loop per entry."""
    if isinstance(family, str) and family == ALL_FAMILIES:
        return BestOfFamilies([solve_many(robot, loop, q, family=name, **options) for name in FAMILIES])
    return solve_many(robot, loop, q, family=family, **options)


def evaluate(
    robot: Kinematics,
    loop: Any,
    q: FloatArray,
    *,
    family: Any,
    constraints: tuple[Any, ...],
    solve_options: dict[str, Any],
    score: Callable[[FloatArray, FloatArray], FloatArray] | None = None,
) -> tuple[BatchSolveResult, FloatArray, NDArray[Any], NDArray[Any]]:
    """Run the algorithm on ``q`` (B, n), every loop checked against ``constraints`` (its status says which
    one it broke). Returns the objective per entry: the length, or ``score(paths, lengths)`` (NaN for entries
    without an acceptable closed loop)."""
    res = solve_candidates(robot, loop, q, family, {**solve_options, "constraints": constraints})
    lengths = np.where(res.ok, res.length, np.nan)
    status = np.array([str(v) for v in res.status.reshape(-1)], dtype=object)
    reason = np.asarray(res.track.reason, dtype=object).copy()
    return res, lengths if score is None else score(res.track.path, lengths), status, reason


def entry_filter(constraints: tuple[Any, ...], q: FloatArray) -> tuple[NDArray[np.bool_], NDArray[Any]]:
    """Candidates ``(K, n)`` acceptable at the entry; the reason key of each rejected one."""
    why = np.full(len(q), "", dtype=object)
    if not len(q):
        return np.zeros(0, dtype=bool), why
    v = check_all(constraints, q[:, None, :]).arrays()
    bad = v["status"] != "ok"
    why[bad] = v["status"][bad]
    why[why == "joint_limit"] = "outside_limits_at_entry"
    return ~bad, why


def search_constraints(robot: Kinematics, constraints: Any, joint_limits: Any, self_collision: bool) -> tuple:
    """The list of a search: ``constraints``, the robot's (or ``joint_limits``') limits, and a self-collision
    test when ``self_collision`` and the list has none."""
    items = list(resolve_constraints(robot, constraints))
    if joint_limits is not None:
        lo, hi = joint_limits
        items = [c for c in items if not isinstance(c, JointLimits)]
        items.insert(0, JointLimits.of(robot, lower=lo, upper=hi))
    if self_collision and not any(isinstance(c, SelfCollision) for c in items):
        items.append(SelfCollision(robot))
    return tuple(items)


def most_often(constraints: tuple[Any, ...], paths: FloatArray, status: NDArray[Any]) -> dict[str, str]:
    """The joint (or pair of bodies) that removed most candidates, for each constraint status."""
    out: dict[str, str] = {}
    for c in constraints:
        ids = np.flatnonzero(status == c.status)
        if not ids.size or c.status in out:
            continue
        v = c.check(paths[ids]).arrays()
        hit = v["status"] != "ok"
        what = v["joint"][hit] if c.status == "joint_limit" else [" and ".join(b) for b in v["bodies"][hit]]
        if len(what):
            names, counts = np.unique(np.asarray(what, dtype=str), return_counts=True)
            out[c.status] = str(names[int(np.argmax(counts))])
    return out


def objective_score(
    robot: Kinematics, objective: str, timing: Mapping[str, Any] | None
) -> Callable[[FloatArray, FloatArray], FloatArray] | None:
    """``None`` for the loop length, else the cycle time of the loops that passed (checked before any work)."""
    if objective == "length":  # objective and timing keys checked by SearchOptions
        return None
    from repik.trajectory import cycle_times, resolve_limits

    opts = dict(timing or {})
    resolve_limits(robot, **{k: v for k, v in opts.items() if k != "gridpoints"})
    return lambda paths, lengths: cycle_times(robot, paths, mask=np.isfinite(lengths), **opts)
