"""Self-collision and obstacles as constraints.

A :class:`~repik.robots.UrdfArm` with collision geometry is checked with Pinocchio's geometry model and coal
(:class:`~repik.robots.geometry.CollisionGeometry`: convex hulls of the meshes, adjacent links left out, an
SRDF's disabled pairs honoured). A planar chain (a :class:`~repik.robots.PlanarArm`, or a planar URDF arm without
collision geometry) keeps the segment test of its links, and meets circular obstacles. A robot with neither
is not checked, and the :class:`~repik.constraints.Violation` says so (``checked=False`` and a ``note``).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik.constraints.base import Violation, as_paths, clearance_fields
from repik.constraints.bounded import ExactDistances, VolumeBounds, bounded_contact, first_contact
from repik.constraints.obstacles import Circle, Obstacle
from repik.constraints.planar import circle_distances, segment_distances
from repik.errors import InvalidArgumentError
from repik.robots.sweep import NO_OBSTACLES, PRISMATIC

__all__ = ["Obstacles", "SelfCollision"]

FloatArray = NDArray[np.float64]


def _geometry(robot: Any, geometry: Any, package_dirs: Any, srdf: Any) -> Any:
    """The robot's collision geometry (built here unless given), or None for a robot without a URDF."""
    if geometry is not None:
        return geometry
    if not hasattr(robot, "pinocchio_joint_ids"):
        if package_dirs or srdf is not None:
            raise InvalidArgumentError("srdf" if srdf is not None else "package_dir", "only URDF arms have meshes")
        return None
    from repik.robots.geometry import CollisionGeometry

    return CollisionGeometry(robot, package_dirs=package_dirs, srdf=srdf)


def _is_planar(robot: Any) -> bool:
    try:
        return callable(robot.joint_positions)
    except AttributeError:
        return False


def _stack(parts: list[tuple[Any, ...]]) -> tuple[NDArray[Any], ...]:
    B = len(parts)
    cols = []
    for i, dtype in enumerate((object, object, np.int64, float, object, float, float, object)):
        a = np.empty(B, dtype=dtype)
        for b in range(B):
            a[b] = parts[b][i]
        cols.append(a)
    return tuple(cols)


def _coal_check(
    geometry: Any,
    p: FloatArray,
    pairs: tuple[NDArray[np.int64], NDArray[np.int64], tuple[Any, ...]],
    model: Any,
    names: Any,
    status: str,
    what: str,
    workspace: dict[str, Any],
    bodies: tuple[Any, ...] | None = None,
    margin: float = 0.0,
    clearance: bool = True,
) -> Any:
    """Per path of ``p`` ``(B, S, n)``: the sweep of the placements (shared between checks of the same path),
    the volume bounds and motion bounds of the ``pairs`` ``(ia, ib, frames)`` (:mod:`repik.robots.sweep`: robot
    object ``ia[k]`` against robot object ``ib[k]``, or against obstacle ``-ib[k] - 1`` of ``frames``), the exact
    distances of ``model``'s pairs (the same, in order) where the bounds cannot decide. ``workspace``: the
    caller's, where the Pinocchio data of ``model`` is kept between calls. ``bodies``: the pairs' bodies as
    support sets (:func:`_support_bodies`, their radii grown by the ``margin``), for separation bounds.
    ``margin``: closer than this is a contact. ``clearance=False``: the contacts only, no clearance measured
    (:func:`~repik.constraints.bounded.bounded_contact`)."""
    ia, ib, frames = pairs
    parts = []
    static = bool(np.all(ib < 0))  # against obstacles, which do not move
    for b in range(p.shape[0]):
        finite = np.all(np.isfinite(p[b]), axis=-1)
        if not finite.any():
            parts.append(("ok", "", -1, float("nan"), None, float("nan"), float("nan"), None))
            continue
        sweep = geometry.sweep(p[b] if finite.all() else np.where(finite[:, None], p[b], 0.0))
        volume = VolumeBounds(sweep, ia, ib, frames, finite, margin)

        def motion(cols: Any, sw: Any = sweep) -> FloatArray:
            return sw.motion(ia[cols]) if static else sw.pair_motion(ia[cols], ib[cols])

        exact = ExactDistances(
            geometry.model, model, sweep.pinocchio_q, workspace.get("data"), normals=bodies is not None, margin=margin
        )
        workspace["data"] = exact.workspace
        separation = None if bodies is None else (sweep.R, sweep.p, *bodies)
        parts.append(bounded_contact(volume, motion, exact, names, status, what, separation, clearance=clearance))
    return _stack(parts)


