"""Serial manipulators described by a URDF: the kinematics protocol of :mod:`repik.kinematics` for any chain of
revolute, continuous or prismatic joints between a base frame and a tip frame.

Pinocchio (PyPI package ``pin``) parses the URDF and names the frames; the serial chain (joint placements and
axes) is then extracted once (:class:`~repik.robots.chain.Chain`) and the forward kinematics (eq. 1) and the
geometric Jacobian are evaluated over any leading batch shape by compiled kernels (``engine="numba"``, the
default) or vectorised numpy (``engine="numpy"``, the reference); the tests check both against Pinocchio to
1e-12.

Task coordinates (``axes``), all expressed in the base frame:

* position ``x, y, z`` of the tip frame's origin;
* orientation, either all three ``rx, ry, rz`` (``fk`` carries the rotation matrix, flattened row by row, and
  ``task_error`` returns the world-frame rotation error ``log3(R_target R^T)``: the Jacobian rows are the
  angular velocity in the base frame, so Newton steps (eq. 4, 5) converge quadratically on rotations), or a
  single axis of a chain whose revolute joints all turn about that axis (a planar arm): the absolute angle,
  unwrapped, as :class:`~repik.kinematics.PlanarArm` uses it, wrapped in ``task_error``.
"""

from __future__ import annotations

import os
from functools import cached_property
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik._validation import as_float_array
from repik.errors import InvalidArgumentError
from repik.robots.chain import Chain, chain_states
from repik.robots.urdf_model import (
    CONTINUOUS,
    build_model,
    chain_joints,
    find_chain,
    packaged_urdf,
    packaged_urdfs,
    parse_axes,
    rate_limits,
    skew,
)
from repik.tasks import ChainGeometry, PlanarPose, Task, ToolAxis, as_task

__all__ = ["UrdfArm", "packaged_urdf", "packaged_urdfs", "parse_axes"]

FloatArray = NDArray[np.float64]
IndexArray = NDArray[np.intp]

#: the six rows of the geometric Jacobian (linear, then angular)
_ALL_ROWS = (0, 1, 2, 3, 4, 5)

#: a joint axis this close to parallel (or normal) to a plane's normal counts as such for the planar test
_PARALLEL_TOL = 1e-9


