"""The shortest closed Q-loop tracing an X-loop: the yardstick for every method.

Direct transcription of the repeatable task (eq. 3) with the length of eq. (38), the constraints eliminated,
not penalised: the optimiser walks on the product of the samples' self-motion manifolds
(:mod:`repik.optimal.problem`) by a Riemannian Newton method (:mod:`repik.optimal.descent`), so every iterate
satisfies forward kinematics to the projection tolerance. It is a local method: :func:`optimal_loop` runs it
from several starts (:mod:`repik.optimal.starts`) and keeps the shortest; no result is ever longer than the
loop it started from.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik._validation import check_kinematics, positive_float, positive_int
from repik.constraints import JointLimits, check_all
from repik.constraints.apply import resolve_constraints
from repik.entry.manifold import wrap_entries
from repik.errors import InvalidArgumentError
from repik.families import Family, get_family
from repik.limits import check_optimal, check_samples
from repik.loops import Loop
from repik.optimal.descent import Descent, descend
from repik.optimal.problem import BARRIER_WEIGHT, Problem
from repik.optimal.results import OptimalResult, StartRecord, failed_start
from repik.optimal.starts import DEFAULT_SEARCH_ENTRIES, collect_starts
from repik.robots.base import Kinematics
from repik.status import Status
from repik.task import complete_loop, prepare_loop
from repik.tracking.result import loop_length

__all__ = ["optimal_loop"]
FloatArray = NDArray[np.float64]
Ranked = list[tuple[float, str, FloatArray]]


def optimal_loop(
    robot: Kinematics,
    loop: Loop | ArrayLike,
    *,
    points: int = 360,
    starts: Any = None,
    fix_entry: bool = False,
    family: str | Family = "linear",
    search_entries: int | None = None,
    max_starts: int = 4,
    seed: int = 0,
    gtol: float = 1e-9,
    max_iterations: int = 300,
    tol: float = 1e-12,
    constraints: Any = None,
) -> OptimalResult:
    """Shortest closed Q-loop tracing ``loop`` (a local optimum of eq. 38 subject to eq. 3), by direct transcription.

    A Riemannian Newton descent on the samples' self-motion manifolds from each start; the shortest is returned.

    Parameters
    ----------
    robot : Kinematics
        The arm, redundant.
    loop : Loop or array_like
        The X-loop the optimum traces, or its samples ``(points + 1, m)``.
    points : int
        Equal steps in ``s``: ``points + 1`` samples, the last equal to the first (at least 4).
    starts : array_like or list, optional
        Where the descents start. ``None``: ``search_entries`` random configurations (``seed``; uniform in the
        joint limits, or in ``[-pi, pi)``) projected onto the self-motion manifold at ``x(0)``, those within
        the joint limits each giving two closed loops as an entry does. Entry configurations ``(n,)`` or
        ``(B, n)`` radians (projected onto ``x(0)`` if slightly off): each gives the repeatable loop of the
        section-4 algorithm with ``family`` and its pseudo-inverse loop (eq. 4) closed up by
        :func:`~repik.optimal.starts.close_up`. Closed paths ``(points + 1, n)`` (in a list) or ``(B, points +
        1, n)``, or result objects with a ``path`` (``TrackResult``, ``SolveResult``, ``OptimalResult``): each
        sample is first projected onto its X-loop point. Or a list mixing these.
    fix_entry : bool
        Keep the first sample at the start's entry: the shortest closed loop *through* that entry.
    family : str or Family
        Family of the repeatable loop an entry start gives.
    search_entries : int, optional
        Random entries added to the starts (default 32 without ``starts``, 0 with them).
    max_starts : int
        How many starts are optimised in all: every start given, then the shortest of the search entries' (the
        others are recorded as skipped).
    seed : int
        Seed of the random entries.
    gtol : float
        A descent stops when the projected gradient's 2-norm is at most this.
    max_iterations : int
        Newton iterations per start at most.
    tol : float
        Forward-kinematics tolerance of every sample of every iterate.
    constraints : list, optional
        :mod:`repik.constraints` objects; the robot's joint limits always, unless the list brings a
        :class:`~repik.constraints.JointLimits`. The joint limits are bounds of the optimisation: a start loop
        that leaves them is pushed inside (every sample projected onto its X-loop point within the limits,
        :func:`~repik.optimal.starts.push_inside`), one that cannot be is recorded with the status
        ``joint_limit`` and how far outside it stayed, and a logarithmic barrier of weight
        :data:`~repik.optimal.problem.BARRIER_WEIGHT` keeps every iterate strictly inside
        (:mod:`repik.optimal.problem`). The other constraints are checked on the returned loop.

    Returns
    -------
    OptimalResult
        The shortest loop found (``path``, ``length``, ``closure``; never longer than the loop it started from),
        its periodic joints shifted by whole turns as :func:`~repik.entry.manifold.wrap_entries` places ``q(0)``
        (into ``[-pi, pi)``, or into the joint limits); its optimality measures and a status (``joint_limit``,
        saying so, when no start is left inside the limits; ``self_collision`` or ``collision`` when the loop
        breaks one of the other constraints).

    Raises
    ------
    InvalidArgumentError
        Naming the argument: a bad start, a size the transcription would not fit in memory (checked first).

    Examples
    --------
    >>> import repik
    >>> best = repik.optimal_loop(repik.robots.PlanarArm([1, 1, 1]), repik.loops.Circle((1.5, 0.5), 0.9))
    >>> print(best.status, round(best.length_deg, 1))
    ok 238.1
    """
    t0 = time.perf_counter()
    points, gtol, tol, max_iterations, max_starts = _checked(points, gtol, tol, max_iterations, max_starts)
    search_entries = _search_count(search_entries, starts)
    _check_flags(seed, fix_entry)
    prob, ranked, records, limits, others = _ranked_starts(
        robot, loop, starts, points=points, family=family, search_entries=search_entries, seed=int(seed), tol=tol,
        fix_entry=bool(fix_entry), constraints=constraints,
    )  # fmt: skip
    best = _descend_shortest(prob, ranked, records, max_starts=max_starts, gtol=gtol, max_iterations=max_iterations)
    if best is None:
        return _no_start(prob, records, time.perf_counter() - t0)
    return _result(prob, *best, records, t0, limits=limits, others=others)


def _ranked_starts(
    robot: Kinematics,
    loop: Loop | ArrayLike,
    starts: Any,
    *,
    points: int,
    family: str | Family,
    search_entries: int,
    seed: int,
    tol: float,
    fix_entry: bool,
    constraints: Any,
) -> tuple[Problem, Ranked, list[StartRecord], list[Any], list[Any]]:
    """The transcription of the problem and its starts, shortest first (after the robot, the sizes and the
    constraints are checked): the problem, the ranked starts, the records of the starts already dropped, the
    joint-limit constraint (a list of at most one) and the other constraints."""
    check_kinematics(robot)
    check_optimal("points", points, samples=points + 1, n=robot.n, r=max(robot.n - robot.m, 1))
    if search_entries:
        check_samples("search_entries", search_entries, count=search_entries, n=robot.n, m=robot.m)
    fam = get_family(family)
    cons = resolve_constraints(robot, constraints)
    limits = [c for c in cons if isinstance(c, JointLimits)][:1]
    others = [c for c in cons if not isinstance(c, JointLimits)]
    x = prepare_loop(robot, complete_loop(robot, loop, _entries_of(starts, robot.n)), points)
    if robot.n - robot.m < 1:
        raise InvalidArgumentError("robot", f"is not redundant (n = {robot.n}, m = {robot.m})")
    candidates, records = collect_starts(
        robot, x, starts, family=fam, search_entries=search_entries, seed=seed, tol=tol, limits=limits
    )
    lower, upper = limits[0].bounds if limits else (None, None)
    prob = Problem(robot, x[:-1], fix_entry, tol, lower, upper, BARRIER_WEIGHT if limits else 0.0)
    return prob, _rank(prob, candidates, records), records, limits, others


def _search_count(search_entries: int | None, starts: Any) -> int:
    if search_entries is None:
        return DEFAULT_SEARCH_ENTRIES if starts is None else 0
    return positive_int(search_entries, "search_entries", minimum=0 if starts is not None else 1)


def _checked(
    points: Any, gtol: Any, tol: Any, max_iterations: Any, max_starts: Any
) -> tuple[int, float, float, int, int]:
    """The numeric settings of :func:`optimal_loop`, each checked (the argument named where one is bad)."""
    return (
        positive_int(points, "points", minimum=4),
        positive_float(gtol, "gtol"),
        positive_float(tol, "tol"),
        positive_int(max_iterations, "max_iterations"),
        positive_int(max_starts, "max_starts"),
    )


def _check_flags(seed: Any, fix_entry: Any) -> None:
    positive_int(seed, "seed", minimum=0)
    if not isinstance(fix_entry, (bool, np.bool_)):
        raise InvalidArgumentError("fix_entry", f"expected True or False, got {fix_entry!r}")


def _rank(prob: Problem, candidates: list[tuple[str, FloatArray]], records: list[StartRecord]) -> Ranked:
    """Project every candidate's samples tightly onto the X-loop and sort by length; a candidate whose
    projection fails is recorded in ``records``."""
    S = prob.S
    ranked: Ranked = []
    for label, p in candidates:
        q, ok = prob.project(np.array(p[:S]))
        if prob.fix_entry:
            q[0] = p[0]
        if not ok or not np.all(np.isfinite(q)):
            records.append(failed_start(label, "projection of its samples onto the X-loop did not converge"))
            continue
        if not prob.inside(q):  # the barrier needs a start strictly inside the joint limits
            records.append(failed_start(label, "a sample lies on or outside a joint limit", Status.JOINT_LIMIT))
            continue
        ranked.append((float(loop_length(np.concatenate([q, q[:1]]))), label, q))
    ranked.sort(key=lambda t: t[0])
    return ranked


def _descend_shortest(
    prob: Problem, ranked: Ranked, records: list[StartRecord], *, max_starts: int, gtol: float, max_iterations: int
) -> tuple[Descent, StartRecord] | None:
    """Descend from every start given and from the shortest of the others up to ``max_starts`` starts in all
    (the rest recorded as skipped); the shortest result."""
    best: tuple[Descent, StartRecord] | None = None
    given = sum(1 for _, label, _ in ranked if "search entry" not in label)
    room = max(max_starts - given, 0)
    for L0, label, q in ranked:
        if "search entry" in label and room == 0:
            reason = f"not among the {max_starts} shortest starts"
            records.append(StartRecord(label, "skipped", reason, L0, L0, float("nan"), 0, 0.0))
            continue
        room -= "search entry" in label
        t1 = time.perf_counter()
        d = descend(prob, q, gtol=gtol, max_iterations=max_iterations)
        L = d.geo.length
        if L > L0:  # rounding only: never return a loop longer than its start
            d = Descent(q, d.status, d.reason, d.iterations, prob.evaluate(q), d.min_eig)
            L = L0
        rec = StartRecord(label, d.status, d.reason, L0, L, d.geo.gnorm, d.iterations, time.perf_counter() - t1)
        records.append(rec)
        if best is None or L < best[0].geo.length:
            best = (d, rec)
    return best


def _no_start(prob: Problem, records: list[StartRecord], seconds: float) -> OptimalResult:
    why = "; ".join(f"{r.label}: {r.reason}" for r in records) or "no starts"
    nan = float("nan")
    S, n = prob.S, prob.robot.n
    limited = bool(records) and all(r.status == Status.JOINT_LIMIT for r in records)
    return OptimalResult(
        path=np.full((S + 1, n), np.nan), s=np.linspace(0.0, 1.0, S + 1),
        status=Status.JOINT_LIMIT if limited else Status.NO_START,
        reason=f"no closed loop to start from ({why})", length=nan, closure=nan, closure_max=nan,
        max_tracking_error=nan, max_joint_step=nan, optimality=nan, optimality_max=nan, min_hessian_eigenvalue=nan,
        min_singular_value=nan, iterations=0, time=seconds, fix_entry=prob.fix_entry, within_joint_limits=None,
        start=None, starts=tuple(records),
    )  # fmt: skip


def _result(
    prob: Problem,
    d: Descent,
    rec: StartRecord,
    records: list[StartRecord],
    t0: float,
    *,
    limits: list[Any],
    others: list[Any],
) -> OptimalResult:
    robot = prob.robot
    closed = np.concatenate([d.Q, d.Q[:1]])
    path = closed + (wrap_entries(robot, closed[0]) - closed[0])  # whole turns of the periodic joints
    step = np.abs(np.diff(path, axis=0))
    per_sample = np.linalg.norm(d.geo.G, axis=-1)
    status, reason = d.status, f"{d.reason} (start: {rec.label})"
    v = check_all(others, path)  # collisions are checked on the loop found, the limits are bounds
    if v.status != Status.OK:
        status, reason = Status(v.status), f"{v.reason} (start: {rec.label})"
    return OptimalResult(
        path=path,
        s=np.linspace(0.0, 1.0, prob.S + 1),
        status=status,
        reason=reason,
        length=float(loop_length(path)),
        closure=float(np.linalg.norm(path[-1] - path[0])),
        closure_max=float(np.max(np.abs(path[-1] - path[0]))),
        max_tracking_error=prob.tracking_error(path[:-1]),
        max_joint_step=float(step.max()),
        optimality=d.geo.gnorm,
        optimality_max=float(per_sample.max()),
        min_hessian_eigenvalue=d.min_eig,
        min_singular_value=d.geo.sv_min,
        iterations=d.iterations,
        time=time.perf_counter() - t0,
        fix_entry=prob.fix_entry,
        within_joint_limits=bool(limits[0].within(path).all()) if limits else None,
        start=rec,
        starts=tuple(records),
        min_clearance_m=float(v.min_clearance),
        unchecked=v.note,
        **v.clearances(),
    )


def _entries_of(starts: Any, n: int) -> Any:
    """``starts`` when it holds entry configurations ``(n,)`` or ``(B, n)`` (whose orientation or tool direction a
    position-only loop then holds), else ``None``."""
    if starts is None or (isinstance(starts, (list, tuple)) and any(hasattr(s, "path") for s in starts)):
        return None
    try:
        arr = np.asarray(starts, dtype=np.float64)
    except (TypeError, ValueError):
        return None
    return arr if arr.ndim in (1, 2) and arr.shape[-1] == n else None
