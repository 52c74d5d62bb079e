"""Entry configurations on the self-motion manifold ``{q : k(q) = x(0)}`` (grid, random, given),
deduplicated modulo 2 pi on the periodic joints.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik._validation import as_float_array, positive_float, positive_int
from repik.errors import InvalidArgumentError
from repik.limits import check_grid, check_samples
from repik.robots.base import Kinematics, wrap_angle
from repik.robots.planar import PlanarArm
from repik.task import project_to_task

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class EntrySet:
    """Entry configurations ``q`` ``(K, n)`` reaching ``x(0)``; ``generated`` counts every candidate tried
    (grid points times elbow branches, or random draws), before unreachable ones and duplicates were dropped.
    ``info``: how they were drawn (:func:`limited_entries`: the way, the draws it needed, the curve's branches)."""

    q: FloatArray
    generated: int
    method: str
    info: dict[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.q.shape[0])


def periodic_joints(robot: Kinematics, q: ArrayLike | None = None) -> NDArray[np.bool_]:
    """Joints along which the kinematics repeats after a full turn (revolute joints), checked numerically at
    ``q`` (default: zeros); a prismatic joint is never periodic."""
    n = robot.n
    q0 = np.zeros(n) if q is None else np.asarray(q, dtype=np.float64).reshape(-1, n)[0]
    err = np.linalg.norm(robot.task_error(robot.fk(q0), robot.fk(q0 + 2.0 * np.pi * np.eye(n))), axis=-1)
    return err < 1e-9


def wrap_entries(robot: Kinematics, q: ArrayLike, *, joint_limits: Any = None) -> FloatArray:
    """The representative of each configuration ``(..., n)`` modulo full turns of its periodic joints: in
    ``[-pi, pi)``, or shifted by a whole turn into the joint limits where that brings it inside them. A joint
    value inside its limits is never moved outside them (it stays as it is when no whole turn keeps it inside)."""
    q = np.asarray(q, dtype=np.float64)
    periodic = periodic_joints(robot)
    lo, hi = joint_limit_arrays(robot, joint_limits)
    wrapped = np.where(periodic, wrap_angle(q), q)
    for shift in (2.0 * np.pi, -2.0 * np.pi):
        outside = (wrapped < lo) | (wrapped > hi)
        moved = wrapped + shift
        wrapped = np.where(periodic & outside & (moved >= lo) & (moved <= hi), moved, wrapped)
    was_inside = (q >= lo) & (q <= hi)
    return np.where(was_inside & ((wrapped < lo) | (wrapped > hi)), q, wrapped)


#: up to this many configurations, :func:`dedupe` compares every pair directly (numpy; no k-d tree to build and
#: no scipy.spatial to import, 0.25 s of a command's start)
DIRECT_DEDUPE = 1024


def dedupe(q: ArrayLike, *, tol: float = 1e-6, periodic: ArrayLike | None = None) -> FloatArray:
    """Remove configurations equal to an earlier one within ``tol`` (max-norm); angles of the ``periodic``
    joints (default: all) are compared modulo 2 pi. Up to :data:`DIRECT_DEDUPE` configurations every pair is
    compared; beyond, a periodic k-d tree (scipy) finds the close pairs, so it scales to large candidate sets.
    The first of each group of duplicates is kept, order preserved."""
    q = np.asarray(q, dtype=np.float64)
    if len(q) <= 1:
        return q
    per = np.ones(q.shape[-1], dtype=bool) if periodic is None else np.asarray(periodic, dtype=bool)
    pairs = _close_pairs(q, per, tol)
    keep = np.ones(len(q), dtype=bool)
    if len(pairs):
        pairs = np.sort(pairs, axis=1)
        pairs = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]
        for i, j in pairs:
            if keep[i]:
                keep[j] = False
    return q[keep]


def _close_pairs(q: FloatArray, per: NDArray[np.bool_], tol: float) -> NDArray[np.intp]:
    """The pairs ``(i, j)``, ``i < j``, of configurations ``q`` within ``tol`` of each other (max-norm, the
    ``per`` joints modulo 2 pi)."""
    two_pi = 2.0 * np.pi
    if len(q) <= DIRECT_DEDUPE:
        d = q[:, None, :] - q[None, :, :]
        d = np.where(per, np.abs(d - two_pi * np.round(d / two_pi)), np.abs(d))
        i, j = np.nonzero(np.triu(np.max(d, axis=-1) <= tol, k=1))
        return np.stack([i, j], axis=1)
    from scipy.spatial import KDTree

    lo = q.min(axis=0)
    span = q.max(axis=0) - lo
    data = np.where(per, np.mod(q, two_pi), q - lo)
    box = np.where(per, two_pi, span + 4.0 * tol + 1.0)
    data = np.where(data >= box, data - box, data)
    return KDTree(data, boxsize=box).query_pairs(r=tol, p=np.inf, output_type="ndarray")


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
    free = n - arm.m
    check_grid("step_deg", step, step_deg=step, free=free, n=n)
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
    if arm.m == 3:
        target = x0[:2] - a[-1] * np.array([np.cos(x0[2]), np.sin(x0[2])])
    i = free
    branches = _two_link(p, target, a[i], a[i + 1], base)
    rows = []
    for br in branches:
        q = np.concatenate([head, br], axis=-1)
        if arm.m == 3:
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
    seed = positive_int(seed, "seed", minimum=0)
    check_samples("samples", samples, count=samples, n=robot.n, m=robot.m)
    rng = np.random.default_rng(seed)
    lo, hi = joint_limit_arrays(robot, None)
    lo = np.where(np.isfinite(lo), lo, -np.pi)
    hi = np.where(np.isfinite(hi), hi, np.pi)
    q = rng.uniform(lo, hi, size=(samples, robot.n))
    qp, ok = project_to_task(robot, q, np.asarray(x0, dtype=np.float64), tol=tol)
    qp = wrap_entries(robot, qp[ok])
    return EntrySet(dedupe(qp, tol=dedupe_tol, periodic=periodic_joints(robot)), samples, "random")


