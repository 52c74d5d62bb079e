"""Compiled tracking kernel for serial chains, planar and spatial (numba).

The Newton trackers of eq. (4) and (5) spend their time in many tiny dense operations (n <= 10, m <= 6),
where numpy's per-call overhead dominates. For a :class:`~repik.PlanarArm` or a :class:`~repik.UrdfArm` with the
pseudo-inverse step or a *linear* augmentation, :func:`track_chain` runs each entry's whole loop in compiled code,
in parallel over the batch, on the chain kernels of :mod:`repik.robots.chain` (the planar arm is the chain of
z-revolute joints, evaluated in closed form).

Task coordinates: the kept position coordinates, then nothing, one absolute angle (wrapped in the error) or the
full rotation (the error is the base-frame ``log3(R_target R^T)``, as :meth:`UrdfArm.task_error` computes it).

For a linear family the augmenting rows ``P`` are constant, so the augmented step ``J_aug^-1 [e; 0]`` of eq. (5)
is ``N_P (J N_P)^-1 e`` with ``N_P`` an orthonormal basis of null(P), computed once per fit: an m x m solve per
Newton step. The same convergence test, jump bound and singularity measures as the numpy engine are used, so
both give the same loops to rounding (checked in the tests). An entry stops costing work at the sample where it
fails: its thread moves on to the next entries (the batch is handed out in small chunks, not in one static share
per thread).
"""

from __future__ import annotations

import math
from typing import Any

import numba as nb
import numpy as np
from numpy.typing import NDArray

import repik._kernel_cache  # noqa: F401  (chooses numba's cache folder before any kernel is defined)
from repik._kernel_cache import compiled_call
from repik._linalg_kernels import cholesky_det
from repik.robots.chain import Chain, chain_state, jacobian_rows, planar_chain

FloatArray = NDArray[np.float64]

# status codes shared with repik.tracking
OK, NO_CONVERGENCE, SINGULAR_J, SINGULAR_AUG, JUMP = 0, 1, 2, 3, 4

#: rotation modes of the task coordinates
ROT_NONE, ROT_ANGLE, ROT_FULL = 0, 1, 3


def kernel_model(robot: Any) -> tuple[Chain, tuple[Any, ...]] | None:
    """The chain and the task arrays of ``robot`` for :func:`track_chain`, or ``None`` when the robot is neither
    a :class:`~repik.PlanarArm` nor a :class:`~repik.UrdfArm`."""
    from repik.robots.planar import PlanarArm
    from repik.robots.urdf import UrdfArm

    if type(robot) is PlanarArm:
        n = robot.n
        chain = planar_chain(np.asarray(robot.link_lengths, dtype=np.float64))
        pose = robot.m == 3
        rows = (0, 1, 5) if pose else (0, 1)
        task = ((0, 1), ROT_ANGLE if pose else ROT_NONE, 0.0, np.ones(n), rows)
    elif type(robot) is UrdfArm:
        chain = robot.chain
        rot = robot.rotation_axes
        mode = ROT_FULL if len(rot) == 3 else ROT_ANGLE if rot else ROT_NONE
        amap = robot.angle_map
        angle0, sign = (0.0, np.zeros(robot.n)) if amap is None else amap
        rows = robot.position_axes + tuple(3 + i for i in rot)
        task = (robot.position_axes, mode, angle0, sign, rows)
    else:
        return None
    pos, mode, angle0, sign, rows = task
    arrays = (
        np.asarray(pos, dtype=np.int64),
        mode,
        angle0,
        np.ascontiguousarray(sign, dtype=np.float64),
        np.asarray(rows, dtype=np.int64),
    )
    return chain, arrays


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
def _eval_work(n, m, d):  # pragma: no cover - compiled
    """Work arrays of :func:`_task_eval`: ``xk`` (d,), ``J`` (m, n), origins and axes (n, 3), ``p`` (3,), ``R``,
    ``T``, ``E`` (3, 3)."""
    return (np.empty(d), np.empty((m, n)), np.empty((n, 3)), np.empty((n, 3)), np.empty(3), np.empty((3, 3)),
            np.empty((3, 3)), np.empty((3, 3)))  # fmt: skip


