"""Compiled (numba) linear-algebra kernels: for stacks of small matrices (null-space rows, polar factors), and
the Cholesky test of a small symmetric matrix (``cholesky_det``), inlined into the tracker kernel of
:mod:`repik.tracking.compiled`.

Used by :mod:`repik.nullspace` on the large stacks of the region fit, where numpy's per-call overhead dominates.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

import repik._kernel_cache  # noqa: F401  (chooses numba's cache folder before any kernel is defined)
from repik._kernel_cache import compiled_call


def null_rows(J):
    """Orthonormal rows spanning null(J) for a stack ``J`` (K, m, n), by Householder QR of ``J^T``."""
    return compiled_call(_null_rows, J)


def polar_factors(M):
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
