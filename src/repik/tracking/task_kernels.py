"""Compiled (numba) evaluation of the tasks of :mod:`repik.tasks`: the sample ``x_k`` and the task Jacobian of one
configuration of a chain, and the Newton residual of a target sample, as the trackers' kernels inline them.

A task reaches the kernels as the tuple of :meth:`repik.tasks.Task.kernel_spec`: position indices, rotation mode
(none, one angle, a tool axis, the full rotation), angle offset and joint signs (planar pose), the rows of the
geometric Jacobian kept, and the tool axis in the tool frame. Each mode computes exactly what the task's numpy
methods compute (tested to rounding): the full rotation's error is the base-frame ``log3(R_target R^T)``; the tool
axis' residual is the target direction in an orthonormal basis of the plane normal to the current axis, chosen from
the axis alone as :func:`repik.tasks.tool_axis.tangent_basis` chooses it.
"""

from __future__ import annotations

import math
from typing import Any

import numba as nb
import numpy as np
from numpy.typing import NDArray

import repik._kernel_cache  # noqa: F401  (chooses numba's cache folder before any kernel is defined)
from repik._kernel_cache import compiled_call
from repik.robots.chain import Chain, chain_state, jacobian_rows
from repik.tasks.base import ROT_ANGLE, ROT_AXIS, ROT_FULL, ROT_NONE

__all__ = [
    "ROT_ANGLE",
    "ROT_AXIS",
    "ROT_FULL",
    "ROT_NONE",
    "contiguous",
    "eval_work",
    "evaluate",
    "kernel_model",
    "model",
    "residual",
    "task_error",
    "task_error_one",
]

FloatArray = NDArray[np.float64]


def kernel_model(robot: Any) -> tuple[Chain, tuple[Any, ...]] | None:
    """The chain and the task arrays of ``robot`` for the kernels, or ``None`` when the robot offers no
    ``compiled_model()`` (a chain and a task of :mod:`repik.tasks`)."""
    get = getattr(robot, "compiled_model", None)
    if get is None:
        return None
    chain, task = get()
    return chain, task.kernel_spec(robot.n)


def model(robot: Any) -> tuple[Chain, tuple[Any, ...]]:
    """:func:`kernel_model`, or ``TypeError`` for a robot the kernels cannot run."""
    found = kernel_model(robot)
    if found is None:
        raise TypeError(f"no compiled kernel for {type(robot).__name__}")
    return found


@nb.njit(cache=True, inline="always")
def _planar_eval(trans, tip_t, pose, q, xk, J):  # pragma: no cover - compiled
    """Closed form of eq. (40) for the planar chain: ``xk = (x, y[, q_1 + ... + q_n])`` and its Jacobian."""
    n = q.shape[0]
    th = 0.0
    for i in range(n):
        th += q[i]
        J[0, i] = th  # the absolute angles, overwritten below
    sx = 0.0
    sy = 0.0
    for i in range(n - 1, -1, -1):
        ai = trans[i + 1, 0] if i + 1 < n else tip_t[0]
        t = J[0, i]
        sx += ai * math.sin(t)
        sy += ai * math.cos(t)
        J[0, i] = -sx
        J[1, i] = sy
        if pose:
            J[2, i] = 1.0
    xk[0] = sy
    xk[1] = sx
    if pose:
        xk[2] = th


@nb.njit(cache=True, inline="always")
def eval_work(n, m, d):  # pragma: no cover - compiled
    """Work arrays of a task's evaluation (:func:`chain_eval` and the others): ``xk`` (d,), ``J`` (m, n),
    origins and axes (n, 3), ``p`` (3,), ``R``, ``T``, ``E`` (3, 3)."""
    return (np.empty(d), np.empty((m, n)), np.empty((n, 3)), np.empty((n, 3)), np.empty(3), np.empty((3, 3)),
            np.empty((3, 3)), np.empty((3, 3)))  # fmt: skip