@nb.njit(cache=True, inline="always")
def _task_eval(chain, task, q, xk, J, origins, zs, p, R, T, E):  # pragma: no cover - compiled
    """Task coordinates ``xk`` (d,) and Jacobian ``J`` (m, n) at ``q``."""
    planar, revolute, rot, trans, axis, base_R, base_t, tip_R, tip_t = chain
    pos, mode, angle0, sign, rows = task
    if planar:
        _planar_eval(trans, tip_t, mode == ROT_ANGLE, q, xk, J)
        return
    chain_state(planar, revolute, rot, trans, axis, base_R, base_t, tip_R, tip_t, q, origins, zs, p, R, T, E)
    jacobian_rows(revolute, origins, zs, p, rows, J)
    npos = pos.shape[0]
    for i in range(npos):
        xk[i] = p[pos[i]]
    if mode == ROT_FULL:
        for a in range(3):
            for b in range(3):
                xk[npos + 3 * a + b] = R[a, b]
    elif mode == ROT_ANGLE:
        s = angle0
        for c in range(q.shape[0]):
            s += sign[c] * q[c]
        xk[npos] = s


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
def _task_error(task, xt, xc, e, M):  # pragma: no cover - compiled
    """Newton residual ``e`` (m,) of the target ``xt`` (d,) at ``xc`` (d,); returns its 2-norm (``M`` a (3, 3)
    work array)."""
    pos = task[0]
    mode = task[1]
    npos = pos.shape[0]
    for i in range(npos):
        e[i] = xt[i] - xc[i]
    if mode == ROT_ANGLE:
        d = xt[npos] - xc[npos]
        e[npos] = (d + math.pi) % (2.0 * math.pi) - math.pi
    elif mode == ROT_FULL:
        _log3_error(xt, xc, npos, e, npos, M)
    nrm = 0.0
    for i in range(e.shape[0]):
        nrm += e[i] * e[i]
    return math.sqrt(nrm)


@nb.njit(cache=True, inline="always")
def _solve_small(A, b, y, M, r):  # pragma: no cover - compiled
    """Gaussian elimination with partial pivoting for a small m x m system (work arrays ``M``, ``r``);
    returns False if singular."""
    m = b.shape[0]
    for i in range(m):
        r[i] = b[i]
        for j in range(m):
            M[i, j] = A[i, j]
    for c in range(m):
        p = c
        best = abs(M[c, c])
        for i in range(c + 1, m):
            if abs(M[i, c]) > best:
                best = abs(M[i, c])
                p = i
        if best == 0.0:
            return False
        if p != c:
            for j in range(m):
                t = M[c, j]
                M[c, j] = M[p, j]
                M[p, j] = t
            t = r[c]
            r[c] = r[p]
            r[p] = t
        for i in range(c + 1, m):
            f = M[i, c] / M[c, c]
            for j in range(c, m):
                M[i, j] -= f * M[c, j]
            r[i] -= f * r[c]
    for i in range(m - 1, -1, -1):
        s = r[i]
        for j in range(i + 1, m):
            s -= M[i, j] * y[j]
        y[i] = s / M[i, i]
    return True


