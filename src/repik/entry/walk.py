"""The continuation walk of :mod:`repik.entry.curve` compiled (numba) for the chains of the tracking kernels.

A seed on ``x(0)`` is left in both directions along the tangent of the self-motion curve, one step of
``step`` of each walk in turn: the tangent at ``q`` is the previous one projected onto ``null(J(q))`` and
normalised (``t - J^T (J J^T)^-1 J t``: the unit null vector with the sign that continues the walk), the predictor
``q + step t`` is corrected onto ``x(0)`` by pseudo-inverse Newton (eq. 4, xi = 1, at most ``newton``
evaluations, until the task's residual is below ``tol``), and a walk stops where the corrector fails, the point
leaves ``[lower, upper]`` or lands ``2 step`` or more from the point before (another branch); both stop where they
meet (within ``1.5 step``, periodic joints modulo a full turn: the curve closed inside the limits). These are the
tests of the numpy walk (:func:`repik.entry.curve.walk_numpy`, the same arcs to rounding in the tests), in one
compiled call per seed instead of a few numpy calls per step; the seeds run in threads.

One kernel per (engine, task kind), as the trackers' (:func:`repik.tracking.compiled.tracker_kernel`).
"""

from __future__ import annotations

import math
from typing import Any

import numba as nb
import numpy as np
from numpy.typing import NDArray

import repik._kernel_cache  # noqa: F401  (chooses numba's cache folder before any kernel is defined)
from repik._threads import run_chunks
from repik.entry.curve import Box
from repik.nullspace import null_space_rows
from repik.tracking.compiled import _pinv_step, _work
from repik.tracking.task_kernels import contiguous, evaluate, model, residual

__all__ = ["walk_compiled", "walker_kernel"]

FloatArray = NDArray[np.float64]


@nb.njit(cache=True, inline="always")
def _tangent(J, t, lin):  # pragma: no cover - compiled
    """``t`` projected onto null(J) and normalised; False where nothing is left (J rank-deficient there)."""
    e = lin[0]
    for i in range(J.shape[0]):
        s = 0.0
        for c in range(J.shape[1]):
            s += J[i, c] * t[c]
        e[i] = s
    if not _pinv_step(J, e, t, -1.0, lin):
        return False
    s = 0.0
    for c in range(t.shape[0]):
        s += t[c] * t[c]
    s = math.sqrt(s)
    if not s > 1e-9:
        return False
    for c in range(t.shape[0]):
        t[c] /= s
    return True


@nb.njit(cache=True, inline="always")
def _moved(p, q, lower, upper, step):  # pragma: no cover - compiled
    """Whether ``p`` is inside ``[lower, upper]`` and less than ``2 step`` from ``q``."""
    moved = 0.0
    for c in range(q.shape[0]):
        moved += (p[c] - q[c]) ** 2
        if not lower[c] <= p[c] <= upper[c]:
            return False
    return math.sqrt(moved) < 2.0 * step


@nb.njit(cache=True, inline="always")
def _copy(a, b):  # pragma: no cover - compiled
    """``b[...] = a`` for arrays of one shape, written out (numba's slice assignment brings its error messages'
    string formatting into the compile: seconds)."""
    fa, fb = a.reshape(-1), b.reshape(-1)
    for i in range(fa.shape[0]):
        fb[i] = fa[i]


@nb.njit(cache=True, inline="always")
def _gap(a, b, periodic):  # pragma: no cover - compiled
    """Joint-space distance of ``a`` and ``b``, the periodic joints compared modulo a full turn."""
    s = 0.0
    for c in range(a.shape[0]):
        d = a[c] - b[c]
        if periodic[c]:
            d = (d + math.pi) % (2.0 * math.pi) - math.pi
        s += d * d
    return math.sqrt(s)