def _support_bodies(geometry: Any, pairs: NDArray[np.intp], obstacles: Any = ()) -> tuple[Any, ...] | None:
    """The bodies of a check as :func:`repik.constraints.bounded.bounded_contact` takes them for its separation
    bounds: each body's joint (``-1``: fixed in the world), support points, their offsets, radii, and the bodies
    of each pair ``pairs`` ``(P, 2)`` (robot objects, then ``obstacles``, in the world); ``None`` when the
    geometry has no support sets (meshes)."""
    supports = geometry.supports
    if supports is None:
        return None
    from repik.robots.sweep import obstacle_supports

    points, offsets, radii = supports
    joint = np.asarray(geometry.sweep_layout[0], dtype=np.int64)
    if len(obstacles):
        more, counts, more_radii = obstacle_supports(obstacles, geometry.world_base)
        points = np.concatenate([points, more])
        offsets = np.concatenate([offsets, offsets[-1] + np.cumsum(counts)]).astype(np.intp)
        radii = np.concatenate([radii, more_radii])
        joint = np.concatenate([joint, np.full(len(obstacles), -1, dtype=np.int64)])
    return joint, np.ascontiguousarray(points), offsets, radii, np.ascontiguousarray(pairs, dtype=np.int64)


def _capsule_check(
    geometry: Any, p: FloatArray, pairs: tuple[Any, ...], names: Any, status: str, what: str, margin: float = 0.0
) -> Any:
    """Per path of ``p`` ``(B, S, n)``: the distances ``(S, P)`` of the capsules of the ``pairs`` ``(ia, ib,
    frames)`` (the simplified geometry, ``shapes="capsules"``), every cell in closed form; the first contact
    (closer than ``margin``) and clearance from them."""
    from repik.robots.sweep import capsule_distances

    out = []
    for b in range(p.shape[0]):
        finite = np.all(np.isfinite(p[b]), axis=-1)
        d = capsule_distances(geometry.sweep(np.where(finite[:, None], p[b], 0.0)), *pairs)
        out.append(np.where(finite[:, None], d, np.nan))
    return first_contact(np.stack(out) - margin, names, status, what, margin)


def _grown(bodies: tuple[Any, ...] | None, robot_objects: int, grow: float) -> tuple[Any, ...] | None:
    """Support bodies (:func:`_support_bodies`) with the robot's radii grown by ``grow`` (a clearance margin:
    two convex bodies grown by ``r1`` and ``r2`` are ``r1 + r2`` closer)."""
    if bodies is None or grow == 0.0:
        return bodies
    joint, points, offsets, radii, pairs = bodies
    radii = radii.copy()
    radii[:robot_objects] += grow
    return joint, points, offsets, radii, pairs


def _margin(margin: float) -> float:
    m = float(margin) if isinstance(margin, (int, float, np.floating, np.integer)) else float("nan")
    if isinstance(margin, bool) or not (np.isfinite(m) and m >= 0.0):
        raise InvalidArgumentError("margin", f"must be a non-negative distance in metres, got {margin!r}")
    return m