@nb.njit(cache=True, inline="always")
def _lambda_min_sym(G, W):  # pragma: no cover - compiled
    """Smallest eigenvalue of a small symmetric matrix (``W`` a work array of its size)."""
    m = G.shape[0]
    if m == 1:
        return G[0, 0]
    if m == 2:
        tr = G[0, 0] + G[1, 1]
        det = G[0, 0] * G[1, 1] - G[0, 1] * G[1, 0]
        disc = max(tr * tr * 0.25 - det, 0.0)
        return tr * 0.5 - math.sqrt(disc)
    if m == 3:
        # closed form (trigonometric solution of the characteristic cubic): no LAPACK call per sample
        p1 = G[0, 1] * G[0, 1] + G[0, 2] * G[0, 2] + G[1, 2] * G[1, 2]
        q = (G[0, 0] + G[1, 1] + G[2, 2]) / 3.0
        d0 = G[0, 0] - q
        d1 = G[1, 1] - q
        d2 = G[2, 2] - q
        p2 = d0 * d0 + d1 * d1 + d2 * d2 + 2.0 * p1
        if p2 == 0.0:
            return q
        pp = math.sqrt(p2 / 6.0)
        b00 = d0 / pp
        b11 = d1 / pp
        b22 = d2 / pp
        b01 = G[0, 1] / pp
        b02 = G[0, 2] / pp
        b12 = G[1, 2] / pp
        r = 0.5 * (b00 * (b11 * b22 - b12 * b12) - b01 * (b01 * b22 - b12 * b02) + b02 * (b01 * b12 - b11 * b02))
        r = min(max(r, -1.0), 1.0)
        phi = math.acos(r) / 3.0
        return q + 2.0 * pp * math.cos(phi + 2.0 * math.pi / 3.0)
    # cyclic Jacobi rotations (m > 3): converges quadratically, no LAPACK call and no allocation per sample
    scale = 0.0
    for i in range(m):
        for j in range(m):
            W[i, j] = G[i, j]
            scale += G[i, j] * G[i, j]
    for _sweep in range(60):
        off = 0.0
        for i in range(m):
            for j in range(i + 1, m):
                off += W[i, j] * W[i, j]
        if off <= 1e-32 * scale:
            break
        for i in range(m):
            for j in range(i + 1, m):
                apq = W[i, j]
                if apq == 0.0:
                    continue
                theta = (W[j, j] - W[i, i]) / (2.0 * apq)
                if abs(theta) > 1e150:
                    t = 0.5 / theta
                else:
                    t = 1.0 / (abs(theta) + math.sqrt(theta * theta + 1.0))
                    if theta < 0.0:
                        t = -t
                c = 1.0 / math.sqrt(t * t + 1.0)
                sn = t * c
                W[i, i] -= t * apq
                W[j, j] += t * apq
                W[i, j] = 0.0
                W[j, i] = 0.0
                for k in range(m):
                    if k != i and k != j:
                        aki = W[k, i]
                        akj = W[k, j]
                        W[k, i] = c * aki - sn * akj
                        W[i, k] = W[k, i]
                        W[k, j] = sn * aki + c * akj
                        W[j, k] = W[k, j]
    lo = W[0, 0]
    for i in range(1, m):
        lo = min(lo, W[i, i])
    return lo


@nb.njit(cache=True, inline="always")
def _det_sym(G, M):  # pragma: no cover - compiled
    """Determinant of a small symmetric positive semi-definite matrix (work array ``M``)."""
    m = G.shape[0]
    if m == 1:
        return G[0, 0]
    if m == 2:
        return G[0, 0] * G[1, 1] - G[0, 1] * G[1, 0]
    if m == 3:
        return (
            G[0, 0] * (G[1, 1] * G[2, 2] - G[1, 2] * G[2, 1])
            - G[0, 1] * (G[1, 0] * G[2, 2] - G[1, 2] * G[2, 0])
            + G[0, 2] * (G[1, 0] * G[2, 1] - G[1, 1] * G[2, 0])
        )
    return cholesky_det(G, 0.0, M)  # the product of the Cholesky pivots; 0.0 unless positive definite


