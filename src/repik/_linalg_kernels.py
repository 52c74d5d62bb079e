"""Compiled (numba) linear-algebra kernels: for stacks of small matrices (null-space rows, polar factors), and
the small dense operations of one tracker step (products, a pivoted solve, the Cholesky test and the smallest
eigenvalue of a symmetric matrix), inlined into the tracker kernel of :mod:`repik.tracking.compiled`.

Used by :mod:`repik.nullspace` on the large stacks of the region fit, where numpy's per-call overhead dominates.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

import repik._kernel_cache  # noqa: F401  (chooses numba's cache folder before any kernel is defined)
from repik._kernel_cache import compiled_call


def null_rows(J):  # type: ignore[no-untyped-def]
    """Orthonormal rows spanning null(J) for a stack ``J`` (K, m, n), by Householder QR of ``J^T``."""
    return compiled_call(_null_rows, J)


def polar_factors(M):  # type: ignore[no-untyped-def]
    """Orthogonal polar factors ``U V^T`` of a stack of small square matrices ``M`` (K, r, r)."""
    return compiled_call(_polar_factors, M)


@nb.njit(cache=True, parallel=True)
def _null_rows(J):  # pragma: no cover - compiled
    """Orthonormal rows spanning null(J) for a stack ``J`` (K, m, n), by Householder QR of ``J^T``."""
    K, m, n = J.shape
    r = n - m
    out = np.empty((K, r, n))
    for k in nb.prange(K):
        A = np.empty((n, m))
        for i in range(n):
            for j in range(m):
                A[i, j] = J[k, j, i]
        V = np.zeros((m, n))
        for c in range(m):
            nrm = 0.0
            for i in range(c, n):
                nrm += A[i, c] * A[i, c]
            nrm = math.sqrt(nrm)
            alpha = -nrm if A[c, c] >= 0 else nrm
            vn = 0.0
            for i in range(c, n):
                V[c, i] = A[i, c]
            V[c, c] -= alpha
            for i in range(c, n):
                vn += V[c, i] * V[c, i]
            vn = math.sqrt(vn)
            if vn > 0:
                for i in range(c, n):
                    V[c, i] /= vn
            # apply H_c to the remaining columns of A
            for j in range(c, m):
                d = 0.0
                for i in range(c, n):
                    d += V[c, i] * A[i, j]
                for i in range(c, n):
                    A[i, j] -= 2.0 * V[c, i] * d
        # Q[:, m:] = H_1 ... H_m [0; I_r]
        for t in range(r):
            e = np.zeros(n)
            e[m + t] = 1.0
            for c in range(m - 1, -1, -1):
                d = 0.0
                for i in range(c, n):
                    d += V[c, i] * e[i]
                for i in range(c, n):
                    e[i] -= 2.0 * V[c, i] * d
            for i in range(n):
                out[k, t, i] = e[i]
    return out


@nb.njit(cache=True, inline="always")
def _inv3(X, Y):  # pragma: no cover - compiled
    a, b, c = X[0, 0], X[0, 1], X[0, 2]
    d, e, f = X[1, 0], X[1, 1], X[1, 2]
    g, h, i = X[2, 0], X[2, 1], X[2, 2]
    A = e * i - f * h
    Bc = -(d * i - f * g)
    C = d * h - e * g
    det = a * A + b * Bc + c * C
    if det == 0.0:
        return 0.0
    inv = 1.0 / det
    Y[0, 0] = A * inv
    Y[1, 0] = Bc * inv
    Y[2, 0] = C * inv
    Y[0, 1] = -(b * i - c * h) * inv
    Y[1, 1] = (a * i - c * g) * inv
    Y[2, 1] = -(a * h - b * g) * inv
    Y[0, 2] = (b * f - c * e) * inv
    Y[1, 2] = -(a * f - c * d) * inv
    Y[2, 2] = (a * e - b * d) * inv
    return det


@nb.njit(cache=True)
def _inv_small(X, Y, W):  # pragma: no cover - compiled
    """``Y = X^-1`` by Gauss-Jordan elimination with partial pivoting (``W`` a work array); returns det(X), 0.0
    when X is singular."""
    r = X.shape[0]
    for i in range(r):
        for j in range(r):
            W[i, j] = X[i, j]
            Y[i, j] = 1.0 if i == j else 0.0
    det = 1.0
    for c in range(r):
        p = c
        for i in range(c + 1, r):
            if abs(W[i, c]) > abs(W[p, c]):
                p = i
        if W[p, c] == 0.0:
            return 0.0
        if p != c:
            det = -det
            for j in range(r):
                t = W[c, j]
                W[c, j] = W[p, j]
                W[p, j] = t
                t = Y[c, j]
                Y[c, j] = Y[p, j]
                Y[p, j] = t
        piv = W[c, c]
        det *= piv
        for j in range(r):
            W[c, j] /= piv
            Y[c, j] /= piv
        for i in range(r):
            if i != c:
                f = W[i, c]
                if f != 0.0:
                    for j in range(r):
                        W[i, j] -= f * W[c, j]
                        Y[i, j] -= f * Y[c, j]
    return det


@nb.njit(cache=True, parallel=True)
def _polar_factors(M):  # pragma: no cover - compiled
    """Orthogonal polar factors ``U V^T`` of a stack of small square matrices ``M`` (K, r, r).

    2 x 2: closed form (a rotation or a reflection); 3 x 3 and larger: Higham's scaled Newton iteration
    ``X <- (g X + X^-T / g) / 2``; an ill-conditioned matrix falls back to the SVD.
    """
    K, r, _ = M.shape
    out = np.empty((K, r, r))
    for k in nb.prange(K):
        if r == 2:
            a, b, c, d = M[k, 0, 0], M[k, 0, 1], M[k, 1, 0], M[k, 1, 1]
            if a * d - b * c >= 0.0:
                t = math.atan2(c - b, a + d)
                ct, st = math.cos(t), math.sin(t)
                out[k, 0, 0], out[k, 0, 1], out[k, 1, 0], out[k, 1, 1] = ct, -st, st, ct
            else:
                t = math.atan2(c + b, a - d)
                ct, st = math.cos(t), math.sin(t)
                out[k, 0, 0], out[k, 0, 1], out[k, 1, 0], out[k, 1, 1] = ct, st, st, -ct
            continue
        done = False
        if r >= 3:
            X = M[k].copy()
            Y = np.empty((r, r))
            W = np.empty((r, r))
            scale = 0.0
            for i in range(r):
                for j in range(r):
                    scale += X[i, j] * X[i, j]
            if scale > 0.0:
                for _it in range(40):
                    det = _inv3(X, Y) if r == 3 else _inv_small(X, Y, W)
                    nx = 0.0
                    ny = 0.0
                    for i in range(r):
                        for j in range(r):
                            nx += X[i, j] * X[i, j]
                            ny += Y[i, j] * Y[i, j]
                    if abs(det) < 1e-10 * nx ** (0.5 * r) or ny == 0.0:
                        break
                    g = math.sqrt(math.sqrt(ny / nx))
                    diff = 0.0
                    for i in range(r):
                        for j in range(r):
                            v = 0.5 * (g * X[i, j] + Y[j, i] / g)
                            diff += (v - X[i, j]) ** 2
                            X[i, j] = v
                    if diff < 1e-28 * r:
                        done = True
                        break
            if done:
                out[k] = X
        if not done:
            u, _, vh = np.linalg.svd(M[k])
            out[k] = u @ vh
    return out


# -- small dense operations, inlined into the tracker kernel -------------------------------------------------
@nb.njit(cache=True, inline="always")
def product(A, B, C):  # pragma: no cover - compiled
    """``C = A B`` for small matrices (``A``, ``B`` may be transposed views)."""
    for i in range(C.shape[0]):
        for j in range(C.shape[1]):
            s = 0.0
            for c in range(A.shape[1]):
                s += A[i, c] * B[c, j]
            C[i, j] = s


@nb.njit(cache=True, inline="always")
def gram(A, G):  # pragma: no cover - compiled
    """``G = A A^T`` for a small matrix ``A`` (``A^T A`` for a transposed view): the upper triangle, mirrored."""
    for i in range(G.shape[0]):
        for j in range(i, G.shape[0]):
            s = 0.0
            for c in range(A.shape[1]):
                s += A[i, c] * A[j, c]
            G[i, j] = s
            G[j, i] = s


@nb.njit(cache=True, inline="always")
def apply(A, y, out):  # pragma: no cover - compiled
    """``out = A y`` for a small matrix ``A`` (or a transposed view)."""
    for i in range(out.shape[0]):
        s = 0.0
        for j in range(y.shape[0]):
            s += A[i, j] * y[j]
        out[i] = s


@nb.njit(cache=True, inline="always")
def solve_small(A, b, y, M, r):  # pragma: no cover - compiled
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
def cholesky_det(G, shift, L):  # pragma: no cover - compiled
    """``det(G - shift I)`` of a small symmetric matrix ``G`` when ``G - shift I`` is positive definite (the
    product of its Cholesky pivots), else 0.0: a positive value proves that every eigenvalue of ``G`` exceeds
    ``shift`` (0.0 too where the product underflows: the caller then computes the eigenvalue). ``L`` is a work
    array of ``G``'s size (its strict lower triangle receives the factor)."""
    m = G.shape[0]
    det = 1.0
    for j in range(m):
        d = G[j, j] - shift
        for k in range(j):
            d -= L[j, k] * L[j, k]
        if not d > 0.0:  # also a NaN
            return 0.0
        det *= d
        inv = 1.0 / math.sqrt(d)
        for i in range(j + 1, m):
            s = G[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s * inv
    return det


@nb.njit(cache=True, inline="always")
def lambda_min_sym(G, W):  # pragma: no cover - compiled
    """Smallest eigenvalue of a small symmetric matrix (``W`` a work array of its size)."""
    m = G.shape[0]
    if m == 1:
        return G[0, 0]
    if m == 2:
        tr = G[0, 0] + G[1, 1]
        disc = max(tr * tr * 0.25 - (G[0, 0] * G[1, 1] - G[0, 1] * G[1, 0]), 0.0)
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


@nb.njit(cache=True)
def _measures_kernel(G, shift):  # pragma: no cover - compiled
    W = np.empty_like(G)
    return cholesky_det(G, shift, W), lambda_min_sym(G, W)


def symmetric_measures(G, shift):  # type: ignore[no-untyped-def]
    """:func:`cholesky_det` of ``G - shift I`` and :func:`lambda_min_sym` of one small symmetric matrix ``G``
    (tests)."""
    return compiled_call(_measures_kernel, np.ascontiguousarray(G, np.float64), float(shift))
