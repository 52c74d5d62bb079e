"""Approximating families for the augmenting functions ``k_add(p, q)`` (section 3).

Every family is linear in its parameters: ``k_{m+i}(p_i, q) = p_i . phi(q)`` with features ``phi(q)``
``(..., P)`` and feature Jacobian ``dphi/dq`` ``(..., P, n)``, so the criterion of eq. (23), (24) is a linear
least-squares problem in ``p_i``. Linear (eq. 25, closed form eq. 27) and diagonal quadratic (eq. 28 without
cross terms, closed form eq. 31) have their closed forms; full quadratic (eq. 28-30) and harmonic use least
squares. All functions take a leading batch shape.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from repik.errors import InvalidArgumentError

__all__ = [
    "FAMILIES",
    "DiagonalQuadraticFamily",
    "Family",
    "HarmonicFamily",
    "LinearFamily",
    "QuadraticFamily",
    "get_family",
]

FloatArray = NDArray[np.float64]


class Family:
    """Base class: a parametric family of augmenting functions, linear in its parameters."""

    name: ClassVar[str] = ""

    def n_features(self, n: int) -> int:
        raise NotImplementedError

    def feature_names(self, n: int) -> list[str]:
        raise NotImplementedError

    def features(self, q: FloatArray) -> FloatArray:
        """``phi(q)``: ``(..., n) -> (..., P)``."""
        raise NotImplementedError

    def feature_jacobian(self, q: FloatArray) -> FloatArray:
        """``dphi/dq``: ``(..., n) -> (..., P, n)``."""
        raise NotImplementedError

    # -- evaluation ------------------------------------------------------------------------------------
    def value(self, coefficients: FloatArray, q: FloatArray) -> FloatArray:
        """``k_add(q)`` ``(..., r)`` for coefficients ``(..., r, P)``."""
        return np.einsum("...rp,...p->...r", coefficients, self.features(q))

    def gradient(self, coefficients: FloatArray, q: FloatArray) -> FloatArray:
        """``dk_add/dq`` ``(..., r, n)``, the augmenting rows of ``J_aug``."""
        return coefficients @ self.feature_jacobian(q)

    # -- fitting ---------------------------------------------------------------------------------------
    #: weight of the non-linear columns in the minimum-norm solution of an under-determined fit
    NONLINEAR_SCALE: ClassVar[float] = 1e-4
    #: relative cut-off of singular values in the least-squares fit
    RCOND: ClassVar[float] = 1e-10

    def fit(self, region: FloatArray, targets: FloatArray) -> FloatArray:
        """Minimise eq. (24): ``sum_w ||dk_i/dq(q_w) - targets_{w,i}||^2`` for each row ``i``.

        ``region`` ``(..., N, n)``, ``targets`` ``(..., N, r, n)`` (aligned null-space rows) ->
        coefficients ``(..., r, P)``, by least squares. Where the region does not determine every
        coefficient (a single configuration, as in Step 1), the solution is the one with the smallest
        non-linear part: on one configuration every family reduces to eq. (26), ``p_i = J_aug,m+i(q^w)``.
        (The first ``n`` features of every family here are the joint angles themselves.)
        """
        G = self.feature_jacobian(region)  # (..., N, P, n)
        N, P, n = G.shape[-3:]
        # design: rows (w, j), columns p: A[(w,j), p] = G[w, p, j]
        A = np.swapaxes(G, -1, -2).reshape(G.shape[:-3] + (N * n, P))
        scale = np.where(np.arange(P) < n, 1.0, self.NONLINEAR_SCALE)
        b = np.swapaxes(targets, -2, -3)  # (..., r, N, n)
        b = b.reshape(b.shape[:-2] + (N * n,))  # (..., r, N n)
        # truncated SVD: the region of a loop is a curve, along which the non-linear features of a rich
        # family are (nearly) dependent; directions below RCOND would only add huge cancelling coefficients
        pinv = np.linalg.pinv(A * scale, rcond=self.RCOND) * scale[:, None]  # (..., P, N n)
        return np.einsum("...pk,...rk->...rp", pinv, b)


class LinearFamily(Family):
    """``k_{m+i} = sum_s p_{i,s} q_s`` (eq. 25); the fit is the mean of the aligned rows (eq. 27)."""

    name = "linear"

    def n_features(self, n: int) -> int:
        return n

    def feature_names(self, n: int) -> list[str]:
        return [f"q{j + 1}" for j in range(n)]

    def features(self, q: FloatArray) -> FloatArray:
        return np.asarray(q, dtype=np.float64)

    def feature_jacobian(self, q: FloatArray) -> FloatArray:
        q = np.asarray(q)
        return np.broadcast_to(np.eye(q.shape[-1]), q.shape + (q.shape[-1],))

    def gradient(self, coefficients: FloatArray, q: FloatArray) -> FloatArray:
        q = np.asarray(q)
        return np.broadcast_to(coefficients, q.shape[:-1] + coefficients.shape[-2:])

    def fit(self, region: FloatArray, targets: FloatArray) -> FloatArray:
        """Closed form eq. (27): ``p_i = mean_w J_aug,m+i(q_w)``."""
        return np.mean(targets, axis=-3)


class DiagonalQuadraticFamily(Family):
    """``k_{m+i} = sum_j p_{i,j} q_j + 1/2 sum_j p_{i,jj} q_j^2`` (eq. 28, cross terms neglected).

    Coefficients are ordered ``(p_1..p_n, p_11..p_nn)``; the fit solves the 2 x 2 systems of eq. (31) for each
    joint (minimum-norm where a joint does not vary over the region).
    """

    name = "diagonal-quadratic"

    def n_features(self, n: int) -> int:
        return 2 * n

    def feature_names(self, n: int) -> list[str]:
        return [f"q{j + 1}" for j in range(n)] + [f"q{j + 1}^2/2" for j in range(n)]

    def features(self, q: FloatArray) -> FloatArray:
        q = np.asarray(q, dtype=np.float64)
        return np.concatenate([q, 0.5 * q**2], axis=-1)

    def feature_jacobian(self, q: FloatArray) -> FloatArray:
        q = np.asarray(q, dtype=np.float64)
        n = q.shape[-1]
        eye = np.eye(n)
        return np.concatenate([np.broadcast_to(eye, q.shape + (n,)), q[..., :, None] * eye], axis=-2)

    def gradient(self, coefficients: FloatArray, q: FloatArray) -> FloatArray:
        n = np.shape(q)[-1]
        lin, quad = coefficients[..., :n], coefficients[..., n:]
        return lin + quad * np.asarray(q)[..., None, :]  # eq. (29) with p_st = 0 for s != t

    def fit(self, region: FloatArray, targets: FloatArray) -> FloatArray:
        """Closed form eq. (31), vectorised over joints, rows and batch."""
        region = np.asarray(region, dtype=np.float64)
        N = region.shape[-2]
        s1 = region.sum(axis=-2)[..., None, :]  # (..., 1, n)
        s2 = (region**2).sum(axis=-2)[..., None, :]
        t0 = targets.sum(axis=-3)  # (..., r, n)
        t1 = np.einsum("...wrj,...wj->...rj", targets, region)
        det = N * s2 - s1**2
        scale = np.maximum(N * s2, 1.0)
        regular = det > 1e-12 * scale
        safe = np.where(regular, det, 1.0)
        lin = np.where(regular, (s2 * t0 - s1 * t1) / safe, 0.0)
        quad = np.where(regular, (N * t1 - s1 * t0) / safe, 0.0)
        # a joint constant over the region (one configuration, Step 1): the 2 x 2 system has rank one; take
        # the solution without curvature, eq. (26)
        lin = np.where(regular, lin, t0 / N)
        return np.concatenate([lin, quad], axis=-1)


class QuadraticFamily(Family):
    """Full quadratic eq. (28): ``sum_s p_s q_s + 1/2 sum_{s,t} p_st q_s q_t`` with ``p_st = p_ts``, fitted by
    least squares (eq. 30). Coefficients ``(p_1..p_n, p_11, p_12, ..., p_1n, p_22, ..., p_nn)``."""

    name = "quadratic"

    @staticmethod
    def _pairs(n: int) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
        return np.triu_indices(n)

    def n_features(self, n: int) -> int:
        return n + n * (n + 1) // 2

    def feature_names(self, n: int) -> list[str]:
        s, t = self._pairs(n)
        quad = [f"q{a + 1}^2/2" if a == b else f"q{a + 1}*q{b + 1}" for a, b in zip(s, t, strict=True)]
        return [f"q{j + 1}" for j in range(n)] + quad

    def features(self, q: FloatArray) -> FloatArray:
        q = np.asarray(q, dtype=np.float64)
        s, t = self._pairs(q.shape[-1])
        w = np.where(s == t, 0.5, 1.0)
        return np.concatenate([q, w * q[..., s] * q[..., t]], axis=-1)

    def feature_jacobian(self, q: FloatArray) -> FloatArray:
        q = np.asarray(q, dtype=np.float64)
        n = q.shape[-1]
        s, t = self._pairs(n)
        eye = np.eye(n)
        # d(q_s q_t)/dq = q_t e_s + q_s e_t ; d(q_s^2 / 2)/dq = q_s e_s (the same formula times 1/2)
        w = np.where(s == t, 0.5, 1.0)
        quad = w[:, None] * (q[..., t, None] * eye[s] + q[..., s, None] * eye[t])
        return np.concatenate([np.broadcast_to(eye, q.shape + (n,)), quad], axis=-2)


class HarmonicFamily(Family):
    """Harmonic basis: ``sum_j p_j q_j + a_j sin q_j + b_j cos q_j`` (section 4 suggests harmonic bases;
    the linear terms are kept so that the family contains the linear one). Least squares fit."""

    name = "harmonic"

    def n_features(self, n: int) -> int:
        return 3 * n

    def feature_names(self, n: int) -> list[str]:
        r = range(1, n + 1)
        return [f"q{j}" for j in r] + [f"sin(q{j})" for j in r] + [f"cos(q{j})" for j in r]

    def features(self, q: FloatArray) -> FloatArray:
        q = np.asarray(q, dtype=np.float64)
        return np.concatenate([q, np.sin(q), np.cos(q)], axis=-1)

    def feature_jacobian(self, q: FloatArray) -> FloatArray:
        q = np.asarray(q, dtype=np.float64)
        eye = np.eye(q.shape[-1])
        full = np.broadcast_to(eye, q.shape + (q.shape[-1],))
        return np.concatenate([full, np.cos(q)[..., :, None] * eye, -np.sin(q)[..., :, None] * eye], axis=-2)


FAMILIES: dict[str, type[Family]] = {
    f.name: f for f in (LinearFamily, DiagonalQuadraticFamily, QuadraticFamily, HarmonicFamily)
}


def get_family(family: str | Family) -> Family:
    """A family instance from its name.

    Parameters
    ----------
    family : str or Family
        ``"linear"`` (eq. 27), ``"diagonal-quadratic"`` (eq. 31), ``"quadratic"``, ``"harmonic"``, or a
        :class:`Family`, returned as it is.

    Returns
    -------
    Family
        The family.

    Raises
    ------
    InvalidArgumentError
        Naming ``family`` for an unknown name, listing the known ones.

    Examples
    --------
    >>> import repik
    >>> repik.get_family("linear").n_features(3)
    3
    """
    if isinstance(family, Family):
        return family
    try:
        return FAMILIES[family]()
    except (KeyError, TypeError):
        raise InvalidArgumentError(
            "family", f"unknown family {family!r}; choose one of {', '.join(FAMILIES)}"
        ) from None
