"""Batched placements of a URDF arm's collision objects along a joint path, their bounding capsules, the
lower bounds on pair distances that let a check skip the exact (coal) query wherever two bodies are apart, and
how far the bodies can move between samples.

The placements are the forward kinematics of the whole tree (joints off the chain stay at their neutral value),
the bounds closed-form distances, all in compiled (numba) loops over the samples. Each object has a capsule
fitted to it (:mod:`repik.robots.capsules`): the distance between two objects is at least the distance between
their capsules; between an object and a sphere, box or capsule obstacle at least the distance from its capsule to
the obstacle (exact, in closed form). These bound the signed distance where the bodies are apart; where they
touch, the bound is not positive (a penetration may be deeper than it says). Only the pairs and samples whose
bound is small enough reach coal's GJK/EPA query, and every cell with a bound that is not positive does.

A check's pairs are two arrays ``ia``, ``ib``: robot object ``ia[k]`` against robot object ``ib[k]``, or, where
``ib[k] < 0``, against obstacle ``-ib[k] - 1`` of the check's obstacle frames (:func:`obstacle_frames`).
"""

from __future__ import annotations

import math
from functools import cached_property
from typing import Any

import numba as nb
import numpy as np
from numpy.typing import NDArray

import repik._kernel_cache  # noqa: F401  (chooses numba's cache folder before any kernel is defined)
from repik._kernel_cache import compiled_call
from repik.robots.capsules import box_corners, seg_box, seg_dist

__all__ = [
    "NO_OBSTACLES",
    "JointSweep",
    "capsule_distances",
    "lower_bounds",
    "obstacle_frames",
    "obstacle_supports",
    "reach_coefficients",
]

FloatArray = NDArray[np.float64]


#: subtracted from every bound, for the rounding of the closed-form distances (metres; their error is below
#: about 1e-8 of the segments' lengths, nearly parallel segments included)
ROUNDING = 1e-7

#: a capsule farther than this (metres) from a box obstacle gets the bound of its bounding sphere instead of
#: the exact segment-to-box distance (still a lower bound, cheaper to compute)
BOX_EXACT_BELOW = 0.1

#: joint kinds of the tree kernel
FIXED, REVOLUTE, PRISMATIC = 0, 1, 2


def sweep_layout(geometry: Any) -> tuple[NDArray[np.int64], FloatArray, tuple[FloatArray, FloatArray, FloatArray]]:
    """What a :class:`JointSweep` places along a path, in the frames of the joints that carry them: each robot
    object's joint, its capsule's ends as points ``(G, 2, 3)``, the capsules ``(a, b, radius)``."""
    gm = geometry.geometry_model
    joint = np.array([int(o.parentJoint) for o in gm.geometryObjects[: geometry.robot_objects]], dtype=np.int64)
    a, b, radii = geometry.capsules
    return joint, np.ascontiguousarray(np.stack([a, b], axis=1)), (a, b, radii)