class UrdfArm:
    """A serial chain from a URDF, implementing :class:`~repik.kinematics.Kinematics` (batch first).

    ``path``: the URDF file (:func:`packaged_urdf` for the robots shipped with repik; :meth:`from_xml` for
    text). ``tip``: the frame whose origin (and orientation) is the task; ``base``: the frame the task is
    expressed in (default: the URDF's root, Pinocchio's world). The joints ``q`` are those on the path from
    ``base`` to ``tip``, in order from the base; other branches of the tree stay at their neutral position.

    ``task="position"``: ``axes`` default ``"xyz"`` (m = 3); ``task="pose"``: default ``"xyz,rxryrz"``
    (m = 6, ``fk`` gives d = 12 numbers: position, then the rotation matrix row by row). ``axes`` keeps a
    subset, e.g. ``"xy"`` (m = 2) or ``"xy,rz"`` (m = 3): a planar pendulum described by a URDF is then the same
    robot as ``PlanarArm(..., task="position")`` or ``task="pose"``. A single rotation axis requires every
    revolute joint of the chain to turn about it (its coordinate is the absolute angle of the tip frame about
    that axis, unwrapped: ``atan2`` at ``q = 0`` plus the signed sum of the joint angles).

    Rate limits, ``(n,)`` arrays, ``inf`` where the URDF gives none: :attr:`velocity_limits` from
    ``<limit velocity>`` (rad/s or m/s; a zero is taken as not given) and :attr:`acceleration_limits` from an
    ``acceleration`` attribute on ``<limit>`` (not part of the URDF format; other parsers ignore it).

    Joints: revolute (URDF limits in :attr:`joint_limits`), continuous (one angle per joint, unlimited;
    Pinocchio's ``(cos, sin)`` pair is hidden, see :meth:`to_pinocchio`) and prismatic (metres). Any other
    joint type on the chain (floating, planar, spherical...) and a joint that mimics another are refused
    with an error naming the joint. The collision geometry is not read here (see
    :class:`~repik.robots.geometry.CollisionGeometry`): the kinematics never need it.

    ``engine="numba"`` (default) evaluates ``fk`` and ``jacobian`` with the compiled kernels of
    :mod:`repik.robots.chain`, which the compiled trackers also use; ``engine="numpy"`` keeps the vectorised
    numpy reference (the same numbers to rounding).

    Parameters
    ----------
    path : str or path-like
        The URDF file.
    tip : str
        The tip frame.
    base : str, optional
        The base frame (default: the root).
    task : Task or str
        A :mod:`repik.tasks` object, or ``"position"``, ``"pose"``, ``"tool-axis"``.
    axes : str, optional
        The task coordinates kept, for a task given by name.
    tcp : array_like, optional
        The tool centre point relative to the tip frame: ``(x, y, z, roll, pitch, yaw)`` (metres, radians) or
        a 4 × 4 transform.
    engine : str
        ``"numba"`` or ``"numpy"``.

    Raises
    ------
    InvalidArgumentError
        Naming the argument: a missing file, an unknown frame, an unsupported joint on the chain.
    """

    #: set by :func:`repik.robots.load` for a robot chosen by name: its name, SRDF (None: none shipped), the
    #: folders its ``package://`` meshes resolve from and its ready configuration (radians, metres)
    name: str | None = None
    srdf_path: Path | None = None
    package_dirs: tuple[Path, ...] = ()
    ready: FloatArray | None = None

    def __init__(
        self,
        path: str | os.PathLike[str],
        tip: str,
        *,
        base: str | None = None,
        task: Task | str = "position",
        axes: str | None = None,
        tcp: ArrayLike | None = None,
        engine: Literal["numba", "numpy"] = "numba",
    ) -> None:
        if not isinstance(path, (str, os.PathLike)):
            raise InvalidArgumentError("path", f"expected a path to a URDF file, got {type(path).__name__}")
        p = Path(path)
        if not p.is_file():
            raise InvalidArgumentError("path", f"no URDF file at {p}")
        try:
            xml = p.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise InvalidArgumentError("path", f"cannot read {p}: {exc}") from None
        self._init(xml, str(p), tip, p, {"base": base, "task": task, "axes": axes, "tcp": tcp, "engine": engine})

    @classmethod
    def from_xml(cls, xml: str, tip: str, **options: Any) -> UrdfArm:
        """The same robot from URDF text instead of a file; ``options``: the keywords of :class:`UrdfArm`
        (``base``, ``task``, ``axes``, ``tcp``, ``engine``)."""
        if not isinstance(xml, str):
            raise InvalidArgumentError("path", f"expected URDF text, got {type(xml).__name__}")
        unknown = sorted(set(options) - {"base", "task", "axes", "tcp", "engine"})
        if unknown:
            raise InvalidArgumentError(unknown[0], "is not an option of UrdfArm (base, task, axes, tcp, engine)")
        self = cls.__new__(cls)
        self._init(xml, "the URDF text", tip, None, options)
        return self

    def __reduce__(self) -> tuple[Any, ...]:
        # rebuilt from the URDF text (the Pinocchio model itself is not needed to pickle the robot); the
        # attributes of a robot chosen by name (``name``, ``srdf_path``...) travel as its state
        named = {k: v for k, v in vars(self).items() if k in ("name", "srdf_path", "package_dirs", "ready")}
        return _rebuild, (self._xml, self.tip, self.base, self.task, self.path, self.engine, self.tcp), named or None

    # -- construction ----------------------------------------------------------------------------------
    def _init(self, xml: str, where: str, tip: str, path: Path | None, options: dict[str, Any]) -> None:
        """Build from URDF text; ``options`` the keywords of :class:`UrdfArm` (defaults where absent)."""
        base = options.get("base")
        engine = options.get("engine", "numba")
        task_obj = as_task(options.get("task", "position"), options.get("axes"))
        tcp_T = tcp_transform(options.get("tcp"))
        if engine not in ("numba", "numpy"):
            raise InvalidArgumentError("engine", f"expected 'numba' or 'numpy', got {engine!r}")
        self.engine = engine
        model = build_model(xml, where)
        self._xml = xml
        self.path = path
        self.model = model
        chain, tip_frame, base_placement = find_chain(model, xml, tip, base)
        self.tip = tip
        self.base = base
        joints = chain_joints(model, chain, tip)
        kinds, lower, upper = joints["kinds"], joints["lower"], joints["upper"]
        self._chain = tuple(chain)
        self.joint_names = tuple(joints["names"])
        self.joint_types = tuple(
            "continuous" if model.joints[j].shortname() in CONTINUOUS else k for j, k in zip(chain, kinds, strict=True)
        )
        self._revolute = np.array([k == "revolute" for k in kinds])
        self._rot_p = np.stack(joints["rot"])
        self._trans_p = np.stack(joints["trans"])
        self._axis = np.stack(joints["axis"])
        self._K = np.stack([skew(a) for a in self._axis])
        self._K2 = self._K @ self._K
        frame_R = np.asarray(tip_frame.placement.rotation, dtype=np.float64)
        frame_t = np.asarray(tip_frame.placement.translation, dtype=np.float64)
        # the tool centre point: the tip frame's placement composed with the TCP offset
        self.tcp = tcp_T
        self._tip_R = frame_R @ tcp_T[:3, :3]
        self._tip_t = frame_t + frame_R @ tcp_T[:3, 3]
        if base_placement is None:
            self._base_R, self._base_t = np.eye(3), np.zeros(3)
        else:  # the task is expressed in the base frame: start from its inverse
            Rb = np.asarray(base_placement.rotation, dtype=np.float64)
            self._base_R, self._base_t = Rb.T, -Rb.T @ np.asarray(base_placement.translation, dtype=np.float64)
        self.chain = Chain(
            revolute=self._revolute,
            rot=self._rot_p,
            trans=self._trans_p,
            axis=self._axis,
            base_R=self._base_R,
            base_t=self._base_t,
            tip_R=self._tip_R,
            tip_t=self._tip_t,
        )
        lower_a, upper_a = np.array(lower), np.array(upper)
        lower_a.setflags(write=False)
        upper_a.setflags(write=False)
        self.joint_limits: tuple[FloatArray, FloatArray] | None = (
            None if np.all(np.isinf(lower_a) & np.isinf(upper_a)) else (lower_a, upper_a)
        )
        self._lower, self._upper = lower_a, upper_a
        self.velocity_limits, self.acceleration_limits = rate_limits(xml, model, chain)

        self._set_task(task_obj)

    def _set_task(self, task: Task) -> None:
        """The task bound to this chain, the ball of reach, and the planar check."""
        origins, zs, tip0, R0 = self._chain_state_numpy(np.zeros(self.n))
        geometry = ChainGeometry(self._revolute, zs, R0, self.joint_names)
        self.task: Task = task.bind(geometry)
        pos = self.task.position_axes
        self._pos = pos
        self._rows = pos + tuple(3 + i for i in self.task.rotation_axes)
        # ball of reach about the first joint's origin (fixed in the base frame): links' lengths plus travel
        travel = np.where(self._revolute, 0.0, np.maximum(np.abs(self._lower), np.abs(self._upper)))
        self._center = origins[0].copy()
        self._reach = float(
            np.linalg.norm(self._trans_p[1:], axis=-1).sum() + np.linalg.norm(self._tip_t) + travel.sum()
        )
        self._planar = False
        if len(pos) == 2:
            k = 3 - sum(pos)  # the normal of the plane of the two kept position axes
            heights = np.append(origins[:, k], tip0[k])
            turns = np.abs(zs[:, k]) >= 1.0 - _PARALLEL_TOL
            slides = np.abs(zs[:, k]) <= _PARALLEL_TOL
            self._planar = bool(
                np.all(np.where(self._revolute, turns, slides)) and np.ptp(heights) <= 1e-12 * max(1.0, self._reach)
            )

    # -- sizes and descriptions ------------------------------------------------------------------------
    @property
    def n(self) -> int:
        return len(self._chain)

    @property
    def m(self) -> int:
        return self.task.m

    @property
    def d(self) -> int:
        """Number of task coordinates ``fk`` returns (``m``, ``m + 6`` with a full rotation, ``m + 1`` with a
        tool axis)."""
        return self.task.d

    @property
    def axes(self) -> str:
        """The task's coordinates as text, e.g. ``"xyz"``, ``"xy,rz"``, ``"xyz,rxryrz"``, ``"xyz,axis(z)"``."""
        return self.task.axes

    @property
    def coordinates(self) -> tuple[str, ...]:
        """Names of the ``fk`` columns, e.g. ``("x", "y", "rz")`` or ``("x", "y", "z", "r11", ..., "r33")``."""
        return self.task.coordinates

    @property
    def error_coordinates(self) -> tuple[str, ...]:
        """Names of the ``m`` rows of the Jacobian and of ``task_error``."""
        return self.task.error_coordinates

    @property
    def position_axes(self) -> tuple[int, ...]:
        """Indices (0 = x, 1 = y, 2 = z) of the position coordinates kept, in ``fk`` order."""
        return self._pos

    @property
    def rotation_axes(self) -> tuple[int, ...]:
        """Angular rows of the geometric Jacobian the task keeps as they are: ``(0, 1, 2)`` for a full pose, one
        for a planar pose, none for a position or a tool-axis task."""
        return self.task.rotation_axes

    @property
    def angle_map(self) -> tuple[float, FloatArray] | None:
        """For a planar-pose task: ``(angle0, signs)``, the tip angle being ``angle0 + signs @ q``
        (unwrapped); ``None`` for other tasks."""
        if not isinstance(self.task, PlanarPose) or self.task.signs is None:
            return None
        return self.task.angle0, np.array(self.task.signs, dtype=np.float64)

    @cached_property
    def redundancy_note(self) -> str:
        """What the task leaves free, where it says something about the result: for a tool-axis task whose tool
        axis is the last joint's axis through the TCP, the free spin is that joint alone (nothing drifts, with or
        without augmentation); empty otherwise."""
        if not isinstance(self.task, ToolAxis) or not self._revolute[-1] or self.n - self.m != 1:
            return ""
        origins, zs, p, R = self._chain_state_numpy(np.zeros(self.n))
        axis = R @ np.asarray(self.task.axis)
        z_last = zs[-1]
        parallel = np.linalg.norm(np.cross(axis, z_last)) < 1e-9
        through = np.linalg.norm(np.cross(p - origins[-1], z_last)) < 1e-9 * max(1.0, self.reach)
        if not (parallel and through):
            return ""
        return (
            f"the tool axis is the axis of the last joint ({self.joint_names[-1]!r}): the free spin is that joint "
            "alone, so the loop's only self-motion turns it and nothing drifts, augmented or not"
        )

    def compiled_model(self) -> tuple[Chain, Task]:
        """The chain and the task the compiled kernels run."""
        return self.chain, self.task

    @property
    def reach(self) -> float:
        """Radius of a ball about the first joint's origin that contains every tip position (the sum of the
        chain's link lengths plus the prismatic travel): the cheap test of :meth:`in_workspace`."""
        return self._reach

    @property
    def reach_center(self) -> FloatArray:
        """Centre of that ball (the first joint's origin, base frame)."""
        return self._center.copy()

    def __repr__(self) -> str:
        src = self.path.name if self.path is not None else self.model.name
        base = f", base={self.base!r}" if self.base is not None else ""
        tcp = "" if np.array_equal(self.tcp, np.eye(4)) else ", tcp=..."
        return f"UrdfArm({src!r}, tip={self.tip!r}{base}, task={self.task!r}{tcp}, n={self.n}, m={self.m})"

    # -- kinematics ------------------------------------------------------------------------------------
    def _q(self, q: ArrayLike) -> FloatArray:
        return as_float_array(q, "q", last_dim=self.n, min_ndim=1)

    def _chain_state(self, q: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Joint origins ``(..., n, 3)``, joint axes ``(..., n, 3)``, tip position ``(..., 3)`` and rotation
        ``(..., 3, 3)``, all in the base frame: ``T = B^-1 prod_i (M_i exp(a_i q_i)) F_tip``."""
        if self.engine == "numba":
            origins, zs, p, R, _ = chain_states(self.chain, q)
            return origins, zs, p, R
        return self._chain_state_numpy(q)

    def _chain_state_numpy(self, q: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """:meth:`_chain_state` in numpy (the reference the compiled kernel is tested against)."""
        batch = q.shape[:-1]
        R = np.broadcast_to(self._base_R, batch + (3, 3))
        p = np.broadcast_to(self._base_t, batch + (3,))
        origins = np.empty(batch + (self.n, 3))
        zs = np.empty(batch + (self.n, 3))
        eye = np.eye(3)
        for i in range(self.n):
            p = p + R @ self._trans_p[i]
            R = R @ self._rot_p[i]
            z = R @ self._axis[i]
            origins[..., i, :] = p
            zs[..., i, :] = z
            qi = q[..., i, None, None]
            if self._revolute[i]:
                R = R @ (eye + np.sin(qi) * self._K[i] + (1.0 - np.cos(qi)) * self._K2[i])
            else:
                p = p + z * q[..., i, None]
        tip_p = p + R @ self._tip_t
        tip_R = R @ self._tip_R
        return origins, zs, tip_p, tip_R

    def frame_pose(self, q: ArrayLike) -> FloatArray:
        """Homogeneous pose of the tip frame in the base frame, ``(..., n) -> (..., 4, 4)``."""
        _, _, p, R = self._chain_state(self._q(q))
        T = np.zeros(p.shape[:-1] + (4, 4))
        T[..., :3, :3] = R
        T[..., :3, 3] = p
        T[..., 3, 3] = 1.0
        return T

    def fk(self, q: ArrayLike) -> FloatArray:
        """Forward kinematics (eq. 1), ``(..., n) -> (..., d)``: the task's sample of each configuration (see
        :mod:`repik.tasks`: the kept position coordinates, then the rotation matrix row by row, the unwrapped
        angle or the tool axis)."""
        q = self._q(q)
        _, _, p, R = self._chain_state(q)
        return self.task.values(p, R, q)

    def geometric_jacobian(self, q: ArrayLike) -> FloatArray:
        """The 6 x n geometric Jacobian ``(..., 6, n)`` of the tool centre point in the base frame (Pinocchio's
        LOCAL_WORLD_ALIGNED): linear velocity of its origin, then the angular velocity."""
        return self._jacobian6(self._q(q))[0]

    def _jacobian6(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        if self.engine == "numba":
            _, _, _, R, J6 = chain_states(self.chain, q, _ALL_ROWS)
            # with rows asked for, the kernel's Jacobian slot is an array, never None
            return J6, R  # pyright: ignore[reportReturnType]
        origins, zs, p, R = self._chain_state(q)
        rev = self._revolute[:, None]
        lin = np.where(rev, np.cross(zs, p[..., None, :] - origins), zs)
        ang = np.where(rev, zs, 0.0)
        return np.swapaxes(np.concatenate([lin, ang], axis=-1), -1, -2), R

    def jacobian(self, q: ArrayLike) -> FloatArray:
        """Task Jacobian ``(..., m, n)``: the task's rows of the geometric Jacobian (:meth:`geometric_jacobian`),
        the derivative of :meth:`fk` in the coordinates of :meth:`task_error`."""
        J6, R = self._jacobian6(self._q(q))
        return self.task.rows(J6, R)

    def task_error(self, x_target: ArrayLike, x: ArrayLike) -> FloatArray:
        """Newton residual ``(..., m)`` of the task (:meth:`repik.tasks.Task.residual`): position difference,
        then the rotation error ``log3(R_target R^T)``, the wrapped angle difference or the tool-axis residual."""
        return self.task.residual(x_target, x)

    def in_workspace(self, x: ArrayLike, *, margin: float = 0.0) -> NDArray[np.bool_]:
        """Whether the position part of task points ``(..., d)`` lies within :attr:`reach` of the first joint
        (a necessary condition only: a point inside may still be out of reach, which the trackers then report
        as a status). Orientations are not checked."""
        x = np.asarray(x, dtype=np.float64)
        pos = list(self._pos)
        if not pos:
            return np.ones(x.shape[:-1], dtype=bool)
        dist = np.linalg.norm(x[..., : len(pos)] - self._center[pos], axis=-1)
        return dist <= self._reach - margin + 1e-12 * max(1.0, self._reach)

    def joint_origins(self, q: ArrayLike) -> FloatArray:
        """Base origin, every joint's origin and the tip, ``(..., n + 2, 3)`` in the base frame."""
        origins, _, p, _ = self._chain_state(self._q(q))
        zero = np.zeros(p.shape[:-1] + (1, 3))
        return np.concatenate([zero, origins, p[..., None, :]], axis=-2)

    @property
    def planar(self) -> bool:
        """Whether the chain moves in the plane of its two position axes: every revolute joint turns about the
        plane's normal, every prismatic joint slides in the plane, and all joint origins and the tip lie in
        one plane parallel to it (as for the pendula of the paper)."""
        return self._planar

    @property
    def joint_positions(self) -> Any:
        """For a :attr:`planar` chain, ``joint_positions(q)``: the first joint's origin, the following joints'
        origins and the tip in the two position coordinates, ``(..., n + 1, 2)``, as
        :meth:`PlanarArm.joint_positions <repik.kinematics.PlanarArm.joint_positions>` gives them (plots and
        the planar self-collision test use it). A spatial chain has no such attribute (``hasattr`` is false):
        use :meth:`joint_origins`."""
        if not self._planar:
            raise AttributeError(
                f"joint_positions: the chain of {self.model.name!r} with axes {self.axes!r} is not planar; "
                "use joint_origins(q) for its 3D joint positions"
            )
        return self._joint_positions_2d

    def _joint_positions_2d(self, q: ArrayLike) -> FloatArray:
        origins, _, p, _ = self._chain_state(self._q(q))
        pts = np.concatenate([origins, p[..., None, :]], axis=-2)
        return pts[..., list(self._pos)]

    def within_limits(self, q: ArrayLike, *, margin: float = 0.0) -> NDArray[np.bool_]:
        """Whether configurations ``(..., n)`` respect the URDF joint limits (shrunk by ``margin``); False
        for a row with a NaN or infinite value (the tail of a failed run)."""
        q = np.asarray(q, dtype=np.float64)
        if q.ndim < 1 or q.shape[-1] != self.n:
            raise InvalidArgumentError("q", f"expected shape (..., {self.n}), got {q.shape}")
        return np.all(np.isfinite(q) & (q >= self._lower + margin) & (q <= self._upper - margin), axis=-1)

    @property
    def urdf_xml(self) -> str:
        """The URDF text the robot was built from (its collision geometry is read from it)."""
        return self._xml

    def to_pinocchio(self, q: ArrayLike) -> FloatArray:
        """Pinocchio configurations ``(..., model.nq)`` for ``q`` ``(..., n)``: chain joints set (a continuous
        joint as ``(cos, sin)``), every other joint at its neutral value."""
        q = self._q(q)
        neutral, plain, columns, cos_sin, turns = self._pinocchio_layout
        out = np.empty(q.shape[:-1] + (neutral.shape[0],))
        out[...] = neutral
        out[..., plain] = q[..., columns]
        if turns.size:
            out[..., cos_sin] = np.cos(q[..., turns])
            out[..., cos_sin + 1] = np.sin(q[..., turns])
        return out

    @cached_property
    def _pinocchio_layout(self) -> tuple[FloatArray, IndexArray, IndexArray, IndexArray, IndexArray]:
        """Where :meth:`to_pinocchio` puts each joint: the neutral configuration, the indices of one-value joints
        in Pinocchio's ``q`` and their columns of ``q``, the first indices of the ``(cos, sin)`` joints and
        their columns."""
        import pinocchio as pin

        plain, columns, cos_sin, turns = [], [], [], []
        for i, j in enumerate(self._chain):
            jm = self.model.joints[j]
            if jm.nq == 2:
                cos_sin.append(jm.idx_q)
                turns.append(i)
            else:
                plain.append(jm.idx_q)
                columns.append(i)
        neutral = np.asarray(pin.neutral(self.model), dtype=np.float64).copy()
        idx = [np.array(x, dtype=np.intp) for x in (plain, columns, cos_sin, turns)]
        return neutral, idx[0], idx[1], idx[2], idx[3]

    @property
    def pinocchio_joint_ids(self) -> tuple[int, ...]:
        """Pinocchio joint indices of the chain, in the order of ``q`` (``model.joints[j].idx_v`` gives the
        column of a Pinocchio Jacobian)."""
        return self._chain


