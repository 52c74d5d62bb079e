"""A robot and a loop together: the loop sampled for the robot's task, entries projected onto x(0).

This is the robot/loop side of the data flow; trackers, the region algorithm and the entry search call it.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik._validation import as_float_array, check_kinematics
from repik.errors import InvalidArgumentError
from repik.limits import check_tracking
from repik.loops import Loop, degenerate_reason, sample_loop
from repik.loops.base import Held
from repik.robots.base import Kinematics
from repik.tasks import Task

FloatArray = NDArray[np.float64]

#: largest distance of a q_init from x(0) that is projected instead of rejected
PROJECT_LIMIT = 0.1

# -- argument preparation --------------------------------------------------------------------------------
def complete_loop(robot: Kinematics, loop: Any, q_ref: ArrayLike | None) -> Any:
    """``loop`` as it is, or, when it gives positions only and the robot's task also needs an orientation or a
    tool direction, the loop with that part of ``fk(q_ref)`` held (a :class:`~repik.loops.Held`; for a batch
    ``q_ref`` the first entry's). Arrays of samples and complete loops pass unchanged."""
    task = getattr(robot, "task", None)
    dim = getattr(loop, "dim", None)
    if q_ref is None or not isinstance(task, Task) or not callable(loop) or dim is None:
        return loop
    k = len(task.position_axes)
    if int(dim) != k or task.d == k:
        return loop
    q = as_float_array(q_ref, "q_init", min_ndim=1)
    if q.shape[-1] != robot.n:
        return loop  # the entry's own check names the wrong shape
    first = q.reshape(-1, robot.n)[0]
    tail = np.asarray(robot.fk(first), dtype=np.float64)[k:]
    if not np.all(np.isfinite(tail)):
        return loop
    return Held(loop, tuple(float(v) for v in tail), what=f"the {task.name} part of the entry, held")


def prepare_loop(robot: Kinematics, loop: Loop | ArrayLike, points: int) -> FloatArray:
    """Samples ``(points + 1, d)`` of the X-loop, checked against the robot's task and workspace."""
    check_kinematics(robot)
    if isinstance(points, (int, np.integer)) and not isinstance(points, bool) and points >= 3:
        # before the loop is sampled: one entry's path must fit (batches are checked where they are formed)
        check_tracking("points", points, batch=1, samples=int(points) + 1, n=robot.n, d=robot.m)
    if callable(loop):
        x = sample_loop(loop, points)
    else:
        x = as_float_array(loop, "loop", min_ndim=2)
        if x.ndim != 2 or x.shape[0] < 4:
            raise InvalidArgumentError("loop", f"expected a loop object or samples (S, d), got shape {x.shape}")
    d = np.asarray(robot.fk(np.zeros(robot.n))).shape[-1]
    if x.shape[-1] != d:
        task = getattr(robot, "task", None)
        if isinstance(task, Task) and x.shape[-1] == len(task.position_axes):
            need = "a tool direction" if task.name == "tool-axis" else "an orientation"
            raise InvalidArgumentError(
                "loop", f"gives positions only, but the {task.name} task also needs {need} per sample: give it with "
                "the loop, or an entry configuration whose value is held along the loop"
            )
        raise InvalidArgumentError(
            "loop", f"has {x.shape[-1]} task coordinates but the robot's task has {d} (check task/orientation)"
        )
    if not np.all(np.isfinite(x)):
        raise InvalidArgumentError("loop", "evaluates to NaN or infinite values")
    why = degenerate_reason(x)
    if why is not None:
        raise InvalidArgumentError("loop", why)
    in_ws = getattr(robot, "in_workspace", None)
    if in_ws is not None:
        inside = np.asarray(in_ws(x))
        if not np.all(inside):
            k = int(np.argmin(inside))
            s = k / (x.shape[0] - 1)
            raise InvalidArgumentError(
                "loop", f"leaves the workspace at s = {s:.4f} (x = {np.array2string(x[k], precision=4)})"
            )
    return x


def project_to_task(
    robot: Kinematics, q: ArrayLike, x: ArrayLike, *, tol: float = 1e-10, max_iterations: int = 200
) -> tuple[FloatArray, NDArray[np.bool_]]:
    """The nearby configuration reaching ``x``: pseudo-inverse Newton (eq. 4, xi = 1) from ``q`` onto ``k(q) = x``.

    Parameters
    ----------
    robot : Kinematics
        The arm.
    q : array_like
        Start configurations ``(..., n)`` radians.
    x : array_like
        The task point ``(m,)``, or one per configuration ``(..., m)``.
    tol : float
        Stop when ``|x - k(q)| < tol``.
    max_iterations : int
        Newton iterations at most.

    Returns
    -------
    q : ndarray
        The projected configurations ``(..., n)``.
    converged : ndarray
        Boolean mask ``(...)``: which reached ``tol``.

    Examples
    --------
    >>> import numpy as np, repik
    >>> q, ok = repik.project_to_task(repik.PlanarArm([1, 1, 1]), np.deg2rad([51, -34, -52]), [2.4, 0.5])
    >>> bool(ok), np.round(np.rad2deg(q), 2).tolist()
    (True, [51.24, -34.09, -52.22])
    """
    q = np.array(q, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    shape = q.shape[:-1]
    qf = q.reshape(-1, q.shape[-1])
    xf = np.broadcast_to(x, shape + x.shape[-1:]).reshape(len(qf), -1)
    done = np.zeros(len(qf), dtype=bool)
    for _ in range(max_iterations):
        idx = np.flatnonzero(~done)
        if idx.size == 0:
            break
        e = robot.task_error(xf[idx], robot.fk(qf[idx]))
        conv = np.linalg.norm(e, axis=-1) < tol
        done[idx[conv]] = True
        idx, e = idx[~conv], e[~conv]
        if idx.size == 0:
            break
        J = robot.jacobian(qf[idx])
        try:
            dq = np.einsum("bmn,bm->bn", J, np.linalg.solve(J @ np.swapaxes(J, -1, -2), e[..., None])[..., 0])
        except np.linalg.LinAlgError:
            dq = np.einsum("bnm,bm->bn", np.linalg.pinv(J), e)
        qf[idx] += dq
    return qf.reshape(q.shape), done.reshape(shape)


def prepare_q_init(
    robot: Kinematics, x0: ArrayLike, q_init: ArrayLike, *, tol: float = 1e-10, limit: float = PROJECT_LIMIT
) -> FloatArray:
    """Check ``q_init`` ``(..., n)`` and project it onto ``x(0)`` when it misses by more than ``tol``.

    A configuration that misses ``x(0)`` by more than ``limit`` in task space is bad input.
    """
    q = as_float_array(q_init, "q_init", last_dim=robot.n, min_ndim=1)
    if q.size == 0:
        # one behaviour for every batch function: an empty batch is bad input, not an empty result
        raise InvalidArgumentError("q_init", f"is empty (shape {q.shape}): give at least one entry configuration")
    miss = np.linalg.norm(robot.task_error(x0, robot.fk(q)), axis=-1)
    if np.any(miss > limit):
        k = np.unravel_index(int(np.argmax(miss)), miss.shape) if miss.ndim else ()
        where = f" (entry {tuple(int(i) for i in k)})" if miss.size > 1 else ""
        raise InvalidArgumentError(
            "q_init", f"misses x(0) by {float(np.max(miss)):.4g}{where}, more than {limit}: not an entry of this loop"
        )
    if np.all(miss <= tol):
        return q.copy()
    qp, ok = project_to_task(robot, q, x0, tol=tol)
    if not np.all(ok):
        raise InvalidArgumentError("q_init", "could not be projected onto x(0) (singular configuration?)")
    # polish well below the tracking tolerance, so that the closure |q(1) - q(0)| is not limited by it
    polished, _ = project_to_task(robot, qp, x0, tol=1e-15, max_iterations=3)
    return polished


def path_task_errors(robot: Kinematics, x: ArrayLike, path: ArrayLike) -> dict[str, float]:
    """The largest error of a joint path ``(S, n)`` against its samples ``x`` ``(S, d)`` in the units reports
    state: ``max_position_error_m`` and, by the task, ``max_orientation_error_deg`` or ``max_tool_axis_error_deg``
    (NaN for a path with NaN rows, the tail of a failed run). Robots without a task object give ``{}``."""
    task = getattr(robot, "task", None)
    if not isinstance(task, Task):
        return {}
    q = np.asarray(path, dtype=np.float64)
    if q.ndim != 2 or not np.all(np.isfinite(q)):
        errors = {k: np.array([np.nan]) for k in task.sample_errors(np.zeros(task.d), np.zeros(task.d))}
    else:
        errors = task.sample_errors(np.asarray(x, dtype=np.float64), robot.fk(q))
    return {f"max_{name}": float(np.max(v)) for name, v in errors.items()}
