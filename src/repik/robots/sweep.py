"""Batched placements of a URDF arm's collision objects along a joint path, their bounding spheres and
capsules, and the lower bounds on pair distances that let a check skip the exact (coal) query wherever two
bodies are apart.

The placements are the forward kinematics of the whole tree (joints off the chain stay at their neutral value),
the bounds closed-form distances, all in compiled (numba) loops over the samples. Each object has two bounding
volumes: the sphere coal puts about its local AABB and a capsule fitted to it (:mod:`repik.robots.capsules`).
The distance between two objects is at least the larger of the distance between their spheres and the distance
between their capsules; between an object and a sphere, box or capsule obstacle at least the distance from its
capsule to the obstacle (exact, in closed form). These bound the signed distance where the bodies are apart;
where they touch, the bound is not positive (a penetration may be deeper than it says). Only the pairs and
samples whose bound is small enough reach coal's GJK/EPA query, and every cell with a bound that is not positive
does.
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
    "JointSweep",
    "VolumeBounds",
    "capsule_distances",
    "capsule_obstacle_distances",
    "obstacle_frames",
    "obstacle_lower_bounds",
    "pair_lower_bounds",
]

FloatArray = NDArray[np.float64]


#: subtracted from every bound, for the rounding of the closed-form distances (metres; their error is below
#: about 1e-8 of the segments' lengths, nearly parallel segments included)
ROUNDING = 1e-7

#: a capsule farther than this (metres) from a box obstacle gets the bound of its bounding sphere instead of
#: the exact segment-to-box distance (still a lower bound, cheaper to compute)
BOX_EXACT_BELOW = 0.1

#: every how many samples a check's volume bounds are computed for every pair (:class:`VolumeBounds`)
COARSE = 8

#: joint kinds of the tree kernel
FIXED, REVOLUTE, PRISMATIC = 0, 1, 2


def sweep_layout(geometry: Any) -> tuple[NDArray[np.int64], FloatArray, tuple[FloatArray, FloatArray, FloatArray]]:
    """What a :class:`JointSweep` places along a path, in the frames of the joints that carry them: each robot
    object's joint, its bounding sphere's centre and capsule ends as points ``(G, 3, 3)``, the capsules
    ``(a, b, radius)``."""
    gm = geometry.geometry_model
    joint = np.array([int(o.parentJoint) for o in gm.geometryObjects[: geometry.robot_objects]], dtype=np.int64)
    centre = np.einsum("gij,gj->gi", geometry.local_R, geometry.sphere_centre) + geometry.local_p
    a, b, radii = geometry.capsules
    return joint, np.ascontiguousarray(np.stack([centre, a, b], axis=1)), (a, b, radii)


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
def _tree_fk(parents, MR, Mp, kind, axis, col, q, obj_joint, obj_points):  # type: ignore[no-untyped-def]  # pragma: no cover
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
                sn, cs = math.sin(q[s, col[j]]), math.cos(q[s, col[j]])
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
    ``q`` ``(S, n)``; for the robot's collision objects, the world centres ``(S, G, 3)`` of their bounding
    spheres, the world end points of their capsules (:attr:`capsule_ends`) and the motion bounds between
    samples (:attr:`motion`)."""

    def __init__(self, geometry: Any, q: FloatArray) -> None:
        self.joint, points, self._local = geometry.sweep_layout
        self.capsule_radii = self._local[2]
        q = np.ascontiguousarray(q, dtype=np.float64)
        self._arm, self.q = geometry.arm, q
        self.R, self.p, pts = compiled_call(_tree_fk, *geometry.tree, q, self.joint, points)
        self.centres = pts[0]
        #: world end points ``(S, G, 3)`` of the objects' capsules
        self.capsule_ends = (pts[1], pts[2])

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
def _pair_bounds(C, rs, A, B, rc, ia, ib, spheres, need, out, shift):  # type: ignore[no-untyped-def]  # pragma: no cover
    """Into ``out`` ``(S, P)``, where ``need``: the distance between the capsules of the pairs ``(ia, ib)`` (with
    ``spheres``, the larger of it and the distance between their bounding spheres), less ``shift``; the larger of
    that and what ``out`` holds. (Serial, and scalar: a check asks for a few thousand cells, less than it costs
    to wake threads.)"""
    S, P = C.shape[0], ia.shape[0]
    for s in range(S):
        for k in range(P):
            if not need[s, k]:
                continue
            g, h = ia[k], ib[k]
            d = seg_dist(
                A[s, g, 0] - A[s, h, 0], A[s, g, 1] - A[s, h, 1], A[s, g, 2] - A[s, h, 2],
                B[s, g, 0] - A[s, g, 0], B[s, g, 1] - A[s, g, 1], B[s, g, 2] - A[s, g, 2],
                B[s, h, 0] - A[s, h, 0], B[s, h, 1] - A[s, h, 1], B[s, h, 2] - A[s, h, 2],
            ) - rc[g] - rc[h]  # fmt: skip
            if spheres:
                x, y, z = C[s, g, 0] - C[s, h, 0], C[s, g, 1] - C[s, h, 1], C[s, g, 2] - C[s, h, 2]
                d = max(d, math.sqrt(x * x + y * y + z * z) - rs[g] - rs[h])
            out[s, k] = max(out[s, k], d - shift)
    return out