@nb.njit(cache=True)
def _track_one(
    chain, task, x, q0b, Nb, Pb, Ppinvb, use_aug, xi, tol, max_newton, jump_bound, singular_tol, path_b, out
):  # pragma: no cover - compiled
    """One entry's loop into ``path_b`` (S, n); ``out`` receives status, failed sample, detail, largest task error,
    smallest singular measure, smallest manipulability, Newton iterations and the loop length (eq. 38)."""
    S = x.shape[0]
    n = q0b.shape[0]
    m = task[4].shape[0]
    d = x.shape[1]
    status = OK
    failed = -1.0
    detail = 0.0
    max_err = 0.0
    min_sv = np.inf
    min_manip = np.inf
    iters = 0
    length = 0.0
    q = q0b.copy()
    xk = np.empty(d)
    J = np.empty((m, n))
    e = np.empty(m)
    y = np.empty(m)
    M = np.empty((m, m))
    G = np.empty((m, m))
    W = np.empty((m, m))
    rw = np.empty(m)
    dq = np.empty(n)
    origins = np.empty((n, 3))
    zs = np.empty((n, 3))
    p = np.empty(3)
    R = np.empty((3, 3))
    T = np.empty((3, 3))
    E = np.empty((3, 3))
    r = Pb.shape[0]
    w = np.empty(max(r, 1))
    nrm = 0.0
    min_lam = np.inf
    for k in range(S):
        have_jn = False
        if k == 0:
            _task_eval(chain, task, q, xk, J, origins, zs, p, R, T, E)
        else:
            if use_aug and k >= 3:
                # quadratic extrapolation of the three previous samples: the augmented solution is locally
                # unique, so the start only changes the number of Newton steps, not where they converge
                for c in range(n):
                    q[c] = 3.0 * (path_b[k - 1, c] - path_b[k - 2, c]) + path_b[k - 3, c]
            elif use_aug and k == 2:
                for c in range(n):
                    q[c] = 2.0 * path_b[k - 1, c] - path_b[k - 2, c]
            if use_aug and k >= 2:
                # back onto P q = P q_init: the extrapolation would otherwise let rounding grow like k^2
                for i in range(r):
                    s = 0.0
                    for c in range(n):
                        s += Pb[i, c] * (q0b[c] - q[c])
                    w[i] = s
                for c in range(n):
                    s = 0.0
                    for i in range(r):
                        s += Ppinvb[c, i] * w[i]
                    q[c] += s
            converged = False
            singular = False
            xt = x[k]
            for it in range(max_newton + 1):
                _task_eval(chain, task, q, xk, J, origins, zs, p, R, T, E)
                nrm = _task_error(task, xt, xk, e, T)
                if nrm < tol:
                    converged = True
                    if use_aug and nrm > 0.0:
                        # polish with the Jacobian already at hand (no new evaluation): the residual
                        # drops to rounding, so the loop closes to machine precision
                        have_jn = True
                        for i in range(m):
                            for j in range(m):
                                s = 0.0
                                for c in range(n):
                                    s += J[i, c] * Nb[c, j]
                                M[i, j] = s
                        if _solve_small(M, e, y, W, rw):
                            for c in range(n):
                                s = 0.0
                                for j in range(m):
                                    s += Nb[c, j] * y[j]
                                q[c] += s
                    break
                if it == max_newton:
                    detail = nrm
                    break
                iters += 1
                if use_aug:
                    for i in range(m):
                        for j in range(m):
                            s = 0.0
                            for c in range(n):
                                s += J[i, c] * Nb[c, j]
                            M[i, j] = s
                else:
                    for i in range(m):
                        for j in range(m):
                            s = 0.0
                            for c in range(n):
                                s += J[i, c] * J[j, c]
                            M[i, j] = s
                if not _solve_small(M, e, y, W, rw):
                    singular = True
                    break
                if use_aug:
                    for c in range(n):
                        s = 0.0
                        for j in range(m):
                            s += Nb[c, j] * y[j]
                        dq[c] = s
                else:
                    for c in range(n):
                        s = 0.0
                        for j in range(m):
                            s += J[j, c] * y[j]
                        dq[c] = s
                for c in range(n):
                    q[c] += xi * dq[c]
            if not converged:
                if singular:
                    status = SINGULAR_AUG if use_aug else SINGULAR_J
                    detail = 0.0
                else:
                    status = NO_CONVERGENCE
                failed = k
                break
            step = 0.0
            for c in range(n):
                dd = q[c] - path_b[k - 1, c]
                step += dd * dd
            step = math.sqrt(step)
            if step > jump_bound:
                status = JUMP
                failed = k
                detail = step
                break
            if nrm > max_err:
                max_err = nrm
            length += step
        for c in range(n):
            path_b[k, c] = q[c]
        # manipulability sqrt(det(J J^T)) (eq. 8) and the singularity measure
        for i in range(m):
            for j in range(m):
                s = 0.0
                for c in range(n):
                    s += J[i, c] * J[j, c]
                G[i, j] = s
        manip = math.sqrt(max(_det_sym(G, W), 0.0))
        if manip < min_manip:
            min_manip = manip
        if use_aug:
            if not have_jn:
                for i in range(m):
                    for j in range(m):
                        s = 0.0
                        for c in range(n):
                            s += J[i, c] * Nb[c, j]
                        M[i, j] = s
            for i in range(m):
                for j in range(m):
                    s = 0.0
                    for c in range(m):
                        s += M[c, i] * M[c, j]
                    G[i, j] = s
        if m <= 3 or cholesky_det(G, min_lam, W) == 0.0:
            lam = _lambda_min_sym(G, W)
            if lam < min_lam:
                min_lam = lam
            sv = math.sqrt(max(lam, 0.0))
            if sv < min_sv:
                min_sv = sv
            if sv < singular_tol:
                status = SINGULAR_AUG if use_aug else SINGULAR_J
                failed = k
                detail = sv
                for c in range(n):
                    path_b[k, c] = np.nan
                break
    out[0] = status
    out[1] = failed
    out[2] = detail
    out[3] = max_err
    out[4] = min_sv
    out[5] = min_manip
    out[6] = iters
    out[7] = length


