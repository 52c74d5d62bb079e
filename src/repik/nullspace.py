"""Orthonormal augmentation of the Jacobian (sections 2.2 and 2.3).

The SVD ``J = U [D, 0] V^T`` (eq. 6) gives ``r = n - m`` orthonormal rows spanning null(J): the last ``r``
rows of ``V^T``. Stacked under ``J`` they form the orthonormally augmented Jacobian of eq. (9), whose
determinant is the manipulability index (eq. 8) and whose inverse starts with ``J^#`` (eq. 14, 15).

The rows are unique only up to ``O(r)`` (Observation 1, Theorem 1): bases of different configurations are
brought into one orientation with :func:`align_bases` (orthogonal Procrustes) before they are averaged.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "align_bases",
    "augmented_jacobian",
    "gram_schmidt_completion",
    "manipulability",
    "null_space_rows",
    "procrustes",
    "pseudo_inverse",
]

FloatArray = NDArray[np.float64]


def null_space_rows(J: ArrayLike, *, method: str = "svd") -> FloatArray:
    """Orthonormal rows spanning null(J): ``(..., m, n) -> (..., n - m, n)``.

    ``method="svd"``: the last ``r`` rows of ``V^T`` of eq. (6). ``method="qr"``: a compiled Householder QR of
    ``J^T`` (the same space in another orientation, several times faster on large stacks; used by the fit,
    where the orientation is aligned anyway).
    """
    J = np.asarray(J, dtype=np.float64)
    m = J.shape[-2]
    if method == "qr":
        import repik._linalg_kernels as _engine

        flat = np.ascontiguousarray(J.reshape(-1, m, J.shape[-1]))
        return _engine.null_rows(flat).reshape(J.shape[:-2] + (J.shape[-1] - m, J.shape[-1]))
    _, _, vh = np.linalg.svd(J, full_matrices=True)
    return vh[..., m:, :]


def augmented_jacobian(J: ArrayLike, rows: ArrayLike | None = None) -> FloatArray:
    """``J_aug = [J; rows]`` ``(..., n, n)``; with ``rows=None`` the orthonormal completion of eq. (9)."""
    J = np.asarray(J, dtype=np.float64)
    rows = null_space_rows(J) if rows is None else np.asarray(rows, dtype=np.float64)
    rows = np.broadcast_to(rows, J.shape[:-2] + rows.shape[-2:])
    return np.concatenate([J, rows], axis=-2)


def pseudo_inverse(J: ArrayLike) -> FloatArray:
    """Moore-Penrose inverse of a full-rank ``J``: ``J^T (J J^T)^-1`` ``(..., n, m)`` (eq. 4)."""
    J = np.asarray(J, dtype=np.float64)
    jt = np.swapaxes(J, -1, -2)
    return np.swapaxes(np.linalg.solve(J @ jt, J), -1, -2)


def manipulability(J: ArrayLike) -> FloatArray:
    """Manipulability index ``sqrt(det(J J^T))`` (eq. 8), ``(..., m, n) -> (...)``."""
    J = np.asarray(J, dtype=np.float64)
    det = np.linalg.det(J @ np.swapaxes(J, -1, -2))
    return np.sqrt(np.maximum(det, 0.0))


def procrustes(source: ArrayLike, target: ArrayLike) -> FloatArray:
    """Orthogonal ``R`` ``(..., r, r)`` minimising ``||R @ source - target||_F`` (orthogonal Procrustes).

    ``source`` and ``target`` are ``(..., r, n)``. For ``r = 1`` this is the sign choice.
    """
    source = np.asarray(source, dtype=np.float64)
    target = np.asarray(target, dtype=np.float64)
    if source.shape[-2] == 1:
        dot = np.sum(source * target, axis=-1, keepdims=True)
        return np.where(dot < 0, -1.0, 1.0)
    M = target @ np.swapaxes(source, -1, -2)
    if M.ndim >= 3 and M[..., 0, 0].size >= 256:
        import repik._linalg_kernels as _engine

        r = M.shape[-1]
        flat = np.ascontiguousarray(M.reshape(-1, r, r))
        return _engine.polar_factors(flat).reshape(M.shape)
    u, _, vh = np.linalg.svd(M)
    return u @ vh


def align_bases(bases: ArrayLike, reference: ArrayLike) -> FloatArray:
    """Rotate (or reflect) each basis ``(..., r, n)`` to the ``reference`` ``(..., r, n)`` (broadcast)."""
    bases = np.asarray(bases, dtype=np.float64)
    rot = procrustes(bases, reference)
    return rot @ bases


def chain_align(bases: ArrayLike, start: ArrayLike | None = None) -> FloatArray:
    """Align an ordered sequence of bases ``(..., N, r, n)`` so that each follows its predecessor
    continuously, the first aligned to ``start`` ``(..., r, n)`` when given."""
    bases = np.array(bases, dtype=np.float64)
    if start is not None:
        bases[..., 0, :, :] = align_bases(bases[..., 0, :, :], start)
    for w in range(1, bases.shape[-3]):
        bases[..., w, :, :] = align_bases(bases[..., w, :, :], bases[..., w - 1, :, :])
    return bases


def gram_schmidt_program(link_lengths: tuple[float, ...], pose: bool = False) -> tuple[list[Any], list[Any], Any]:
    """Symbolic Gram-Schmidt completion of a planar pendulum's Jacobian (section 2.2), as a straight-line
    program: ``(definitions, rows, q)`` where ``definitions`` is an ordered list of ``(symbol, expression)``
    (each dot product, norm and unit vector of the procedure gets its own symbol, so the expressions stay
    small instead of growing into millions of operations), ``rows`` the ``r x n`` augmenting rows in terms
    of those symbols, and ``q`` the joint symbols. The rows of ``J`` and then the unit vectors
    ``e_n, e_{n-1}, ...`` are orthonormalised in that order.
    """
    import sympy as sp

    n = len(link_lengths)
    q = sp.symbols(f"q1:{n + 1}", real=True)
    theta = [sum(q[: i + 1]) for i in range(n)]
    x = sum(a * sp.cos(t) for a, t in zip(link_lengths, theta, strict=True))
    y = sum(a * sp.sin(t) for a, t in zip(link_lengths, theta, strict=True))
    task = [x, y] + ([theta[-1]] if pose else [])
    J = [[sp.diff(k, qi) for qi in q] for k in task]
    m = len(J)
    defs: list[tuple[Any, Any]] = []

    def name(expr: Any, label: str) -> Any:
        sym = sp.Symbol(f"{label}_{len(defs)}", real=True)
        defs.append((sym, expr))
        return sym

    basis: list[list[Any]] = []

    def orthonormalise(v: list[Any]) -> list[Any]:
        for b in basis:
            c = name(sum(bi * vi for bi, vi in zip(b, v, strict=True)), "dot")
            v = [vi - c * bi for vi, bi in zip(v, b, strict=True)]
        v = [name(vi, "w") for vi in v]
        norm = name(sp.sqrt(sum(vi**2 for vi in v)), "norm")
        return [name(vi / norm, "u") for vi in v]

    for i in range(m):
        basis.append(orthonormalise([name(Jij, "J") for Jij in J[i]]))
    rows = []
    for j in range(n - m):
        e = [sp.Integer(0)] * n
        e[n - 1 - j] = sp.Integer(1)
        row = orthonormalise(e)
        basis.append(row)
        rows.append(row)
    return defs, rows, q


@lru_cache(maxsize=32)
def _gram_schmidt_lambdified(link_lengths: tuple[float, ...], pose: bool) -> Callable[..., object]:
    import sympy as sp

    defs, rows, q = gram_schmidt_program(link_lengths, pose)
    # the program's own definitions play the role of common subexpressions
    return sp.lambdify([q], rows, modules="numpy", cse=lambda exprs: (defs, exprs))


def gram_schmidt_completion(arm: object) -> Callable[[ArrayLike], FloatArray]:
    """Symbolic Gram-Schmidt completion of the Jacobian of a :class:`~repik.PlanarArm` (section 2.2).

    The rows of ``J`` and then the unit vectors ``e_n, e_{n-1}, ...`` are orthonormalised in symbolic form
    with sympy and lambdified. Returns ``f(q) -> (..., r, n)``: orthonormal rows spanning null(J(q)), equal
    to the SVD completion up to a rotation in ``O(r)`` (Observation 2).
    """
    from repik.robots.planar import PlanarArm

    if not isinstance(arm, PlanarArm):
        raise TypeError("gram_schmidt_completion needs a PlanarArm")
    fn = _gram_schmidt_lambdified(arm.link_lengths, arm.m == 3)
    n = arm.n

    def completion(q: ArrayLike) -> FloatArray:
        q = np.asarray(q, dtype=np.float64)
        cols = np.moveaxis(q, -1, 0)
        rows = fn(cols)
        out = np.empty(q.shape[:-1] + (n - arm.m, n))
        for i, row in enumerate(rows):  # loop over the r x n symbolic entries, not the batch
            for j, val in enumerate(row):
                out[..., i, j] = val
        return out

    return completion
