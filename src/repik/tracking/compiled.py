"""Compiled tracking kernels for serial chains, planar and spatial (numba).

The Newton trackers of eq. (4) and (5) spend their time in many tiny dense operations (n <= 10, m <= 6),
where numpy's per-call overhead dominates. For a robot that offers ``compiled_model()`` (a
:class:`~repik.robots.chain.Chain` and a task of :mod:`repik.tasks`: :class:`~repik.robots.PlanarArm` and
:class:`~repik.robots.UrdfArm` do) with the pseudo-inverse step or a *linear* augmentation, :func:`track` runs
each entry's whole loop in compiled code on the chain kernels of :mod:`repik.robots.chain` (the planar arm is the
chain of z-revolute joints, evaluated in closed form) and the task kernels of :mod:`repik.tracking.task_kernels`.

One kernel per (engine, task kind, step): :func:`tracker_kernel` builds the kernel of a planar or a spatial chain,
a task's rotation mode (none, a planar angle, a tool axis, the full rotation) and the pseudo-inverse or the
augmented step, with those three fixed when numba compiles it (they are constants of the kernel, so the branches
of the other kinds are removed before typing): a first Panda position solve compiles the spatial, position,
augmented kernel and nothing of the pose, tool-axis or planar code. Each is cached on disk by numba separately.

For a linear family the augmenting rows ``P`` are constant, so the augmented step ``J_aug^-1 [e; 0]`` of eq. (5)
is ``N_P (J N_P)^-1 e`` with ``N_P`` an orthonormal basis of null(P), computed once per fit: an m x m solve per
Newton step. The same convergence test, jump bound and singularity measures as the numpy engine are used, so
both give the same loops to rounding (checked in the tests). A batch runs in threads (the kernels release the
GIL), each taking the next chunk of entries when it is done with one: an entry stops costing work at the sample
where it fails, and a thread whose entries die early takes more.
"""

from __future__ import annotations

import math
from typing import Any

import numba as nb
import numpy as np
from numpy.typing import NDArray

import repik._kernel_cache  # noqa: F401  (chooses numba's cache folder before any kernel is defined)
from repik._linalg_kernels import cholesky_det
from repik._threads import run_chunks
from repik.tracking.small_linalg import det_small, lambda_min_jacobi, lambda_min_small, solve_small, symmetric_measures
from repik.tracking.task_kernels import contiguous, eval_work, evaluate, kernel_model, model, residual

__all__ = ["kernel_model", "symmetric_measures", "track", "tracker_kernel", "warm_up"]

FloatArray = NDArray[np.float64]

# status codes shared with repik.tracking
OK, NO_CONVERGENCE, SINGULAR_J, SINGULAR_AUG, JUMP = 0, 1, 2, 3, 4
# columns of an entry's record: status, failed sample, detail, largest task error, smallest singular measure,
# smallest manipulability, Newton iterations, loop length (eq. 38), and the smallest Gram eigenvalue so far
_STATUS, _FAILED, _DETAIL, _MAX_ERR, _MIN_SV, _MIN_MANIP, _ITERS, _LENGTH, _MIN_LAM = range(9)


@nb.njit(cache=True, inline="always")
def _work(d, m, n, r):  # pragma: no cover - compiled
    """Work arrays: the task evaluation's (:func:`eval_work`) and the linear algebra's ``e``, ``y`` (m,), ``M``,
    ``G``, ``W`` (m, m), ``rw`` (m,), ``dq`` (n,), ``w`` (r,), and the configuration ``q`` (n,)."""
    lin = (np.empty(m), np.empty(m), np.empty((m, m)), np.empty((m, m)), np.empty((m, m)), np.empty(m),
           np.empty(n), np.empty(max(r, 1)), np.empty(n))  # fmt: skip
    return eval_work(n, m, d), lin