class _Checked:
    """What both collision constraints share: the check of the samples (each class's :meth:`_sample_parts`) and
    of the motion between them (:func:`repik.constraints.motion.between_samples`, with the class's pairs'
    reach coefficients)."""

    status: str
    robot: Any
    mode: str
    note: str
    margin: float
    between: bool
    what: str
    #: whether a check measures the clearance (the smallest distance along the path) besides the contacts; a
    #: search turns it off for its candidates (mesh geometry: a fraction of the exact queries) and measures it
    #: on the loops it returns
    measure_clearance: bool = True

    def _sample_parts(self, p: FloatArray) -> tuple[NDArray[Any], ...]:  # pragma: no cover - overridden
        raise NotImplementedError

    def _reach(self, q_max: FloatArray) -> FloatArray:  # pragma: no cover - overridden
        raise NotImplementedError

    def _coefficients(self, p: FloatArray) -> FloatArray:
        """The reach coefficients of the pairs for the paths ``p``: the same for every path unless a prismatic
        joint on the chain lengthens the reach (then from the largest ``|q|`` of the paths)."""
        cached = self.__dict__.get("_reach_cache")
        if cached is not None:
            return cached
        tree = getattr(getattr(self, "geometry", None), "tree", None) if self.mode in ("coal", "capsules") else None
        prismatic = tree is not None and bool(np.any((tree[3] == PRISMATIC) & (tree[5] >= 0)))
        if not prismatic:
            self.__dict__["_reach_cache"] = C = self._reach(np.zeros(p.shape[-1]))
            return C
        with np.errstate(invalid="ignore"):
            q_max = np.nanmax(np.abs(p), axis=(0, 1)) if np.isfinite(p).any() else np.zeros(p.shape[-1])
        return self._reach(np.nan_to_num(q_max))

    def check(self, path: ArrayLike) -> Violation:
        """The first contact along each path ``(..., S, n)``, at the samples or between them (closer than
        :attr:`margin` counts), and the clearance."""
        p, batch = as_paths(path, self.robot.n)
        if self.mode == "none":
            return Violation.empty(batch, checked=False, note=self.note)
        if self.mode == "empty":
            return Violation.empty(batch)
        parts = self._sample_parts(p)
        if self.between and p.shape[1] > 1:
            from repik.constraints.motion import between_samples

            C = self._coefficients(p)

            def step_bound(q0: FloatArray, q1: FloatArray) -> FloatArray:
                return np.max(np.abs(q1 - q0) @ C, axis=1) if C.shape[1] else np.zeros(q0.shape[0])

            parts = between_samples(self._sample_parts, step_bound, p, parts, self.margin, self.status, self.what)
        return _violation(batch, p.shape[0], parts, self.status)


def _planar_reach(robot: Any, pairs: Any) -> FloatArray:
    """Reach coefficients ``(n, P)`` of a planar chain's link pairs ``(i, j)`` (``j`` a link, ``i`` a link or
    ``-1``: the world), as :func:`repik.robots.sweep.reach_coefficients` gives them for a URDF: joint ``l``
    moves link ``j`` by at most ``|dq_l|`` times the lengths of links ``l .. j``; for two links, only the joints
    between them count."""
    pts = np.asarray(robot.joint_positions(np.zeros(robot.n)), dtype=np.float64)
    L = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    n = robot.n
    C = np.zeros((n, len(pairs)))
    for k, (i, j) in enumerate(pairs):
        for l in range(i + 1, j + 1):
            C[l, k] = float(np.sum(L[l : j + 1]))
    return C


def _violation(batch: tuple[int, ...], B: int, parts: tuple[NDArray[Any], ...], status: str) -> Violation:
    """A constraint's violation from the columns of :func:`first_contact`; its clearance is the self or the
    obstacle one by ``status``."""
    st, reason, sample, s, bodies, amount, clearance, closest = parts
    return Violation.from_arrays(
        batch,
        **clearance_fields(status, clearance, closest, (B,)),
        status=st,
        reason=reason,
        sample=sample,
        s=s,
        joint=np.full(B, "", dtype=object),
        bodies=bodies,
        amount=amount,
        min_clearance=clearance,
    )


