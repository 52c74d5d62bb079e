"""Refinement of the best entries by a batched compass search over the self-motion manifold."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from repik.algorithm import SolveResult
from repik.constraints import JointLimits, check_all
from repik.entry.evaluate import entry_filter, evaluate
from repik.nullspace import null_space_rows
from repik.robots.base import Kinematics
from repik.task import PROJECT_LIMIT, project_to_task

FloatArray = NDArray[np.float64]


def distinct(q_sorted: FloatArray, count: int, *, min_dist: float = np.deg2rad(5.0)) -> FloatArray:
    """The first ``count`` configurations that are at least ``min_dist`` apart (max-norm, modulo 2 pi)."""
    chosen: list[FloatArray] = []
    for q in q_sorted:
        if all(np.max(np.abs((q - c + np.pi) % (2 * np.pi) - np.pi)) >= min_dist for c in chosen):
            chosen.append(q)
        if len(chosen) == count:
            break
    return np.array(chosen)


#: after this many rounds a centre whose objective is more than PRUNE_BEHIND (relative) above the best centre's
#: stops moving: a compass search is local, and one that far behind has not overtaken the best in the runs
#: measured (the Panda and planar workloads of the benchmarks)
PRUNE_AFTER = 4
PRUNE_BEHIND = 0.01


def refine_entries(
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
    """Batched compass search over the self-motion manifold from several centres at once.

    The moves run with the cheap constraints (joint limits) only; the costly ones (self-collision, obstacles)
    are checked lazily, on the improving moves of a centre in order of their objective until one passes: the
    same move is chosen as if every loop had been checked, for a fraction of the collision queries. The
    result returned is evaluated again with every constraint (its clearance and statuses as the search
    reports them)."""
    cheap = tuple(c for c in opts["constraints"] if isinstance(c, JointLimits))
    costly = tuple(c for c in opts["constraints"] if not isinstance(c, JointLimits))
    lazy_opts = {**opts, "constraints": cheap}
    K, n = centres.shape
    centres = centres.copy()
    best_len = lengths.astype(np.float64).copy()
    best_res: list[SolveResult | None] = [None] * K
    steps = np.full(K, step)
    history: list[dict[str, Any]] = []
    evaluations = 0
    for rnd in range(rounds):
        if rnd >= PRUNE_AFTER and np.isfinite(best_len).any():  # a centre far behind the best stops
            steps[best_len > np.nanmin(best_len) * (1.0 + PRUNE_BEHIND)] = 0.0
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
            acc, _ = entry_filter(cheap, cand[ids])  # the costly ones on the chosen loops, their entry included
            ids = ids[acc]
        if ids.size:
            res, Lv, _, _ = evaluate(robot, loop, cand[ids], **lazy_opts)
            L[ids] = Lv
            results = {int(i): (res, j) for j, i in enumerate(ids)}
            evaluations += ids.size
        L = L.reshape(len(active), 2 * r)
        for a_i, k in enumerate(active):
            j = _first_acceptable(L[a_i], best_len[k] - 1e-12, a_i * 2 * r, results, costly)
            if j is None:
                steps[k] *= 0.5
                continue
            flat = a_i * 2 * r + j
            res, jj = results[flat]
            best_len[k] = L[a_i, j]
            best_res[k] = res[jj]
            centres[k] = cand[flat]
        history.append(
            {
                "round": rnd + 1,
                label: float(np.nanmin(best_len) if label != "best_length_deg" else np.rad2deg(np.nanmin(best_len))),
                "active": int(active.size),
            }
        )
        if progress is not None:
            progress("refine", rnd + 1, rounds)
    found = [(best_len[k], r) for k, r in enumerate(best_res) if r is not None]
    if not found:
        return None, float("nan"), history, evaluations
    value, res = min(found, key=lambda t: t[0])
    if costly:  # the winner with every constraint: its clearance, as the search reports it
        full, v_full, _, _ = evaluate(robot, loop, np.asarray(res.q_init)[None, :], **opts)
        res, value = full[0], float(v_full[0])
    return res, float(value), history, evaluations


def _first_acceptable(
    row: FloatArray, bound: float, offset: int, results: dict[int, Any], costly: tuple[Any, ...]
) -> int | None:
    """The move of lowest objective below ``bound`` whose loop passes the costly constraints, or ``None``."""
    for j in np.argsort(np.where(np.isfinite(row), row, np.inf)):
        if not np.isfinite(row[j]) or row[j] >= bound:
            return None
        res, jj = results[offset + int(j)]
        path = np.asarray(res[jj].path)
        if not costly or check_all(costly, path[None]).arrays()["status"][0] == "ok":
            return int(j)
    return None
