"""A one-dimensional self-motion manifold (``r = 1``) traced by continuation, entries chosen along it.

Where ``n = m + 1`` the configurations reaching ``x(0)`` form curves. Random draws land on them only by way of
a projection that fails often near the limits; instead every curve that the draws meet is walked: from a seed,
steps of ``step`` along the tangent (the null space of ``J``, its sign kept from the step before) each corrected
back onto ``x(0)`` by Newton, in both directions, until the walk leaves the joint limits or closes on itself.
The entries are then spread evenly by arc length over the arcs found.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from repik.nullspace import null_space_rows
from repik.robots.base import Kinematics, wrap_angle
from repik.task import project_to_task

FloatArray = NDArray[np.float64]

#: most steps of one walk (with the default step of 2 degrees: 12 full turns of a joint)
MAX_STEPS = 2000
#: most curves traced (each from a seed that no arc traced before passes near)
MAX_BRANCHES = 16


@dataclass(frozen=True)
class Arcs:
    """The traced pieces of the curve inside the limits: each ``(k, n)``, points ``step`` apart in order."""

    pieces: list[FloatArray]
    step: float
    branches: int

    @property
    def length(self) -> float:
        """Total arc length (radians, joint-space norm)."""
        return float(sum(np.linalg.norm(np.diff(p, axis=0), axis=-1).sum() for p in self.pieces))


def _tangent(robot: Kinematics, q: FloatArray, previous: FloatArray | None) -> FloatArray:
    """Unit tangents ``(F, n)`` of the curve at ``q``, signed to continue ``previous``."""
    t = null_space_rows(robot.jacobian(q))[:, 0, :]
    if previous is not None:
        t = np.where(np.sum(t * previous, axis=-1, keepdims=True) < 0.0, -t, t)
    return t


def _gap(a: FloatArray, b: FloatArray, periodic: NDArray[np.bool_]) -> FloatArray:
    """Joint-space distances of ``a`` and ``b`` (broadcast), the periodic joints compared modulo a full turn."""
    d = a - b
    return np.linalg.norm(np.where(periodic, wrap_angle(d), d), axis=-1)


def _walk(
    robot: Kinematics,
    x0: FloatArray,
    seed: FloatArray,
    box: tuple[FloatArray, FloatArray, NDArray[np.bool_]],
    step: float,
) -> FloatArray:
    """Both directions from ``seed`` until each leaves ``[lo, hi]``, fails to converge or meets the other:
    the points of the arc in order ``(k, n)``."""
    lo, hi, periodic = box
    t0 = _tangent(robot, seed[None, :], None)[0]
    q = np.stack([seed, seed])
    t = np.stack([t0, -t0])
    alive = np.ones(2, dtype=bool)
    sides: list[list[FloatArray]] = [[], []]
    for k in range(MAX_STEPS):
        idx = np.flatnonzero(alive)
        if idx.size == 0:
            break
        t[idx] = _tangent(robot, q[idx], t[idx])
        pred = q[idx] + step * t[idx]
        new, conv = project_to_task(robot, pred, x0, max_iterations=20)
        inside = np.all((new >= lo) & (new <= hi), axis=-1)
        moved = np.linalg.norm(new - q[idx], axis=-1) < 2.0 * step  # not jumped to another branch
        keep = conv & inside & moved
        for j, i in enumerate(idx):
            if keep[j]:
                q[i] = new[j]
                sides[i].append(new[j].copy())
            else:
                alive[i] = False
        if alive.all() and k > 2 and _gap(q[0], q[1], periodic) < 1.5 * step:
            break  # the two walks met: the curve closed inside the limits
    return np.concatenate([np.array(sides[1][::-1]).reshape(-1, len(seed)), seed[None, :],
                           np.array(sides[0]).reshape(-1, len(seed))])  # fmt: skip


def trace_curves(
    robot: Kinematics,
    x0: FloatArray,
    seeds: FloatArray,
    box: tuple[FloatArray, FloatArray, NDArray[np.bool_]],
    *,
    step: float,
) -> Arcs:
    """Every arc inside the limits ``box = (lower, upper, periodic)`` of the curves through the ``seeds``
    ``(K, n)`` (on ``x(0)`` and inside the limits; on a periodic joint without limits a walk closes modulo a
    full turn): a seed within ``2 step`` of an arc traced already starts no new walk."""
    pieces: list[FloatArray] = []
    remaining = np.asarray(seeds, dtype=np.float64)
    while len(remaining) and len(pieces) < MAX_BRANCHES:
        arc = _walk(robot, x0, remaining[0], box, step)
        pieces.append(arc)
        near = np.array([np.min(_gap(arc, s, box[2])) for s in remaining])
        remaining = remaining[near >= 2.0 * step]
    return Arcs(pieces, step, len(pieces))


def spread(robot: Kinematics, x0: FloatArray, arcs: Arcs, count: int) -> FloatArray:
    """``count`` entries ``(count, n)`` evenly spaced by arc length over all ``arcs`` (the arcs' single points
    where they have no length), projected onto ``x(0)``; those whose projection fails are dropped."""
    n = robot.n
    if not arcs.pieces:
        return np.zeros((0, n))
    seg = [np.linalg.norm(np.diff(p, axis=0), axis=-1) for p in arcs.pieces]
    ends = np.cumsum([float(sg.sum()) for sg in seg])
    total = float(ends[-1])
    if total <= 0.0:
        return np.array([p[0] for p in arcs.pieces])
    at = (np.arange(count) + 0.5) * (total / count)  # positions along the arcs laid end to end
    which = np.minimum(np.searchsorted(ends, at, side="right"), len(ends) - 1)
    out = np.empty((count, n))
    for k, (p, sg) in enumerate(zip(arcs.pieces, seg, strict=True)):
        mine = which == k
        if not mine.any():
            continue
        cum = np.concatenate([[0.0], np.cumsum(sg)])
        local = at[mine] - (ends[k] - cum[-1])
        out[mine] = np.stack([np.interp(local, cum, p[:, j]) for j in range(n)], axis=-1)
    qp, ok = project_to_task(robot, out, x0)
    return qp[ok]
