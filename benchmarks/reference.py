"""A straightforward reference implementation of the algorithm of section 4, kept for the benchmark.

One configuration at a time, plain numpy, ``numpy.linalg.inv`` of ``J_aug`` at every Newton step as eq. (5)
reads, the linear family fitted by eq. (27) after aligning each null-space basis to the previous fit. It
uses nothing of repik's engine (only ``PlanarArm.fk``/``jacobian``), so that the benchmark compares the
engine against an independent, obviously-correct version.
"""

from __future__ import annotations

import numpy as np


def _null_rows(J: np.ndarray) -> np.ndarray:
    m = J.shape[0]
    return np.linalg.svd(J)[2][m:]


def _align(basis: np.ndarray, reference: np.ndarray) -> np.ndarray:
    u, _, vh = np.linalg.svd(reference @ basis.T)
    return (u @ vh) @ basis


def reference_track(arm, x: np.ndarray, q_init: np.ndarray, P: np.ndarray, tol: float = 1e-10):
    """Eq. (5) with ``J_aug = [J; P]``, inverted at every Newton step; returns the path or None."""
    m = arm.m
    q = q_init.copy()
    path = [q.copy()]
    for k in range(1, len(x)):
        for _ in range(101):
            e = x[k] - arm.fk(q)
            if np.linalg.norm(e) < tol:
                break
            J_aug = np.vstack([arm.jacobian(q), P])
            q = q + np.linalg.inv(J_aug)[:, :m] @ e
        else:
            return None
        if np.linalg.norm(q - path[-1]) > 0.5:
            return None
        path.append(q.copy())
    return np.array(path)


def reference_solve(
    arm,
    x: np.ndarray,
    q_init: np.ndarray,
    *,
    region_size: int = 100,
    delta: float = np.deg2rad(1e-3),
    max_iterations: int = 30,
) -> float:
    """Length (radians) of the loop returned by Steps 1-7, or NaN if the first tracking fails."""
    region = [q_init]
    P_prev = None
    L_prev = np.inf
    best = np.inf
    for _ in range(max_iterations):
        rows = []
        for q in region:
            Nq = _null_rows(arm.jacobian(q))
            rows.append(Nq if P_prev is None else _align(Nq, P_prev))
        P = np.mean(rows, axis=0)
        path = reference_track(arm, x, q_init, P)
        if path is None:
            break
        L = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))
        best = min(best, L)
        if L_prev - L <= delta:
            break
        L_prev = L
        S = len(path)
        pos = np.arange(region_size) * (S - 1) / region_size
        lo = np.floor(pos).astype(int)
        hi = np.minimum(lo + 1, S - 1)
        w = (pos - lo)[:, None]
        region = list(path[lo] * (1 - w) + path[hi] * w)
        P_prev = P
    return best if np.isfinite(best) else float("nan")
