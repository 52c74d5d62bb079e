"""The free entry configuration (section 4, outer loop; section 5).

* :func:`grid_entries`, :func:`random_entries`, :func:`given_entries`: configurations on the self-motion
  manifold ``{q : k(q) = x(0)}``, deduplicated modulo 2 pi.
* :func:`check_configurations`, :func:`check_paths`: the paper's "geometrical constraints" (joint limits and
  self-collision of the planar chain), at the entry and along the whole loop.
* :func:`search`: evaluate sampled entries with the full algorithm (batched), then refine the best ones
  continuously over the manifold; returns the shortest repeatable loop, the longest, and the counts of
  Table 3 (generated, accepted, passed).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik._validation import as_float_array, positive_float, positive_int
from repik.algorithm import BatchSolveResult, SolveResult, solve_many
from repik.errors import InvalidArgumentError
from repik.kinematics import Kinematics, PlanarArm
from repik.loops import Loop
from repik.nullspace import null_space_rows
from repik.tracking import PROJECT_LIMIT, prepare_loop, project_to_task

__all__ = [
    "EntrySet",
    "SearchResult",
    "check_configurations",
    "check_paths",
    "dedupe",
    "given_entries",
    "grid_entries",
    "periodic_joints",
    "random_entries",
    "search",
    "segment_distances",
    "wrap_entries",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class EntrySet:
    """Entry configurations ``q`` ``(K, n)`` reaching ``x(0)``; ``generated`` counts every candidate tried
    (grid points times elbow branches, or random draws), before unreachable ones and duplicates were dropped."""

    q: FloatArray
    generated: int
    method: str

    def __len__(self) -> int:
        return int(self.q.shape[0])


def periodic_joints(robot: Kinematics, q: ArrayLike | None = None) -> NDArray[np.bool_]:
    """Joints along which the kinematics repeats after a full turn (revolute joints), checked numerically at
    ``q`` (default: zeros); a prismatic joint is never periodic."""
    n = robot.n
    q = np.zeros(n) if q is None else np.asarray(q, dtype=np.float64).reshape(-1, n)[0]
    err = np.linalg.norm(robot.task_error(robot.fk(q), robot.fk(q + 2.0 * np.pi * np.eye(n))), axis=-1)
    return err < 1e-9


def wrap_entries(robot: Kinematics, q: ArrayLike, *, joint_limits: Any = None) -> FloatArray:
    """The representative of each configuration ``(..., n)`` modulo full turns of its periodic joints: in
    ``[-pi, pi)``, or shifted by a whole turn into the joint limits where that brings it inside them."""
    q = np.asarray(q, dtype=np.float64)
    periodic = periodic_joints(robot)
    lo, hi = _limits(robot, joint_limits)
    wrapped = _wrap(q, periodic)
    for shift in (2.0 * np.pi, -2.0 * np.pi):
        outside = (wrapped < lo) | (wrapped > hi)
        moved = wrapped + shift
        wrapped = np.where(periodic & outside & (moved >= lo) & (moved <= hi), moved, wrapped)
    return wrapped


def _wrap(q: FloatArray, periodic: NDArray[np.bool_] | None) -> FloatArray:
    wrapped = (q + np.pi) % (2 * np.pi) - np.pi
    return wrapped if periodic is None else np.where(periodic, wrapped, q)


def dedupe(q: ArrayLike, *, tol: float = 1e-6, periodic: ArrayLike | None = None) -> FloatArray:
    """Remove configurations equal to an earlier one within ``tol`` (max-norm); angles of the ``periodic``
    joints (default: all) are compared modulo 2 pi. Uses a periodic k-d tree (scipy), so it scales to large
    candidate sets; the first of each group of duplicates is kept, order preserved."""
    from scipy.spatial import cKDTree

    q = np.asarray(q, dtype=np.float64)
    if len(q) <= 1:
        return q
    per = np.ones(q.shape[-1], dtype=bool) if periodic is None else np.asarray(periodic, dtype=bool)
    two_pi = 2.0 * np.pi
    lo = q.min(axis=0)
    span = q.max(axis=0) - lo
    data = np.where(per, np.mod(q, two_pi), q - lo)
    box = np.where(per, two_pi, span + 4.0 * tol + 1.0)
    data = np.where(data >= box, data - box, data)
    pairs = cKDTree(data, boxsize=box).query_pairs(r=tol, p=np.inf, output_type="ndarray")
    keep = np.ones(len(q), dtype=bool)
    if len(pairs):
        pairs = np.sort(pairs, axis=1)
        pairs = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]
        for i, j in pairs:
            if keep[i]:
                keep[j] = False
    return q[keep]


def _two_link(p: FloatArray, target: FloatArray, a1: float, a2: float, base_angle: FloatArray) -> list[FloatArray]:
    """Both elbow branches of a 2-link chain from points ``p`` ``(K, 2)`` (absolute angle ``base_angle``) to
    ``target``: relative joint angles ``(K, 2)`` per branch, NaN where unreachable."""
    d = target - p
    dist2 = np.sum(d**2, axis=-1)
    c2 = (dist2 - a1**2 - a2**2) / (2 * a1 * a2)
    reach = np.abs(c2) <= 1.0
    c2 = np.clip(c2, -1.0, 1.0)
    out = []
    for sign in (1.0, -1.0):
        q2 = sign * np.arccos(c2)
        phi = np.arctan2(d[:, 1], d[:, 0]) - np.arctan2(a2 * np.sin(q2), a1 + a2 * np.cos(q2))
        q1 = (phi - base_angle + np.pi) % (2 * np.pi) - np.pi
        branch = np.stack([q1, q2], axis=-1)
        branch[~reach] = np.nan
        out.append(branch)
    return out


def grid_entries(arm: PlanarArm, x0: ArrayLike, *, step_deg: float = 30.0, tol: float = 1e-6) -> EntrySet:
    """The paper's grid: the first ``n - 2`` joints (``n - 3`` for a pose task) on a grid of ``step_deg``
    over ``[-180, 180)``, the last two solved in closed form with both elbow branches (for a pose task the
    last joint then sets the orientation); unreachable points dropped, duplicates removed.

    ``generated`` = grid points x 2 branches (Table 3's "all q_init": 288 for n = 3 with 2.5 deg steps, 648
    for n = 4 with 20 deg, 2000 for n = 5 with 36 deg).
    """
    if not isinstance(arm, PlanarArm):
        raise InvalidArgumentError("arm", "grid entries need a PlanarArm (use random_entries for other robots)")
    step = positive_float(step_deg, "step_deg")
    x0 = as_float_array(x0, "x0", last_dim=arm.m)
    a = np.asarray(arm.link_lengths)
    n = arm.n
    free = n - 2 if arm.task == "position" else n - 3
    values = np.deg2rad(np.arange(-180.0, 180.0 - 1e-9, step))
    if free > 0:
        grids = np.meshgrid(*([values] * free), indexing="ij")
        head = np.stack([g.ravel() for g in grids], axis=-1)
    else:
        head = np.zeros((1, 0))
    theta = np.cumsum(head, axis=-1)
    p = np.stack([np.cos(theta) @ a[:free], np.sin(theta) @ a[:free]], axis=-1) if free else np.zeros((1, 2))
    base = theta[:, -1] if free else np.zeros(1)
    target = x0[:2]
    if arm.task == "pose":
        target = x0[:2] - a[-1] * np.array([np.cos(x0[2]), np.sin(x0[2])])
    i = free
    branches = _two_link(p, target, a[i], a[i + 1], base)
    rows = []
    for br in branches:
        q = np.concatenate([head, br], axis=-1)
        if arm.task == "pose":
            last = (x0[2] - np.sum(q, axis=-1) + np.pi) % (2 * np.pi) - np.pi
            q = np.concatenate([q, last[:, None]], axis=-1)
        rows.append(q)
    q = np.concatenate(rows)
    generated = len(q)
    q = q[np.all(np.isfinite(q), axis=-1)]
    return EntrySet(dedupe(q, tol=tol), generated, "grid")


def random_entries(
    robot: Kinematics,
    x0: ArrayLike,
    *,
    samples: int,
    seed: int = 0,
    tol: float = 1e-10,
    dedupe_tol: float = 1e-6,
) -> EntrySet:
    """``samples`` configurations drawn uniformly (within the robot's joint limits, else in [-pi, pi)) and
    projected onto ``x(0)`` by pseudo-inverse Newton; those that do not converge are dropped, duplicates
    removed. Works for any kinematics."""
    samples = positive_int(samples, "samples")
    rng = np.random.default_rng(seed)
    lo, hi = _limits(robot, None)
    lo = np.where(np.isfinite(lo), lo, -np.pi)
    hi = np.where(np.isfinite(hi), hi, np.pi)
    q = rng.uniform(lo, hi, size=(samples, robot.n))
    qp, ok = project_to_task(robot, q, np.asarray(x0, dtype=np.float64), tol=tol)
    qp = wrap_entries(robot, qp[ok])
    return EntrySet(dedupe(qp, tol=dedupe_tol, periodic=periodic_joints(robot)), samples, "random")


def given_entries(robot: Kinematics, x0: ArrayLike, q: ArrayLike, *, tol: float = 1e-10) -> EntrySet:
    """A given list ``(K, n)`` (radians), each projected onto ``x(0)``; one far from it is bad input."""
    q = as_float_array(q, "q_inits", last_dim=robot.n, min_ndim=2)
    if len(q) == 0:
        raise InvalidArgumentError("q_inits", "is empty")
    from repik.tracking import prepare_q_init

    q0 = prepare_q_init(robot, x0, q, tol=tol)
    return EntrySet(dedupe(q0, periodic=periodic_joints(robot)), len(q), "given")


# -- acceptability -----------------------------------------------------------------------------------------
def _limits(robot: Kinematics, joint_limits: Any) -> tuple[FloatArray, FloatArray]:
    lim = joint_limits if joint_limits is not None else getattr(robot, "joint_limits", None)
    if lim is None:
        return np.full(robot.n, -np.inf), np.full(robot.n, np.inf)
    lo, hi = (np.broadcast_to(np.asarray(v, dtype=np.float64), (robot.n,)) for v in lim)
    return lo, hi


def segment_distances(p: ArrayLike) -> tuple[FloatArray, NDArray[np.intp]]:
    """Distances between non-adjacent links of planar chains with joint points ``p`` ``(..., n + 1, 2)``.

    Returns ``(..., P)`` distances and the ``(P, 2)`` link index pairs ``(i, j)``, ``j >= i + 2``.
    """
    p = np.asarray(p, dtype=np.float64)
    n = p.shape[-2] - 1
    pairs = np.array([(i, j) for i in range(n) for j in range(i + 2, n)], dtype=np.intp).reshape(-1, 2)
    if len(pairs) == 0:
        return np.zeros(p.shape[:-2] + (0,)), pairs
    a0, a1 = p[..., pairs[:, 0], :], p[..., pairs[:, 0] + 1, :]
    b0, b1 = p[..., pairs[:, 1], :], p[..., pairs[:, 1] + 1, :]

    def cross(u: FloatArray, v: FloatArray) -> FloatArray:
        return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]

    def point_seg(pt: FloatArray, s0: FloatArray, s1: FloatArray) -> FloatArray:
        d = s1 - s0
        t = np.clip(np.sum((pt - s0) * d, axis=-1) / np.maximum(np.sum(d * d, axis=-1), 1e-300), 0.0, 1.0)
        return np.linalg.norm(pt - (s0 + t[..., None] * d), axis=-1)

    da, db = a1 - a0, b1 - b0
    d1, d2 = cross(da, b0 - a0), cross(da, b1 - a0)
    d3, d4 = cross(db, a0 - b0), cross(db, a1 - b0)
    crossing = (d1 * d2 < 0) & (d3 * d4 < 0)
    dist = np.minimum.reduce(
        [point_seg(a0, b0, b1), point_seg(a1, b0, b1), point_seg(b0, a0, a1), point_seg(b1, a0, a1)]
    )
    return np.where(crossing, 0.0, dist), pairs


def check_configurations(
    robot: Kinematics,
    q: ArrayLike,
    *,
    joint_limits: Any = None,
    self_collision: bool = True,
    clearance: float = 1e-9,
) -> tuple[NDArray[np.bool_], NDArray[Any]]:
    """Acceptability of configurations ``(..., n)``: within the joint limits (``joint_limits`` or the robot's
    own) and, for planar chains, no two non-adjacent links closer than ``clearance``.

    Returns a mask ``(...)`` and the reason ``(...)`` (``""`` when accepted).
    """
    q = np.asarray(q, dtype=np.float64)
    lo, hi = _limits(robot, joint_limits)
    shape = q.shape[:-1]
    reason = np.full(shape, "", dtype=object)
    out_lo, out_hi = q < lo, q > hi
    bad_joint = out_lo | out_hi
    if np.any(bad_joint):
        idx = np.argwhere(np.any(bad_joint, axis=-1))
        for ix in map(tuple, idx):
            j = int(np.argmax(bad_joint[ix]))
            reason[ix] = f"joint {j + 1} at {np.rad2deg(q[ix][j]):.2f} deg outside its limits"
    if self_collision and hasattr(robot, "joint_positions"):
        dist, pairs = segment_distances(robot.joint_positions(q))  # type: ignore[attr-defined]
        hit = dist < clearance
        idx = np.argwhere(np.any(hit, axis=-1) & (reason == ""))
        for ix in map(tuple, idx):
            k = int(np.argmax(hit[ix]))
            i, j = pairs[k]
            reason[ix] = f"links {i + 1} and {j + 1} intersect"
    return reason == "", reason


def check_paths(
    robot: Kinematics, paths: ArrayLike, *, joint_limits: Any = None, self_collision: bool = True
) -> tuple[NDArray[np.bool_], NDArray[Any]]:
    """Acceptability along whole Q-loops ``(B, S, n)``: the first conflict, with its ``s``, is the reason."""
    paths = np.asarray(paths, dtype=np.float64)
    B, S, _ = paths.shape
    finite = np.all(np.isfinite(paths), axis=(-1, -2))
    ok = np.zeros(B, dtype=bool)
    reason = np.full(B, "no loop", dtype=object)
    ids = np.flatnonzero(finite)
    if ids.size:
        good, why = check_configurations(robot, paths[ids], joint_limits=joint_limits, self_collision=self_collision)
        ok[ids] = np.all(good, axis=-1)
        reason[ids] = ""
        for b, row_good, row_why in zip(ids, good, why, strict=True):
            if not row_good.all():
                k = int(np.argmin(row_good))
                reason[b] = f"{row_why[k]} at s = {k / (S - 1):.4f}"
    return ok, reason


# -- entry search ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SearchResult:
    """Outcome of :func:`search`.

    ``best``/``worst``: the shortest and longest acceptable closed loops (SolveResult) among the evaluated
    entries (``best`` after refinement). Counts as in Table 3: ``generated`` candidates, ``accepted`` at the
    entry, ``passed`` (a closed loop that stays acceptable along the whole loop). ``entries``/``lengths``/
    ``status``/``reason`` describe every accepted entry of the first evaluation.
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

    @property
    def best_length_deg(self) -> float:
        return float("nan") if self.best is None else self.best.length_deg


def _evaluate(
    robot: Kinematics,
    loop: Any,
    q: FloatArray,
    *,
    family: Any,
    joint_limits: Any,
    self_collision: bool,
    solve_options: dict[str, Any],
) -> tuple[BatchSolveResult, FloatArray, NDArray[Any], NDArray[Any]]:
    """Run the algorithm on ``q`` (B, n); a loop that violates the constraints counts as failed."""
    res = solve_many(robot, loop, q, family=family, **solve_options)
    lengths = np.where(res.ok, res.length, np.nan)
    status = res.status.astype(object).copy()
    reason = np.asarray(res.track.reason, dtype=object).copy()
    ok_path, why = check_paths(robot, res.track.path, joint_limits=joint_limits, self_collision=self_collision)
    conflict = res.ok & ~ok_path
    lengths[conflict] = np.nan
    status[conflict] = "rejected"
    reason[conflict] = why[conflict]
    return res, lengths, status, reason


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
    chunk: int = 2000,
    progress: Callable[[str, int, int], None] | None = None,
    **solve_options: Any,
) -> SearchResult:
    """Free entry configuration: the outer loop of section 4.

    1. Candidates on the self-motion manifold at ``x(0)``: ``entries`` when given, else ``method="random"``
       (``samples`` draws projected by Newton, any robot) or ``"grid"`` (planar arms, ``grid_step_deg``).
    2. Acceptability at the entry (joint limits, self-collision); the full algorithm (:func:`solve_many`) on
       every accepted entry, in chunks of ``chunk``; a loop that meets a conflict anywhere is not passed.
    3. Refinement of the ``refine`` best distinct entries by a batched compass search over the manifold:
       each round moves every centre by +-``step`` along an orthonormal basis of its tangent space (the null
       space of ``J``), projects the moves back onto ``x(0)``, evaluates them all with the full algorithm and
       keeps an improvement; otherwise the step halves, down to ``refine_min_step_deg``.

    ``progress(stage, done, total)`` is called as work completes. Other keyword options go to
    :func:`solve_many`.
    """
    t0 = time.perf_counter()
    x = prepare_loop(robot, loop, int(solve_options.get("points", 360)))
    x0 = x[0]
    if entries is None:
        if method == "random":
            entry_set = random_entries(robot, x0, samples=samples, seed=seed)
        elif method == "grid":
            entry_set = grid_entries(robot, x0, step_deg=grid_step_deg)  # type: ignore[arg-type]
        else:
            raise InvalidArgumentError("method", f"expected 'random' or 'grid', got {method!r}")
    elif isinstance(entries, EntrySet):
        entry_set = entries
    else:
        entry_set = given_entries(robot, x0, entries)
    if len(entry_set) == 0:
        raise InvalidArgumentError("entries", "the candidate set is empty (x(0) unreachable, or no sample converged)")
    refine = positive_int(refine, "refine", minimum=0)
    chunk = positive_int(chunk, "chunk")
    accepted_mask, _ = check_configurations(
        robot, entry_set.q, joint_limits=joint_limits, self_collision=self_collision
    )
    q_acc = entry_set.q[accepted_mask]
    opts = {
        "family": family,
        "joint_limits": joint_limits,
        "self_collision": self_collision,
        "solve_options": solve_options,
    }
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

    passed = int(np.sum(np.isfinite(lengths)))
    best = worst = None
    refinement: list[dict[str, Any]] = []
    if passed:
        order = np.argsort(np.where(np.isfinite(lengths), lengths, np.inf))
        worst = pick(int(np.nanargmax(lengths)))
        best = pick(int(order[0]))
        if refine:
            centres = _distinct(q_acc[order[:passed]], refine)
            best_ref, refinement, n_eval = _refine(
                robot,
                loop,
                x0,
                centres,
                np.array([lengths[np.flatnonzero((q_acc == c).all(-1))[0]] for c in centres]),
                step=np.deg2rad(refine_step_deg),
                min_step=np.deg2rad(refine_min_step_deg),
                rounds=refine_rounds,
                progress=progress,
                **opts,
            )
            evaluations += n_eval
            if best_ref is not None and best_ref.length < best.length:
                best = best_ref
    return SearchResult(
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
        batch=batches[0][1] if len(batches) == 1 else None,
    )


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
    **opts: Any,
) -> tuple[SolveResult | None, list[dict[str, Any]], int]:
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
            acc, _ = check_configurations(
                robot, cand[ids], joint_limits=opts["joint_limits"], self_collision=opts["self_collision"]
            )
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
            {"round": rnd + 1, "best_length_deg": float(np.rad2deg(np.nanmin(best_len))), "active": int(active.size)}
        )
        if progress is not None:
            progress("refine", rnd + 1, rounds)
    found = [(best_len[k], best_res[k]) for k in range(K) if best_res[k] is not None]
    if not found:
        return None, history, evaluations
    return min(found, key=lambda t: t[0])[1], history, evaluations
