"""The starts of :func:`~repik.optimal.optimal_loop`: closed loops built from entry configurations (the
section-4 algorithm and pseudo-inverse loops closed up), from given paths, and from random entries."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik._validation import as_float_array
from repik.algorithm import solve_many
from repik.entry.acceptability import check_configurations
from repik.entry.manifold import limited_entries, random_entries
from repik.errors import InvalidArgumentError
from repik.families import Family
from repik.optimal.results import StartRecord, failed_start
from repik.robots.base import Kinematics
from repik.status import Status
from repik.task import prepare_q_init, project_to_task
from repik.tracking.trackers import track_pinv

__all__ = ["DEFAULT_SEARCH_ENTRIES", "START_LIMIT", "close_up", "collect_starts", "read_starts", "start_entries"]

FloatArray = NDArray[np.float64]

#: random entries of the automatic start search
DEFAULT_SEARCH_ENTRIES = 32
#: a start sample farther than this from its X-loop point (task units) is bad input, not projected
START_LIMIT = 0.1


def close_up(robot: Kinematics, x: ArrayLike, path: ArrayLike) -> tuple[FloatArray, NDArray[np.bool_]]:
    """Close an open Q-loop ``(..., S + 1, n)`` (e.g. a pseudo-inverse loop) over samples ``x`` ``(S + 1, d)``:
    subtract the drift linearly, ``q_k - (k / S) (q_S - q_0)``, and project every sample back onto
    ``k(q) = x_k`` by pseudo-inverse Newton (eq. 4). Returns the closed loops ``(..., S + 1, n)`` (last sample
    exactly the first) and a mask of those whose projection converged."""
    path = np.asarray(path, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    S = path.shape[-2] - 1
    w = (np.arange(S + 1) / S)[:, None]
    blended = path - w * (path[..., -1:, :] - path[..., :1, :])
    finite = np.all(np.isfinite(path), axis=(-1, -2))  # a failed run (NaN samples) is not closed up
    q = np.full(path.shape[:-2] + (S, path.shape[-1]), np.nan)
    ok = np.zeros(path.shape[:-2], dtype=bool)
    if np.any(finite):
        q[finite], conv = project_to_task(robot, blended[finite][..., :-1, :], x[:-1], tol=1e-12, max_iterations=50)
        ok[finite] = np.all(conv, axis=-1)
    closed = np.concatenate([q, q[..., :1, :]], axis=-2)
    return closed, ok


def read_starts(starts: Any, n: int, S: int) -> tuple[list[FloatArray], list[FloatArray]]:
    """Split ``starts`` into entry configurations ``(n,)`` and paths ``(S + 1, n)`` or ``(S, n)``."""
    if isinstance(starts, (list, tuple)):
        items = list(starts)
    else:
        items = [starts]
    entries: list[FloatArray] = []
    paths: list[FloatArray] = []
    for item in cast(list[Any], items):  # arrays, or results with a path
        from_result = hasattr(item, "path") and not isinstance(item, np.ndarray)
        arr = as_float_array(cast(Any, item).path if from_result else item, "starts", last_dim=n, min_ndim=1)
        if arr.ndim == 1:
            entries.append(arr)
        elif arr.ndim == 2 and not from_result and not isinstance(starts, (list, tuple)):
            if arr.shape[0] == S + 1 and np.allclose(arr[0], arr[-1]):
                raise InvalidArgumentError(
                    "starts",
                    f"an array of shape {arr.shape} is read as entry configurations but looks like a path; "
                    "pass paths in a list ([path]) or as a (B, points + 1, n) array",
                )
            entries.extend(arr)
        elif arr.ndim == 2:
            if arr.shape[0] == S + 1 or arr.shape[0] == S:
                paths.append(arr)
            elif from_result:
                raise InvalidArgumentError(
                    "starts", f"a result with {arr.shape[0]} samples does not match points = {S} ({S + 1} samples)"
                )
            else:
                entries.extend(arr)
        elif arr.ndim == 3:
            if arr.shape[1] not in (S, S + 1):
                raise InvalidArgumentError(
                    "starts", f"paths of shape {arr.shape[1:]} do not match points = {S} (expected {S + 1} samples)"
                )
            paths.extend(arr)
        else:
            raise InvalidArgumentError("starts", f"expected entries (n,), (B, n) or paths (S + 1, n), got {arr.shape}")
    return entries, paths


def _fmt(q: FloatArray) -> str:
    return "(" + ", ".join(f"{v:.1f}" for v in np.rad2deg(q)) + ")"


def _starts_from_entries(
    robot: Kinematics,
    x: FloatArray,
    entries: FloatArray,
    family: Family,
    labels: Sequence[str],
    limits: Sequence[Any] = (),
) -> tuple[list[tuple[str, FloatArray]], list[StartRecord]]:
    """Closed loops from entry configurations ``(B, n)``: the section-4 algorithm with ``family`` and the
    pseudo-inverse loop closed up (:func:`close_up`)."""
    good: list[tuple[str, FloatArray]] = []
    failed: list[StartRecord] = []
    sol = solve_many(robot, x, entries, family=family, constraints=limits)
    status = np.asarray(sol.status).astype(str)
    for i in range(len(entries)):
        label = f"{family.name} from {labels[i]}"
        if bool(sol.ok[i]):
            good.append((label, sol.track.path[i]))
        elif status[i] == Status.JOINT_LIMIT:  # a closed loop that leaves the limits: the closest there is
            _push(robot, x, sol.track.path[i], label, limits, good, failed)
        else:
            failed.append(failed_start(label, str(np.asarray(sol.track.reason)[i]), str(sol.status[i])))
    pinv = track_pinv(robot, x, entries, constraints=limits)
    closed, ok = close_up(robot, x, pinv.path)
    pinv_status = np.asarray(pinv.status).astype(str)
    for i in range(len(entries)):
        label = f"pinv closed up from {labels[i]}"
        if pinv_status[i] == Status.OK and ok[i]:
            good.append((label, closed[i]))
        elif pinv_status[i] == Status.JOINT_LIMIT and ok[i]:
            _push(robot, x, closed[i], label, limits, good, failed)
        else:
            bad = pinv_status[i] != Status.OK
            why = str(np.asarray(pinv.reason)[i]) if bad else "closing projection did not converge"
            failed.append(failed_start(label, why, pinv_status[i] if bad else "failed"))
    return good, failed


#: how far inside its limits a pushed loop's samples are placed (radians): the barrier needs them strictly inside
PUSH_MARGIN = 1e-4


def push_inside(
    robot: Kinematics, x: FloatArray, path: FloatArray, lower: FloatArray, upper: FloatArray
) -> tuple[FloatArray, float]:
    """A closed loop ``(S + 1, n)`` that leaves the joint limits pushed inside them: every sample projected onto
    its X-loop point by the bounded Newton step of :mod:`repik.entry.bounded` within the limits less
    :data:`PUSH_MARGIN`, from the sample clamped into them. Returns the loop and the largest task error left
    (0 where every sample converged)."""
    from repik.entry.bounded import project_within_limits

    lo = np.where(np.isfinite(lower), lower + PUSH_MARGIN, lower)
    hi = np.where(np.isfinite(upper), upper - PUSH_MARGIN, upper)
    S = x.shape[0] - 1
    q, ok = project_within_limits(robot, path[:S], x[:S], lo, hi, tol=1e-12, max_iterations=200)
    miss = float(np.max(np.linalg.norm(robot.task_error(x[:S], robot.fk(q)), axis=-1)))
    return np.concatenate([q, q[:1]]), 0.0 if ok.all() else miss


def _push(
    robot: Kinematics,
    x: FloatArray,
    path: FloatArray,
    label: str,
    limits: Sequence[Any],
    good: list[tuple[str, FloatArray]],
    failed: list[StartRecord],
) -> None:
    """The start ``label`` from ``path`` pushed inside the limits (:func:`push_inside`), or a record saying how
    far outside it stays."""
    lower, upper = limits[0].bounds
    outside = float(np.rad2deg(np.nanmax(np.maximum(lower - path, path - upper))))
    pushed, miss = push_inside(robot, x, path, lower, upper)
    if miss == 0.0:
        good.append((f"{label}, pushed inside the joint limits (it left them by {outside:.2f} deg)", pushed))
    else:
        why = (
            f"leaves the joint limits by {outside:.2f} deg at most; pushed inside them it misses the X-loop by "
            f"{miss:.3g}"
        )
        failed.append(failed_start(label, why, Status.JOINT_LIMIT))


def start_entries(robot: Kinematics, x0: ArrayLike, *, count: int, seed: int) -> FloatArray:
    """Random entry configurations for the optimum's starts: for a robot with joint limits drawn inside them
    (:func:`~repik.entry.manifold.limited_entries`), else :func:`~repik.entry.manifold.random_entries`
    (``count`` draws, fixed ``seed``, projected onto ``x(0)``, periodic joints wrapped, duplicates removed); only
    those within the robot's joint limits are kept."""
    if getattr(robot, "joint_limits", None) is not None:  # drawn inside the limits from the start
        found = limited_entries(robot, x0, samples=count, seed=seed).q
        if len(found):
            found, _ = project_to_task(robot, found, x0, tol=1e-12, max_iterations=5)
    else:
        found = random_entries(robot, x0, samples=count, seed=seed, tol=1e-12).q
    if len(found) and getattr(robot, "joint_limits", None) is not None:
        found = found[check_configurations(robot, found, self_collision=False)[0]]
    return found