def _make_walker(planar: bool, mode: int) -> Any:
    """The walk kernel of one (engine, task kind), both constants of the kernel (as the trackers'; only constants
    in the closure, so that numba can cache it)."""

    @nb.njit(cache=True, nogil=True)
    def walk_range(
        chain, task, x0, seeds, t0, J0, lower, upper, periodic, step, tol, newton, path, count, b0, b1
    ):  # pragma: no cover - compiled
        """Seeds ``b0 <= b < b1`` (Jacobians ``J0``): the walk in direction ``+t0[b]`` into ``path[b, 0]`` and
        the one in direction ``-t0[b]`` into ``path[b, 1]``, a step of each in turn; their numbers of points into
        ``count[b]``."""
        n = seeds.shape[1]
        ev, lin = _work(x0.shape[0], J0.shape[1], n, 1)
        xk, J, e, M3 = ev[0], ev[1], lin[0], ev[6]
        q = np.empty((2, n))
        t = np.empty((2, n))
        Jf = np.empty((2, J0.shape[1], n))  # each walk's Jacobian where it stands
        p = np.empty(n)
        alive = np.empty(2, dtype=np.bool_)
        for b in range(b0, b1):
            for f in range(2):
                count[b, f] = 0
                alive[f] = True
                _copy(J0[b], Jf[f])
                for c in range(n):
                    q[f, c] = seeds[b, c]
                    t[f, c] = t0[b, c] if f == 0 else -t0[b, c]
            for k in range(path.shape[2]):
                if not (alive[0] or alive[1]):
                    break
                for f in range(2):
                    if not alive[f]:
                        continue
                    reached = _tangent(Jf[f], t[f], lin)
                    for c in range(n):
                        p[c] = q[f, c] + step * t[f, c]
                    for it in range(newton if reached else 0):
                        reached = False
                        evaluate(planar, mode, chain, task, p, ev)
                        nrm = residual(mode, task, x0, xk, e, M3)
                        if nrm < tol:
                            reached = True
                            break
                        if it + 1 == newton or not _pinv_step(J, e, p, 1.0, lin):
                            break
                    alive[f] = reached and _moved(p, q[f], lower, upper, step)
                    if alive[f]:
                        _copy(p, q[f])
                        _copy(J, Jf[f])
                        _copy(p, path[b, f, k])
                        count[b, f] = k + 1
                if k > 2 and alive[0] and alive[1] and _gap(q[0], q[1], periodic) < 1.5 * step:
                    break  # the two walks met: the curve closed inside the limits

    return walk_range


_KERNELS: dict[tuple[bool, int], Any] = {}


def walker_kernel(planar: bool, mode: int) -> Any:
    """The (cached) walk kernel of a planar or spatial chain and a rotation mode, built on first use."""
    key = (bool(planar), int(mode))
    kernel = _KERNELS.get(key)
    if kernel is None:
        kernel = _KERNELS[key] = _make_walker(*key)
        kernel.repik_variant = f"{'planar' if key[0] else 'chain'}-mode{key[1]}"
    return kernel


def walk_compiled(
    robot: Any,
    x0: FloatArray,
    seeds: FloatArray,
    box: Box,
    step: float,
    *,
    max_steps: int,
    newton: int,
    tol: float,
) -> list[FloatArray]:
    """Each seed's arc ``(k, n)`` in order (the second direction's points reversed, the seed, the first
    direction's): the walks of :mod:`repik.entry.walk` from ``seeds`` ``(K, n)``, the first along the unit null
    vector of the Jacobian at the seed (its orientation as :func:`repik.nullspace.null_space_rows` gives it)."""
    chain, task = model(robot)
    K, n = seeds.shape
    lo, hi, periodic = box
    path = np.empty((K, 2, max_steps, n))
    count = np.zeros((K, 2), dtype=np.int64)
    kernel = walker_kernel(chain.planar, task[1])
    J0 = robot.jacobian(seeds)
    t0 = null_space_rows(J0)[:, 0, :]
    args = (chain.arrays, task, *contiguous(x0, seeds, t0, J0, lo, hi), np.ascontiguousarray(periodic, np.bool_),
            float(step), float(tol), int(newton), path, count)  # fmt: skip
    run_chunks(kernel, args, K, chunk=1)
    out = []
    for i in range(K):
        ahead, back = path[i, 0, : count[i, 0]], path[i, 1, : count[i, 1]]
        out.append(np.concatenate([back[::-1], seeds[i : i + 1], ahead]))
    return out
