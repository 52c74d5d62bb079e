"""Collision geometry of a URDF arm, apart from its kinematics (as Pinocchio keeps a ``GeometryModel`` apart
from its ``Model``): the URDF's ``<collision>`` elements, meshes found through ``package://`` paths and
package directories, the pairs to check (adjacent links and rigidly joined bodies left out, an SRDF's
disabled pairs removed) and batched distances along joint paths, computed by coal.

Meshes are replaced by their convex hulls (coal builds them): the distance between two convex bodies is one
GJK/EPA query, signed (negative inside), instead of a traversal of two triangle trees. A hull contains its
mesh, so the test is conservative: it may report a contact the true mesh does not have, never miss one.
Every object also gets a bounding capsule (:mod:`repik.robots.capsules`), the broad phase that decides most
pairs without a coal query.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik.errors import InvalidArgumentError
from repik.robots.urdf_model import frame_index

__all__ = ["SHAPES", "CollisionGeometry", "MissingGeometryError", "example_robot_data"]

#: what a collision check measures (:class:`CollisionGeometry`)
SHAPES = ("hulls", "meshes", "capsules")

FloatArray = NDArray[np.float64]


def example_robot_data(robot: str = "panda") -> tuple[Path, Path | None, Path]:
    """``(urdf, srdf or None, package_dir)`` of a robot of the example-robot-data package (PyPI
    ``example-robot-data``, the optional extra ``examples``) laid out as ``robots/NAME_description/urdf/NAME.urdf``,
    e.g. its Franka Panda with collision meshes (:func:`repik.robots.load` knows every arm it ships by name).

    Raises :class:`~repik.InvalidArgumentError` naming ``robot`` when the package or the robot is missing.
    """
    from repik.robots.registry import example_robot_data_share

    share = example_robot_data_share("robot")
    desc = share / "example-robot-data" / "robots" / f"{robot}_description"
    urdf = desc / "urdf" / f"{robot}.urdf"
    if not urdf.is_file():
        raise InvalidArgumentError("robot", f"no {robot}.urdf in example-robot-data at {desc}")
    srdf = desc / "srdf" / f"{robot}.srdf"
    return urdf, (srdf if srdf.is_file() else None), share


def _default_dirs(urdf_path: Path | None) -> list[str]:
    """The URDF's folder and its ancestors: a ``package://NAME/...`` path resolves when one of them holds
    ``NAME`` (as for a URDF inside its own package tree)."""
    if urdf_path is None:
        return []
    p = urdf_path.resolve().parent
    return [str(p), *(str(a) for a in p.parents)]


class MissingGeometryError(InvalidArgumentError):
    """The collision geometry of a URDF cannot be built (argument ``package_dir``): :attr:`mesh` is the mesh that
    was not found (``None`` when Pinocchio failed otherwise). The ways out are a folder that holds the mesh
    packages (``package_dirs``) or no collision check."""

    def __init__(self, robot: str, error: str) -> None:
        import re

        found = re.search(r"[Mm]esh (\S+) could not be found", error)
        self.mesh = found.group(1) if found else None
        self.robot = robot
        what = f"the mesh {self.mesh} of {robot!r} is not found" if self.mesh else (
            f"cannot load the collision geometry of {robot!r}: {error.rstrip('. ')}"
        )  # fmt: skip
        self.what = what
        super().__init__(
            "package_dir",
            f"{what}: give the folder that holds its package in package_dirs (the folder with the package's name "
            "as a sub-folder), or check no collisions",
        )


def _own_dirs(arm: Any) -> list[str]:
    """The package folders the arm itself names (a robot of :func:`repik.robots.load`), then its URDF's."""
    return [str(d) for d in getattr(arm, "package_dirs", ())] + _default_dirs(arm.path)


