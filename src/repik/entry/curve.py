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
#: the joint box of a walk: lower and upper limits ``(n,)`` and which joints are periodic
Box = tuple[FloatArray, FloatArray, NDArray[np.bool_]]

#: most steps of one walk (with the default step of 4 degrees: 22 full turns of a joint)
MAX_STEPS = 2000
#: most curves traced (each from a seed that no arc traced before passes near)
MAX_BRANCHES = 16
#: seeds walked in the same round are at least this many steps apart (joint-space distance)
SEED_APART = 10.0
#: the corrector of a step: pseudo-inverse Newton onto x(0), at most this many evaluations, to this residual
NEWTON_EVALUATIONS = 20
PROJECTION_TOL = 1e-10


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


def _walk(robot: Kinematics, x0: FloatArray, seeds: FloatArray, box: Box, step: float) -> list[FloatArray]:
    """The arcs through ``seeds`` ``(K, n)``: compiled (:mod:`repik.entry.walk`) for a robot of the tracking
    kernels, else :func:`walk_numpy`."""
    from repik.tracking.task_kernels import kernel_model

    if kernel_model(robot) is None:
        return walk_numpy(robot, x0, seeds, box, step)
    from repik.entry.walk import walk_compiled

    return walk_compiled(robot, x0, seeds, box, step, max_steps=MAX_STEPS, newton=NEWTON_EVALUATIONS,
                         tol=PROJECTION_TOL)  # fmt: skip


def walk_numpy(robot: Kinematics, x0: FloatArray, seeds: FloatArray, box: Box, step: float) -> list[FloatArray]:
    """Both directions from each of the ``seeds`` ``(K, n)`` at once, until each walk leaves ``[lo, hi]``, fails
    to converge or meets its partner: the points of each seed's arc in order, ``(k, n)`` each."""
    lo, hi, periodic = box
    K, n = seeds.shape
    t0 = _tangent(robot, seeds, None)
    q = np.repeat(seeds, 2, axis=0)  # fronts 2i and 2i + 1 leave seed i in opposite directions
    t = np.empty_like(q)
    t[0::2], t[1::2] = t0, -t0
    alive = np.ones(2 * K, dtype=bool)
    sides: list[list[FloatArray]] = [[] for _ in range(2 * K)]
    for k in range(MAX_STEPS):
        idx = np.flatnonzero(alive)
        if idx.size == 0:
            break
        t[idx] = _tangent(robot, q[idx], t[idx])
        new, conv = project_to_task(robot, q[idx] + step * t[idx], x0, tol=PROJECTION_TOL,
                                    max_iterations=NEWTON_EVALUATIONS)  # fmt: skip
        inside = np.all((new >= lo) & (new <= hi), axis=-1)
        moved = np.linalg.norm(new - q[idx], axis=-1) < 2.0 * step  # not jumped to another branch
        keep = conv & inside & moved
        q[idx[keep]] = new[keep]
        for j in np.flatnonzero(keep):
            sides[idx[j]].append(new[j].copy())
        alive[idx[~keep]] = False
        if k > 2:  # the two walks of a seed met: its curve closed inside the limits
            met = alive[0::2] & alive[1::2] & (_gap(q[0::2], q[1::2], periodic) < 1.5 * step)
            alive[0::2] &= ~met
            alive[1::2] &= ~met
    back = [np.array(sides[2 * i + 1][::-1]).reshape(-1, n) for i in range(K)]
    ahead = [np.array(sides[2 * i]).reshape(-1, n) for i in range(K)]
    return [np.concatenate([back[i], seeds[i : i + 1], ahead[i]]) for i in range(K)]


def _apart(seeds: FloatArray, count: int, distance: float, periodic: NDArray[np.bool_]) -> FloatArray:
    """Up to ``count`` of the ``seeds``, each at least ``distance`` from those chosen before it."""
    chosen = [seeds[0]]
    for s in seeds[1:]:
        if len(chosen) == count:
            break
        if np.min(_gap(np.array(chosen), s, periodic)) >= distance:
            chosen.append(s)
    return np.array(chosen)


def _covered(arc: FloatArray, traced: FloatArray, periodic: NDArray[np.bool_], distance: float) -> bool:
    """Whether every tenth point of ``arc`` lies within ``distance`` of the points ``traced`` (it adds nothing)."""
    probe = arc[:: max(1, len(arc) // 10)]
    return bool(np.all(np.min(_gap(probe[:, None, :], traced[None, :, :], periodic), axis=-1) < distance))


def trace_curves(
    robot: Kinematics,
    x0: FloatArray,
    seeds: FloatArray,
    box: Box,
    *,
    step: float,
) -> Arcs:
    """Every arc inside the limits ``box = (lower, upper, periodic)`` of the curves through the ``seeds``
    ``(K, n)`` (on ``x(0)`` and inside the limits; on a periodic joint without limits a walk closes modulo a
    full turn): a seed within ``2 step`` of an arc traced already starts no new walk. The walks of seeds far
    apart (``SEED_APART`` steps) run together, in rounds, until every seed lies on an arc."""
    pieces: list[FloatArray] = []
    remaining = np.asarray(seeds, dtype=np.float64)
    while len(remaining) and len(pieces) < MAX_BRANCHES:
        batch = _apart(remaining, MAX_BRANCHES - len(pieces), SEED_APART * step, box[2])
        for arc in _walk(robot, x0, batch, box, step):
            if pieces and _covered(arc, np.concatenate(pieces), box[2], 2.0 * step):
                continue  # two seeds of one round on the same arc: keep it once
            pieces.append(arc)
            near = np.min(_gap(arc[None, :, :], remaining[:, None, :], box[2]), axis=-1)
            remaining = remaining[near >= 2.0 * step]
        remaining = remaining[[not any(np.array_equal(r, b) for b in batch) for r in remaining]]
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
