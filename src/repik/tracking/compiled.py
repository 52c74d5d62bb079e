"""Compiled tracking kernel for serial chains, planar and spatial (numba).

The Newton trackers of eq. (4) and (5) spend their time in many tiny dense operations (n <= 10, m <= 6),
where numpy's per-call overhead dominates. For a robot that offers ``compiled_model()`` (a
:class:`~repik.robots.chain.Chain` and a task of :mod:`repik.tasks`: :class:`~repik.PlanarArm` and
:class:`~repik.UrdfArm` do) with the pseudo-inverse step or a *linear* augmentation, :func:`track_chain` runs each
entry's whole loop in compiled code, in parallel over the batch, on the chain kernels of :mod:`repik.robots.chain`
(the planar arm is the chain of z-revolute joints, evaluated in closed form) and the task kernels of
:mod:`repik.tracking.task_kernels`.

For a linear family the augmenting rows ``P`` are constant, so the augmented step ``J_aug^-1 [e; 0]`` of eq. (5)
is ``N_P (J N_P)^-1 e`` with ``N_P`` an orthonormal basis of null(P), computed once per fit: an m x m solve per
Newton step. The same convergence test, jump bound and singularity measures as the numpy engine are used, so
both give the same loops to rounding (checked in the tests). An entry stops costing work at the sample where it
fails: its thread moves on to the next entries (the batch is handed out in small chunks, not in one static share
per thread). The per-sample stages (the start of Newton's iteration, the iteration, the singularity measures) are
inlined into one kernel (numba's ``inline="always"``: no call and no array reference counting per stage).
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
from repik.tracking.task_kernels import contiguous, kernel_model, model, path_errors, task_error, task_eval

__all__ = ["kernel_model", "path_errors", "symmetric_measures", "track", "track_chain", "warm_up"]

FloatArray = NDArray[np.float64]

# status codes shared with repik.tracking
OK, NO_CONVERGENCE, SINGULAR_J, SINGULAR_AUG, JUMP = 0, 1, 2, 3, 4


# -- small dense linear algebra, inlined: written out for m <= 3 (no LAPACK call, no allocation per sample) --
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
def _measures_kernel(G, shift):  # pragma: no cover - compiled
    W = np.empty_like(G)
    return cholesky_det(G, shift, W), _lambda_min_sym(G, W)


def symmetric_measures(G: FloatArray, shift: float) -> tuple[float, float]:
    """``cholesky_det`` of ``G - shift I`` and the tracker's smallest eigenvalue of one small symmetric matrix
    ``G`` (the two singularity measures of the kernel, for tests)."""
    return compiled_call(_measures_kernel, np.ascontiguousarray(G, np.float64), float(shift))



@nb.njit(cache=True, inline="always")
def _start(k, q, q0b, path_b, Pb, Ppinvb, w, use_aug):  # pragma: no cover - compiled
    """Where Newton starts at sample ``k``: the previous sample, or (augmented) an extrapolation of the previous
    samples put back onto ``P q = P q_init``."""
    n = q.shape[0]
    r = Pb.shape[0]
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


@nb.njit(cache=True, inline="always")
def _jn(J, Nb, M):  # pragma: no cover - compiled
    """``M = J N`` (m x m)."""
    m, n = J.shape
    for i in range(m):
        for j in range(m):
            s = 0.0
            for c in range(n):
                s += J[i, c] * Nb[c, j]
            M[i, j] = s


@nb.njit(cache=True, inline="always")
def _newton(chain, task, xt, q, Nb, use_aug, xi, tol, max_newton, work):  # pragma: no cover - compiled
    """Newton's iteration at one sample from ``q`` (updated in place). Returns the status (OK, NO_CONVERGENCE or
    a singular code), the last residual norm, the steps taken and whether ``J N`` of the final ``q`` is in
    ``M`` (the augmented polish)."""
    xk, J, e, y, M, _G, W, rw, dq, origins, zs, p, R, T, E = work
    m, n = J.shape
    nrm = 0.0
    steps = 0
    for it in range(max_newton + 1):
        task_eval(chain, task, q, xk, J, origins, zs, p, R, T, E)
        nrm = task_error(task, xt, xk, e, T)
        if nrm < tol:
            have_jn = False
            if use_aug and nrm > 0.0:
                # polish with the Jacobian already at hand (no new evaluation): the residual
                # drops to rounding, so the loop closes to machine precision
                have_jn = True
                _jn(J, Nb, M)
                if _solve_small(M, e, y, W, rw):
                    for c in range(n):
                        s = 0.0
                        for j in range(m):
                            s += Nb[c, j] * y[j]
                        q[c] += s
            return OK, nrm, steps, have_jn
        if it == max_newton:
            break
        steps += 1
        if use_aug:
            _jn(J, Nb, M)
        else:
            for i in range(m):
                for j in range(m):
                    s = 0.0
                    for c in range(n):
                        s += J[i, c] * J[j, c]
                    M[i, j] = s
        if not _solve_small(M, e, y, W, rw):
            return SINGULAR_AUG if use_aug else SINGULAR_J, nrm, steps, False
        for c in range(n):
            s = 0.0
            if use_aug:
                for j in range(m):
                    s += Nb[c, j] * y[j]
            else:
                for j in range(m):
                    s += J[j, c] * y[j]
            dq[c] = s
        for c in range(n):
            q[c] += xi * dq[c]
    return NO_CONVERGENCE, nrm, steps, False


@nb.njit(cache=True, inline="always")
def _measures(J, Nb, use_aug, have_jn, min_lam, work):  # pragma: no cover - compiled
    """Manipulability ``sqrt(det(J J^T))`` (eq. 8) and the smallest eigenvalue of the Gram matrix of ``J`` (or of
    ``J N`` when augmented; ``inf`` when the Cholesky test proves it above ``min_lam``)."""
    M, G, W = work[4], work[5], work[6]
    m, n = J.shape
    for i in range(m):
        for j in range(m):
            s = 0.0
            for c in range(n):
                s += J[i, c] * J[j, c]
            G[i, j] = s
    manip = math.sqrt(max(_det_sym(G, W), 0.0))
    if use_aug:
        if not have_jn:
            _jn(J, Nb, M)
        for i in range(m):
            for j in range(m):
                s = 0.0
                for c in range(m):
                    s += M[c, i] * M[c, j]
                G[i, j] = s
    if m <= 3 or cholesky_det(G, min_lam, W) == 0.0:
        return manip, _lambda_min_sym(G, W)
    return manip, np.inf


@nb.njit(cache=True)
def _track_one(
    chain, task, x, q0b, Nb, Pb, Ppinvb, use_aug, xi, tol, max_newton, jump_bound, singular_tol, path_b, out
):  # pragma: no cover - compiled
    """One entry's loop into ``path_b`` (S, n); ``out`` receives status, failed sample, detail, largest task error,
    smallest singular measure, smallest manipulability, Newton iterations and the loop length (eq. 38)."""
    S = x.shape[0]
    n = q0b.shape[0]
    m = task[4].shape[0]
    status = OK
    failed = -1.0
    detail = 0.0
    max_err = 0.0
    min_sv = np.inf
    min_manip = np.inf
    iters = 0
    length = 0.0
    q = q0b.copy()
    work = (np.empty(x.shape[1]), np.empty((m, n)), np.empty(m), np.empty(m), np.empty((m, m)), np.empty((m, m)),
            np.empty((m, m)), np.empty(m), np.empty(n), np.empty((n, 3)), np.empty((n, 3)), np.empty(3),
            np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3)))  # fmt: skip
    J = work[1]
    w = np.empty(max(Pb.shape[0], 1))
    min_lam = np.inf
    for k in range(S):
        have_jn = False
        if k == 0:
            task_eval(chain, task, q, work[0], J, work[9], work[10], work[11], work[12], work[13], work[14])
        else:
            _start(k, q, q0b, path_b, Pb, Ppinvb, w, use_aug)
            code, nrm, steps, have_jn = _newton(chain, task, x[k], q, Nb, use_aug, xi, tol, max_newton, work)
            iters += steps
            if code != OK:
                status = code
                detail = nrm if code == NO_CONVERGENCE else 0.0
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
        manip, lam = _measures(J, Nb, use_aug, have_jn, min_lam, work)
        if manip < min_manip:
            min_manip = manip
        if lam < np.inf:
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
) -> tuple[FloatArray, ...]:
    """:func:`track_chain` for ``robot`` (a PlanarArm or a UrdfArm), entries ``q0`` (B, n); ``P`` (B, r, n) the
    linear augmenting rows, ``N`` (B, n, m) a basis of null(P), ``Ppinv`` (B, n, r) (all ``None``: pseudo-inverse)."""
    chain, task = model(robot)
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


def _call(chain, task, x, q0, N, P, Ppinv, use_aug, xi, tol, max_newton, jump_bound, singular_tol):  # type: ignore[no-untyped-def]
    return compiled_call(
        track_chain,
        chain.arrays,
        task,
        *contiguous(x, q0, N, P, Ppinv),
        use_aug,
        float(xi),
        float(tol),
        int(max_newton),
        float(jump_bound),
        float(singular_tol),
    )


def warm_up() -> None:
    """Compile the kernels (cached on disk by numba after the first run)."""
    from repik.robots.planar import PlanarArm

    x = np.array([[2.4, 0.5], [2.39, 0.55], [2.38, 0.6]])
    track(PlanarArm((1.0, 1.0, 1.0)), x, np.zeros((1, 3)), None, None, None, xi=1.0, tol=1e-10, max_newton=2,
          jump_bound=0.5, singular_tol=1e-6)  # fmt: skip