def tcp_transform(tcp: ArrayLike | None) -> FloatArray:
    """The tool centre point relative to the tip frame as a 4 x 4 transform: ``None`` (the tip frame itself),
    ``(x, y, z, roll, pitch, yaw)`` (metres, radians, URDF roll-pitch-yaw: ``Rz(yaw) Ry(pitch) Rx(roll)``) or a
    4 x 4 homogeneous transform (its rotation checked). Errors name ``tcp``."""
    import pinocchio as pin  # lazy like the rest of the module's Pinocchio use (scipy's rotations cost 0.5 s)

    if tcp is None:
        return np.eye(4)
    v = as_float_array(tcp, "tcp")
    if v.shape == (6,):
        T = np.eye(4)
        T[:3, :3] = pin.rpy.rpyToMatrix(float(v[3]), float(v[4]), float(v[5]))  # pyright: ignore[reportAttributeAccessIssue]  # pinocchio's stubs lack the rpy submodule
        T[:3, 3] = v[:3]
        return T
    if v.shape == (4, 4):
        R = v[:3, :3]
        defect = np.abs(R @ R.T - np.eye(3)).max()
        if defect > 1e-6 or np.linalg.det(R) <= 0 or np.any(v[3] != (0, 0, 0, 1)):
            raise InvalidArgumentError("tcp", "a 4 x 4 transform needs a rotation block and a last row 0, 0, 0, 1")
        T = v.copy()
        if defect > 1e-12:  # the nearest rotation (the block is within 1e-6 of one)
            u, _, vt = np.linalg.svd(R)
            T[:3, :3] = u @ vt
        return T
    raise InvalidArgumentError("tcp", f"expected (x, y, z, roll, pitch, yaw) or a 4 x 4 transform, got shape {v.shape}")


def _rebuild(
    xml: str, tip: str, base: str | None, task: Task, path: Path | None, engine: str = "numba", tcp: Any = None
) -> UrdfArm:
    arm = UrdfArm.from_xml(xml, tip, base=base, task=task, tcp=tcp, engine=engine)
    arm.path = path
    return arm