@nb.njit(cache=True, inline="always")
def _begin(q, q0b, o):  # pragma: no cover - compiled
    """``q`` from the entry, the entry's record cleared."""
    for c in range(q.shape[0]):
        q[c] = q0b[c]
    o[_STATUS] = OK
    o[_FAILED] = -1.0
    o[_DETAIL] = 0.0
    o[_MAX_ERR] = 0.0
    o[_MIN_SV] = np.inf
    o[_MIN_MANIP] = np.inf
    o[_ITERS] = 0.0
    o[_LENGTH] = 0.0
    o[_MIN_LAM] = np.inf


@nb.njit(cache=True)
def _start(k, q, q0b, path_b, Pb, Ppinvb, w):  # pragma: no cover - compiled
    """Where the augmented Newton starts at sample ``k >= 2``: an extrapolation of the previous samples put back
    onto ``P q = P q_init``."""
    n = q.shape[0]
    r = Pb.shape[0]
    if k >= 3:
        # quadratic extrapolation of the three previous samples: the augmented solution is locally
        # unique, so the start only changes the number of Newton steps, not where they converge
        for c in range(n):
            q[c] = 3.0 * (path_b[k - 1, c] - path_b[k - 2, c]) + path_b[k - 3, c]
    else:
        for c in range(n):
            q[c] = 2.0 * path_b[k - 1, c] - path_b[k - 2, c]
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
def _mul(A, B, C):  # pragma: no cover - compiled
    """``C = A B`` for small matrices (``A`` or ``B`` may be a transposed view)."""
    for i in range(A.shape[0]):
        for j in range(B.shape[1]):
            s = 0.0
            for c in range(A.shape[1]):
                s += A[i, c] * B[c, j]
            C[i, j] = s


@nb.njit(cache=True, inline="always")
def _solve_step(M, D, e, q, xi, lin):  # pragma: no cover - compiled
    """``q += xi D y`` with ``M y = e`` (``D`` (n, m)); False when ``M`` is singular."""
    y, W, rw = lin[1], lin[4], lin[5]
    if not solve_small(M, e, y, W, rw):
        return False
    for c in range(D.shape[0]):
        s = 0.0
        for j in range(D.shape[1]):
            s += D[c, j] * y[j]
        q[c] += xi * s
    return True


@nb.njit(cache=True, inline="always")
def _aug_step(J, Nb, e, q, xi, lin):  # pragma: no cover - compiled
    """The augmented step of eq. (5), ``q += xi N (J N)^-1 e`` (``J N`` left in ``lin[2]``); False when ``J N``
    is singular."""
    _mul(J, Nb, lin[2])
    return _solve_step(lin[2], Nb, e, q, xi, lin)


@nb.njit(cache=True, inline="always")
def _pinv_step(J, e, q, xi, lin):  # pragma: no cover - compiled
    """The pseudo-inverse step of eq. (4), ``q += xi J^T (J J^T)^-1 e``; False when ``J J^T`` is singular."""
    _mul(J, J.T, lin[2])
    return _solve_step(lin[2], J.T, e, q, xi, lin)


@nb.njit(cache=True)
def _accept(k, code, nrm, q, path_b, jump_bound, o):  # pragma: no cover - compiled
    """Sample ``k``'s outcome into the record ``o``: a failure (Newton's ``code``, or a step longer than
    ``jump_bound``) stops the entry (False); otherwise ``q`` joins the path and the error and length grow."""
    n = q.shape[0]
    if code != OK:
        o[_STATUS] = code
        o[_DETAIL] = nrm if code == NO_CONVERGENCE else 0.0
        o[_FAILED] = k
        return False
    if k > 0:
        step = 0.0
        for c in range(n):
            dd = q[c] - path_b[k - 1, c]
            step += dd * dd
        step = math.sqrt(step)
        if step > jump_bound:
            o[_STATUS] = JUMP
            o[_FAILED] = k
            o[_DETAIL] = step
            return False
        o[_MAX_ERR] = max(o[_MAX_ERR], nrm)
        o[_LENGTH] += step
    for c in range(n):
        path_b[k, c] = q[c]
    return True


