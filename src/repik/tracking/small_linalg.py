"""Small dense linear algebra for the tracker kernels (numba): written out for the sizes the trackers meet
(m <= 6), without a LAPACK call or an allocation per sample.

:func:`solve_small` is Gaussian elimination with partial pivoting; :func:`lambda_min_sym` the smallest eigenvalue
of a small symmetric matrix (closed forms up to 3 x 3, cyclic Jacobi rotations above); :func:`det_sym` its
determinant. :func:`symmetric_measures` exposes the tracker's two singularity measures for tests.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from numpy.typing import NDArray

import repik._kernel_cache  # noqa: F401  (chooses numba's cache folder before any kernel is defined)
from repik._kernel_cache import compiled_call
from repik._linalg_kernels import cholesky_det

__all__ = [
    "det_small",
    "det_sym",
    "lambda_min_jacobi",
    "lambda_min_small",
    "lambda_min_sym",
    "solve_small",
    "symmetric_measures",
]

FloatArray = NDArray[np.float64]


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
def lambda_min_small(G):  # pragma: no cover - compiled
    """Smallest eigenvalue of a symmetric matrix of size 1, 2 or 3 (closed forms)."""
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
    return np.nan


@nb.njit(cache=True)
def lambda_min_jacobi(G, W):  # pragma: no cover - compiled
    """Smallest eigenvalue of a small symmetric matrix by cyclic Jacobi rotations (``W`` a work array of its size):
    converges quadratically, no LAPACK call and no allocation per sample."""
    m = G.shape[0]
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
def lambda_min_sym(G, W):  # pragma: no cover - compiled
    """Smallest eigenvalue of a small symmetric matrix (``W`` a work array of its size): closed forms up to 3 x 3,
    Jacobi rotations above."""
    if G.shape[0] <= 3:
        return lambda_min_small(G)
    return lambda_min_jacobi(G, W)


@nb.njit(cache=True, inline="always")
def det_small(G):  # pragma: no cover - compiled
    """Determinant of a matrix of size 1, 2 or 3."""
    if G.shape[0] == 3:
        return (
            G[0, 0] * (G[1, 1] * G[2, 2] - G[1, 2] * G[2, 1])
            - G[0, 1] * (G[1, 0] * G[2, 2] - G[1, 2] * G[2, 0])
            + G[0, 2] * (G[1, 0] * G[2, 1] - G[1, 1] * G[2, 0])
        )
    return G[0, 0] if G.shape[0] == 1 else G[0, 0] * G[1, 1] - G[0, 1] * G[1, 0]


@nb.njit(cache=True)
def det_sym(G, M):  # pragma: no cover - compiled
    """Determinant of a small symmetric positive semi-definite matrix (work array ``M``): closed forms up to
    3 x 3, the product of the Cholesky pivots above (0.0 unless positive definite)."""
    if G.shape[0] <= 3:
        return det_small(G)
    return cholesky_det(G, 0.0, M)


@nb.njit(cache=True)
def _measures_kernel(G, shift):  # pragma: no cover - compiled
    W = np.empty_like(G)
    return cholesky_det(G, shift, W), lambda_min_sym(G, W)


def symmetric_measures(G: FloatArray, shift: float) -> tuple[float, float]:
    """``cholesky_det`` of ``G - shift I`` and the tracker's smallest eigenvalue of one small symmetric matrix
    ``G`` (the two singularity measures of the kernel, for tests)."""
    return compiled_call(_measures_kernel, np.ascontiguousarray(G, np.float64), float(shift))
