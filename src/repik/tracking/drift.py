"""Baselines practitioners use: the pseudo-inverse with null-space drift compensation.

The repetitive-motion-planning scheme adds to the pseudo-inverse velocity (eq. 4) a null-space motion that pulls
the configuration back towards the entry configuration:

    q' = J^# x' + k (I - J^# J)(q_init - q),        ' = d/ds, s in [0, 1] one traversal of the X-loop.

:func:`track_drift_compensated` integrates it along the samples of the loop. From ``q_k`` at ``s_k`` to ``s_{k+1}``:

1. null-space predictor: ``q <- q_k + (k / points) (I - J^#(q_k) J(q_k)) (q_init - q_k)`` (the
   ``k (I - J^# J)(q_init - q)`` term over one step ``1 / points`` of ``s``);
2. pseudo-inverse Newton corrector (eq. 4): ``q <- q + xi J^#(q) (x(s_{k+1}) - k(q))`` until the task residual is
   below ``tol``; these corrections lie in the row space of ``J``, so they realise ``J^# x'`` without undoing
   the null-space motion to first order.

The gain ``k`` (keyword ``gain``) is per traversal: ``k = 0`` is the plain pseudo-inverse loop of
:func:`~repik.tracking.track_pinv`; the predictor contracts the null-space error by ``1 - k / points`` per step, so
``0 <= k <= points``. The loop is not closed exactly for any finite ``k``; larger ``k`` closes it better and
costs length (see docs/COMPARISON.md).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik._validation import as_float_array, positive_float, positive_int
from repik.errors import InvalidArgumentError
from repik.loops import Loop
from repik.robots.base import Kinematics
from repik.task import prepare_loop, prepare_q_init
from repik.tracking.result import STATUS_OK, TrackResult, loop_length

__all__ = ["DEFAULT_GAIN", "track_drift_compensated"]

FloatArray = NDArray[np.float64]

#: the gain used by ``repik compare`` unless told otherwise (per traversal of the loop)
DEFAULT_GAIN = 10.0


def _unwrap(v: NDArray[Any]) -> Any:
    return v.item() if v.ndim == 0 else v


def _pinv_and_null(J: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``J^#`` ``(B, n, m)``, the null-space projector ``I - J^# J`` ``(B, n, n)`` and singular values, by SVD."""
    u, sv, vh = np.linalg.svd(J, full_matrices=True)
    m = J.shape[-2]
    Vr = vh[:, :m, :]  # row space
    pinv = np.einsum("bkn,bk,bmk->bnm", Vr, 1.0 / sv, u)
    Nr = vh[:, m:, :]
    null_proj = np.einsum("brn,brp->bnp", Nr, Nr)
    return pinv, null_proj, sv