@nb.njit(cache=True, inline="always")
def _singular_check(lam, singular_tol, singular, o, path_b, k):  # pragma: no cover - compiled
    """The Gram eigenvalue ``lam`` into the record; below ``singular_tol`` (as a singular value) the entry stops
    at ``k`` with the status ``singular`` (False)."""
    o[_MIN_LAM] = min(o[_MIN_LAM], lam)
    sv = math.sqrt(max(lam, 0.0))
    o[_MIN_SV] = min(o[_MIN_SV], sv)
    if sv < singular_tol:
        o[_STATUS] = singular
        o[_FAILED] = k
        o[_DETAIL] = sv
        for c in range(path_b.shape[1]):
            path_b[k, c] = np.nan
        return False
    return True


@nb.njit(cache=True)
def _measure_small(J, Nb, aug, have_jn, singular_tol, singular, lin, o, path_b, k):  # pragma: no cover - compiled
    """Manipulability ``sqrt(det(J J^T))`` (eq. 8) and the smallest eigenvalue of the Gram matrix of ``J`` (or of
    ``J N`` when augmented) of a task of at most three rows (closed forms) into the record; below
    ``singular_tol`` (as a singular value) the entry stops at ``k`` with the status ``singular`` (False)."""
    M, G = lin[2], lin[3]
    _mul(J, J.T, G)
    o[_MIN_MANIP] = min(o[_MIN_MANIP], math.sqrt(max(det_small(G), 0.0)))
    if aug:
        if not have_jn:
            _mul(J, Nb, M)
        _mul(M.T, M, G)
    return _singular_check(lambda_min_small(G), singular_tol, singular, o, path_b, k)


@nb.njit(cache=True)
def _measure_large(J, Nb, aug, have_jn, singular_tol, singular, lin, o, path_b, k):  # pragma: no cover - compiled
    """:func:`_measure_small` for a task of more than three rows: determinant from the Cholesky pivots, and the
    eigenvalue (cyclic Jacobi rotations) only where the Cholesky test of ``G - min I`` does not prove it larger
    than the smallest so far."""
    M, G, W = lin[2], lin[3], lin[4]
    _mul(J, J.T, G)
    o[_MIN_MANIP] = min(o[_MIN_MANIP], math.sqrt(max(cholesky_det(G, 0.0, W), 0.0)))
    if aug:
        if not have_jn:
            _mul(J, Nb, M)
        _mul(M.T, M, G)
    if cholesky_det(G, o[_MIN_LAM], W) != 0.0:
        return True
    return _singular_check(lambda_min_jacobi(G, W), singular_tol, singular, o, path_b, k)


def _make_tracker(planar: bool, mode: int, aug: bool, small: bool) -> Any:
    """The tracker kernel of one (engine, task kind, step): ``planar`` the closed-form planar chain (else a
    spatial chain), ``mode`` the task's rotation mode, ``aug`` the augmented step (else the pseudo-inverse one),
    ``small`` a task of at most three rows (closed-form singularity measures). They are constants of the kernel
    (numba removes the other branches before typing it)."""
    singular = SINGULAR_AUG if aug else SINGULAR_J

    @nb.njit(cache=True, nogil=True)
    def track_range(
        chain, task, x, q0, N, P, Ppinv, xi, tol, max_newton, jump_bound, singular_tol, path, out, b0, b1
    ):  # pragma: no cover - compiled
        """Entries ``b0 <= b < b1`` of ``q0`` tracked along ``x`` into ``path[b]``, their records into ``out[b]``."""
        ev, lin = _work(x.shape[1], task[4].shape[0], q0.shape[1], P.shape[1])
        xk, J, M3 = ev[0], ev[1], ev[6]
        e, q = lin[0], lin[8]
        for b in range(b0, b1):
            o = out[b]
            _begin(q, q0[b], o)
            for k in range(x.shape[0]):
                if aug and k >= 2:
                    _start(k, q, q0[b], path[b], P[b], Ppinv[b], lin[7])
                code = OK
                nrm = 0.0
                have_jn = False
                for it in range(max_newton + 1 if k > 0 else 1):
                    evaluate(planar, mode, chain, task, q, ev)
                    if k == 0:
                        break
                    nrm = residual(mode, task, x[k], xk, e, M3)
                    if nrm < tol:
                        if aug and nrm > 0.0:
                            # polish with the Jacobian already at hand (no new evaluation): the residual drops to
                            # rounding, so the loop closes to machine precision
                            have_jn = _aug_step(J, N[b], e, q, 1.0, lin)
                        break
                    if it == max_newton:
                        code = NO_CONVERGENCE
                        break
                    o[_ITERS] += 1.0
                    stepped = _aug_step(J, N[b], e, q, xi, lin) if aug else _pinv_step(J, e, q, xi, lin)
                    if not stepped:
                        code = singular
                        break
                if not _accept(k, code, nrm, q, path[b], jump_bound, o):
                    break
                if small:
                    going = _measure_small(J, N[b], aug, have_jn, singular_tol, singular, lin, o, path[b], k)
                else:
                    going = _measure_large(J, N[b], aug, have_jn, singular_tol, singular, lin, o, path[b], k)
                if not going:
                    break

    return track_range