def _model(robot: Any) -> tuple[Chain, tuple[Any, ...]]:
    model = kernel_model(robot)
    if model is None:
        raise TypeError(f"no compiled kernel for {type(robot).__name__}")
    return model


#: entries per parallel work item (numba's parallel chunk size): a thread whose entries die early, or that the
#: system holds back, takes the next chunk instead of idling at the end of a static share of the batch
_CHUNK = 8


@nb.njit(cache=True, parallel=True)
def track_chain(
    chain, task, x, q0, N, P, Ppinv, use_aug, xi, tol, max_newton, jump_bound, singular_tol
):  # pragma: no cover - compiled
    """Track the samples ``x`` (S, d) from each ``q0[b]``; ``chain`` and ``task`` as :func:`kernel_model` gives
    them; ``N`` (B, n, m) null(P) bases when ``use_aug``, ``P`` (B, r, n) the augmenting rows and ``Ppinv``
    (B, n, r) their pseudo-inverse.

    Returns path (B, S, n) (NaN after a failure), status (B,), failed sample (B,), detail (B,), largest task error
    (B,), smallest singular measure (B,), smallest manipulability (B,), Newton iterations (B,), loop length (B,).
    """
    B, n = q0.shape
    S = x.shape[0]
    path = np.full((B, S, n), np.nan)
    out = np.empty((B, 8))
    for b in nb.prange(B):
        _track_one(
            chain, task, x, q0[b], N[b], P[b], Ppinv[b], use_aug, xi, tol, max_newton, jump_bound, singular_tol,
            path[b], out[b],
        )  # fmt: skip
    status = out[:, 0].astype(np.int64)
    failed = out[:, 1].astype(np.int64)
    iters = out[:, 6].astype(np.int64)
    return (
        path,
        status,
        failed,
        out[:, 2].copy(),
        out[:, 3].copy(),
        out[:, 4].copy(),
        out[:, 5].copy(),
        iters,
        out[:, 7].copy(),
    )


def track(
    robot: Any,
    x: FloatArray,
    q0: FloatArray,
    P: FloatArray | None,
    N: FloatArray | None,
    Ppinv: FloatArray | None,
    *,
    xi: float,
    tol: float,
    max_newton: int,
    jump_bound: float,
    singular_tol: float,
) -> tuple[NDArray[Any], ...]:
    """:func:`track_chain` for ``robot`` (a PlanarArm or a UrdfArm), entries ``q0`` (B, n); ``P`` (B, r, n) the
    linear augmenting rows, ``N`` (B, n, m) a basis of null(P), ``Ppinv`` (B, n, r) (all ``None``: pseudo-inverse)."""
    chain, task = _model(robot)
    B, n = q0.shape
    use_aug = P is not None
    if not use_aug:
        N = np.zeros((B, n, robot.m))
        P = np.zeros((B, 1, n))
        Ppinv = np.zeros((B, n, 1))
    previous = nb.set_parallel_chunksize(_CHUNK)
    try:
        return _call(chain, task, x, q0, N, P, Ppinv, use_aug, xi, tol, max_newton, jump_bound, singular_tol)
    finally:
        nb.set_parallel_chunksize(previous)


