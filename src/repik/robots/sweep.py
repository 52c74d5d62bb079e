"""Batched placements of a URDF arm's collision objects along a joint path, bounding spheres, and the lower
bounds on pair distances that let a check skip the exact (coal) query wherever two bodies are far apart.

The placements are the forward kinematics of the whole tree, vectorised over the samples in numpy (joints off
the chain stay at their neutral value); each object's bounding sphere is the one coal puts about its local
AABB. The distance between two objects is at least the distance between their spheres; between an object and a
sphere, box or capsule obstacle at least the distance from the sphere's centre to the obstacle minus its
radius. Only the pairs and samples whose bound is small enough reach coal's GJK/EPA query.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["JointSweep", "obstacle_lower_bounds"]

FloatArray = NDArray[np.float64]


def _rodrigues(axis: FloatArray, q: FloatArray) -> FloatArray:
    """Rotations ``(S, 3, 3)`` about the unit ``axis`` by angles ``q`` ``(S,)``."""
    K = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    s, c = np.sin(q)[:, None, None], np.cos(q)[:, None, None]
    return np.eye(3) + s * K + (1.0 - c) * (K @ K)


class JointSweep:
    """World placements ``R`` ``(S, J, 3, 3)``, ``p`` ``(S, J, 3)`` of every joint of ``geometry``'s model along
    ``q`` ``(S, n)``, and the world centres ``(S, G, 3)`` of the collision objects' bounding spheres."""

    def __init__(self, geometry: Any, q: FloatArray) -> None:
        import pinocchio as pin

        model = geometry.model
        arm = geometry.arm
        S = q.shape[0]
        J = model.njoints
        R = np.empty((S, J, 3, 3))
        p = np.empty((S, J, 3))
        R[:, 0] = np.eye(3)
        p[:, 0] = 0.0
        column = {j: i for i, j in enumerate(arm.pinocchio_joint_ids)}
        data = model.createData()
        pin.forwardKinematics(model, data, pin.neutral(model))
        for j in range(1, J):
            parent = int(model.parents[j])
            M = model.jointPlacements[j]
            Rm, pm = np.asarray(M.rotation), np.asarray(M.translation)
            Rp, pp = R[:, parent], p[:, parent]
            Rj = Rp @ Rm
            pj = pp + Rp @ pm
            if j in column:
                Sv = np.asarray(data.joints[j].S, dtype=np.float64).reshape(6)  # motion subspace (linear; angular)
                qi = q[:, column[j]]
                if np.linalg.norm(Sv[3:]) > 0.5:  # revolute (continuous included): turn about the axis
                    a = Sv[3:] / np.linalg.norm(Sv[3:])
                    Rj = Rj @ _rodrigues(a, qi)
                else:  # prismatic: slide along the axis
                    a = Sv[:3] / np.linalg.norm(Sv[:3])
                    pj = pj + np.einsum("sij,j,s->si", Rj, a, qi)
            R[:, j], p[:, j] = Rj, pj
        self.R, self.p = R, p
        gm = geometry.geometry_model
        self.joint = np.array([int(o.parentJoint) for o in gm.geometryObjects[: geometry.robot_objects]])
        self.local_R = geometry.local_R
        self.local_p = geometry.local_p
        centre_in_joint = np.einsum("gij,gj->gi", self.local_R, geometry.sphere_centre) + self.local_p
        self.centres = np.einsum("sgij,gj->sgi", R[:, self.joint], centre_in_joint) + p[:, self.joint]

    def transform(self, k: int, g: int) -> Any:
        """coal placement of object ``g`` at sample ``k``."""
        import coal

        j = self.joint[g]
        Rk, pk = self.R[k, j], self.p[k, j]
        return coal.Transform3s(Rk @ self.local_R[g], pk + Rk @ self.local_p[g])


def obstacle_lower_bounds(
    centres: FloatArray, radii: FloatArray, obstacle: Any, world: tuple[FloatArray, FloatArray]
) -> FloatArray:
    """Lower bounds ``(S, G)`` on the distance between objects (bounding spheres ``centres`` ``(S, G, 3)``,
    ``radii`` ``(G,)``, world frame) and a sphere, box or capsule ``obstacle`` given in the base frame, whose
    placement in the world is ``world = (R, t)``."""
    Rw, tw = world
    c = np.einsum("ij,sgj->sgi", Rw.T, centres - tw)  # sphere centres in the base frame
    if obstacle.kind == "sphere":
        d = np.linalg.norm(c - np.asarray(obstacle.center), axis=-1) - obstacle.radius
    elif obstacle.kind == "box":
        local = np.einsum("ji,sgj->sgi", obstacle.rotation, c - np.asarray(obstacle.center))
        half = 0.5 * np.asarray(obstacle.size)
        outside = np.maximum(np.abs(local) - half, 0.0)
        d = np.linalg.norm(outside, axis=-1)  # 0 inside the box
    else:  # capsule
        a, b = np.asarray(obstacle.a), np.asarray(obstacle.b)
        ab = b - a
        t = np.clip(np.einsum("sgi,i->sg", c - a, ab) / max(float(ab @ ab), 1e-300), 0.0, 1.0)
        d = np.linalg.norm(c - (a + t[..., None] * ab), axis=-1) - obstacle.radius
    return d - radii
