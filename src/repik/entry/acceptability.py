"""The paper's geometrical constraints (section 5): joint limits and self-collision of the planar chain,
at the entry and along the whole loop.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik.entry.manifold import joint_limit_arrays
from repik.robots.base import Kinematics

FloatArray = NDArray[np.float64]

# -- acceptability -----------------------------------------------------------------------------------------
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
    lo, hi = joint_limit_arrays(robot, joint_limits)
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