def _call(chain, task, x, q0, N, P, Ppinv, use_aug, xi, tol, max_newton, jump_bound, singular_tol):
    return compiled_call(
        track_chain,
        chain.arrays,
        task,
        *_contiguous(x, q0, N, P, Ppinv),
        use_aug,
        float(xi),
        float(tol),
        int(max_newton),
        float(jump_bound),
        float(singular_tol),
    )


@nb.njit(cache=True)
def _path_errors(chain, task, x, paths, ok):  # pragma: no cover - compiled
    """Largest Newton-residual norm ``max_k |e(x[k], k(paths[b, k]))|`` of each path ``paths`` (B, S, n) where
    ``ok``, NaN elsewhere (serial: about 0.6 us a sample, and a parallel kernel would compile 2 s longer)."""
    B, S, n = paths.shape
    m = task[4].shape[0]
    out = np.full(B, np.nan)
    for b in range(B):
        if not ok[b]:
            continue
        xk, J, origins, zs, p, R, T, E = _eval_work(n, m, x.shape[1])
        e = np.empty(m)
        worst = 0.0
        for k in range(S):
            _task_eval(chain, task, paths[b, k], xk, J, origins, zs, p, R, T, E)
            err = _task_error(task, x[k], xk, e, T)
            if not err <= worst:  # a larger one or a NaN
                worst = err
                if err != err:
                    break
        out[b] = worst
    return out


def path_errors(robot: Any, x: FloatArray, paths: FloatArray, ok: NDArray[np.bool_]) -> FloatArray:
    """The largest task error ``max_s |x(s) - k(q(s))|`` of each path ``paths`` (B, S, n) of ``robot`` (a PlanarArm
    or a UrdfArm) on the samples ``x`` (S, d), for the entries ``ok`` (B,) (NaN for the others)."""
    chain, task = _model(robot)
    return compiled_call(
        _path_errors,
        chain.arrays,
        task,
        *_contiguous(x, paths),
        np.ascontiguousarray(ok, dtype=np.bool_),
    )


def _contiguous(*arrays: Any) -> tuple[FloatArray, ...]:
    return tuple(np.ascontiguousarray(a, dtype=np.float64) for a in arrays)


def warm_up() -> None:
    """Compile the kernels (cached on disk by numba after the first run)."""
    from repik.robots.planar import PlanarArm

    x = np.array([[2.4, 0.5], [2.39, 0.55], [2.38, 0.6]])
    track(PlanarArm((1.0, 1.0, 1.0)), x, np.zeros((1, 3)), None, None, None, xi=1.0, tol=1e-10, max_newton=2,
          jump_bound=0.5, singular_tol=1e-6)  # fmt: skip


@nb.njit(cache=True)
def _task_error_kernel(task, xt, xc):  # pragma: no cover - compiled
    e = np.empty(task[4].shape[0])
    _task_error(task, xt, xc, e, np.empty((3, 3)))
    return e


def task_error_one(task: tuple[Any, ...], x_target: FloatArray, x: FloatArray) -> FloatArray:
    """The kernels' Newton residual ``(m,)`` for one target and one value of the task coordinates (tests)."""
    return compiled_call(
        _task_error_kernel, task, np.ascontiguousarray(x_target, np.float64), np.ascontiguousarray(x, np.float64)
    )


@nb.njit(cache=True)
def _measures_kernel(G, shift):  # pragma: no cover - compiled
    W = np.empty_like(G)
    return cholesky_det(G, shift, W), _lambda_min_sym(G, W)


def symmetric_measures(G: FloatArray, shift: float) -> tuple[float, float]:
    """``cholesky_det`` of ``G - shift I`` and the tracker's smallest eigenvalue of one small symmetric matrix
    ``G`` (the two singularity measures of the kernel, for tests)."""
    return compiled_call(_measures_kernel, np.ascontiguousarray(G, np.float64), float(shift))