_KERNELS: dict[tuple[bool, int, bool, bool], Any] = {}


def tracker_kernel(planar: bool, mode: int, aug: bool, m: int) -> Any:
    """The (cached) tracker kernel of a planar or spatial chain, a rotation mode, a step and a task of ``m`` rows
    (:func:`_make_tracker`), built on first use: a process compiles only the kinds it runs."""
    key = (bool(planar), int(mode), bool(aug), m <= 3)
    kernel = _KERNELS.get(key)
    if kernel is None:
        kernel = _KERNELS[key] = _make_tracker(*key)
        kernel.repik_variant = (
            f"{'planar' if key[0] else 'chain'}-mode{key[1]}-{'aug' if key[2] else 'pinv'}-{'small' if key[3] else 'm'}"
        )
    return kernel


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
    """Track the samples ``x`` (S, d) from each entry of ``q0`` (B, n) of ``robot`` (a PlanarArm or a UrdfArm);
    ``P`` (B, r, n) the linear augmenting rows, ``N`` (B, n, m) a basis of null(P), ``Ppinv`` (B, n, r) their
    pseudo-inverse (all ``None``: the pseudo-inverse step).

    Returns path (B, S, n) (NaN after a failure), status (B,), failed sample (B,), detail (B,), largest task error
    (B,), smallest singular measure (B,), smallest manipulability (B,), Newton iterations (B,), loop length (B,).
    """
    chain, task = model(robot)
    B, n = q0.shape
    S = x.shape[0]
    aug = P is not None
    if not aug:
        N = np.zeros((B, n, robot.m))
        P = np.zeros((B, 1, n))
        Ppinv = np.zeros((B, n, 1))
    kernel = tracker_kernel(chain.planar, task[1], aug, robot.m)
    path = np.full((B, S, n), np.nan)
    out = np.empty((B, 9))
    args = (chain.arrays, task, *contiguous(x, q0, N, P, Ppinv), float(xi), float(tol), int(max_newton),
            float(jump_bound), float(singular_tol), path, out)  # fmt: skip
    # small chunks: an entry that fails early frees its thread for the next ones
    run_chunks(kernel, args, B, chunk=max(1, min(64, B // (8 * nb.get_num_threads()))))
    as_int = out[:, [_STATUS, _FAILED, _ITERS]].astype(np.int64)
    return (path, as_int[:, 0], as_int[:, 1], out[:, _DETAIL].copy(), out[:, _MAX_ERR].copy(),
            out[:, _MIN_SV].copy(), out[:, _MIN_MANIP].copy(), as_int[:, 2], out[:, _LENGTH].copy())  # fmt: skip


def warm_up() -> None:
    """Compile the planar kernels (cached on disk by numba after the first run)."""
    from repik.robots.planar import PlanarArm

    x = np.array([[2.4, 0.5], [2.39, 0.55], [2.38, 0.6]])
    track(PlanarArm((1.0, 1.0, 1.0)), x, np.zeros((1, 3)), None, None, None, xi=1.0, tol=1e-10, max_newton=2,
          jump_bound=0.5, singular_tol=1e-6)  # fmt: skip