class CollisionGeometry:
    """The collision bodies of ``arm`` (a :class:`~repik.UrdfArm`), built once.

    ``package_dirs``: folders where ``package://NAME/...`` mesh paths are looked up (``NAME`` a sub-folder of
    one of them), tried before the arm's own ``package_dirs`` (a robot of :func:`repik.robots.load`), the
    URDF's folder and its ancestors. ``srdf``: an SRDF file whose
    ``<disable_collisions>`` pairs are not checked. ``shapes``: what the checks measure, ``"hulls"`` (the
    default: meshes replaced by their convex hulls, see the module docstring; primitives — boxes, spheres,
    cylinders, capsules — kept as they are), ``"meshes"`` (the meshes themselves: slower, less conservative) or
    ``"capsules"`` (every object replaced by its bounding capsule: a simplified geometry, more conservative
    still — a capsule contains its body — and measured in closed form without a coal query, so the fastest).

    :attr:`available` is False when the URDF has no collision geometry (then no distance can be computed and
    the constraints built on it say so). :attr:`self_pairs` are the body pairs a self-collision test checks.
    """

    def __init__(
        self,
        arm: Any,
        *,
        package_dirs: Sequence[str | os.PathLike[str]] = (),
        srdf: str | os.PathLike[str] | None = None,
        shapes: str = "hulls",
    ) -> None:
        import pinocchio as pin

        if shapes not in SHAPES:
            raise InvalidArgumentError("shapes", f"expected one of {', '.join(SHAPES)}, got {shapes!r}")

        if isinstance(package_dirs, (str, os.PathLike)):
            package_dirs = [package_dirs]
        dirs = []
        for d in package_dirs:
            if not Path(d).is_dir():
                raise InvalidArgumentError("package_dir", f"no folder at {d}")
            dirs.append(str(Path(d).resolve()))
        self.arm = arm
        self.model = arm.model
        self.srdf = None if srdf is None else Path(srdf)
        self.shapes = shapes
        try:
            geom = pin.buildGeomFromUrdfString(
                self.model, arm.urdf_xml, pin.GeometryType.COLLISION, package_dirs=dirs + _own_dirs(arm)
            )
        except (ValueError, RuntimeError, OSError) as exc:
            raise MissingGeometryError(arm.model.name, str(exc)) from None
        if shapes != "meshes":  # hulls (also the capsules' source: a hull's vertices)
            for obj in geom.geometryObjects:
                g = obj.geometry
                if hasattr(g, "buildConvexRepresentation"):
                    g.buildConvexRepresentation(False)
                    obj.geometry = g.convex
        self.geometry_model = geom
        self._last_sweep: tuple[FloatArray, Any] | None = None
        frames = self.model.frames
        self.body_names = tuple(str(frames[obj.parentFrame].name) for obj in geom.geometryObjects)
        self.available = geom.ngeoms > 0

        # pairs: not on the same body, not on adjacent bodies, not rigidly joined for this chain
        chain = set(arm.pinocchio_joint_ids)
        parents = [int(p) for p in self.model.parents]

        def movers(j: int) -> frozenset[int]:
            out = set()
            while j != 0:
                if j in chain:
                    out.add(j)
                j = parents[j]
            return frozenset(out)

        joints = [int(obj.parentJoint) for obj in geom.geometryObjects]
        #: whether a joint of the chain moves each collision object (False: fixed to the base, e.g. link 0)
        self.moving = tuple(bool(movers(j)) for j in joints)
        pairs = []
        for a in range(geom.ngeoms):
            for b in range(a + 1, geom.ngeoms):
                ja, jb = joints[a], joints[b]
                if ja == jb or parents[ja] == jb or parents[jb] == ja or movers(ja) == movers(jb):
                    continue
                if self.body_names[a] == self.body_names[b]:
                    continue
                geom.addCollisionPair(pin.CollisionPair(a, b))
        if srdf is not None:
            if not Path(srdf).is_file():
                raise InvalidArgumentError("srdf", f"no SRDF file at {srdf}")
            try:
                pin.removeCollisionPairs(self.model, geom, str(srdf), False)
            except (ValueError, RuntimeError) as exc:
                raise InvalidArgumentError("srdf", f"cannot read {srdf}: {exc}") from None
        pairs = [(int(cp.first), int(cp.second)) for cp in geom.collisionPairs]
        self.self_pairs: tuple[tuple[int, int], ...] = tuple(pairs)
        geom.removeAllCollisionPairs()

        # what the bounded check needs: each object's placement in its joint's frame
        self.robot_objects = geom.ngeoms
        self.local_R = np.array([np.asarray(o.placement.rotation) for o in geom.geometryObjects]).reshape(-1, 3, 3)
        self.local_p = np.array([np.asarray(o.placement.translation) for o in geom.geometryObjects]).reshape(-1, 3)

        data = self.model.createData()
        pin.framesForwardKinematics(self.model, data, pin.neutral(self.model))
        if arm.base is None:
            self._world_base = pin.SE3.Identity()
        else:
            self._world_base = pin.SE3(data.oMf[frame_index(self.model, arm.base)])
        #: the base frame's placement in the world ``(R, t)`` (obstacles are given in the base frame)
        self.world_base = (
            np.asarray(self._world_base.rotation).copy(),
            np.asarray(self._world_base.translation).copy(),
        )

    @cached_property
    def capsules(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Bounding capsules of the robot's objects in their joints' frames: end points ``a``, ``b`` ``(G, 3)``
        and radii ``(G,)`` (fitted once, on first use: about 10 ms an object)."""
        from repik.robots.capsules import shape_capsule

        caps = [shape_capsule(o.geometry) for o in self.geometry_model.geometryObjects[: self.robot_objects]]
        ends = [np.array([c[i] for c in caps]).reshape(-1, 3) for i in (0, 1)]
        a, b = (np.einsum("gij,gj->gi", self.local_R, x) + self.local_p for x in ends)
        return a, b, np.array([c.radius for c in caps])

    @cached_property
    def supports(self) -> tuple[FloatArray, NDArray[np.intp], FloatArray] | None:
        """The robot objects as their support sets in their joints' frames (:func:`repik.robots.capsules.
        shape_support`): points ``(V, 3)``, the offsets ``(G + 1,)`` of each object's points, radii ``(G,)``;
        ``None`` unless every object is convex (``shapes="hulls"``), where a direction's separation bounds the
        distance (the separating-axis bounds of :mod:`repik.constraints.bounded`)."""
        from repik.robots.capsules import shape_support

        if self.shapes != "hulls":
            return None
        pts, radii, offsets = [], [], [0]
        for g, o in enumerate(self.geometry_model.geometryObjects[: self.robot_objects]):
            v, r = shape_support(o.geometry)
            pts.append(v @ self.local_R[g].T + self.local_p[g])
            radii.append(r)
            offsets.append(offsets[-1] + len(v))
        return np.concatenate(pts), np.array(offsets, dtype=np.intp), np.array(radii)

    @cached_property
    def tree(self) -> tuple[Any, ...]:
        """The model's kinematic tree as arrays for the compiled placements of a sweep."""
        from repik.robots.sweep import kinematic_tree

        return kinematic_tree(self)

    @cached_property
    def sweep_layout(self) -> tuple[Any, ...]:
        """The objects' joints, bounding points and capsules as a sweep places them
        (:func:`repik.robots.sweep.sweep_layout`)."""
        from repik.robots.sweep import sweep_layout

        return sweep_layout(self)

    def base_bottom(self) -> float | None:
        """The lowest point (``z`` of the base frame, metres) of the bodies fixed to the base (the surface the
        robot stands on goes through it); ``None`` when no body is fixed to it. From the hulls' vertices (or
        the bounding capsules where the bodies are meshes: a little lower than the bodies)."""
        fixed = [g for g in range(self.robot_objects) if not self.moving[g]]
        if not fixed:
            return None
        sw = self.sweep(np.zeros((1, self.arm.n)))
        joint = self.sweep_layout[0]
        Rw, tw = self.world_base
        low = np.inf
        for g in fixed:
            if self.supports is not None:
                pts, off, rad = self.supports
                local, r = pts[off[g] : off[g + 1]], rad[g]
            else:
                a, b, radii = self.capsules
                local, r = np.stack([a[g], b[g]]), radii[g]
            world = local @ sw.R[0, joint[g]].T + sw.p[0, joint[g]]
            low = min(low, float(np.min(((world - tw) @ Rw)[:, 2])) - float(r))
        return low

    def sweep(self, q: FloatArray) -> Any:
        """The :class:`~repik.robots.sweep.JointSweep` of the configurations ``q`` ``(S, n)`` (finite rows),
        kept for the next call with the same ``q`` (the self-collision and obstacle checks of one path share it)."""
        from repik.robots.sweep import JointSweep

        last = self._last_sweep
        if last is not None and last[0].shape == q.shape and np.array_equal(last[0], q):
            return last[1]
        sw = JointSweep(self, q)
        self._last_sweep = (q.copy(), sw)
        return sw

    def __repr__(self) -> str:
        return (
            f"CollisionGeometry({self.model.name!r}, bodies={len(set(self.body_names))}, "
            f"objects={self.geometry_model.ngeoms}, self_pairs={len(self.self_pairs)}, shapes={self.shapes!r})"
        )

    def pair_names(self, pairs: Sequence[tuple[int, int]]) -> list[tuple[str, str]]:
        return [(self.body_names[a], self.body_names[b]) for a, b in pairs]

    def with_obstacles(self, obstacles: Sequence[Any], *, moving: bool = True) -> tuple[Any, list[str]]:
        """A copy of the geometry model with ``obstacles`` (base frame) fixed to the world, paired with every
        robot body the chain moves (``moving=False``: with every body fixed to the base instead, whose
        distances do not change along a loop; those ignore half-spaces, the surface the robot stands on);
        returns the model and the obstacles' names."""
        import coal
        import pinocchio as pin

        gm = self.geometry_model.copy()
        names = []
        first = gm.ngeoms
        for ob in obstacles:
            if ob.kind == "sphere":
                shape, R, t = coal.Sphere(ob.radius), np.eye(3), np.asarray(ob.center)
            elif ob.kind == "box":
                shape, R, t = coal.Box(*ob.size), ob.rotation, np.asarray(ob.center)
            elif ob.kind == "capsule":
                shape, R = coal.Capsule(ob.radius, ob.length), ob.rotation
                t = 0.5 * (np.asarray(ob.a) + np.asarray(ob.b))
            elif ob.kind == "halfspace":
                shape, R, t = coal.Halfspace(np.asarray(ob.normal), ob.offset), np.eye(3), np.zeros(3)
            else:
                raise InvalidArgumentError("obstacles", f"{ob.name}: a {ob.kind} belongs to a planar arm")
            placement = self._world_base * pin.SE3(R, t)
            gm.addGeometryObject(pin.GeometryObject(f"obstacle:{ob.name}", 0, 0, placement, shape))
            names.append(ob.name)
        for g in range(first):
            if self.moving[g] != moving:
                continue
            for o in range(first, gm.ngeoms):
                if moving or obstacles[o - first].kind != "halfspace":
                    gm.addCollisionPair(pin.CollisionPair(g, o))
        return gm, names

    def self_model(self) -> Any:
        """A copy of the geometry model whose pairs are :attr:`self_pairs`."""
        import pinocchio as pin

        gm = self.geometry_model.copy()
        for a, b in self.self_pairs:
            gm.addCollisionPair(pin.CollisionPair(a, b))
        return gm

    def distances(self, geometry_model: Any, q: ArrayLike) -> FloatArray:
        """Signed distances (metres, negative inside) of every pair of ``geometry_model`` at configurations
        ``q`` ``(S, n)``: ``(S, P)``; rows of ``q`` that are not finite give NaN."""
        import pinocchio as pin

        q = np.asarray(q, dtype=np.float64)
        P = len(geometry_model.collisionPairs)
        out = np.full((q.shape[0], P), np.nan)
        if P == 0:
            return out
        gd = geometry_model.createData()
        data = self.model.createData()
        finite = np.all(np.isfinite(q), axis=-1)
        qp = self.arm.to_pinocchio(np.where(finite[:, None], q, 0.0))
        for k in np.flatnonzero(finite):
            pin.computeDistances(self.model, data, geometry_model, gd, qp[k])
            out[k] = [r.min_distance for r in gd.distanceResults]
        return out
