"""Compiled (numba) linear-algebra kernels: for stacks of small matrices (null-space rows, polar factors), and
the Cholesky test of a small symmetric matrix (``cholesky_det``), inlined into the tracker kernel of
:mod:`repik.tracking.compiled`.

Used by :mod:`repik.nullspace` on the large stacks of the region fit, where numpy's per-call overhead dominates.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from numpy.typing import NDArray

import repik._kernel_cache  # noqa: F401  (chooses numba's cache folder before any kernel is defined)
from repik._threads import run_chunks

FloatArray = NDArray[np.float64]


def null_rows(J: FloatArray) -> FloatArray:
    """Orthonormal rows spanning null(J) for a stack ``J`` (K, m, n), by Householder QR of ``J^T``."""
    J = np.ascontiguousarray(J, dtype=np.float64)
    K, m, n = J.shape
    out = np.empty((K, n - m, n))
    run_chunks(_null_rows, (J, out), K, serial=K * n < _THREADED_WORK)
    return out


def polar_factors(M: FloatArray) -> FloatArray:
    """Orthogonal polar factors ``U V^T`` of a stack of small square matrices ``M`` (K, r, r).

    1 x 1: the sign; 2 x 2: closed form (a rotation or a reflection), in numpy; 3 x 3 and larger: Higham's scaled
    Newton iteration ``X <- (g X + X^-T / g) / 2`` compiled, and numpy's SVD for a matrix too ill-conditioned for
    it (or one that does not converge in 40 steps)."""
    M = np.ascontiguousarray(M, dtype=np.float64)
    K, r, _ = M.shape
    if r == 1:
        return np.where(M >= 0.0, 1.0, -1.0)
    if r == 2:
        return _polar2(M)
    out = np.empty((K, r, r))
    done = np.zeros(K, dtype=np.bool_)
    run_chunks(_polar_newton, (M, out, done), K, serial=K * r * r < _THREADED_WORK)
    if not done.all():
        u, _, vh = np.linalg.svd(M[~done])
        out[~done] = u @ vh
    return out


def _polar2(M: FloatArray) -> FloatArray:
    """Polar factors of 2 x 2 matrices in closed form: the rotation (det >= 0) or the reflection nearest each."""
    a, b, c, d = M[:, 0, 0], M[:, 0, 1], M[:, 1, 0], M[:, 1, 1]
    turn = a * d - b * c >= 0.0
    t = np.where(turn, np.arctan2(c - b, a + d), np.arctan2(c + b, a - d))
    ct, st = np.cos(t), np.sin(t)
    out = np.empty_like(M)
    out[:, 0, 0] = ct
    out[:, 0, 1] = np.where(turn, -st, st)
    out[:, 1, 0] = st
    out[:, 1, 1] = np.where(turn, ct, -ct)
    return out


#: below this many scalars of work a stack is done in the calling thread (starting threads costs more)
_THREADED_WORK = 4096


@nb.njit(cache=True, nogil=True)
def _null_rows(J, out, k0, k1):  # pragma: no cover - compiled
    """:func:`null_rows` of ``J[k0:k1]`` into ``out[k0:k1]``."""
    _, m, n = J.shape
    r = n - m
    for k in range(k0, k1):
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


@nb.njit(cache=True, nogil=True)
def _polar_newton(M, out, done, k0, k1):  # pragma: no cover - compiled
    """Polar factors of ``M[k0:k1]`` (r >= 3) by Higham's scaled Newton iteration into ``out``; ``done[k]`` False
    where it stops short (an ill-conditioned matrix: the caller takes the SVD)."""
    r = M.shape[1]
    X = np.empty((r, r))
    Y = np.empty((r, r))
    W = np.empty((r, r))
    for k in range(k0, k1):
        scale = 0.0
        for i in range(r):
            for j in range(r):
                X[i, j] = M[k, i, j]
                scale += X[i, j] * X[i, j]
        if scale == 0.0:
            continue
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
                done[k] = True
                for i in range(r):
                    for j in range(r):
                        out[k, i, j] = X[i, j]
                break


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