class SelfCollision(_Checked):
    """No two bodies of the robot touch along the path: at its samples nor on the joint segments between them
    (``between``, :mod:`repik.constraints.motion`); closer than ``margin`` (metres) counts as touching.

    URDF arm: ``geometry`` (a :class:`~repik.robots.geometry.CollisionGeometry`, shared with an
    :class:`Obstacles`) or one built here from ``package_dirs`` and ``srdf``. Planar chain: links are
    segments, non-adjacent ones must not come closer than ``clearance`` (in the arm's length unit), or
    ``margin`` when that is larger.

    Parameters
    ----------
    robot : Kinematics
        A URDF arm or a planar chain.
    geometry : CollisionGeometry, optional
        A URDF arm's collision model (:class:`~repik.robots.geometry.CollisionGeometry`), built once and shared
        between constraints; default: built here from ``package_dirs`` and ``srdf``.
    package_dirs : sequence of path-like
        Folders holding the URDF's mesh packages (``package://NAME/...``).
    srdf : path-like, optional
        An SRDF file whose ``<disable_collisions>`` pairs are never checked.
    clearance : float
        Planar chains: the smallest distance allowed between non-adjacent links.
    margin : float
        Anything closer than this counts as a collision (``--clearance-margin``), metres or the arm's unit.
    between : bool
        Also check the straight joint motion between consecutive samples (a bound on how far the distances can
        change along each segment, the undecided segments cut into pieces): a contact there is reported with
        ``s`` between the two samples. ``False``: the samples only (quicker, and blind to a thin obstacle swept
        over between two of them).

    Attributes
    ----------
    status : str
        ``"self_collision"``: the status of a path on which two bodies touch.
    what : str
        ``"self-collision"``, the word its reasons start with.
    robot : Kinematics
        The arm.
    clearance : float
        As given.
    margin : float
        As given, metres (or the arm's unit).
    between : bool
        As given.
    geometry : CollisionGeometry or None
        The collision model in use (``None`` for a planar chain).
    mode : str
        How it checks: ``"coal"`` (coal's distances between the URDF's collision shapes), ``"capsules"``
        (bounding capsules), ``"segments"`` (a planar chain's links) or ``"none"`` (nothing to check with).
    pairs : list of tuple of str
        The pairs of bodies checked, by name (URDF arms with collision geometry; the SRDF's disabled pairs and
        adjacent links left out).
    note : str
        Why nothing is checked (``mode == "none"``), else ``""``.

    Raises
    ------
    InvalidArgumentError
        Naming ``package_dirs`` or ``srdf`` for a missing file or mesh.
    """

    status = "self_collision"
    what = "self-collision"

    def __init__(
        self,
        robot: Any,
        *,
        geometry: Any = None,
        package_dirs: Sequence[str | os.PathLike[str]] = (),
        srdf: str | os.PathLike[str] | None = None,
        clearance: float = 1e-9,
        margin: float = 0.0,
        between: bool = True,
    ) -> None:
        self.robot = robot
        self.clearance = float(clearance)
        self.margin = _margin(margin)
        self.between = bool(between)
        self.geometry = _geometry(robot, geometry, package_dirs, srdf)
        self._gm = None
        self._workspace: dict[str, Any] = {}
        self.mode = "none"
        if self.geometry is not None and self.geometry.available:
            self.mode = "capsules" if self.geometry.shapes == "capsules" else "coal"
            self._gm = self.geometry.self_model()
            self.pairs = self.geometry.pair_names(self.geometry.self_pairs)
            self._ia = np.array([a for a, _ in self.geometry.self_pairs], dtype=np.int64)
            self._ib = np.array([b for _, b in self.geometry.self_pairs], dtype=np.int64)
            self._pairs = (self._ia, self._ib, NO_OBSTACLES)
        elif _is_planar(robot):
            self.mode = "segments"
        self.note = "" if self.mode != "none" else f"self-collision not checked: {_no_geometry(robot)}"

    def __repr__(self) -> str:
        return f"SelfCollision({self.robot!r}, mode={self.mode!r})"

    def _reach(self, q_max: FloatArray) -> FloatArray:
        if self.mode == "segments":
            n = self.robot.n
            return _planar_reach(self.robot, [(i, j) for i in range(n) for j in range(i + 2, n)])
        from repik.robots.sweep import reach_coefficients

        return reach_coefficients(self.geometry, self._ia, self._ib, q_max)

    def _sample_parts(self, p: FloatArray) -> tuple[NDArray[Any], ...]:
        if self.mode == "capsules":
            return _capsule_check(self.geometry, p, self._pairs, self.pairs, self.status, self.what, self.margin)
        if self.mode == "coal":
            if "bodies" not in self._workspace:
                bodies = _support_bodies(self.geometry, np.stack([self._ia, self._ib], axis=1))
                self._workspace["bodies"] = _grown(bodies, self.geometry.robot_objects, self.margin / 2)
            return _coal_check(
                self.geometry, p, self._pairs, self._gm, self.pairs, self.status, self.what, self._workspace,
                self._workspace["bodies"], self.margin, self.measure_clearance,
            )  # fmt: skip
        finite = np.all(np.isfinite(p), axis=-1)
        pts = self.robot.joint_positions(np.where(finite[..., None], p, 0.0))
        dist, pairs = segment_distances(pts)
        level = max(self.clearance, self.margin)
        dist = np.where(finite[..., None], dist - level, np.nan)
        names = [(f"link {i + 1}", f"link {j + 1}") for i, j in pairs]
        parts = list(first_contact(dist, names, self.status, self.what, level))
        for b in np.flatnonzero(parts[2] >= 0):  # segments have no thickness: say that they cross, not how deep
            (a, c), k = parts[4][b], int(parts[2][b])
            gap = float(np.nanmin(dist[b, k])) + level
            limit = f"margin {level:g}" if self.margin > self.clearance else f"clearance {level:g}"
            how = "cross" if gap <= 0.0 else f"come within {gap:.3g} of each other ({limit})"
            parts[1][b] = f"self-collision: {a} and {c} {how} at s = {parts[3][b]:.4f} (sample {k})"
        return tuple(parts)