@nb.njit(cache=True)
def _obstacle_bounds(A, B, rc, ig, io, need, out, shift, exact_below, kind, M, m0, u, v, radius):  # type: ignore[no-untyped-def]  # pragma: no cover
    """Capsules (world ends ``A``, ``B`` ``(S, G, 3)``, radii ``rc``) of the objects ``ig`` ``(P,)`` against the
    obstacles ``io`` ``(P,)``, obstacle ``o`` of ``kind[o]`` (0 sphere: centre ``u[o]``; 1 box: half extents
    ``u[o]``; 2 capsule: segment ``u[o]``–``v[o]``) of radius ``radius[o]``, in whose frame a world point ``x``
    is at ``M[o] x + m0[o]``; against a box, the exact segment distance only below ``exact_below``. Into ``out``
    where ``need``, less ``shift`` (the larger of that and what ``out`` holds)."""
    S, P = A.shape[0], ig.shape[0]
    a, b, h = np.empty(3), np.empty(3), np.empty(3)
    knots, d3 = np.empty(8), np.empty(3)
    for s in range(S):
        for k in range(P):
            if not need[s, k]:
                continue
            g, o = ig[k], io[k]
            for i in range(3):
                a[i] = m0[o, i] + M[o, i, 0] * A[s, g, 0] + M[o, i, 1] * A[s, g, 1] + M[o, i, 2] * A[s, g, 2]
                b[i] = m0[o, i] + M[o, i, 0] * B[s, g, 0] + M[o, i, 1] * B[s, g, 1] + M[o, i, 2] * B[s, g, 2]
            if kind[o] == 1:
                # the distance from the capsule's middle to the box, less its half length, bounds it from
                # below; the exact segment distance only where that is small enough to matter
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


def _every_cell(sweep: JointSweep, pairs: NDArray[Any]) -> tuple[NDArray[np.bool_], FloatArray]:
    shape = (sweep.q.shape[0], len(pairs))
    return np.ones(shape, dtype=np.bool_), np.full(shape, -np.inf)


def pair_lower_bounds(
    sweep: JointSweep, radii: FloatArray, ia: Any, ib: Any, need: Any = None, out: Any = None
) -> FloatArray:
    """Lower bounds ``(S, P)`` on the distances of the object pairs ``(ia[k], ib[k])`` along ``sweep``: the larger
    of the sphere bound (sphere radii ``radii``) and the capsule bound; only the cells ``need`` ``(S, P)`` (all by
    default), into ``out`` (where the larger of the two is kept)."""
    a, b = sweep.capsule_ends
    ia, ib = np.asarray(ia, dtype=np.int64), np.asarray(ib, dtype=np.int64)
    if need is None:
        need, out = _every_cell(sweep, ia)
    args = (sweep.centres, radii, a, b, sweep.capsule_radii, ia, ib, True, need, out, ROUNDING)
    return compiled_call(_pair_bounds, *args)


