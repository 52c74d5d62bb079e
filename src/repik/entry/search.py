"""The free entry configuration (section 4, outer loop): sampled entries evaluated with the full algorithm
(batched), the best ones refined continuously over the self-motion manifold.

:func:`search` runs three steps:

1. Candidates on the self-motion manifold at ``x(0)``: the ``entries`` given, else ``method="random"`` (inside
   the joint limits from the start, :func:`~repik.entry.manifold.limited_entries`: ``samples`` draws projected
   by a bounded Newton step, or where ``r = 1`` the curve traced by continuation and ``samples`` entries spread
   along it), ``"projection"`` (``samples`` draws projected by plain Newton, the limits checked afterwards) or
   ``"grid"`` (planar arms, ``grid_step_deg``). ``result.sampling`` says which way was used and how many draws
   it needed.
2. Acceptability at the entry (joint limits, self-collision, obstacles); the full algorithm
   (:func:`~repik.solve_many`) on every accepted entry, in chunks of ``chunk``; a loop that breaks a constraint
   is not passed (its status says which: ``joint_limit``, ``self_collision``, ``collision``). The candidates
   are ranked with the collision constraints checked at their samples; the motion between the samples is
   checked on the loops the search returns, best first, and a loop that fails there gives way to the next
   (:mod:`repik.entry.verify`; ``result.between_samples`` counts them).
3. Refinement of the ``refine`` best distinct entries by a batched compass search over the manifold: each
   round moves every centre by +-``step`` along an orthonormal basis of its tangent space (the null space of
   ``J``), projects the moves back onto ``x(0)``, evaluates them all with the full algorithm and keeps an
   improvement; otherwise the step halves, down to ``refine_min_step_deg``.

Constraints: ``constraints`` (a list of :mod:`repik.constraints` objects), the robot's joint limits (or
``joint_limits = (lower, upper)`` in their place) and, with ``self_collision``, a
:class:`~repik.constraints.SelfCollision` of the robot when the list has none (the segment test of a planar
chain; a URDF arm's collision geometry, or a note in ``unchecked`` when it has none).

Objectives: ``"length"`` (eq. 38) or ``"cycle-time"``, the time-optimal periodic cycle of the loop under the rate
limits (:func:`~repik.trajectory.cycle_times` with the ``timing`` options ``vmax``, ``amax``, ``max_tool_speed``,
``gridpoints``; about 0.1-0.3 s per passed entry on top of the algorithm). ``family="all"``: every candidate (and
every move of the refinement) runs with each of the four families and keeps its shortest acceptable loop, so the
search also chooses the family per entry (four times the work). ``polish``: the best loop's augmenting function
then gets the coefficients that minimise its length (:func:`~repik.entry.polish_coefficients`: BFGS from the fit
of eq. (24), the entry and the family kept, or the family ``polish_family`` started from a linear loop;
``result.polish`` says what it gave); objective ``"length"`` only.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik.algorithm import BatchSolveResult, SolveResult
from repik.constraints import JointLimits
from repik.entry.evaluate import ALL_FAMILIES, entry_filter, evaluate, most_often, objective_score, search_constraints
from repik.entry.manifold import (
    EntrySet,
    given_entries,
    grid_entries,
    joint_limit_arrays,
    limited_entries,
    random_entries,
)
from repik.entry.polish import polish_coefficients
from repik.entry.refine import distinct, refine_entries
from repik.entry.result import SearchResult
from repik.entry.verify import Verifier, samples_only
from repik.errors import InvalidArgumentError
from repik.families import FAMILIES, get_family
from repik.limits import tracking_batch_limit
from repik.loops import Loop
from repik.options import AlgorithmOptions, SearchOptions, TrackerOptions, split_search_options
from repik.robots.base import Kinematics
from repik.robots.planar import PlanarArm
from repik.task import prepare_loop

FloatArray = NDArray[np.float64]


def search(
    robot: Kinematics,
    loop: Loop,
    *,
    entries: EntrySet | ArrayLike | None = None,
    joint_limits: Any = None,
    constraints: Any = None,
    progress: Callable[[str, int, int], None] | None = None,
    options: SearchOptions | None = None,
    tracker: TrackerOptions | None = None,
    algorithm: AlgorithmOptions | None = None,
    **overrides: Any,
) -> SearchResult:
    """Free entry configuration: the outer loop of section 4 (its three steps, the constraints, objectives,
    families and polish: see :mod:`repik.entry.search`).

    The search's own options are the fields of one :class:`~repik.SearchOptions` (``options=``) or the same
    names as keywords (``samples=50``), which override it. Tracker and algorithm options as for
    :func:`~repik.solve` (objects or their fields by keyword); every candidate runs with the same ones.

    Parameters
    ----------
    robot, loop
        The arm and the closed task-space loop.
    entries
        Candidate entries ``(B, n)`` (projected onto ``x(0)``) or an :class:`~repik.entry.EntrySet`; ``None``
        draws them with ``method``.
    joint_limits
        ``(lower, upper)`` in place of the robot's own limits.
    constraints
        Further :mod:`repik.constraints` objects checked along every loop.
    progress
        ``progress(stage, done, total)``, called as work completes.
    options, tracker, algorithm
        :class:`~repik.SearchOptions`, :class:`~repik.TrackerOptions`, :class:`~repik.AlgorithmOptions`.
    **overrides
        Fields of any of the three options objects by name.

    Returns
    -------
    SearchResult
        The best and worst loops, the counts of the candidates and why each was rejected.

    Raises
    ------
    InvalidArgumentError
        A bad argument or option (named), before any work.

    Examples
    --------
    >>> import repik
    >>> found = repik.search(repik.robots.PlanarArm([1, 1, 1]), repik.loops.Circle((1.5, 0.5), 0.9), samples=60,
    ...                    refine=0)
    >>> found.passed > 0, found.best.closure_deg < 1e-9
    (True, True)
    """
    t0 = time.perf_counter()
    o, topts, aopts = split_search_options(overrides, options=options, tracker=tracker, algorithm=algorithm)
    _check_options(robot, entries, joint_limits, o)
    score = objective_score(robot, o.objective, o.timing)
    x = prepare_loop(robot, loop, topts.points)
    entry_set = _candidates(
        robot, x[0], entries, method=o.method, samples=o.samples, seed=o.seed, step_deg=o.grid_step_deg,
        limits=joint_limits,
    )  # fmt: skip
    cons = search_constraints(robot, constraints, joint_limits, o.self_collision)
    quick, deferred = samples_only(cons)
    accepted_mask, entry_why = entry_filter(quick, entry_set.q)
    q_acc = entry_set.q[accepted_mask]
    opts = {"family": o.family, "constraints": quick, "solve_options": {"tracker": topts, "algorithm": aopts},
            "score": score}  # fmt: skip
    chunk = _chunk_size(robot, x, o.family, aopts, o.chunk)
    lengths, status, reason, batches = _evaluate_all(robot, loop, q_acc, chunk, opts, progress)
    values = lengths
    if score is not None:  # the objective is the cycle time: the loop lengths of the same entries
        lengths = np.where(np.isfinite(values), np.concatenate([r.length for _, r in batches]), np.nan)
    refiner = _Refiner(
        robot, loop, x[0], q_acc, batches, int(np.sum(np.isfinite(values))), o.refine, np.deg2rad(o.refine_step_deg),
        np.deg2rad(o.refine_min_step_deg), o.refine_rounds, progress, opts,
    )  # fmt: skip
    verify = Verifier(cons, deferred, (values, lengths), status, reason, lambda i: _pick(batches, i))
    chosen = _choose(refiner, verify, values, lengths, score)
    best, polished = chosen.best, None
    if o.polish and best is not None:
        best, polished = polish_coefficients(
            robot, x, best, tracker=topts, family=o.polish_family, constraints=cons, region_size=aopts.region_size
        )
    passed = int(np.sum(np.isfinite(values)))
    return SearchResult(
        rejected=_rejected(entry_set, accepted_mask, entry_why, status, values),
        most_often={} if passed else _most_often_all(quick, batches, status, entry_set.q, entry_why),
        unchecked="; ".join(getattr(c, "note", "") for c in cons if getattr(c, "note", "")),
        best=best, worst=chosen.worst, generated=entry_set.generated, accepted=int(accepted_mask.sum()),
        passed=passed, entries=q_acc, lengths=lengths, status=status, reason=reason, refinement=chosen.refinement,
        evaluations=len(q_acc) + chosen.evaluations, seconds=time.perf_counter() - t0,
        batch=batches[0][1] if len(batches) == 1 and isinstance(batches[0][1], BatchSolveResult) else None,
        objective=o.objective, values=values, shortest=best if o.polish else chosen.shortest, polish=polished,
        sampling={"method": entry_set.method, "candidates": entry_set.generated, **entry_set.info},
        between_samples=verify.summary(),
    )  # fmt: skip


@dataclass(frozen=True)
class _Chosen:
    """The loops a search returns, checked between their samples, and what their refinement cost."""

    best: SolveResult | None
    worst: SolveResult | None
    shortest: SolveResult | None
    refinement: list[dict[str, Any]]
    evaluations: int


def _choose(refiner: _Refiner, verify: Verifier, values: FloatArray, lengths: FloatArray, score: Any) -> _Chosen:
    """The worst passed candidate, the best after refinement and, for the cycle-time objective, the shortest
    loop refined the same way; each checked between its samples (the next in the ranking where it fails)."""
    worst = verify.ranked(values, largest=True)
    if worst is None:
        return _Chosen(None, None, None, [], 0)
    refiner.passed = int(np.sum(np.isfinite(values)))
    refined, refinement, evaluations = refiner.best(values, score, "best_length_deg" if score is None else
                                                    "best_cycle_time_s")  # fmt: skip
    best = verify.loop(refined) or verify.ranked(values)
    shortest = best
    if score is not None:  # the best entry of the other objective too, for comparison
        refined, _, more = refiner.best(lengths, None, "best_length_deg")
        evaluations += more
        shortest = verify.loop(refined) or verify.ranked(lengths)
    return _Chosen(best, worst, shortest, refinement, evaluations)


def _check_options(robot: Kinematics, entries: Any, joint_limits: Any, o: SearchOptions) -> None:
    """What the options need of the robot, checked before any work: a planar arm for the grid, the polish
    family, the joint limits given."""
    if o.method == "grid" and entries is None and not isinstance(robot, PlanarArm):
        raise InvalidArgumentError("method", "grid entries need a planar arm; use method='random' for other robots")
    check_polish_family(o.polish, o.polish_family, o.family)
    joint_limit_arrays(robot, joint_limits)


def check_polish_family(polish: bool, polish_family: str | None, family: Any) -> None:
    """``polish_family`` before any work: a known family, with ``polish``, from a linear search (or its own)."""
    if polish_family is None:
        return
    if not polish:
        raise InvalidArgumentError("polish_family", "is used only together with polish")
    try:
        name = get_family(polish_family).name
    except InvalidArgumentError as exc:
        raise InvalidArgumentError("polish_family", exc.message) from None
    if family not in ("linear", name):
        raise InvalidArgumentError(
            "polish_family", f"starts from the loops of family 'linear' (or {name!r}), not of {family!r}"
        )


def _candidates(
    robot: Kinematics,
    x0: FloatArray,
    entries: Any,
    *,
    method: str,
    samples: int,
    seed: int,
    step_deg: float,
    limits: Any,
) -> EntrySet:
    """Step 1: the candidates on the self-motion manifold at ``x(0)`` (given, drawn inside the limits, plain
    projected draws or the paper's grid)."""
    if entries is None and method == "random":
        entry_set = limited_entries(robot, x0, samples=samples, seed=seed, joint_limits=limits)
        if len(entry_set) == 0:  # nothing inside the limits: plain draws, to say which joint keeps them out
            plain = random_entries(robot, x0, samples=samples, seed=seed)
            info = {**entry_set.info, "method": "projection", "fallback": "no draw reached x(0) inside the limits"}
            entry_set = EntrySet(plain.q, plain.generated, "projection", info)
    elif entries is None and method == "projection":
        entry_set = random_entries(robot, x0, samples=samples, seed=seed)
    elif entries is None:
        try:
            entry_set = grid_entries(cast(PlanarArm, robot), x0, step_deg=step_deg)  # search() checked it is one
        except InvalidArgumentError as exc:
            if exc.argument != "step_deg":
                raise
            raise InvalidArgumentError("grid_step_deg", exc.message) from None
    elif isinstance(entries, EntrySet):
        entry_set = entries
    else:
        entry_set = given_entries(robot, x0, entries)
    if len(entry_set) == 0:
        raise InvalidArgumentError("entries", "the candidate set is empty (x(0) unreachable, or no sample converged)")
    return entry_set


def _chunk_size(robot: Kinematics, x: FloatArray, family: Any, aopts: AlgorithmOptions, asked: int) -> int:
    """The chunks of the batched evaluation: as large as asked, and as memory allows."""
    every = isinstance(family, str) and family == ALL_FAMILIES
    features = max(get_family(f).n_features(robot.n) for f in (FAMILIES if every else [family]))
    fits = tracking_batch_limit(
        samples=x.shape[0], n=robot.n, d=x.shape[-1], region=aopts.region_size, r=robot.n - robot.m,
        features=features, iterations=aopts.max_iterations,
    )  # fmt: skip
    if every:
        fits = max(1, fits // len(FAMILIES))  # the runs of every family are held together
    return min(asked, fits)


def _rejected(
    entry_set: EntrySet, accepted: NDArray[np.bool_], entry_why: NDArray[Any], status: NDArray[Any], values: FloatArray
) -> dict[str, int]:
    """Candidates dropped, by reason: with the passed ones they add up to ``generated``."""
    rejected = {"unreachable_or_duplicate": entry_set.generated - len(entry_set)}
    for key in entry_why[~accepted]:
        rejected[key] = rejected.get(key, 0) + 1
    for key in status[~np.isfinite(values)]:
        key = str(key) if key != "ok" else "timing_failed"  # a closed loop without a time law (cycle-time)
        rejected[key] = rejected.get(key, 0) + 1
    return {k: v for k, v in rejected.items() if v}


def _most_often_all(
    cons: tuple[Any, ...], batches: list[tuple[int, Any]], status: NDArray[Any], q: FloatArray, entry_why: NDArray[Any]
) -> dict[str, str]:
    """When nothing passed: the joint or pair of bodies behind each reason, at the entry and along the loops."""
    paths = np.concatenate([np.asarray(r.track.path) for _, r in batches]) if batches else np.zeros((0, 1, 1))
    most = most_often(cons, paths, status)
    limits = [c for c in cons if isinstance(c, JointLimits)]
    outside = entry_why == "outside_limits_at_entry"
    if limits and np.any(outside):
        v = limits[0].check(q[outside][:, None, :]).arrays()
        names, counts = np.unique(v["joint"].astype(str), return_counts=True)
        most["outside_limits_at_entry"] = str(names[int(np.argmax(counts))])
    return most


def _evaluate_all(
    robot: Kinematics, loop: Any, q: FloatArray, chunk: int, opts: dict[str, Any], progress: Any
) -> tuple[FloatArray, NDArray[Any], NDArray[Any], list[tuple[int, Any]]]:
    """Step 2: the full algorithm on every accepted candidate, in chunks: the objective, status and reason of
    each, and the batch results with their first index."""
    values = np.full(len(q), np.nan)
    status = np.full(len(q), "", dtype=object)
    reason = np.full(len(q), "", dtype=object)
    batches: list[tuple[int, Any]] = []
    for start in range(0, len(q), chunk):
        part = q[start : start + chunk]
        res, v, st, why = evaluate(robot, loop, part, **opts)
        values[start : start + len(part)] = v
        status[start : start + len(part)] = st
        reason[start : start + len(part)] = why
        batches.append((start, res))
        if progress is not None:
            progress("entries", min(start + chunk, len(q)), len(q))
    return values, status, reason, batches


def _pick(batches: list[tuple[int, Any]], i: int) -> SolveResult:
    """The result of accepted candidate ``i``."""
    for start, res in batches:
        if start <= i < start + len(res):
            return res[i - start]
    raise IndexError(i)


@dataclass
class _Refiner:
    """Step 3: the entry of lowest objective, refined over the manifold from the best distinct candidates."""

    robot: Kinematics
    loop: Any
    x0: FloatArray
    q: FloatArray
    batches: list[tuple[int, Any]]
    passed: int
    count: int
    step: float
    min_step: float
    rounds: int
    progress: Any
    opts: dict[str, Any]

    def best(self, v: FloatArray, score: Any, label: str) -> tuple[SolveResult, list[dict[str, Any]], int]:
        order = np.argsort(np.where(np.isfinite(v), v, np.inf))
        found = _pick(self.batches, int(order[0]))
        if not self.count:
            return found, [], 0
        centres = distinct(self.q[order[: self.passed]], self.count)
        ref, value, history, n_eval = refine_entries(
            self.robot,
            self.loop,
            self.x0,
            centres,
            np.array([v[np.flatnonzero((self.q == c).all(-1))[0]] for c in centres]),
            step=self.step,
            min_step=self.min_step,
            rounds=self.rounds,
            progress=self.progress,
            label=label,
            **{**self.opts, "score": score},
        )
        return (ref if ref is not None and value < v[order[0]] else found), history, n_eval
