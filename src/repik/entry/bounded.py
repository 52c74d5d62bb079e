"""Entries on the self-motion manifold of ``x(0)`` inside the joint limits from the start.

Configurations drawn uniformly within the limits are projected onto ``k(q) = x(0)`` by a bounded Gauss-Newton
step: a joint at a limit whose step would push it outside is held there (its column taken out of ``J``) and
the step is recomputed with the others, and every iterate is clamped into the box. With redundancy to spare
(``r`` joints more than the task needs) the projection reaches ``x(0)`` without leaving the limits for most
draws, where the plain Newton projection lands outside them for most (on the Panda, five draws in six).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from repik.robots.base import Kinematics
from repik.task import project_to_task

FloatArray = NDArray[np.float64]

#: largest joint step of one iteration (radians): a far draw approaches x(0) in steps instead of jumping
MAX_STEP = 0.5


def sampling_box(lo: FloatArray, hi: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Where draws are made: the limits, ``[-pi, pi)`` on a joint without one."""
    return np.where(np.isfinite(lo), lo, -np.pi), np.where(np.isfinite(hi), hi, np.pi)


def _bounded_step(J: FloatArray, e: FloatArray, q: FloatArray, lo: FloatArray, hi: FloatArray) -> FloatArray:
    """The least-norm step ``J dq = e`` ``(B, n)`` with the joints held that sit at a limit and would leave it."""
    free = np.ones(q.shape, dtype=bool)
    damping = 1e-9 * np.eye(J.shape[-2])
    at_lo, at_hi = q <= lo, q >= hi
    dq = np.zeros(q.shape)
    for _ in range(q.shape[-1]):
        Jf = J * free[:, None, :]
        A = Jf @ np.swapaxes(Jf, -1, -2) + damping
        dq = np.einsum("bmn,bm->bn", Jf, np.linalg.solve(A, e[..., None])[..., 0])
        held = free & ((at_lo & (dq < 0.0)) | (at_hi & (dq > 0.0)))
        if not held.any():
            break
        free &= ~held
    norm = np.max(np.abs(dq), axis=-1, keepdims=True)
    return dq * np.minimum(1.0, MAX_STEP / np.maximum(norm, 1e-300))


def project_within_limits(
    robot: Kinematics,
    q: FloatArray,
    x: FloatArray,
    lo: FloatArray,
    hi: FloatArray,
    *,
    tol: float = 1e-10,
    max_iterations: int = 100,
) -> tuple[FloatArray, NDArray[np.bool_]]:
    """Bounded Gauss-Newton from ``q`` ``(B, n)`` onto ``k(q) = x`` (one target ``(d,)`` or one a row
    ``(B, d)``) with every iterate inside ``[lo, hi]``.

    Returns the configurations and a mask of those that reached ``x`` within ``tol`` (task-error norm)."""

    def step(J: FloatArray, e: FloatArray, qk: FloatArray) -> FloatArray:
        return np.clip(qk + _bounded_step(J, e, qk, lo, hi), lo, hi)

    start = np.clip(np.array(q, dtype=np.float64), lo, hi)
    return project_to_task(robot, start, x, tol=tol, max_iterations=max_iterations, step=step)


def bounded_draws(
    robot: Kinematics, x0: FloatArray, lo: FloatArray, hi: FloatArray, *, samples: int, seed: int, tol: float = 1e-10
) -> tuple[FloatArray, int]:
    """``samples`` draws uniform in the box of the limits, projected onto ``x0`` inside them: the converged
    configurations and the number of draws."""
    rng = np.random.default_rng(seed)
    box_lo, box_hi = sampling_box(lo, hi)
    q = rng.uniform(box_lo, box_hi, size=(samples, robot.n))
    qp, ok = project_within_limits(robot, q, x0, lo, hi, tol=tol)
    return qp[ok], samples