def capsule_distances(sweep: JointSweep, ia: Any, ib: Any) -> FloatArray:
    """Signed distances ``(S, P)`` between the capsules of the object pairs ``(ia[k], ib[k])`` along ``sweep``
    (exact for capsules, penetrations included: the distance of the segments less both radii)."""
    a, b = sweep.capsule_ends
    ia, ib = np.asarray(ia, dtype=np.int64), np.asarray(ib, dtype=np.int64)
    need, out = _every_cell(sweep, ia)
    radii = sweep.capsule_radii
    return compiled_call(_pair_bounds, sweep.centres, radii, a, b, radii, ia, ib, False, need, out, 0.0)


def obstacle_frames(obstacles: Any, world: tuple[FloatArray, FloatArray]) -> tuple[Any, ...]:
    """The sphere, box and capsule ``obstacles`` (base frame, whose placement in the world is ``world = (R,
    t)``) as the arrays of :func:`obstacle_lower_bounds`: kind, world-to-obstacle rotation and offset, the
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
        else:  # capsule
            kind[o], u[o], v[o], radius[o] = 2, ob.a, ob.b, ob.radius
        M[o] = RO.T @ Rw.T  # world -> base: Rw^T (x - tw); base -> obstacle: RO^T (y - cO)
        m0[o] = -(M[o] @ tw) - RO.T @ cO
    return kind, M, m0, u, v, radius


def obstacle_supports(obstacles: Any, world: tuple[FloatArray, FloatArray]) -> tuple[FloatArray, list[int], FloatArray]:
    """The sphere, box and capsule ``obstacles`` (base frame, placed in the world at ``world = (R, t)``) as
    support sets in the world: points ``(V, 3)``, the number of points of each, radii (a sphere's centre, a box's
    corners, a capsule's axis)."""
    Rw, tw = (np.asarray(x, dtype=np.float64) for x in world)
    pts, counts, radii = [], [], []
    for ob in obstacles:
        if ob.kind == "sphere":
            v, r = np.asarray(ob.center, dtype=np.float64)[None], ob.radius
        elif ob.kind == "box":
            corners = box_corners(0.5 * np.asarray(ob.size, dtype=np.float64))
            v, r = corners @ np.asarray(ob.rotation, dtype=np.float64).T + np.asarray(ob.center), 0.0
        else:  # capsule
            v, r = np.array([ob.a, ob.b], dtype=np.float64), ob.radius
        pts.append(v @ Rw.T + tw)
        counts.append(len(v))
        radii.append(float(r))
    return np.concatenate(pts).reshape(-1, 3), counts, np.array(radii)


def obstacle_lower_bounds(
    sweep: JointSweep, frames: tuple[Any, ...], ig: Any, io: Any, need: Any = None, out: Any = None
) -> FloatArray:
    """Lower bounds ``(S, P)`` on the distances between the objects ``ig`` ``(P,)`` of ``sweep`` (their
    capsules) and the obstacles ``io`` ``(P,)`` of ``frames`` (:func:`obstacle_frames`); only the cells ``need``
    (all by default), into ``out`` (where the larger of the two is kept)."""
    A, B = sweep.capsule_ends
    ig, io = np.asarray(ig, dtype=np.int64), np.asarray(io, dtype=np.int64)
    if need is None:
        need, out = _every_cell(sweep, ig)
    args = (A, B, sweep.capsule_radii, ig, io, need, out, ROUNDING, BOX_EXACT_BELOW, *frames)
    return compiled_call(_obstacle_bounds, *args)


def capsule_obstacle_distances(sweep: JointSweep, frames: tuple[Any, ...], ig: Any, io: Any) -> FloatArray:
    """Distances ``(S, P)`` between the capsules of the objects ``ig`` and the obstacles ``io`` of ``frames``,
    exact where they are apart; where they meet, less than zero by the capsule's radius (a capsule against a
    box: at least that deep), by the overlap of the radii against a sphere or capsule."""
    A, B = sweep.capsule_ends
    ig, io = np.asarray(ig, dtype=np.int64), np.asarray(io, dtype=np.int64)
    need, out = _every_cell(sweep, ig)
    return compiled_call(_obstacle_bounds, A, B, sweep.capsule_radii, ig, io, need, out, 0.0, np.inf, *frames)


@nb.njit(cache=True)
def _between(lb, rows, travel, ia, ib):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Into ``lb`` ``(S, P)`` between the sorted ``rows`` where it is known: the larger of the bounds of the two
    rows around, less how far the pair's objects ``(ia, ib)`` (``ib < 0``: an obstacle, which does not move)
    can have moved since (or until) then, from their cumulative world ``travel`` ``(S, G)``."""
    P = lb.shape[1]
    for r in range(rows.shape[0] - 1):
        k0, k1 = rows[r], rows[r + 1]
        for j in range(P):
            g, h = ia[j], ib[j]
            t0, t1 = travel[k0, g], travel[k1, g]
            if h >= 0:
                t0 += travel[k0, h]
                t1 += travel[k1, h]
            for k in range(k0 + 1, k1):
                t = travel[k, g] + (travel[k, h] if h >= 0 else 0.0)
                lb[k, j] = max(lb[k0, j] - (t - t0), lb[k1, j] - (t1 - t))


@nb.njit(cache=True)
def _needing(lb, done, level):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The cells not ``done`` whose bound is below ``level`` or not positive; they are marked done."""
    S, P = lb.shape
    need = np.zeros((S, P), dtype=np.bool_)
    for k in range(S):
        for j in range(P):
            if not done[k, j] and (lb[k, j] < level or lb[k, j] <= 0.0):
                need[k, j] = done[k, j] = True
    return need


class VolumeBounds:
    """Lower bounds :attr:`lb` ``(S, P)`` on the distances of a check's pairs along one sweep, computed where they
    matter: the volume bounds of every pair on every :data:`COARSE`-th sample (and the last); between those,
    the bounds that follow from how far the objects can move in the world (a distance changes by no more
    than the two bodies move), and the volume bound itself wherever :meth:`refine` asks for it.

    ``fill(need, out)``: the volume bounds of the cells ``need`` ``(S, P)`` into ``out`` (the larger of the two
    kept); ``objects`` ``(P, 2)``: the sweep's objects of each pair (second column ``-1``: an obstacle);
    ``exists`` ``(S,)``: the samples of the path (the others get ``inf``)."""

    def __init__(self, sweep: JointSweep, fill: Any, objects: NDArray[np.intp], exists: NDArray[np.bool_]) -> None:
        S, P = exists.shape[0], objects.shape[0]
        self._fill = fill
        #: the samples where every pair's volume bound is computed
        self.rows = np.unique(np.r_[np.arange(0, S, COARSE), S - 1]).astype(np.intp)
        self._done = np.zeros((S, P), dtype=np.bool_)
        self._done[self.rows] = True
        self.lb = np.full((S, P), -np.inf)
        fill(self._done, self.lb)
        ia = np.ascontiguousarray(objects[:, 0], dtype=np.int64)
        ib = np.ascontiguousarray(objects[:, 1], dtype=np.int64)
        compiled_call(_between, self.lb, self.rows, sweep.world_travel, ia, ib)
        self._done[~exists] = True
        self.lb[~exists] = np.inf

    def refine(self, level: float) -> None:
        """The volume bounds of every cell whose bound is below ``level`` or not positive (once a cell)."""
        self._fill(compiled_call(_needing, self.lb, self._done, level), self.lb)