@nb.njit(cache=True, inline="always")
def _basis(z0, z1, z2):  # pragma: no cover - compiled
    """``b1`` of the plane normal to the unit ``z``: the coordinate axis least aligned with ``z`` (first of
    equals) made normal to it; ``b2 = z x b1`` follows."""
    k = 0
    zk = z0
    if abs(z1) < abs(zk):
        k = 1
        zk = z1
    if abs(z2) < abs(zk):
        k = 2
        zk = z2
    b0 = (1.0 if k == 0 else 0.0) - zk * z0
    b1 = (1.0 if k == 1 else 0.0) - zk * z1
    b2 = (1.0 if k == 2 else 0.0) - zk * z2
    nb_ = math.sqrt(b0 * b0 + b1 * b1 + b2 * b2)
    b0 /= nb_
    b1 /= nb_
    b2 /= nb_
    return b0, b1, b2, z1 * b2 - z2 * b1, z2 * b0 - z0 * b2, z0 * b1 - z1 * b0


@nb.njit(cache=True, inline="always")
def _axis_rows(revolute, zs, R, axis, npos, xk, J):  # pragma: no cover - compiled
    """The tool axis ``z = R a`` into ``xk[npos:npos + 3]`` and its two rows ``B^T (omega_i x z)`` into
    ``J[npos:npos + 2]``."""
    z0 = R[0, 0] * axis[0] + R[0, 1] * axis[1] + R[0, 2] * axis[2]
    z1 = R[1, 0] * axis[0] + R[1, 1] * axis[1] + R[1, 2] * axis[2]
    z2 = R[2, 0] * axis[0] + R[2, 1] * axis[1] + R[2, 2] * axis[2]
    xk[npos] = z0
    xk[npos + 1] = z1
    xk[npos + 2] = z2
    a0, a1, a2, c0, c1, c2 = _basis(z0, z1, z2)
    for c in range(zs.shape[0]):
        if revolute[c] == 0.0:
            J[npos, c] = 0.0
            J[npos + 1, c] = 0.0
            continue
        w0, w1, w2 = zs[c, 0], zs[c, 1], zs[c, 2]
        d0 = w1 * z2 - w2 * z1
        d1 = w2 * z0 - w0 * z2
        d2 = w0 * z1 - w1 * z0
        J[npos, c] = a0 * d0 + a1 * d1 + a2 * d2
        J[npos + 1, c] = c0 * d0 + c1 * d1 + c2 * d2


@nb.njit(cache=True, inline="always")
def planar_eval(chain, task, q, w):  # pragma: no cover - compiled
    """The planar chain's task coordinates ``w[0]`` and Jacobian ``w[1]`` at ``q``, in closed form."""
    _planar_eval(chain[3], chain[8], task[1] == ROT_ANGLE, q, w[0], w[1])


@nb.njit(cache=True)
def chain_eval(chain, task, q, w):  # pragma: no cover - compiled
    """A chain's joint frames and tip at ``q``, the kept rows of its geometric Jacobian into ``w[1]`` and the
    position coordinates into ``w[0]`` (the part every spatial task shares)."""
    planar, revolute, rot, trans, axis, base_R, base_t, tip_R, tip_t = chain
    xk, J, origins, zs, p, R, T, E = w
    chain_state(planar, revolute, rot, trans, axis, base_R, base_t, tip_R, tip_t, q, origins, zs, p, R, T, E)
    jacobian_rows(revolute, origins, zs, p, task[4], J)
    pos = task[0]
    for i in range(pos.shape[0]):
        xk[i] = p[pos[i]]


@nb.njit(cache=True)
def eval_full(chain, task, q, w):  # pragma: no cover - compiled
    """:func:`chain_eval` and the tip rotation, row by row, after the position coordinates."""
    chain_eval(chain, task, q, w)
    xk, R = w[0], w[5]
    npos = task[0].shape[0]
    for a in range(3):
        for b in range(3):
            xk[npos + 3 * a + b] = R[a, b]


@nb.njit(cache=True)
def eval_angle(chain, task, q, w):  # pragma: no cover - compiled
    """:func:`chain_eval` and the planar angle ``angle0 + sum(sign_i q_i)`` after the position coordinates."""
    chain_eval(chain, task, q, w)
    s = task[2]
    sign = task[3]
    for c in range(q.shape[0]):
        s += sign[c] * q[c]
    w[0][task[0].shape[0]] = s


