"""The free entry configuration (section 4, outer loop): sampled entries evaluated with the full algorithm
(batched), the best ones refined continuously over the self-motion manifold.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik._validation import positive_float, positive_int
from repik.algorithm import BatchSolveResult, SolveResult, solve_many
from repik.constraints import JointLimits, SelfCollision, check_all
from repik.constraints.apply import resolve_constraints
from repik.entry.manifold import (
    EntrySet,
    given_entries,
    grid_entries,
    joint_limit_arrays,
    random_entries,
)
from repik.errors import InvalidArgumentError
from repik.families import FAMILIES, get_family
from repik.limits import tracking_batch_limit
from repik.loops import Loop
from repik.nullspace import null_space_rows
from repik.options import AlgorithmOptions, TrackerOptions, split_options
from repik.robots.base import Kinematics
from repik.robots.planar import PlanarArm
from repik.task import PROJECT_LIMIT, prepare_loop, project_to_task

FloatArray = NDArray[np.float64]


# -- entry search ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SearchResult:
    """Outcome of :func:`search`.

    ``best``/``worst``: the acceptable closed loops (SolveResult) with the lowest and highest ``objective``
    among the evaluated entries (``best`` after refinement): the shortest and longest loops, or the fastest and
    slowest time-optimal cycles. Counts as in Table 3: ``generated`` candidates, ``accepted`` at the entry,
    ``passed`` (a closed loop that stays acceptable along the whole loop). ``entries``/``lengths``/``values``
    (the objective: lengths in radians or cycle times in seconds)/``status``/``reason`` describe every accepted
    entry of the first evaluation. ``shortest``: the best loop of the length objective, refined the same way
    (``best`` itself for ``"length"``), to compare with the fastest cycle.
    ``rejected`` maps each reason a candidate was dropped for to its count (``unreachable_or_duplicate``: the
    draw did not reach ``x(0)`` or repeated another; ``outside_limits_at_entry``; then the status of its loop:
    ``joint_limit``, ``self_collision``, ``collision`` or a tracker failure such as ``no_convergence``); with
    ``passed`` they add up to ``generated``. ``most_often`` names, for the constraint reasons, the joint or the
    pair of bodies met most often; ``message`` sums it up in a sentence; ``unchecked`` says what a constraint
    could not check.
    """

    best: SolveResult | None
    worst: SolveResult | None
    generated: int
    accepted: int
    passed: int
    entries: FloatArray
    lengths: FloatArray
    status: NDArray[Any]
    reason: NDArray[Any]
    refinement: list[dict[str, Any]] = field(default_factory=list)
    evaluations: int = 0
    seconds: float = 0.0
    batch: BatchSolveResult | None = None
    objective: str = "length"
    values: FloatArray | None = None
    shortest: SolveResult | None = None
    rejected: dict[str, int] = field(default_factory=dict)
    most_often: dict[str, str] = field(default_factory=dict)
    unchecked: str = ""

    @property
    def best_length_deg(self) -> float:
        return float("nan") if self.best is None else self.best.length_deg

    @property
    def message(self) -> str:
        """One sentence: how many passed, or which reason removed the candidates."""
        if self.passed:
            return f"{self.passed} of {self.generated} candidates passed"
        counts = sorted(((c, r) for r, c in self.rejected.items() if c), reverse=True)
        parts = []
        for count, why in counts:
            text = _REASON_TEXT.get(why, f"failed with {why}")
            often = f" (most often {self.most_often[why]})" if why in self.most_often else ""
            parts.append(f"{count} {text}{often}")
        if len(counts) == 1 and counts[0][0] == self.generated:
            return f"all {self.generated} candidates " + parts[0].split(" ", 1)[1]
        return f"none of the {self.generated} candidates passed: " + ", ".join(parts)


_REASON_TEXT = {
    "unreachable_or_duplicate": "did not reach x(0) or repeated another",
    "outside_limits_at_entry": "were outside the joint limits at the entry",
    "joint_limit": "left the joint limits",
    "self_collision": "self-collided",
    "collision": "hit an obstacle",
}


#: ``family=ALL_FAMILIES``: each candidate runs with every family and keeps its shortest acceptable loop
ALL_FAMILIES = "all"


class _BestOfFamilies:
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


def _solve_candidates(robot: Kinematics, loop: Any, q: FloatArray, family: Any, options: dict[str, Any]) -> Any:
    """:func:`solve_many` with ``family``; for ``"all"`` with every family, keeping the shortest loop per entry."""
    if isinstance(family, str) and family == ALL_FAMILIES:
        return _BestOfFamilies([solve_many(robot, loop, q, family=name, **options) for name in FAMILIES])
    return solve_many(robot, loop, q, family=family, **options)


def _evaluate(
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
    res = _solve_candidates(robot, loop, q, family, {**solve_options, "constraints": constraints})
    lengths = np.where(res.ok, res.length, np.nan)
    status = np.array([str(v) for v in res.status.reshape(-1)], dtype=object)
    reason = np.asarray(res.track.reason, dtype=object).copy()
    return res, lengths if score is None else score(res.track.path, lengths), status, reason


def _entry_filter(constraints: tuple[Any, ...], q: FloatArray) -> tuple[NDArray[np.bool_], NDArray[Any]]:
    """Candidates ``(K, n)`` acceptable at the entry; the reason key of each rejected one."""
    why = np.full(len(q), "", dtype=object)
    if not len(q):
        return np.zeros(0, dtype=bool), why
    v = check_all(constraints, q[:, None, :]).arrays()
    bad = v["status"] != "ok"
    why[bad] = v["status"][bad]
    why[why == "joint_limit"] = "outside_limits_at_entry"
    return ~bad, why


def _search_constraints(robot: Kinematics, constraints: Any, joint_limits: Any, self_collision: bool) -> tuple:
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


def _most_often(constraints: tuple[Any, ...], paths: FloatArray, status: NDArray[Any]) -> dict[str, str]:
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
    work). ``progress(stage, done, total)`` is called as work completes. Tracker and algorithm options as for
    :func:`~repik.solve` (objects or their fields by keyword); every candidate runs with the same ones.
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
    solve_options: dict[str, Any] = {"tracker": topts, "algorithm": aopts}
    joint_limit_arrays(robot, joint_limits)  # checked before any work
    score = _objective(robot, objective, timing)
    x = prepare_loop(robot, loop, topts.points)
    x0 = x[0]
    if entries is None:
        if method == "random":
            entry_set = random_entries(robot, x0, samples=samples, seed=seed)
        elif method == "grid":
            try:
                entry_set = grid_entries(robot, x0, step_deg=grid_step_deg)  # type: ignore[arg-type]
            except InvalidArgumentError as exc:
                if exc.argument != "step_deg":
                    raise
                raise InvalidArgumentError("grid_step_deg", exc.message) from None
        else:
            raise InvalidArgumentError("method", f"expected 'random' or 'grid', got {method!r}")
    elif isinstance(entries, EntrySet):
        entry_set = entries
    else:
        entry_set = given_entries(robot, x0, entries)
    if len(entry_set) == 0:
        raise InvalidArgumentError("entries", "the candidate set is empty (x(0) unreachable, or no sample converged)")
    refine = positive_int(refine, "refine", minimum=0)
    # the chunks of the batched evaluation are as large as asked, and as memory allows
    every = isinstance(family, str) and family == ALL_FAMILIES
    features = max(get_family(f).n_features(robot.n) for f in (FAMILIES if every else [family]))
    fits = tracking_batch_limit(
        samples=x.shape[0], n=robot.n, d=x.shape[-1], region=aopts.region_size, r=robot.n - robot.m,
        features=features, iterations=aopts.max_iterations,
    )  # fmt: skip
    if every:
        fits = max(1, fits // len(FAMILIES))  # the runs of every family are held together
    chunk = min(positive_int(chunk, "chunk"), fits)
    cons = _search_constraints(robot, constraints, joint_limits, self_collision)
    accepted_mask, entry_why = _entry_filter(cons, entry_set.q)
    q_acc = entry_set.q[accepted_mask]
    opts = {"family": family, "constraints": cons, "solve_options": solve_options, "score": score}
    lengths = np.full(len(q_acc), np.nan)
    status = np.full(len(q_acc), "", dtype=object)
    reason = np.full(len(q_acc), "", dtype=object)
    batches: list[tuple[int, BatchSolveResult]] = []
    for start in range(0, len(q_acc), chunk):
        part = q_acc[start : start + chunk]
        res, L, st, why = _evaluate(robot, loop, part, **opts)
        lengths[start : start + len(part)] = L
        status[start : start + len(part)] = st
        reason[start : start + len(part)] = why
        batches.append((start, res))
        if progress is not None:
            progress("entries", min(start + chunk, len(q_acc)), len(q_acc))
    evaluations = len(q_acc)

    def pick(i: int) -> SolveResult:
        for start, res in batches:
            if start <= i < start + len(res):
                return res[i - start]
        raise IndexError(i)

    values = lengths
    if score is not None:  # the objective is the cycle time: the loop lengths of the same entries
        lengths = np.where(np.isfinite(values), np.concatenate([r.length for _, r in batches]), np.nan)
    passed = int(np.sum(np.isfinite(values)))

    def refined(v: FloatArray, objective_score: Any, label: str) -> tuple[SolveResult, list[dict[str, Any]], int]:
        """The entry of lowest ``v``, refined over the manifold on the same objective."""
        order = np.argsort(np.where(np.isfinite(v), v, np.inf))
        found = pick(int(order[0]))
        if not refine:
            return found, [], 0
        centres = _distinct(q_acc[order[:passed]], refine)
        ref, value, history, n_eval = _refine(
            robot,
            loop,
            x0,
            centres,
            np.array([v[np.flatnonzero((q_acc == c).all(-1))[0]] for c in centres]),
            step=np.deg2rad(refine_step_deg),
            min_step=np.deg2rad(refine_min_step_deg),
            rounds=refine_rounds,
            progress=progress,
            label=label,
            **{**opts, "score": objective_score},
        )
        return (ref if ref is not None and value < v[order[0]] else found), history, n_eval

    best = worst = shortest = None
    refinement: list[dict[str, Any]] = []
    if passed:
        worst = pick(int(np.nanargmax(values)))
        best, refinement, n_eval = refined(values, score, "best_length_deg" if score is None else "best_cycle_time_s")
        evaluations += n_eval
        shortest = best
        if score is not None:  # the best entry of the other objective too, for comparison
            shortest, _, n_eval = refined(lengths, None, "best_length_deg")
            evaluations += n_eval
    rejected = {"unreachable_or_duplicate": entry_set.generated - len(entry_set)}
    for key in entry_why[~accepted_mask]:
        rejected[key] = rejected.get(key, 0) + 1
    for key in status[~np.isfinite(values)]:
        key = str(key) if key != "ok" else "timing_failed"  # a closed loop without a time law (cycle-time)
        rejected[key] = rejected.get(key, 0) + 1
    rejected = {k: v for k, v in rejected.items() if v}
    most_often: dict[str, str] = {}
    if not passed:
        paths = np.concatenate([np.asarray(r.track.path) for _, r in batches]) if batches else np.zeros((0, 1, 1))
        most_often = _most_often(cons, paths, status)
        limits = [c for c in cons if isinstance(c, JointLimits)]
        outside = entry_why == "outside_limits_at_entry"
        if limits and np.any(outside):
            v = limits[0].check(entry_set.q[outside][:, None, :]).arrays()
            names, counts = np.unique(v["joint"].astype(str), return_counts=True)
            most_often["outside_limits_at_entry"] = str(names[int(np.argmax(counts))])
    return SearchResult(
        rejected=rejected,
        most_often=most_often,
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
    )


def _objective(
    robot: Kinematics, objective: str, timing: dict[str, Any] | None
) -> Callable[[FloatArray, FloatArray], FloatArray] | None:
    """``None`` for the loop length, else the cycle time of the loops that passed (checked before any work)."""
    if objective not in ("length", "cycle-time"):
        raise InvalidArgumentError("objective", f"expected 'length' or 'cycle-time', got {objective!r}")
    if objective == "length":
        return None
    from repik.trajectory import cycle_times, resolve_limits

    opts = dict(timing or {})
    unknown = sorted(set(opts) - {"vmax", "amax", "max_tool_speed", "gridpoints"})
    if unknown:
        known = "vmax, amax, max_tool_speed, gridpoints"
        raise InvalidArgumentError("timing", f"unknown option {unknown[0]!r}: use {known}")
    resolve_limits(robot, **{k: v for k, v in opts.items() if k != "gridpoints"})
    return lambda paths, lengths: cycle_times(robot, paths, mask=np.isfinite(lengths), **opts)


def _distinct(q_sorted: FloatArray, count: int, *, min_dist: float = np.deg2rad(5.0)) -> FloatArray:
    """The first ``count`` configurations that are at least ``min_dist`` apart (max-norm, modulo 2 pi)."""
    chosen: list[FloatArray] = []
    for q in q_sorted:
        if all(np.max(np.abs((q - c + np.pi) % (2 * np.pi) - np.pi)) >= min_dist for c in chosen):
            chosen.append(q)
        if len(chosen) == count:
            break
    return np.array(chosen)


def _refine(
    robot: Kinematics,
    loop: Any,
    x0: FloatArray,
    centres: FloatArray,
    lengths: FloatArray,
    *,
    step: float,
    min_step: float,
    rounds: int,
    progress: Any,
    label: str = "best_length_deg",
    **opts: Any,
) -> tuple[SolveResult | None, float, list[dict[str, Any]], int]:
    """Batched compass search over the self-motion manifold from several centres at once."""
    K, n = centres.shape
    centres = centres.copy()
    best_len = lengths.astype(np.float64).copy()
    best_res: list[SolveResult | None] = [None] * K
    steps = np.full(K, step)
    history: list[dict[str, Any]] = []
    evaluations = 0
    for rnd in range(rounds):
        active = np.flatnonzero(steps >= min_step)
        if active.size == 0:
            break
        T = null_space_rows(robot.jacobian(centres[active]))  # (A, r, n) tangent basis of the manifold
        r = T.shape[-2]
        moves = np.concatenate([T, -T], axis=-2) * steps[active, None, None]  # (A, 2r, n)
        cand = (centres[active, None, :] + moves).reshape(-1, n)
        cand, conv = project_to_task(robot, cand, x0)
        far = np.linalg.norm(robot.task_error(x0, robot.fk(cand)), axis=-1) > PROJECT_LIMIT
        valid = conv & ~far
        L = np.full(len(cand), np.nan)
        results: dict[int, Any] = {}
        ids = np.flatnonzero(valid)
        if ids.size:
            acc, _ = _entry_filter(opts["constraints"], cand[ids])
            ids = ids[acc]
        if ids.size:
            res, Lv, _, _ = _evaluate(robot, loop, cand[ids], **opts)
            L[ids] = Lv
            results = {int(i): (res, j) for j, i in enumerate(ids)}
            evaluations += ids.size
        L = L.reshape(len(active), 2 * r)
        for a_i, k in enumerate(active):
            row = L[a_i]
            if np.any(np.isfinite(row)) and np.nanmin(row) < best_len[k] - 1e-12:
                j = int(np.nanargmin(row))
                flat = a_i * 2 * r + j
                res, jj = results[flat]
                best_len[k] = row[j]
                best_res[k] = res[jj]
                centres[k] = cand[flat]
            else:
                steps[k] *= 0.5
        history.append(
            {
                "round": rnd + 1,
                label: float(np.nanmin(best_len) if label != "best_length_deg" else np.rad2deg(np.nanmin(best_len))),
                "active": int(active.size),
            }
        )
        if progress is not None:
            progress("refine", rnd + 1, rounds)
    found = [(best_len[k], best_res[k]) for k in range(K) if best_res[k] is not None]
    if not found:
        return None, float("nan"), history, evaluations
    value, res = min(found, key=lambda t: t[0])
    return res, float(value), history, evaluations