def kinematic_tree(geometry: Any) -> tuple[Any, ...]:
    """The tree of ``geometry``'s model as arrays for :func:`_tree_fk`: parent, placement rotation and
    translation, kind (joints off the chain are fixed at their neutral value), unit axis and the column of
    ``q`` of each joint."""
    import pinocchio as pin

    model, arm = geometry.model, geometry.arm
    J = model.njoints
    column = {j: i for i, j in enumerate(arm.pinocchio_joint_ids)}
    data = model.createData()
    q0 = pin.neutral(model)
    pin.forwardKinematics(model, data, q0)
    parents = np.array([max(int(model.parents[j]), 0) for j in range(J)], dtype=np.int64)
    MR = np.array([np.asarray(model.jointPlacements[j].rotation) for j in range(J)]).reshape(J, 3, 3)
    Mp = np.array([np.asarray(model.jointPlacements[j].translation) for j in range(J)]).reshape(J, 3)
    kind = np.zeros(J, dtype=np.int64)
    axis = np.zeros((J, 3))
    col = np.full(J, -1, dtype=np.int64)
    for j in range(1, J):
        if j not in column:  # off the chain: rigid at its neutral placement
            M = model.jointPlacements[j] * data.joints[j].M if model.joints[j].nq else model.jointPlacements[j]
            MR[j], Mp[j] = np.asarray(M.rotation), np.asarray(M.translation)
            continue
        Sv = np.asarray(data.joints[j].S, dtype=np.float64).reshape(6)  # motion subspace (linear; angular)
        if np.linalg.norm(Sv[3:]) > 0.5:  # revolute (continuous included): turns about the axis
            kind[j], axis[j] = REVOLUTE, Sv[3:] / np.linalg.norm(Sv[3:])
        else:  # prismatic: slides along the axis
            kind[j], axis[j] = PRISMATIC, Sv[:3] / np.linalg.norm(Sv[:3])
        col[j] = column[j]
    return parents, MR, Mp, kind, axis, col


@nb.njit(cache=True)
def _tree_fk(parents, MR, Mp, kind, axis, col, q, sin_q, cos_q, obj_joint, obj_points):  # type: ignore[no-untyped-def]  # pragma: no cover
    """World rotations ``(S, J, 3, 3)``, positions ``(S, J, 3)`` of the joints along ``q`` ``(S, n)``, and the
    world positions ``(K, S, G, 3)`` of points ``obj_points`` ``(G, K, 3)`` fixed in the frames ``obj_joint``."""
    S, J = q.shape[0], parents.shape[0]
    R = np.empty((S, J, 3, 3))
    p = np.empty((S, J, 3))
    G, K = obj_points.shape[0], obj_points.shape[1]
    pts = np.empty((K, S, G, 3))
    T = np.empty((3, 3))
    Rot = np.empty((3, 3))
    for s in range(S):
        for i in range(3):
            p[s, 0, i] = 0.0
            for c in range(3):
                R[s, 0, i, c] = 1.0 if i == c else 0.0
        for j in range(1, J):
            a = parents[j]
            for i in range(3):
                acc = 0.0
                for c in range(3):
                    acc += R[s, a, i, c] * Mp[j, c]
                    T[i, c] = R[s, a, i, 0] * MR[j, 0, c] + R[s, a, i, 1] * MR[j, 1, c] + R[s, a, i, 2] * MR[j, 2, c]
                p[s, j, i] = p[s, a, i] + acc
            if kind[j] == 1:
                x, y, z = axis[j, 0], axis[j, 1], axis[j, 2]
                sn, cs = sin_q[s, col[j]], cos_q[s, col[j]]
                v = 1.0 - cs
                Rot[0, 0], Rot[0, 1], Rot[0, 2] = cs + x * x * v, x * y * v - z * sn, x * z * v + y * sn
                Rot[1, 0], Rot[1, 1], Rot[1, 2] = y * x * v + z * sn, cs + y * y * v, y * z * v - x * sn
                Rot[2, 0], Rot[2, 1], Rot[2, 2] = z * x * v - y * sn, z * y * v + x * sn, cs + z * z * v
                for i in range(3):
                    for c in range(3):
                        R[s, j, i, c] = T[i, 0] * Rot[0, c] + T[i, 1] * Rot[1, c] + T[i, 2] * Rot[2, c]
            else:
                for i in range(3):
                    for c in range(3):
                        R[s, j, i, c] = T[i, c]
                if kind[j] == 2:
                    qi = q[s, col[j]]
                    for i in range(3):
                        p[s, j, i] += qi * (T[i, 0] * axis[j, 0] + T[i, 1] * axis[j, 1] + T[i, 2] * axis[j, 2])
        for g in range(G):
            jg = obj_joint[g]
            for k in range(K):
                for i in range(3):
                    acc = p[s, jg, i]
                    for c in range(3):
                        acc += R[s, jg, i, c] * obj_points[g, k, c]
                    pts[k, s, g, i] = acc
    return R, p, pts