@nb.njit(cache=True)
def eval_axis(chain, task, q, w):  # pragma: no cover - compiled
    """:func:`chain_eval` and the tool axis with its two Jacobian rows after the position coordinates."""
    chain_eval(chain, task, q, w)
    _axis_rows(chain[1], w[3], w[5], task[5], task[0].shape[0], w[0], w[1])


@nb.njit(cache=True)
def _log3_error(xt, xc, off, e, eoff, M):  # pragma: no cover - compiled
    """``log3(R_t R_c^T)`` of the rotations stored row by row at ``xt[off:]``, ``xc[off:]``, into ``e[eoff:]``
    (``M`` a (3, 3) work array)."""
    for a in range(3):
        for b in range(3):
            s = 0.0
            for c in range(3):
                s += xt[off + 3 * a + c] * xc[off + 3 * b + c]
            M[a, b] = s
    vx = 0.5 * (M[2, 1] - M[1, 2])
    vy = 0.5 * (M[0, 2] - M[2, 0])
    vz = 0.5 * (M[1, 0] - M[0, 1])
    s = math.sqrt(vx * vx + vy * vy + vz * vz)
    c = 0.5 * (M[0, 0] + M[1, 1] + M[2, 2] - 1.0)
    theta = math.atan2(s, c)
    if c > -0.9:
        f = theta / s if s > 1e-12 else 1.0 + theta * theta / 6.0
        e[eoff] = f * vx
        e[eoff + 1] = f * vy
        e[eoff + 2] = f * vz
        return
    # near a half turn the antisymmetric part is small: the axis from the symmetric part, (1 - c) a a^T
    k = 0
    for i in range(1, 3):
        if M[i, i] > M[k, k]:
            k = i
    w0 = 0.5 * (M[0, k] + M[k, 0]) - (c if k == 0 else 0.0)
    w1 = 0.5 * (M[1, k] + M[k, 1]) - (c if k == 1 else 0.0)
    w2 = 0.5 * (M[2, k] + M[k, 2]) - (c if k == 2 else 0.0)
    nrm = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    sgn = -1.0 if w0 * vx + w1 * vy + w2 * vz < 0.0 else 1.0
    f = sgn * theta / nrm
    e[eoff] = f * w0
    e[eoff + 1] = f * w1
    e[eoff + 2] = f * w2


@nb.njit(cache=True, inline="always")
def _axis_error(xt, xc, off, e):  # pragma: no cover - compiled
    """The tool-axis residual of the target direction ``xt[off:off + 3]`` at the axis ``xc[off:off + 3]`` into
    ``e[off:off + 2]``: ``B^T t``, stretched to ``2 - sin`` beyond a right angle."""
    z0, z1, z2 = xc[off], xc[off + 1], xc[off + 2]
    t0, t1, t2 = xt[off], xt[off + 1], xt[off + 2]
    a0, a1, a2, c0, c1, c2 = _basis(z0, z1, z2)
    e0 = a0 * t0 + a1 * t1 + a2 * t2
    e1 = c0 * t0 + c1 * t1 + c2 * t2
    if z0 * t0 + z1 * t1 + z2 * t2 < 0.0:
        s = math.sqrt(e0 * e0 + e1 * e1)
        if s > 0.0:
            f = (2.0 - s) / s
            e0 *= f
            e1 *= f
        else:
            e0 = 2.0
            e1 = 0.0
    e[off] = e0
    e[off + 1] = e1


@nb.njit(cache=True, inline="always")
def position_error(task, xt, xc, e):  # pragma: no cover - compiled
    """The position part of the residual, ``e[i] = xt[i] - xc[i]``."""
    for i in range(task[0].shape[0]):
        e[i] = xt[i] - xc[i]


@nb.njit(cache=True, inline="always")
def norm(e):  # pragma: no cover - compiled
    nrm = 0.0
    for i in range(e.shape[0]):
        nrm += e[i] * e[i]
    return math.sqrt(nrm)


