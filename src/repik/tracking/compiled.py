"""Compiled tracking kernels for planar arms (numba).

The Newton trackers of eq. (4) and (5) spend their time in many tiny dense operations (n <= 10, m <= 3),
where numpy's per-call overhead dominates. For a :class:`~repik.PlanarArm` with the pseudo-inverse step or a
*linear* augmentation, these kernels run each entry's whole loop in compiled code, in parallel over the batch.

For a linear family the augmenting rows ``P`` are constant, so the augmented step ``J_aug^-1 [e; 0]`` of eq. (5)
is ``N_P (J N_P)^-1 e`` with ``N_P`` an orthonormal basis of null(P), computed once per fit: an m x m solve per
Newton step. The same convergence test, jump bound and singularity measures as the numpy engine are used, so
both give the same loops to rounding (checked in the tests).
"""

from __future__ import annotations

import math
import os

# OpenMP threads that spin while waiting cost ~60 ms per parallel call on a loaded machine (measured on the
# 2-core CI machine with another process running); passive waiting costs nothing measurable on large batches.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numba as nb
import numpy as np

# status codes shared with repik.tracking
OK, NO_CONVERGENCE, SINGULAR_J, SINGULAR_AUG, JUMP = 0, 1, 2, 3, 4


@nb.njit(cache=True, inline="always")
def _fk_jac(a, q, pose, x, J, th_acc):  # pragma: no cover - compiled
    n = q.shape[0]
    th = 0.0
    for i in range(n):
        th += q[i]
        th_acc[i] = th
    sx = 0.0
    sy = 0.0
    for i in range(n - 1, -1, -1):
        sx += a[i] * math.sin(th_acc[i])
        sy += a[i] * math.cos(th_acc[i])
        J[0, i] = -sx
        J[1, i] = sy
        if pose:
            J[2, i] = 1.0
    x[0] = sy
    x[1] = sx
    if pose:
        x[2] = th


@nb.njit(cache=True, inline="always")
def _solve_small(A, b, y):  # pragma: no cover - compiled
    """Gaussian elimination with partial pivoting for a small m x m system; returns False if singular."""
    m = b.shape[0]
    M = A.copy()
    r = b.copy()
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
def _lambda_min_sym(G):  # pragma: no cover - compiled
    """Smallest eigenvalue of a symmetric 2 x 2 or 3 x 3 matrix."""
    m = G.shape[0]
    if m == 1:
        return G[0, 0]
    if m == 2:
        tr = G[0, 0] + G[1, 1]
        det = G[0, 0] * G[1, 1] - G[0, 1] * G[1, 0]
        disc = max(tr * tr * 0.25 - det, 0.0)
        return tr * 0.5 - math.sqrt(disc)
    return np.linalg.eigvalsh(G)[0]


@nb.njit(cache=True, inline="always")
def _det_sym(G):  # pragma: no cover - compiled
    m = G.shape[0]
    if m == 1:
        return G[0, 0]
    if m == 2:
        return G[0, 0] * G[1, 1] - G[0, 1] * G[1, 0]
    return (
        G[0, 0] * (G[1, 1] * G[2, 2] - G[1, 2] * G[2, 1])
        - G[0, 1] * (G[1, 0] * G[2, 2] - G[1, 2] * G[2, 0])
        + G[0, 2] * (G[1, 0] * G[2, 1] - G[1, 1] * G[2, 0])
    )