class Obstacles(_Checked):
    """No body of the robot touches any of ``obstacles`` (base frame) along the path, at its samples nor on the
    joint segments between them (``between``, :mod:`repik.constraints.motion`); closer than ``margin`` (metres)
    counts as touching. ``min_clearance`` is the smallest distance between an obstacle and a body the chain
    moves. Spheres, boxes, capsules for a URDF
    arm with collision geometry; circles for a planar chain (its links as segments).

    Bodies the chain does not move (a URDF's base link) keep the same distances along every loop: they are
    measured once (:attr:`static_clearance`, e.g. the base standing on a table), and a contact there makes
    every loop collide at ``s = 0`` (a contact, not a margin: a base on its table touches it by design).
    Half-spaces (a floor) are not measured against them at all.

    Parameters
    ----------
    robot : Kinematics
        A URDF arm with collision geometry, or a planar chain.
    obstacles : sequence of Obstacle
        The shapes (:mod:`repik.constraints`), e.g. from :func:`~repik.constraints.load_obstacles`.
    geometry : CollisionGeometry, optional
        As for :class:`SelfCollision` (one model can serve both).
    package_dirs : sequence of path-like
        As for :class:`SelfCollision`.
    srdf : path-like, optional
        As for :class:`SelfCollision`.
    margin : float
        Anything closer than this to an obstacle counts as a collision (``--clearance-margin``), metres.
    between : bool
        As for :class:`SelfCollision`: also check the joint motion between consecutive samples (``False``: the
        samples only).

    Attributes
    ----------
    status : str
        ``"collision"``: the status of a path on which a body touches an obstacle.
    what : str
        ``"collision"``, the word its reasons start with.
    robot : Kinematics
        The arm.
    obstacles : tuple of Obstacle
        The shapes, as given.
    margin : float
        As given, metres.
    between : bool
        As given.
    geometry : CollisionGeometry or None
        The collision model in use (``None`` for a planar chain or without solids).
    mode : str
        How it checks: ``"coal"``, ``"capsules"`` (as for :class:`SelfCollision`), ``"circles"`` (a planar
        chain against circles), ``"empty"`` (no obstacles) or ``"none"`` (no collision geometry).
    static_clearance : float
        The smallest distance, metres, between an obstacle and a body the chain does not move (NaN: none
        measured).
    note : str
        Why nothing is checked (``mode == "none"``), else ``""``.

    Raises
    ------
    InvalidArgumentError
        Naming ``obstacles`` for something that is not a shape, or a shape the robot cannot be checked against.
    """

    status = "collision"
    what = "collision"

    def __init__(
        self,
        robot: Any,
        obstacles: Sequence[Obstacle],
        *,
        geometry: Any = None,
        package_dirs: Sequence[str | os.PathLike[str]] = (),
        srdf: str | os.PathLike[str] | None = None,
        margin: float = 0.0,
        between: bool = True,
    ) -> None:
        self.margin = _margin(margin)
        self.between = bool(between)
        obstacles = tuple(obstacles)
        for ob in obstacles:
            if not hasattr(ob, "kind"):
                raise InvalidArgumentError(
                    "obstacles", f"expected Sphere, Box, Capsule, HalfSpace or Circle, got {ob!r}"
                )
        self.robot = robot
        self.obstacles = obstacles
        circles = [o for o in obstacles if isinstance(o, Circle)]
        solids = [o for o in obstacles if not isinstance(o, Circle)]
        self.geometry: Any = None
        self.mode = "none"
        self.static_clearance = float("nan")
        if solids:
            if circles:
                raise InvalidArgumentError("obstacles", "circles (planar) and solids (spatial) cannot be mixed")
            self.geometry = _geometry(robot, geometry, package_dirs, srdf)
            if self.geometry is not None and self.geometry.available:
                self.mode = "capsules" if self.geometry.shapes == "capsules" else "coal"
                self._gm, self.pairs = self._pairs(solids, moving=True)
                self._workspace: dict[str, Any] = {}
                self._pair_arrays: tuple[Any, ...] | None = None
                self._solids = solids
                n_robot = self.geometry.robot_objects
                self._ig = np.array([int(cp.first) for cp in self._gm.collisionPairs], dtype=np.int64)
                self._io = np.array([int(cp.second) - n_robot for cp in self._gm.collisionPairs], dtype=np.int64)
                # bodies fixed to the base (link 0 on its table): their distances are the same all along the
                # loop, so they are measured once; a contact there is a collision at s = 0 of every loop
                gm, names = self._pairs(solids, moving=False)
                d = self.geometry.distances(gm, np.zeros((1, robot.n)))[0]
                self._static = first_contact(d[None, None, :], names, self.status, "collision")
                self.static_clearance = float(np.min(d)) if d.size else float("nan")
            elif self.geometry is None and _is_planar(robot):
                raise InvalidArgumentError(
                    "obstacles", f"{solids[0].name}: a planar arm meets circles ([[circle]]), not {solids[0].kind}s"
                )
        elif circles:
            if not _is_planar(robot):
                raise InvalidArgumentError("obstacles", f"{circles[0].name}: circles are for planar arms")
            self.mode = "circles"
            self._centers = np.array([c.center for c in circles])
            self._radii = np.array([c.radius for c in circles])
        else:
            self.mode = "empty"
        self.note = "" if self.mode != "none" else f"obstacles not checked: {_no_geometry(robot)}"

    def _pairs(self, solids: Sequence[Obstacle], *, moving: bool) -> tuple[Any, list[tuple[str, str]]]:
        gm, names = self.geometry.with_obstacles(solids, moving=moving)
        robot_names = self.geometry.body_names
        pairs = [(robot_names[int(cp.first)], names[int(cp.second) - len(robot_names)]) for cp in gm.collisionPairs]
        return gm, pairs

    def __repr__(self) -> str:
        return f"Obstacles({len(self.obstacles)} obstacles, mode={self.mode!r})"

    def _bound_pairs(self) -> tuple[Any, ...]:
        """The pairs as the sweep's bounds take them: robot objects against obstacles ``-ib - 1``."""
        if self._pair_arrays is None:
            from repik.robots.sweep import obstacle_frames

            self._pair_arrays = (self._ig, -1 - self._io, obstacle_frames(self._solids, self.geometry.world_base))
        return self._pair_arrays

    def _reach(self, q_max: FloatArray) -> FloatArray:
        if self.mode == "circles":
            n = self.robot.n
            return _planar_reach(self.robot, [(-1, i) for i in range(n)])
        from repik.robots.sweep import reach_coefficients

        return reach_coefficients(self.geometry, self._ig, -1 - self._io, q_max)

    def _sample_parts(self, p: FloatArray) -> tuple[NDArray[Any], ...]:
        B, S, n = p.shape
        if self.mode in ("coal", "capsules"):
            if self.mode == "capsules":
                parts = _capsule_check(
                    self.geometry, p, self._bound_pairs(), self.pairs, self.status, self.what, self.margin
                )
            else:
                if "bodies" not in self._workspace:
                    pairs = np.stack([self._ig, self.geometry.robot_objects + self._io], axis=1)
                    bodies = _support_bodies(self.geometry, pairs, self._solids)
                    self._workspace["bodies"] = _grown(bodies, self.geometry.robot_objects, self.margin)
                parts = _coal_check(
                    self.geometry, p, self._bound_pairs(), self._gm, self.pairs, self.status, self.what,
                    self._workspace, self._workspace["bodies"], self.margin, self.measure_clearance,
                )  # fmt: skip
            st, reason, sample, s, bodies, amount, *_ = self._static
            if st[0] != "ok":  # a body fixed to the base in an obstacle: every existing loop collides at s = 0
                exists = np.all(np.isfinite(p[:, 0]), axis=-1)
                for arr, val in zip(parts[:6], (st, reason, sample, s, bodies, amount), strict=True):
                    arr[exists] = val[0]
            return parts
        finite = np.all(np.isfinite(p), axis=-1)
        pts = self.robot.joint_positions(np.where(finite[..., None], p, 0.0))
        d = circle_distances(pts, self._centers, self._radii)  # (B, S, n, C)
        d = np.where(finite[..., None, None], d, np.nan).reshape(B, S, -1)
        circles = [o.name for o in self.obstacles]
        names = [(f"link {i + 1}", c) for i in range(n) for c in circles]
        return first_contact(d - self.margin, names, self.status, self.what, self.margin)


def _no_geometry(robot: Any) -> str:
    if hasattr(robot, "pinocchio_joint_ids"):
        src = robot.path.name if getattr(robot, "path", None) is not None else robot.model.name
        return f"{src} has no <collision> geometry"
    return f"{type(robot).__name__} has no collision geometry"