class JointSweep:
    """World placements ``R`` ``(S, J, 3, 3)``, ``p`` ``(S, J, 3)`` of every joint of ``geometry``'s model along
    ``q`` ``(S, n)``; for the robot's collision objects, the world end points of their capsules
    (:attr:`capsule_ends`) and the motion bounds between samples (:attr:`motion`, :meth:`pair_motion`)."""

    def __init__(self, geometry: Any, q: FloatArray) -> None:
        self.joint, points, self._local = geometry.sweep_layout
        self.capsule_radii = self._local[2]
        q = np.ascontiguousarray(q, dtype=np.float64)
        self._arm, self.q = geometry.arm, q
        # (the sines and cosines vectorised by numpy: a scalar libm call for each would cost more than the rest)
        self.R, self.p, pts = compiled_call(_tree_fk, *geometry.tree, q, np.sin(q), np.cos(q), self.joint, points)
        #: world end points ``(S, G, 3)`` of the objects' capsules
        self.capsule_ends = (pts[0], pts[1])

    @cached_property
    def pinocchio_q(self) -> FloatArray:
        """The configurations as Pinocchio's model takes them ``(S, nq)`` (for the exact queries of the checks
        that share this sweep)."""
        return self._arm.to_pinocchio(self.q)

    @cached_property
    def world_motion(self) -> FloatArray:
        """Bounds ``(S - 1, G)`` on how far any point of each object moves in the world from one sample to the
        next."""
        A, B = self.capsule_ends
        return compiled_call(_world_motion, self.R, A, B, self.joint, self.capsule_radii)

    @cached_property
    def world_travel(self) -> FloatArray:
        """The cumulative bound ``(S, G)`` on how far each object has moved in the world along the path since
        its first sample (the sum of :attr:`world_motion` over the steps)."""
        out = np.zeros((self.q.shape[0], self.capsule_radii.shape[0]))
        np.cumsum(self.world_motion, axis=0, out=out[1:])
        return out

    def motion(self, objects: Any) -> FloatArray:
        """Bounds ``(S - 1, len(objects))`` on how far any point of each of ``objects`` moves from one sample to
        the next (in the world)."""
        return self.world_motion[:, np.asarray(objects, dtype=np.intp)]

    def pair_motion(self, ia: Any, ib: Any) -> FloatArray:
        """Bounds ``(S - 1, P)`` on how much the distance of each object pair ``(ia[k], ib[k])`` can change from
        one sample to the next: how far any point of one object moves in the frame of the other (the smaller
        of the two ways round). A distance does not change when both bodies move together, so this is far
        below the sum of their motions in the world for two links of the same arm."""
        ia, ib = np.asarray(ia, dtype=np.int64), np.asarray(ib, dtype=np.int64)
        return compiled_call(_pair_motion, self.R, self.p, self.joint, *self._local, ia, ib)