def track_drift_compensated(
    robot: Kinematics,
    loop: Loop | ArrayLike,
    q_init: ArrayLike,
    *,
    gain: ArrayLike = DEFAULT_GAIN,
    points: int = 360,
    xi: float = 1.0,
    tol: float = 1e-10,
    max_newton: int = 100,
    jump_bound: float = 0.5,
    singular_tol: float = 1e-6,
) -> TrackResult:
    """Pseudo-inverse tracking with null-space drift compensation ``k (I - J^# J)(q_init - q)`` (module docstring).

    ``q_init`` ``(..., n)`` radians (projected onto ``x(0)`` when slightly off); ``gain`` a scalar or an array
    broadcast against the batch shape of ``q_init`` (one run per gain: a sweep is one call), each in
    ``[0, points]``. Other options as in :func:`~repik.tracking.track_pinv`; a step between samples longer than
    ``jump_bound`` or a smallest singular value below ``singular_tol`` ends that run with a status. Returns a
    :class:`~repik.tracking.TrackResult` whose ``closure`` / ``closure_deg`` measure how far ``q(1)`` is from
    ``q_init``.
    """
    points = positive_int(points, "points", minimum=3)
    xi = positive_float(xi, "xi")
    tol = positive_float(tol, "tol")
    max_newton = positive_int(max_newton, "max_newton")
    jump_bound = positive_float(jump_bound, "jump_bound")
    singular_tol = positive_float(singular_tol, "singular_tol", allow_zero=True)
    x = prepare_loop(robot, loop, points)
    q0 = prepare_q_init(robot, x[0], q_init, tol=tol)
    steps = x.shape[0] - 1  # = points, or the number of steps of a loop given as samples
    k_arr = as_float_array(gain, "gain")
    if np.any(k_arr < 0) or np.any(k_arr > steps):
        raise InvalidArgumentError(
            "gain", f"must lie in [0, points] = [0, {steps}] (the predictor contracts by 1 - gain/points), got {gain!r}"
        )
    try:
        shape = np.broadcast_shapes(q0.shape[:-1], k_arr.shape)
    except ValueError:
        raise InvalidArgumentError(
            "gain", f"shape {k_arr.shape} does not broadcast against the batch shape {q0.shape[:-1]} of q_init"
        ) from None
    n = robot.n
    S = x.shape[0]
    qf = np.broadcast_to(q0, shape + (n,)).reshape(-1, n).copy()
    alpha = np.broadcast_to(k_arr, shape).reshape(-1) / steps
    B = qf.shape[0]
    q_ref = qf.copy()
    path = np.full((B, S, n), np.nan)
    path[:, 0] = qf
    alive = np.ones(B, dtype=bool)
    status = np.full(B, STATUS_OK, dtype=object)
    reason = np.full(B, "", dtype=object)
    failed = np.full(B, -1, dtype=np.int64)
    max_err = np.zeros(B)
    min_sv = np.full(B, np.inf)
    min_manip = np.full(B, np.inf)
    iters = np.zeros(B, dtype=np.int64)

    def fail(ids: NDArray[np.intp], k: int, code: str, msgs: list[str]) -> None:
        alive[ids] = False
        status[ids] = code
        failed[ids] = k
        for i, msg in zip(ids, msgs, strict=True):
            reason[i] = f"{msg} at s = {k / (S - 1):.4f} (sample {k} of {S - 1})"

    def measure(ids: NDArray[np.intp], sv: FloatArray, k: int) -> None:
        np.minimum.at(min_manip, ids, np.prod(sv, axis=-1))
        min_sv[ids] = np.minimum(min_sv[ids], sv[:, -1])
        bad = sv[:, -1] < singular_tol
        if np.any(bad):
            fail(
                ids[bad],
                k,
                "singular_jacobian",
                [f"singular Jacobian: smallest singular value {v:.3g}" for v in sv[bad, -1]],
            )

    q = qf
    measure(np.arange(B), np.linalg.svd(np.asarray(robot.jacobian(q)), compute_uv=False), 0)
    for k in range(1, S):
        ids = np.flatnonzero(alive)
        if ids.size == 0:
            break
        # 1. null-space predictor at q_k
        _, null_proj, _ = _pinv_and_null(np.asarray(robot.jacobian(q[ids])))
        q[ids] += alpha[ids, None] * np.einsum("bnp,bp->bn", null_proj, q_ref[ids] - q[ids])
        # 2. pseudo-inverse Newton corrector onto x(s_k), eq. (4)
        todo = ids
        target = x[k]
        for it in range(max_newton + 1):
            e = robot.task_error(target, robot.fk(q[todo]))
            res = np.linalg.norm(e, axis=-1)
            conv = res < tol
            if it == max_newton:
                if np.any(~conv):
                    fail(
                        todo[~conv],
                        k,
                        "no_convergence",
                        [f"no convergence after {max_newton} Newton iterations (residual {v:.3g})" for v in res[~conv]],
                    )
                break
            todo, e = todo[~conv], e[~conv]
            if todo.size == 0:
                break
            pinv, _, _ = _pinv_and_null(np.asarray(robot.jacobian(q[todo])))
            q[todo] += xi * np.einsum("bnm,bm->bn", pinv, e)
            iters[todo] += 1
        ids = np.flatnonzero(alive)
        if ids.size == 0:
            break
        step = np.linalg.norm(q[ids] - path[ids, k - 1], axis=-1)
        jump = step > jump_bound
        if np.any(jump):
            fail(
                ids[jump], k, "joint_jump", [f"joint jump of {v:.3g} rad (bound {jump_bound:.3g})" for v in step[jump]]
            )
            ids = ids[~jump]
        if ids.size == 0:
            continue
        path[ids, k] = q[ids]
        err = np.linalg.norm(robot.task_error(target, robot.fk(q[ids])), axis=-1)
        max_err[ids] = np.maximum(max_err[ids], err)
        measure(ids, np.linalg.svd(np.asarray(robot.jacobian(q[ids])), compute_uv=False), k)
    ok = status == STATUS_OK
    length = np.full(B, np.nan)
    length[ok] = loop_length(path[ok])
    return TrackResult.from_arrays(
        path,
        shape,
        status=status,
        reason=reason,
        failed=failed,
        length=length,
        max_err=max_err,
        min_manip=min_manip,
        min_sv=min_sv,
        iters=iters,
    )