@nb.njit(cache=True, parallel=True)
def track_planar(
    a, pose, x, q0, N, P, Ppinv, use_aug, xi, tol, max_newton, jump_bound, singular_tol
):  # pragma: no cover
    """Track the samples ``x`` (S, d) from each ``q0[b]``; ``N`` (B, n, m) null(P) bases when ``use_aug``,
    ``P`` (B, r, n) the augmenting rows and ``Ppinv`` (B, n, r) their pseudo-inverse.

    Returns path (B, S, n), status (B,), failed sample (B,), detail (B,), largest task error (B,), smallest
    singular measure (B,), smallest manipulability (B,), Newton iterations (B,), loop length (B,) (eq. 38).
    """
    B, n = q0.shape
    S = x.shape[0]
    m = 3 if pose else 2
    path = np.full((B, S, n), np.nan)
    status = np.zeros(B, np.int64)
    failed = np.full(B, -1, np.int64)
    detail = np.zeros(B)
    max_err = np.zeros(B)
    min_sv = np.full(B, np.inf)
    min_manip = np.full(B, np.inf)
    iters = np.zeros(B, np.int64)
    length = np.zeros(B)
    two_pi = 2.0 * math.pi
    for b in nb.prange(B):
        q = q0[b].copy()
        xk = np.empty(m)
        J = np.empty((m, n))
        th = np.empty(n)
        e = np.empty(m)
        y = np.empty(m)
        M = np.empty((m, m))
        G = np.empty((m, m))
        dq = np.empty(n)
        w = np.empty(max(P.shape[1], 1))
        for k in range(S):
            if k == 0:
                _fk_jac(a, q, pose, xk, J, th)
            else:
                if use_aug and k >= 3:
                    # quadratic extrapolation of the three previous samples: the augmented solution is locally
                    # unique, so the start only changes the number of Newton steps, not where they converge
                    for c in range(n):
                        q[c] = 3.0 * (path[b, k - 1, c] - path[b, k - 2, c]) + path[b, k - 3, c]
                elif use_aug and k == 2:
                    for c in range(n):
                        q[c] = 2.0 * path[b, k - 1, c] - path[b, k - 2, c]
                if use_aug and k >= 2:
                    # back onto P q = P q_init: the extrapolation would otherwise let rounding grow like k^2
                    r = P.shape[1]
                    for i in range(r):
                        s = 0.0
                        for c in range(n):
                            s += P[b, i, c] * (q0[b, c] - q[c])
                        w[i] = s
                    for c in range(n):
                        s = 0.0
                        for i in range(r):
                            s += Ppinv[b, c, i] * w[i]
                        q[c] += s
                converged = False
                for it in range(max_newton + 1):
                    _fk_jac(a, q, pose, xk, J, th)
                    nrm = 0.0
                    for i in range(m):
                        e[i] = x[k, i] - xk[i]
                    if pose:
                        e[2] = (e[2] + math.pi) % two_pi - math.pi
                    for i in range(m):
                        nrm += e[i] * e[i]
                    nrm = math.sqrt(nrm)
                    if nrm < tol:
                        converged = True
                        if use_aug and nrm > 0.0:
                            # polish with the Jacobian already at hand (no new evaluation): the residual
                            # drops to rounding, so the loop closes to machine precision
                            for i in range(m):
                                for j in range(m):
                                    s = 0.0
                                    for c in range(n):
                                        s += J[i, c] * N[b, c, j]
                                    M[i, j] = s
                            if _solve_small(M, e, y):
                                for c in range(n):
                                    s = 0.0
                                    for j in range(m):
                                        s += N[b, c, j] * y[j]
                                    q[c] += s
                        break
                    if it == max_newton:
                        detail[b] = nrm
                        break
                    iters[b] += 1
                    if use_aug:
                        for i in range(m):
                            for j in range(m):
                                s = 0.0
                                for c in range(n):
                                    s += J[i, c] * N[b, c, j]
                                M[i, j] = s
                    else:
                        for i in range(m):
                            for j in range(m):
                                s = 0.0
                                for c in range(n):
                                    s += J[i, c] * J[j, c]
                                M[i, j] = s
                    if not _solve_small(M, e, y):
                        detail[b] = 0.0
                        break
                    if use_aug:
                        for c in range(n):
                            s = 0.0
                            for j in range(m):
                                s += N[b, c, j] * y[j]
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
                    if detail[b] == 0.0:
                        status[b] = SINGULAR_AUG if use_aug else SINGULAR_J
                    else:
                        status[b] = NO_CONVERGENCE
                    failed[b] = k
                    break
                step = 0.0
                for c in range(n):
                    d = q[c] - path[b, k - 1, c]
                    step += d * d
                step = math.sqrt(step)
                if step > jump_bound:
                    status[b] = JUMP
                    failed[b] = k
                    detail[b] = step
                    break
                if nrm > max_err[b]:
                    max_err[b] = nrm
                length[b] += step
            for c in range(n):
                path[b, k, c] = q[c]
            # manipulability sqrt(det(J J^T)) (eq. 8) and the singularity measure
            for i in range(m):
                for j in range(m):
                    s = 0.0
                    for c in range(n):
                        s += J[i, c] * J[j, c]
                    G[i, j] = s
            manip = math.sqrt(max(_det_sym(G), 0.0))
            if manip < min_manip[b]:
                min_manip[b] = manip
            if use_aug:
                for i in range(m):
                    for j in range(m):
                        s = 0.0
                        for c in range(n):
                            s += J[i, c] * N[b, c, j]
                        M[i, j] = s
                for i in range(m):
                    for j in range(m):
                        s = 0.0
                        for c in range(m):
                            s += M[c, i] * M[c, j]
                        G[i, j] = s
            sv = math.sqrt(max(_lambda_min_sym(G), 0.0))
            if sv < min_sv[b]:
                min_sv[b] = sv
            if sv < singular_tol:
                status[b] = SINGULAR_AUG if use_aug else SINGULAR_J
                failed[b] = k
                detail[b] = sv
                for c in range(n):
                    path[b, k, c] = np.nan
                break
    return path, status, failed, detail, max_err, min_sv, min_manip, iters, length


def warm_up() -> None:
    """Compile the kernels (cached on disk by numba after the first run)."""
    a = np.ones(3)
    x = np.array([[2.4, 0.5], [2.39, 0.55], [2.38, 0.6]])
    q0 = np.zeros((1, 3))
    N = np.zeros((1, 3, 2))
    P = np.zeros((1, 1, 3))
    track_planar(a, False, x, q0, N, P, np.zeros((1, 3, 1)), False, 1.0, 1e-10, 2, 0.5, 1e-6)