@nb.njit(cache=True)
def _world_motion(R, A, B, joint, rc):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Bounds ``(S - 1, G)`` on the displacement in the world of the capsules (world ends ``A``, ``B`` ``(S, G,
    3)``, radii ``rc``) carried by the joints ``joint`` (placements ``R`` ``(S, J, 3, 3)``) between consecutive
    samples: the ends' displacement plus the radius times the spectral norm of the change of the joint's
    rotation, ``2 sin(theta / 2)``."""
    S, J, G = A.shape[0], R.shape[1], A.shape[1]
    out = np.empty((max(S - 1, 0), G))
    chord = np.empty(J)
    for s in range(S - 1):
        for j in range(J):
            tr = 0.0
            for i in range(3):
                for c in range(3):
                    tr += R[s, j, i, c] * R[s + 1, j, i, c]
            # the angle of R_s^T R_{s+1}: cos(theta) = (tr - 1) / 2, and 2 sin(theta / 2) = sqrt(2 - 2 cos(theta))
            chord[j] = math.sqrt(max(3.0 - tr, 0.0))
        for g in range(G):
            da = db = 0.0
            for i in range(3):
                da += (A[s + 1, g, i] - A[s, g, i]) ** 2
                db += (B[s + 1, g, i] - B[s, g, i]) ** 2
            out[s, g] = math.sqrt(max(da, db)) + rc[g] * chord[joint[g]]
    return out


@nb.njit(cache=True)
def _pair_motion(R, p, joint, A, B, rc, ia, ib):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """:meth:`JointSweep.pair_motion`: the relative placement ``Q``, ``t`` of object ``g``'s joint frame in
    object ``h``'s once a sample, the ends of ``g``'s capsule seen from ``h`` (``Q x + t``) and of ``h``'s seen
    from ``g`` (``Q^T (x - t)``); both ways round turn by the same angle."""
    S, P = R.shape[0], ia.shape[0]
    out = np.empty((S - 1, P))
    Q = np.empty((2, 3, 3))
    t = np.empty(3)
    e = np.empty((2, 4, 3))  # g's ends seen from h, h's ends seen from g; this sample and the one before
    for k in range(P):
        g, h = ia[k], ib[k]
        jg, jh = joint[g], joint[h]
        for s in range(S):
            cur = s % 2
            for i in range(3):
                ti = 0.0
                for c in range(3):
                    Q[cur, i, c] = (
                        R[s, jh, 0, i] * R[s, jg, 0, c]
                        + R[s, jh, 1, i] * R[s, jg, 1, c]
                        + R[s, jh, 2, i] * R[s, jg, 2, c]
                    )
                    ti += R[s, jh, c, i] * (p[s, jg, c] - p[s, jh, c])
                t[i] = ti
            for i in range(3):
                e[cur, 0, i] = t[i] + Q[cur, i, 0] * A[g, 0] + Q[cur, i, 1] * A[g, 1] + Q[cur, i, 2] * A[g, 2]
                e[cur, 1, i] = t[i] + Q[cur, i, 0] * B[g, 0] + Q[cur, i, 1] * B[g, 1] + Q[cur, i, 2] * B[g, 2]
                e[cur, 2, i] = (
                    Q[cur, 0, i] * (A[h, 0] - t[0]) + Q[cur, 1, i] * (A[h, 1] - t[1]) + Q[cur, 2, i] * (A[h, 2] - t[2])
                )
                e[cur, 3, i] = (
                    Q[cur, 0, i] * (B[h, 0] - t[0]) + Q[cur, 1, i] * (B[h, 1] - t[1]) + Q[cur, 2, i] * (B[h, 2] - t[2])
                )
            if s == 0:
                continue
            prev = 1 - cur
            d0 = d1 = d2 = d3 = tr = 0.0
            for i in range(3):
                d0 += (e[cur, 0, i] - e[prev, 0, i]) ** 2
                d1 += (e[cur, 1, i] - e[prev, 1, i]) ** 2
                d2 += (e[cur, 2, i] - e[prev, 2, i]) ** 2
                d3 += (e[cur, 3, i] - e[prev, 3, i]) ** 2
                for c in range(3):
                    tr += Q[prev, c, i] * Q[cur, c, i]
            chord = math.sqrt(max(3.0 - tr, 0.0))
            out[s - 1, k] = min(math.sqrt(max(d0, d1)) + rc[g] * chord, math.sqrt(max(d2, d3)) + rc[h] * chord)
    return out


@nb.njit(cache=True)
def _volumes(A, B, rc, ia, ib, exact_below, obstacles, need, out, shift):  # type: ignore[no-untyped-def]  # pragma: no cover
    """Into ``out`` ``(S, P)``, where ``need``: the distance between the capsules of pair ``k`` (``ia[k]``,
    ``ib[k]``: module docstring) at sample ``s`` less ``shift``, the larger of that and what ``out`` holds.
    Capsules of world ends ``A``, ``B`` ``(S, G, 3)`` and radii ``rc``; ``obstacles`` as :func:`obstacle_frames`
    gives them: obstacle ``o`` of ``kind[o]`` (0 sphere: centre ``u[o]``; 1 box: half extents ``u[o]``; 2
    capsule: segment ``u[o]``-``v[o]``; 3 half-space ``u[o] . y <= v[o, 0]``, exact) of radius ``radius[o]``,
    in whose frame a world point ``x`` is at ``M[o] x + m0[o]``; against a box, a cheaper bound (the distance
    from the capsule's middle, less its half length) where that is above ``exact_below``. (Serial and scalar,
    every cell's code in the loop: a check asks for a few thousand cells, fewer than it takes to pay for waking
    threads or passing arrays to a helper.)"""
    S, P = need.shape
    kind, M, m0, u, v, radius = obstacles
    a, b, h = np.empty(3), np.empty(3), np.empty(3)
    knots, d3 = np.empty(8), np.empty(3)
    for s in range(S):
        for k in range(P):
            if not need[s, k]:
                continue
            g, o = ia[k], ib[k]
            if o >= 0:
                d = seg_dist(
                    A[s, g, 0] - A[s, o, 0], A[s, g, 1] - A[s, o, 1], A[s, g, 2] - A[s, o, 2],
                    B[s, g, 0] - A[s, g, 0], B[s, g, 1] - A[s, g, 1], B[s, g, 2] - A[s, g, 2],
                    B[s, o, 0] - A[s, o, 0], B[s, o, 1] - A[s, o, 1], B[s, o, 2] - A[s, o, 2],
                ) - rc[g] - rc[o]  # fmt: skip
                out[s, k] = max(out[s, k], d - shift)
                continue
            o = -o - 1
            for i in range(3):
                a[i] = m0[o, i] + M[o, i, 0] * A[s, g, 0] + M[o, i, 1] * A[s, g, 1] + M[o, i, 2] * A[s, g, 2]
                b[i] = m0[o, i] + M[o, i, 0] * B[s, g, 0] + M[o, i, 1] * B[s, g, 1] + M[o, i, 2] * B[s, g, 2]
            if kind[o] == 3:  # the capsule's lower end point over the plane, less its radius
                d = min(
                    u[o, 0] * a[0] + u[o, 1] * a[1] + u[o, 2] * a[2], u[o, 0] * b[0] + u[o, 1] * b[1] + u[o, 2] * b[2]
                ) - v[o, 0]
            elif kind[o] == 1:
                sq = half = 0.0
                for i in range(3):
                    x = abs(0.5 * (a[i] + b[i])) - u[o, i]
                    if x > 0.0:
                        sq += x * x
                    half += (b[i] - a[i]) ** 2
                d = math.sqrt(sq) - 0.5 * math.sqrt(half)
                if d < exact_below:
                    h[0], h[1], h[2] = u[o, 0], u[o, 1], u[o, 2]
                    d = seg_box(a, b, h, knots, d3)
            else:  # a sphere is a capsule of zero length
                d = seg_dist(
                    a[0] - u[o, 0], a[1] - u[o, 1], a[2] - u[o, 2],
                    b[0] - a[0], b[1] - a[1], b[2] - a[2],
                    v[o, 0] - u[o, 0], v[o, 1] - u[o, 1], v[o, 2] - u[o, 2],
                )  # fmt: skip
            out[s, k] = max(out[s, k], d - radius[o] - rc[g] - shift)
    return out


#: the obstacle frames of a check without obstacles (:func:`obstacle_frames` of none)
NO_OBSTACLES = (
    np.zeros(0, dtype=np.int64), np.zeros((0, 3, 3)), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3)),
    np.zeros(0),
)  # fmt: skip


def lower_bounds(
    sweep: JointSweep,
    ia: Any,
    ib: Any,
    frames: tuple[Any, ...] = NO_OBSTACLES,
    need: Any = None,
    out: Any = None,
    margin: float = 0.0,
) -> FloatArray:
    """Lower bounds ``(S, P)`` on the distances of the pairs ``(ia, ib)`` (module docstring; ``frames``: the
    obstacles' :func:`obstacle_frames`) along ``sweep``, from their capsules, less :data:`ROUNDING` and
    ``margin``; only the cells ``need`` ``(S, P)`` (all by default), into ``out`` (where the larger of the two is
    kept)."""
    A, B = sweep.capsule_ends
    ia, ib = np.asarray(ia, dtype=np.int64), np.asarray(ib, dtype=np.int64)
    if need is None:
        need, out = _every_cell(sweep, ia)
    shift = ROUNDING + margin
    return compiled_call(_volumes, A, B, sweep.capsule_radii, ia, ib, BOX_EXACT_BELOW, frames, need, out, shift)


def reach_coefficients(geometry: Any, ia: Any, ib: Any, q_max: Any = None) -> FloatArray:
    """Coefficients ``C`` ``(n, P)`` of a bound on how far the pairs ``(ia, ib)`` (module docstring) can move
    along any joint motion: between two configurations joined by a straight joint segment ``dq``, no distance
    of pair ``k`` changes by more than ``sum_i |dq_i| C[i, k]``, and at a fraction ``t`` of the way by no more
    than ``t`` times that (the bound holds all along the segment, not only at its ends).

    A revolute joint ``i`` turning by ``dq_i`` moves a point by at most ``|dq_i|`` times its distance from the
    joint's origin, which is at most the lengths of the joint placements from joint ``i`` to the object's joint
    plus the object's reach from its joint (the capsule's farther end plus its radius), in any configuration; a
    prismatic joint moves it by ``|dq_i|`` (and lengthens the reach of the joints before it by at most
    ``q_max``, the largest ``|q|`` of each joint along the motion). Joints that carry both objects of a robot
    pair move them together and leave their distance unchanged: only the joints that carry one of them count
    (against an obstacle, every joint that carries the object)."""
    parents, _, Mp, kind, _, col = geometry.tree
    joint, _, (a, b, radius) = geometry.sweep_layout
    n = geometry.arm.n
    qm = np.zeros(n) if q_max is None else np.abs(np.asarray(q_max, dtype=np.float64))
    length = np.linalg.norm(Mp, axis=1) + np.where((kind == PRISMATIC) & (col >= 0), qm[np.maximum(col, 0)], 0.0)
    ext = np.maximum(np.linalg.norm(a, axis=1), np.linalg.norm(b, axis=1)) + radius

    def carried(g: int) -> dict[int, float]:
        """The chain columns that move object ``g``, each with its coefficient."""
        out, j, reach = {}, int(joint[g]), float(ext[g])
        while j > 0:
            if col[j] >= 0:
                out[int(col[j])] = 1.0 if kind[j] == PRISMATIC else reach
            reach += float(length[j])
            j = int(parents[j])
        return out

    ia, ib = np.asarray(ia, dtype=np.int64), np.asarray(ib, dtype=np.int64)
    cache = {g: carried(int(g)) for g in set(ia.tolist()) | set(ib[ib >= 0].tolist())}
    C = np.zeros((n, len(ia)))
    for k, (g, h) in enumerate(zip(ia.tolist(), ib.tolist(), strict=True)):
        cg, ch = cache[g], (cache[h] if h >= 0 else {})
        for i in set(cg) ^ set(ch):
            C[i, k] = cg.get(i, 0.0) + ch.get(i, 0.0)
    return C


def capsule_distances(sweep: JointSweep, ia: Any, ib: Any, frames: tuple[Any, ...] = NO_OBSTACLES) -> FloatArray:
    """Signed distances ``(S, P)`` between the capsules of the pairs ``(ia, ib)`` along ``sweep``: exact where
    they are apart; where they meet, the distance of the segments (or of the segment and the obstacle's core)
    less the radii — against a box, at least as deep as the capsule's radius."""
    A, B = sweep.capsule_ends
    ia, ib = np.asarray(ia, dtype=np.int64), np.asarray(ib, dtype=np.int64)
    need, out = _every_cell(sweep, ia)
    return compiled_call(_volumes, A, B, sweep.capsule_radii, ia, ib, np.inf, frames, need, out, 0.0)


def _every_cell(sweep: JointSweep, pairs: NDArray[Any]) -> tuple[NDArray[np.bool_], FloatArray]:
    shape = (sweep.q.shape[0], len(pairs))
    return np.ones(shape, dtype=np.bool_), np.full(shape, -np.inf)


def obstacle_frames(obstacles: Any, world: tuple[FloatArray, FloatArray]) -> tuple[Any, ...]:
    """The sphere, box and capsule ``obstacles`` (base frame, whose placement in the world is ``world = (R,
    t)``) as the arrays of :func:`lower_bounds`: kind, world-to-obstacle rotation and offset, the
    centre / half extents / first end, the second end, the radius."""
    Rw, tw = (np.asarray(x, dtype=np.float64) for x in world)
    O = len(obstacles)
    kind = np.zeros(O, dtype=np.int64)
    M, m0 = np.empty((O, 3, 3)), np.empty((O, 3))
    u, v, radius = np.zeros((O, 3)), np.zeros((O, 3)), np.zeros(O)
    for o, ob in enumerate(obstacles):
        RO, cO = np.eye(3), np.zeros(3)  # the obstacle's frame in the base frame
        if ob.kind == "sphere":
            u[o] = v[o] = ob.center
            radius[o] = ob.radius
        elif ob.kind == "box":
            RO, cO = np.asarray(ob.rotation, dtype=np.float64), np.asarray(ob.center, dtype=np.float64)
            kind[o], u[o] = 1, 0.5 * np.asarray(ob.size, dtype=np.float64)
        elif ob.kind == "halfspace":
            kind[o], u[o], v[o, 0] = 3, ob.normal, ob.offset
        else:  # capsule
            kind[o], u[o], v[o], radius[o] = 2, ob.a, ob.b, ob.radius
        M[o] = RO.T @ Rw.T  # world -> base: Rw^T (x - tw); base -> obstacle: RO^T (y - cO)
        m0[o] = -(M[o] @ tw) - RO.T @ cO
    return kind, M, m0, u, v, radius


def obstacle_supports(obstacles: Any, world: tuple[FloatArray, FloatArray]) -> tuple[FloatArray, list[int], FloatArray]:
    """The sphere, box and capsule ``obstacles`` (base frame, placed in the world at ``world = (R, t)``) as
    support sets in the world: points ``(V, 3)``, the number of points of each, radii (a sphere's centre, a box's
    corners, a capsule's axis; a half-space, unbounded, has none: no separation bound)."""
    Rw, tw = (np.asarray(x, dtype=np.float64) for x in world)
    pts, counts, radii = [], [], []
    for ob in obstacles:
        if ob.kind == "sphere":
            v, r = np.asarray(ob.center, dtype=np.float64)[None], ob.radius
        elif ob.kind == "box":
            corners = box_corners(0.5 * np.asarray(ob.size, dtype=np.float64))
            v, r = corners @ np.asarray(ob.rotation, dtype=np.float64).T + np.asarray(ob.center), 0.0
        elif ob.kind == "halfspace":
            v, r = np.empty((0, 3)), 0.0
        else:  # capsule
            v, r = np.array([ob.a, ob.b], dtype=np.float64), ob.radius
        pts.append(v @ Rw.T + tw)
        counts.append(len(v))
        radii.append(float(r))
    return np.concatenate(pts).reshape(-1, 3), counts, np.array(radii)