@nb.njit(cache=True, inline="always")
def error_position(task, xt, xc, e, M):  # pragma: no cover - compiled
    """Residual of a position task; returns its norm."""
    position_error(task, xt, xc, e)
    return norm(e)


@nb.njit(cache=True, inline="always")
def error_angle(task, xt, xc, e, M):  # pragma: no cover - compiled
    """Residual of a planar pose: the angle difference wrapped to [-pi, pi); returns its norm."""
    position_error(task, xt, xc, e)
    npos = task[0].shape[0]
    d = xt[npos] - xc[npos]
    e[npos] = (d + math.pi) % (2.0 * math.pi) - math.pi
    return norm(e)


@nb.njit(cache=True)
def error_full(task, xt, xc, e, M):  # pragma: no cover - compiled
    """Residual of a full pose (the rotation's base-frame log); returns its norm."""
    position_error(task, xt, xc, e)
    npos = task[0].shape[0]
    _log3_error(xt, xc, npos, e, npos, M)
    return norm(e)


@nb.njit(cache=True)
def error_axis(task, xt, xc, e, M):  # pragma: no cover - compiled
    """Residual of a tool-axis task; returns its norm."""
    position_error(task, xt, xc, e)
    _axis_error(xt, xc, task[0].shape[0], e)
    return norm(e)


@nb.njit(cache=True, inline="always")
def evaluate(planar, mode, chain, task, q, w):  # pragma: no cover - compiled
    """The task's coordinates ``w[0]`` and Jacobian ``w[1]`` at ``q`` for a planar chain (``planar``) or a
    spatial one and a rotation ``mode``: inlined where ``planar`` and ``mode`` are constants of the caller (a
    kernel factory's), so that only the kind asked for is compiled."""
    if planar:
        planar_eval(chain, task, q, w)
    elif mode == ROT_FULL:
        eval_full(chain, task, q, w)
    elif mode == ROT_AXIS:
        eval_axis(chain, task, q, w)
    elif mode == ROT_ANGLE:
        eval_angle(chain, task, q, w)
    else:
        chain_eval(chain, task, q, w)


@nb.njit(cache=True, inline="always")
def residual(mode, task, xt, xc, e, M):  # pragma: no cover - compiled
    """The Newton residual of the rotation ``mode`` (a constant of the caller, as in :func:`evaluate`); returns
    its norm."""
    if mode == ROT_FULL:
        return error_full(task, xt, xc, e, M)
    if mode == ROT_AXIS:
        return error_axis(task, xt, xc, e, M)
    if mode == ROT_ANGLE:
        return error_angle(task, xt, xc, e, M)
    return error_position(task, xt, xc, e, M)


@nb.njit(cache=True)
def task_error(task, xt, xc, e, M):  # pragma: no cover - compiled
    """Newton residual ``e`` (m,) of the target ``xt`` (d,) at ``xc`` (d,) for any task (the mode read at run
    time); returns its 2-norm (``M`` a (3, 3) work array)."""
    return residual(task[1], task, xt, xc, e, M)


def contiguous(*arrays: Any) -> tuple[FloatArray, ...]:
    """C-contiguous float64 copies (or the arrays themselves when they are already)."""
    return tuple(np.ascontiguousarray(a, dtype=np.float64) for a in arrays)


@nb.njit(cache=True)
def _task_error_kernel(task, xt, xc):  # pragma: no cover - compiled
    """:func:`task_error` of one target and one value (tests)."""
    e = np.empty(task[4].shape[0])
    task_error(task, xt, xc, e, np.empty((3, 3)))
    return e


def task_error_one(task: tuple[Any, ...], x_target: FloatArray, x: FloatArray) -> FloatArray:
    """The kernels' Newton residual ``(m,)`` for one target and one value of the task coordinates (tests)."""
    return compiled_call(
        _task_error_kernel, task, np.ascontiguousarray(x_target, np.float64), np.ascontiguousarray(x, np.float64)
    )
