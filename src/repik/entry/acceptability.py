"""The paper's geometrical constraints (section 5): joint limits and self-collision of the planar chain,
at the entry and along the whole loop.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik.constraints.planar import segment_distances
from repik.entry.manifold import joint_limit_arrays
from repik.robots.base import Kinematics

FloatArray = NDArray[np.float64]

__all__ = ["check_configurations", "check_paths", "segment_distances"]


# -- acceptability -----------------------------------------------------------------------------------------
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
    joint_positions = getattr(robot, "joint_positions", None)  # a planar chain's joints (not in Kinematics)
    if self_collision and joint_positions is not None:
        dist, pairs = segment_distances(joint_positions(q))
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
