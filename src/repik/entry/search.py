"""The free entry configuration (section 4, outer loop): sampled entries evaluated with the full algorithm
(batched), the best ones refined continuously over the self-motion manifold.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik._validation import positive_float, positive_int
from repik.algorithm import BatchSolveResult, SolveResult
from repik.constraints import JointLimits
from repik.entry.evaluate import ALL_FAMILIES, entry_filter, evaluate, most_often, objective_score, search_constraints
from repik.entry.manifold import (
    EntrySet,
    given_entries,
    grid_entries,
    joint_limit_arrays,
    random_entries,
)
from repik.entry.polish import polish_coefficients
from repik.entry.refine import distinct, refine_entries
from repik.entry.result import SearchResult
from repik.errors import InvalidArgumentError
from repik.families import FAMILIES, get_family
from repik.limits import tracking_batch_limit
from repik.loops import Loop
from repik.options import AlgorithmOptions, TrackerOptions, split_options
from repik.robots.base import Kinematics
from repik.robots.planar import PlanarArm
from repik.task import prepare_loop

FloatArray = NDArray[np.float64]


def search(
    robot: Kinematics,
    loop: Loop,
    *,
    family: str = "linear",
    entries: EntrySet | ArrayLike | None = None,
    method: str = "random",
    samples: int = 300,
    seed: int = 0,
    grid_step_deg: float = 30.0,
    refine: int = 6,
    refine_rounds: int = 40,
    refine_step_deg: float = 8.0,
    refine_min_step_deg: float = 0.05,
    joint_limits: Any = None,
    self_collision: bool = True,
    constraints: Any = None,
    chunk: int = 2000,
    progress: Callable[[str, int, int], None] | None = None,
    tracker: TrackerOptions | None = None,
    algorithm: AlgorithmOptions | None = None,
    objective: str = "length",
    timing: dict[str, Any] | None = None,
    polish: bool = False,
    polish_family: str | None = None,
    **overrides: Any,
) -> SearchResult:
    """Free entry configuration: the outer loop of section 4.

    1. Candidates on the self-motion manifold at ``x(0)``: ``entries`` when given, else ``method="random"``
       (``samples`` draws projected by Newton, any robot) or ``"grid"`` (planar arms, ``grid_step_deg``).
    2. Acceptability at the entry (joint limits, self-collision, obstacles); the full algorithm
       (:func:`solve_many`) on every accepted entry, in chunks of ``chunk``; a loop that breaks a constraint
       anywhere is not passed (its status says which: ``joint_limit``, ``self_collision``, ``collision``).

    Constraints: ``constraints`` (a list of :mod:`repik.constraints` objects), the robot's joint limits (or
    ``joint_limits = (lower, upper)`` in their place) and, with ``self_collision``, a
    :class:`~repik.constraints.SelfCollision` of the robot when the list has none (the segment test of a
    planar chain; a URDF arm's collision geometry, or a note in ``unchecked`` when it has none).
    3. Refinement of the ``refine`` best distinct entries by a batched compass search over the manifold:
       each round moves every centre by +-``step`` along an orthonormal basis of its tangent space (the null
       space of ``J``), projects the moves back onto ``x(0)``, evaluates them all with the full algorithm and
       keeps an improvement; otherwise the step halves, down to ``refine_min_step_deg``.

    ``objective``: ``"length"`` (eq. 38) or ``"cycle-time"``, the time-optimal periodic cycle of the loop under
    the rate limits (:func:`~repik.trajectory.cycle_times` with the ``timing`` options ``vmax``, ``amax``,
    ``max_tool_speed``, ``gridpoints``; about 0.1-0.3 s per passed entry on top of the algorithm).
    ``family="all"``: every candidate (and every move of the refinement) runs with each of the four families
    and keeps its shortest acceptable loop, so the search also chooses the family per entry (four times the
    work). ``polish``: the best loop's augmenting function then gets the coefficients that minimise its length
    (:func:`~repik.entry.polish.polish_coefficients`: BFGS from the fit of eq. (24), the entry and the family
    kept, or the family ``polish_family`` started from a linear loop; ``result.polish`` says what it gave);
    objective ``"length"`` only. ``progress(stage, done, total)``
    is called as work completes. Tracker and algorithm options as for
    :func:`~repik.solve` (objects or their fields by keyword); every candidate runs with the same ones.

    Parameters
    ----------
    robot : Kinematics
        The arm.
    loop : Loop
        The closed task loop.
    family : str
        The augmenting family, or ``"all"`` to choose it per entry.
    entries : EntrySet or array_like, optional
        Candidate entries ``(K, n)`` radians in place of sampled ones.
    method : str
        ``"random"`` or ``"grid"`` (planar arms).
    samples : int
        Random draws.
    seed : int
        Seed of the draws.
    grid_step_deg : float
        Grid step, degrees.
    refine : int
        Best distinct entries refined (0: none).
    refine_rounds : int
        Compass-search rounds at most.
    refine_step_deg : float
        First step of the compass search, degrees.
    refine_min_step_deg : float
        Smallest step, degrees.
    joint_limits : tuple, optional
        ``(lower, upper)`` radians in place of the robot's limits.
    self_collision : bool
        Check self-collision when ``constraints`` has no :class:`~repik.constraints.SelfCollision`.
    constraints : list, optional
        :mod:`repik.constraints` objects.
    chunk : int
        Entries per batch of the algorithm.
    progress : callable, optional
        ``progress(stage, done, total)``.
    tracker : TrackerOptions, optional
        Sampling and Newton settings.
    algorithm : AlgorithmOptions, optional
        Region, stop rule and alignment settings.
    objective : str
        ``"length"`` or ``"cycle-time"``.
    timing : dict, optional
        Options of the cycle-time objective (``vmax``, ``amax``, ``max_tool_speed``, ``gridpoints``).
    polish : bool
        Choose the best loop's coefficients for length afterwards.
    polish_family : str, optional
        The family of the polish (default: ``family``).
    **overrides : Any
        Option fields by keyword, as for :func:`~repik.solve`.

    Returns
    -------
    SearchResult
        The best and worst loops, the counts and the reasons candidates were rejected.

    Raises
    ------
    InvalidArgumentError
        For a bad argument, named (sizes checked against memory before any work).

    Examples
    --------
    >>> import repik
    >>> found = repik.search(repik.PlanarArm([1, 1, 1]), repik.Circle((1.5, 0.5), 0.9), samples=60, refine=0)
    >>> found.passed > 0, found.best.closure_deg < 1e-9
    (True, True)
    """
    t0 = time.perf_counter()
    topts, aopts = split_options(overrides, tracker=tracker, algorithm=algorithm, where="search")
    samples = positive_int(samples, "samples")
    seed = positive_int(seed, "seed", minimum=0)
    grid_step_deg = positive_float(grid_step_deg, "grid_step_deg")
    if method not in ("random", "grid"):
        raise InvalidArgumentError("method", f"expected 'random' or 'grid', got {method!r}")
    if method == "grid" and entries is None and not isinstance(robot, PlanarArm):
        raise InvalidArgumentError("method", "grid entries need a planar arm; use method='random' for other robots")
    if polish and objective != "length":
        raise InvalidArgumentError(
            "polish", f"polishes the loop length; it needs objective 'length', not {objective!r}"
        )
    check_polish_family(polish, polish_family, family)
    solve_options: dict[str, Any] = {"tracker": topts, "algorithm": aopts}
    joint_limit_arrays(robot, joint_limits)  # checked before any work
    score = objective_score(robot, objective, timing)
    x = prepare_loop(robot, loop, topts.points)
    x0 = x[0]
    entry_set = _candidates(robot, x0, entries, method=method, samples=samples, seed=seed, step_deg=grid_step_deg)
    refine = positive_int(refine, "refine", minimum=0)
    chunk = _chunk_size(robot, x, family, aopts, positive_int(chunk, "chunk"))
    cons = search_constraints(robot, constraints, joint_limits, self_collision)
    accepted_mask, entry_why = entry_filter(cons, entry_set.q)
    q_acc = entry_set.q[accepted_mask]
    opts = {"family": family, "constraints": cons, "solve_options": solve_options, "score": score}
    lengths, status, reason, batches = _evaluate_all(robot, loop, q_acc, chunk, opts, progress)
    evaluations = len(q_acc)
    values = lengths
    if score is not None:  # the objective is the cycle time: the loop lengths of the same entries
        lengths = np.where(np.isfinite(values), np.concatenate([r.length for _, r in batches]), np.nan)
    passed = int(np.sum(np.isfinite(values)))
    refiner = _Refiner(
        robot, loop, x0, q_acc, batches, passed, refine, np.deg2rad(refine_step_deg),
        np.deg2rad(refine_min_step_deg), refine_rounds, progress, opts,
    )  # fmt: skip
    best = worst = shortest = None
    refinement: list[dict[str, Any]] = []
    if passed:
        worst = _pick(batches, int(np.nanargmax(values)))
        best, refinement, n_eval = refiner.best(
            values, score, "best_length_deg" if score is None else "best_cycle_time_s"
        )
        evaluations += n_eval
        shortest = best
        if score is not None:  # the best entry of the other objective too, for comparison
            shortest, _, n_eval = refiner.best(lengths, None, "best_length_deg")
            evaluations += n_eval
    polished = None
    if polish and best is not None:
        best, polished = polish_coefficients(
            robot, x, best, tracker=topts, family=polish_family, constraints=cons, region_size=aopts.region_size
        )
        shortest = best
    rejected = _rejected(entry_set, accepted_mask, entry_why, status, values)
    most = {} if passed else _most_often_all(cons, batches, status, entry_set.q, entry_why)
    return SearchResult(
        rejected=rejected,
        most_often=most,
        unchecked="; ".join(getattr(c, "note", "") for c in cons if getattr(c, "note", "")),
        best=best,
        worst=worst,
        generated=entry_set.generated,
        accepted=int(accepted_mask.sum()),
        passed=passed,
        entries=q_acc,
        lengths=lengths,
        status=status,
        reason=reason,
        refinement=refinement,
        evaluations=evaluations,
        seconds=time.perf_counter() - t0,
        batch=batches[0][1] if len(batches) == 1 and isinstance(batches[0][1], BatchSolveResult) else None,
        objective=objective,
        values=values,
        shortest=shortest,
        polish=polished,
    )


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
    robot: Kinematics, x0: FloatArray, entries: Any, *, method: str, samples: int, seed: int, step_deg: float
) -> EntrySet:
    """Step 1: the candidates on the self-motion manifold at ``x(0)`` (given, random or the paper's grid)."""
    if entries is None and method == "random":
        entry_set = random_entries(robot, x0, samples=samples, seed=seed)
    elif entries is None:
        try:
            entry_set = grid_entries(robot, x0, step_deg=step_deg)  # type: ignore[arg-type]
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
