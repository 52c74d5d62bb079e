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
from typing import Any

import numba as nb
import numpy as np
from numpy.typing import NDArray

import repik._kernel_cache  # noqa: F401  (chooses numba's cache folder before any kernel is defined)
from repik._kernel_cache import compiled_call
from repik.robots.capsules import seg_box, seg_seg

__all__ = [
    "JointSweep",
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

#: joint kinds of the tree kernel
FIXED, REVOLUTE, PRISMATIC = 0, 1, 2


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


@nb.njit(cache=True, parallel=True)
def _tree_fk(parents, MR, Mp, kind, axis, col, q, obj_joint, obj_points):  # type: ignore[no-untyped-def]  # pragma: no cover
    """World rotations ``(S, J, 3, 3)``, positions ``(S, J, 3)`` of the joints along ``q`` ``(S, n)``, and the
    world positions ``(K, S, G, 3)`` of points ``obj_points`` ``(G, K, 3)`` fixed in the frames ``obj_joint``."""
    S, J = q.shape[0], parents.shape[0]
    R = np.empty((S, J, 3, 3))
    p = np.empty((S, J, 3))
    G, K = obj_points.shape[0], obj_points.shape[1]
    pts = np.empty((K, S, G, 3))
    for s in nb.prange(S):
        T = np.empty((3, 3))
        Rot = np.empty((3, 3))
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
        gm = geometry.geometry_model
        self.joint = np.array(
            [int(o.parentJoint) for o in gm.geometryObjects[: geometry.robot_objects]], dtype=np.int64
        )
        centre = np.einsum("gij,gj->gi", geometry.local_R, geometry.sphere_centre) + geometry.local_p
        a, b, self.capsule_radii = geometry.capsules
        self._local = (a, b, self.capsule_radii)
        points = np.ascontiguousarray(np.stack([centre, a, b], axis=1))  # (G, 3, 3) in the joints' frames
        q = np.ascontiguousarray(q, dtype=np.float64)
        self.R, self.p, pts = compiled_call(_tree_fk, *geometry.tree, q, self.joint, points)
        self.centres = pts[0]
        #: world end points ``(S, G, 3)`` of the objects' capsules
        self.capsule_ends = (pts[1], pts[2])

    def motion(self, objects: Any) -> FloatArray:
        """Bounds ``(S - 1, len(objects))`` on how far any point of each of ``objects`` moves from one sample to
        the next (in the world)."""
        eye = np.ascontiguousarray(np.broadcast_to(np.eye(3), (self.R.shape[0], 3, 3)))
        zero = np.zeros((self.R.shape[0], 3))
        objects = np.asarray(objects, dtype=np.int64)
        return compiled_call(_motion, self.R, self.p, self.joint, *self._local, eye, zero, objects)

    def pair_motion(self, ia: Any, ib: Any) -> FloatArray:
        """Bounds ``(S - 1, P)`` on how much the distance of each object pair ``(ia[k], ib[k])`` can change from
        one sample to the next: how far any point of one object moves in the frame of the other (the smaller
        of the two ways round). A distance does not change when both bodies move together, so this is far
        below the sum of their motions in the world for two links of the same arm."""
        ia, ib = np.asarray(ia, dtype=np.int64), np.asarray(ib, dtype=np.int64)
        return compiled_call(_pair_motion, self.R, self.p, self.joint, *self._local, ia, ib)


@nb.njit(cache=True)
def _motion_between(RA, pA, RB, pB, a, b, r):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Bounds ``(S - 1,)`` on the displacement of the capsule (ends ``a``, ``b`` and radius ``r`` in frame A)
    seen from frame B, between consecutive samples of the frames ``RA``, ``pA``, ``RB``, ``pB`` ``(S, 3, 3)``,
    ``(S, 3)``: the ends' displacement plus the radius times the spectral norm of the change of the relative
    rotation, ``2 sin(theta / 2)``."""
    S = RA.shape[0]
    ea = np.empty((S, 3))
    eb = np.empty((S, 3))
    Q = np.empty((S, 3, 3))
    for s in range(S):
        for i in range(3):
            xa = 0.0
            for c in range(3):
                xa += RB[s, c, i] * (pA[s, c] - pB[s, c])
            ea[s, i] = eb[s, i] = xa
            for c in range(3):
                acc = 0.0
                for k in range(3):
                    acc += RB[s, k, i] * RA[s, k, c]
                Q[s, i, c] = acc
        for i in range(3):
            sa = sb = 0.0
            for c in range(3):
                sa += Q[s, i, c] * a[c]
                sb += Q[s, i, c] * b[c]
            ea[s, i] += sa
            eb[s, i] += sb
    out = np.empty(S - 1)
    for s in range(S - 1):
        da = db = 0.0
        tr = 0.0
        for i in range(3):
            da += (ea[s + 1, i] - ea[s, i]) ** 2
            db += (eb[s + 1, i] - eb[s, i]) ** 2
            for c in range(3):
                tr += Q[s, c, i] * Q[s + 1, c, i]
        # the angle of Q_s^T Q_{s+1}: cos(theta) = (tr - 1) / 2, and 2 sin(theta / 2) = sqrt(2 - 2 cos(theta))
        chord = math.sqrt(max(3.0 - tr, 0.0))
        out[s] = math.sqrt(max(da, db)) + r * chord
    return out


@nb.njit(cache=True)
def _motion(R, p, joint, A, B, rc, eye, zero, objects):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    S, G = R.shape[0], objects.shape[0]
    out = np.empty((S - 1, G))
    for i in range(G):
        g = objects[i]
        out[:, i] = _motion_between(R[:, joint[g]], p[:, joint[g]], eye, zero, A[g], B[g], rc[g])
    return out


@nb.njit(cache=True)
def _pair_motion(R, p, joint, A, B, rc, ia, ib):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    S, P = R.shape[0], ia.shape[0]
    out = np.empty((S - 1, P))
    for k in range(P):
        g, h = ia[k], ib[k]
        Rg, pg, Rh, ph = R[:, joint[g]], p[:, joint[g]], R[:, joint[h]], p[:, joint[h]]
        one = _motion_between(Rg, pg, Rh, ph, A[g], B[g], rc[g])
        other = _motion_between(Rh, ph, Rg, pg, A[h], B[h], rc[h])
        for s in range(S - 1):
            out[s, k] = min(one[s], other[s])
    return out


@nb.njit(cache=True, parallel=True)
def _pair_bounds(C, rs, A, B, rc, ia, ib, spheres):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    S, P = C.shape[0], ia.shape[0]
    out = np.empty((S, P))
    for s in nb.prange(S):
        for k in range(P):
            g, h = ia[k], ib[k]
            d = seg_seg(A[s, g], B[s, g], A[s, h], B[s, h]) - rc[g] - rc[h]
            if spheres:
                sq = 0.0
                for i in range(3):
                    x = C[s, g, i] - C[s, h, i]
                    sq += x * x
                d = max(d, math.sqrt(sq) - rs[g] - rs[h])
            out[s, k] = d
    return out


def pair_lower_bounds(sweep: JointSweep, radii: FloatArray, ia: Any, ib: Any) -> FloatArray:
    """Lower bounds ``(S, P)`` on the distances of the object pairs ``(ia[k], ib[k])`` along ``sweep``: the larger
    of the sphere bound (sphere radii ``radii``) and the capsule bound."""
    a, b = sweep.capsule_ends
    ia, ib = np.asarray(ia, dtype=np.int64), np.asarray(ib, dtype=np.int64)
    out = compiled_call(_pair_bounds, sweep.centres, radii, a, b, sweep.capsule_radii, ia, ib, True)
    return out - ROUNDING


def capsule_distances(sweep: JointSweep, ia: Any, ib: Any) -> FloatArray:
    """Signed distances ``(S, P)`` between the capsules of the object pairs ``(ia[k], ib[k])`` along ``sweep``
    (exact for capsules, penetrations included: the distance of the segments less both radii)."""
    a, b = sweep.capsule_ends
    ia, ib = np.asarray(ia, dtype=np.int64), np.asarray(ib, dtype=np.int64)
    return compiled_call(_pair_bounds, sweep.centres, sweep.capsule_radii, a, b, sweep.capsule_radii, ia, ib, False)


@nb.njit(cache=True, parallel=True)
def _obstacle_bounds(A, B, rc, ig, io, exact_below, kind, M, m0, u, v, radius):  # type: ignore[no-untyped-def]  # pragma: no cover
    """Capsules (world ends ``A``, ``B`` ``(S, G, 3)``, radii ``rc``) of the objects ``ig`` ``(P,)`` against the
    obstacles ``io`` ``(P,)``, obstacle ``o`` of ``kind[o]`` (0 sphere: centre ``u[o]``; 1 box: half extents
    ``u[o]``; 2 capsule: segment ``u[o]``–``v[o]``) of radius ``radius[o]``, in whose frame a world point ``x``
    is at ``M[o] x + m0[o]``; against a box, the exact segment distance only below ``exact_below``."""
    S, P = A.shape[0], ig.shape[0]
    out = np.empty((S, P))
    for s in nb.prange(S):
        a = np.empty(3)
        b = np.empty(3)
        knots, d3 = np.empty(8), np.empty(3)
        for k in range(P):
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
                    d = seg_box(a, b, u[o], knots, d3)
            else:  # a sphere is a capsule of zero length
                d = seg_seg(a, b, u[o], v[o])
            out[s, k] = d - radius[o] - rc[g]
    return out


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


def obstacle_lower_bounds(sweep: JointSweep, frames: tuple[Any, ...], ig: Any, io: Any) -> FloatArray:
    """Lower bounds ``(S, P)`` on the distances between the objects ``ig`` ``(P,)`` of ``sweep`` (their
    capsules) and the obstacles ``io`` ``(P,)`` of ``frames`` (:func:`obstacle_frames`)."""
    A, B = sweep.capsule_ends
    ig, io = np.asarray(ig, dtype=np.int64), np.asarray(io, dtype=np.int64)
    args = (A, B, sweep.capsule_radii, ig, io, BOX_EXACT_BELOW, *frames)
    return compiled_call(_obstacle_bounds, *args) - ROUNDING


def capsule_obstacle_distances(sweep: JointSweep, frames: tuple[Any, ...], ig: Any, io: Any) -> FloatArray:
    """Distances ``(S, P)`` between the capsules of the objects ``ig`` and the obstacles ``io`` of ``frames``,
    exact where they are apart; where they meet, less than zero by the capsule's radius (a capsule against a
    box: at least that deep), by the overlap of the radii against a sphere or capsule."""
    A, B = sweep.capsule_ends
    ig, io = np.asarray(ig, dtype=np.int64), np.asarray(io, dtype=np.int64)
    return compiled_call(_obstacle_bounds, A, B, sweep.capsule_radii, ig, io, np.inf, *frames)