#: the share of each joint's range kept free at both ends by :func:`limited_entries` (an entry at a limit leaves
#: it along most loops)
LIMIT_MARGIN = 0.1


def limited_entries(
    robot: Kinematics,
    x0: ArrayLike,
    *,
    samples: int,
    seed: int = 0,
    joint_limits: Any = None,
    margin: float = LIMIT_MARGIN,
    curve_step_deg: float = 4.0,
    dedupe_tol: float = 1e-6,
) -> EntrySet:
    """Candidates on the self-motion manifold of ``x(0)`` inside the joint limits from the start.

    ``r >= 2``: ``samples`` draws uniform within the limits, projected onto ``x(0)`` by the bounded Newton step
    of :mod:`repik.entry.bounded` inside the limits less ``margin`` of each joint's range at both ends
    (``method = "bounded projection"``). ``r = 1`` (the manifold is a curve): the draws that reach ``x(0)`` are
    seeds; every curve they meet is traced inside the limits (:mod:`repik.entry.curve`, steps of
    ``curve_step_deg``) and ``samples`` entries are spread evenly by arc length along the arcs
    (``method = "continuation"``). A robot without finite limits (the paper's planar arms): the plain draws of
    :func:`random_entries`, as before. ``info`` says the way, the draws and, for a curve, its branches and arc
    length."""
    from repik.entry.bounded import bounded_draws

    samples = positive_int(samples, "samples")
    seed = positive_int(seed, "seed", minimum=0)
    step = np.deg2rad(positive_float(curve_step_deg, "curve_step_deg"))
    check_samples("samples", samples, count=samples, n=robot.n, m=robot.m)
    lo, hi = joint_limit_arrays(robot, joint_limits)
    x0 = np.asarray(x0, dtype=np.float64)
    periodic = periodic_joints(robot)
    limited = bool(np.any(np.isfinite(lo) | np.isfinite(hi)))
    if robot.n - robot.m == 1 and limited:
        from repik.entry.curve import spread, trace_curves

        seeds, draws = bounded_draws(robot, x0, lo, hi, samples=samples, seed=seed)
        arcs = trace_curves(robot, x0, seeds, (lo, hi, periodic), step=step)
        q = wrap_entries(robot, spread(robot, x0, arcs, samples).reshape(-1, robot.n), joint_limits=joint_limits)
        info = {"method": "continuation", "draws": draws, "seeds": len(seeds), "branches": arcs.branches,
                "arc_length_deg": float(np.rad2deg(arcs.length)), "curve_step_deg": float(curve_step_deg)}  # fmt: skip
        return EntrySet(dedupe(q, tol=dedupe_tol, periodic=periodic), len(q), "continuation", info)
    if not limited:
        found = random_entries(robot, x0, samples=samples, seed=seed, dedupe_tol=dedupe_tol)
        return EntrySet(found.q, found.generated, "projection", {"method": "projection", "draws": samples})
    span = np.where(np.isfinite(hi - lo), hi - lo, 0.0)
    qp, draws = bounded_draws(robot, x0, lo + margin * span, hi - margin * span, samples=samples, seed=seed)
    q = wrap_entries(robot, qp.reshape(-1, robot.n), joint_limits=joint_limits)
    info = {"method": "bounded projection", "draws": draws, "reached": len(q), "limit_margin": margin}
    return EntrySet(dedupe(q, tol=dedupe_tol, periodic=periodic), draws, "bounded projection", info)


def given_entries(robot: Kinematics, x0: ArrayLike, q: ArrayLike, *, tol: float = 1e-10) -> EntrySet:
    """A given list ``(K, n)`` (radians), each projected onto ``x(0)``; one far from it is bad input."""
    q = as_float_array(q, "q_inits", last_dim=robot.n, min_ndim=2)
    if len(q) == 0:
        raise InvalidArgumentError("q_inits", "is empty")
    from repik.task import prepare_q_init

    q0 = prepare_q_init(robot, x0, q, tol=tol)
    return EntrySet(dedupe(q0, periodic=periodic_joints(robot)), len(q), "given")


def joint_limit_arrays(robot: Kinematics, joint_limits: Any) -> tuple[FloatArray, FloatArray]:
    """Lower and upper joint limits ``(n,)`` each: ``joint_limits`` if given, else the robot's, else infinite."""
    lim = joint_limits if joint_limits is not None else getattr(robot, "joint_limits", None)
    if lim is None:
        return np.full(robot.n, -np.inf), np.full(robot.n, np.inf)
    try:
        lo, hi = (np.broadcast_to(np.asarray(v, dtype=np.float64), (robot.n,)) for v in lim)
    except (TypeError, ValueError):
        raise InvalidArgumentError(
            "joint_limits", f"expected (lower, upper), each a number or {robot.n} numbers, got {lim!r}"
        ) from None
    if np.any(np.isnan(lo)) or np.any(np.isnan(hi)):
        raise InvalidArgumentError("joint_limits", "contains NaN (use -inf/inf, or None, for no limit)")
    if np.any(lo > hi):
        k = int(np.argmax(lo > hi))
        raise InvalidArgumentError(
            "joint_limits", f"joint {k + 1}: the lower limit {lo[k]:g} is above the upper {hi[k]:g}"
        )
    return lo, hi
