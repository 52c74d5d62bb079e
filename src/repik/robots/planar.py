"""Planar pendula with relative joint angles (eq. 40 of the paper)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik._validation import MAX_MAGNITUDE, as_float_array
from repik.errors import InvalidArgumentError
from repik.robots.chain import Chain, planar_chain
from repik.tasks import ChainGeometry, PlanarPose, Position, Task, as_task

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class PlanarArm:
    """Planar pendulum with revolute joints and relative joint angles, eq. (40).

    ``task="position"`` (:class:`~repik.tasks.Position` ``("xy")``): ``x = (x, y)`` of the tip, ``m = 2``.
    ``task="pose"`` (:class:`~repik.tasks.PlanarPose`): adds the tip orientation ``q_1 + ... + q_n`` as a third
    coordinate, ``m = 3``; orientation differences are wrapped to ``[-pi, pi)``. After construction ``task`` is
    the task object, bound to the arm.
    ``joint_limits``: optional ``(lower, upper)`` in radians, used by the acceptability checks of
    :mod:`repik.entry` (the trackers themselves do not clip).

    Parameters
    ----------
    link_lengths : sequence of float
        The links' lengths, at least 2, positive.
    task : {"position", "pose"}
        The task coordinates.
    joint_limits : tuple, optional
        ``(lower, upper)`` radians.

    Examples
    --------
    >>> import numpy as np, repik
    >>> arm = repik.PlanarArm([1, 1, 1])
    >>> arm.n, arm.m, np.round(arm.fk(np.deg2rad([51, -34, -52])), 3).tolist()
    (3, 2, [2.405, 0.496])
    """

    link_lengths: tuple[float, ...]
    task: Task | str = "position"
    joint_limits: tuple[tuple[float, ...], tuple[float, ...]] | None = None
    _a: FloatArray = field(init=False, repr=False, compare=False)
    _chain: Chain = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        a = as_float_array(self.link_lengths, "link_lengths", max_abs=MAX_MAGNITUDE)
        if a.ndim != 1:
            raise InvalidArgumentError("link_lengths", f"expected a flat list of lengths, got shape {a.shape}")
        if a.size < 2:
            raise InvalidArgumentError("link_lengths", f"a planar arm needs at least 2 links, got {a.size}")
        if np.any(a <= 0):
            raise InvalidArgumentError("link_lengths", f"every link length must be positive, got {a.tolist()}")
        object.__setattr__(self, "task", _planar_task(self.task, a.size))
        object.__setattr__(self, "link_lengths", tuple(float(v) for v in a))
        if self.joint_limits is not None:
            lim = as_float_array(self.joint_limits, "joint_limits")
            if lim.shape == (2,):
                lim = np.stack([np.full(a.size, lim[0]), np.full(a.size, lim[1])])
            if lim.shape != (2, a.size) or np.any(lim[0] >= lim[1]):
                raise InvalidArgumentError(
                    "joint_limits",
                    f"expected (lower, upper) with lower < upper for {a.size} joints, got {lim.tolist()}",
                )
            object.__setattr__(self, "joint_limits", (tuple(lim[0].tolist()), tuple(lim[1].tolist())))
        a.setflags(write=False)
        object.__setattr__(self, "_a", a)
        object.__setattr__(self, "_chain", planar_chain(a))

    # -- sizes -----------------------------------------------------------------------------------------
    @property
    def n(self) -> int:
        return len(self.link_lengths)

    @property
    def m(self) -> int:
        return self.task.m  # type: ignore[union-attr]  # a Task after __post_init__

    @property
    def chain(self) -> Chain:
        """The arm as a chain of z-revolute joints (closed-form kernels)."""
        return self._chain

    def compiled_model(self) -> tuple[Chain, Task]:
        """The chain and the task the compiled kernels run."""
        return self._chain, self.task  # type: ignore[return-value]

    @property
    def _pose(self) -> bool:
        return isinstance(self.task, PlanarPose)

    @property
    def reach(self) -> float:
        """Outer radius of the reachable annulus."""
        return float(self._a.sum())

    @property
    def inner_reach(self) -> float:
        """Inner radius of the reachable annulus (0 when the tip can reach the base)."""
        return float(max(0.0, 2.0 * self._a.max() - self._a.sum()))

    # -- kinematics ------------------------------------------------------------------------------------
    def _q(self, q: ArrayLike) -> FloatArray:
        return as_float_array(q, "q", last_dim=self.n, min_ndim=1)

    def fk(self, q: ArrayLike) -> FloatArray:
        """Task coordinates, eq. (40): ``(..., n) -> (..., m)``."""
        q = self._q(q)
        theta = np.cumsum(q, axis=-1)
        x = np.cos(theta) @ self._a
        y = np.sin(theta) @ self._a
        p = np.stack([x, y, np.zeros_like(x)], axis=-1)
        return self.task.values(p, None, q)  # type: ignore[union-attr]

    def geometric_jacobian(self, q: ArrayLike) -> FloatArray:
        """The 6 x n geometric Jacobian ``(..., 6, n)`` of the tip: linear x, y (column i sums the links from i to
        the tip), then the angular velocity about z (ones)."""
        return self._rows(q, (0, 1, 2, 3, 4, 5))

    def _rows(self, q: ArrayLike, rows: tuple[int, ...]) -> FloatArray:
        """Rows ``rows`` of :meth:`geometric_jacobian`, built alone (a batch's Jacobian holds only them)."""
        theta = np.cumsum(self._q(q), axis=-1)
        J = np.zeros(theta.shape[:-1] + (len(rows), self.n))
        for k, row in enumerate(rows):
            if row == 0:  # reverse cumulative sums: column i collects links i..n-1
                J[..., k, :] = -np.flip(np.cumsum(np.flip(self._a * np.sin(theta), -1), -1), -1)
            elif row == 1:
                J[..., k, :] = np.flip(np.cumsum(np.flip(self._a * np.cos(theta), -1), -1), -1)
            elif row == 5:
                J[..., k, :] = 1.0
        return J

    def jacobian(self, q: ArrayLike) -> FloatArray:
        """Analytic Jacobian ``(..., m, n)``: the task's rows of :meth:`geometric_jacobian` (only those built)."""
        task: Task = self.task  # type: ignore[assignment]  # a Task after __post_init__
        rows = task.selected_rows
        if rows is None:
            return task.rows(self.geometric_jacobian(q), None)
        return self._rows(q, rows)

    def task_error(self, x_target: ArrayLike, x: ArrayLike) -> FloatArray:
        """``x_target - x``, with the orientation difference wrapped for a pose task."""
        return self.task.residual(x_target, x)  # type: ignore[union-attr]

    def joint_positions(self, q: ArrayLike) -> FloatArray:
        """Positions of the base, every joint and the tip: ``(..., n + 1, 2)``."""
        theta = np.cumsum(self._q(q), axis=-1)
        seg = np.stack([self._a * np.cos(theta), self._a * np.sin(theta)], axis=-1)
        zero = np.zeros(seg.shape[:-2] + (1, 2))
        return np.concatenate([zero, np.cumsum(seg, axis=-2)], axis=-2)

    def in_workspace(self, x: ArrayLike, *, margin: float = 0.0) -> NDArray[np.bool_]:
        """Whether task points ``(..., m)`` lie in the reachable annulus (orientation is always reachable
        for the position part alone; for a pose task the wrist point must lie in the annulus of the
        first n - 1 links)."""
        x = np.asarray(x, dtype=np.float64)
        if self._pose:
            a_last = self._a[-1]
            p = x[..., :2] - a_last * np.stack([np.cos(x[..., 2]), np.sin(x[..., 2])], axis=-1)
            rest = self._a[:-1]
            outer, inner = rest.sum(), max(0.0, 2 * rest.max() - rest.sum())
        else:
            p = x[..., :2]
            outer, inner = self.reach, self.inner_reach
        d = np.linalg.norm(p, axis=-1)
        return (d <= outer - margin) & (d >= inner + margin)


def _planar_task(task: Task | str, n: int) -> Task:
    """The task of a planar arm (position or planar pose in the x-y plane), bound to its ``n`` z-revolute joints."""
    t = as_task(task, planar=True)
    in_plane = set(t.position_axes) <= {0, 1}
    if not (isinstance(t, Position) or (isinstance(t, PlanarPose) and t.rotation_axes == (2,))) or not in_plane:
        raise InvalidArgumentError(
            "task", f"a planar arm moves in the x-y plane: use 'position' or 'pose' (Position('xy'), PlanarPose()), "
            f"got {t!r}"
        )
    z = np.zeros((n, 3))
    z[:, 2] = 1.0
    names = tuple(f"joint{i + 1}" for i in range(n))
    return t.bind(ChainGeometry(np.ones(n, dtype=bool), z, np.eye(3), names))