def collect_starts(
    robot: Kinematics,
    x: FloatArray,
    starts: Any,
    *,
    family: Family,
    search_entries: int,
    seed: int,
    tol: float,
    limits: Sequence[Any] = (),
) -> tuple[list[tuple[str, FloatArray]], list[StartRecord]]:
    """The candidate closed loops ``(label, path (S + 1, n))`` for the X-loop samples ``x`` ``(S + 1, d)``,
    and the records of the starts that gave none. ``limits`` (a ``JointLimits`` in a list, or empty): an
    entry outside them gives no start (recorded with the status ``joint_limit``), a loop that leaves them
    neither."""
    S, n = x.shape[0] - 1, robot.n
    entry_list, paths = ([], []) if starts is None else read_starts(starts, n, S)
    entries = np.empty((0, n))
    if entry_list:
        try:
            entries = prepare_q_init(robot, x[0], np.asarray(entry_list), tol=tol)
        except InvalidArgumentError as exc:
            raise InvalidArgumentError("starts", f"entry configurations: {exc.message}") from None
    labels = [f"entry {_fmt(q)}" for q in entries]
    if search_entries:
        found = start_entries(robot, x[0], count=search_entries, seed=seed)
        labels += [f"search entry {i} {_fmt(q)}" for i, q in enumerate(found)]
        entries = np.concatenate([entries, found])
    candidates: list[tuple[str, FloatArray]] = []
    records: list[StartRecord] = []
    if len(entries) and limits:
        inside = limits[0].within(entries)
        records += [failed_start(lab, "entry outside the joint limits", Status.JOINT_LIMIT)
                    for lab, ok in zip(labels, inside, strict=True) if not ok]  # fmt: skip
        labels = [lab for lab, ok in zip(labels, inside, strict=True) if ok]
        entries = entries[inside]
    if len(entries):
        good, failed = _starts_from_entries(robot, x, entries, family, labels, limits)
        candidates, records = good, records + failed
    if search_entries and not any(label.startswith("search entry") for label in labels):
        why = f"none of {search_entries} random configurations reaches x(0) within the joint limits"
        records.append(failed_start("search entries", why))
    for i, p in enumerate(paths):
        candidates.append((f"path {i}", _checked_path(robot, x, p, i)))
    return candidates, records


def _checked_path(robot: Kinematics, x: FloatArray, p: FloatArray, i: int) -> FloatArray:
    """A given path ``(S + 1, n)`` or ``(S, n)`` as a closed loop ``(S + 1, n)``; one that misses the X-loop or
    is not closed is bad input."""
    S = x.shape[0] - 1
    q = p[:S]
    miss = np.linalg.norm(robot.task_error(x[:S], robot.fk(q)), axis=-1)
    if np.max(miss) > START_LIMIT:
        k = int(np.argmax(miss))
        raise InvalidArgumentError(
            "starts", f"path {i} misses the X-loop by {miss[k]:.3g} at sample {k}: not a loop of this X-loop"
        )
    if p.shape[0] == S + 1 and not np.allclose(p[0], p[-1], atol=1e-6):
        raise InvalidArgumentError(
            "starts", f"path {i} is not closed (|q(1) - q(0)| = {np.abs(p[-1] - p[0]).max():.3g})"
        )
    return np.concatenate([q, q[:1]])
