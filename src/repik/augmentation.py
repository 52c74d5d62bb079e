"""Fitting the augmenting functions on a region of configurations (eq. 21-24, 27, 31).

The criterion of eq. (24) compares ``dk_add/dq`` with the orthonormal null-space rows of ``J``. Those rows
are defined only up to ``O(r)`` at each configuration (Observation 1), so the fit alternates two steps until
they settle: align every configuration's basis to the current fit (orthogonal Procrustes, a sign for
``r = 1``), then refit the family to the aligned rows. Each step lowers the criterion.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from repik.families import Family, get_family
from repik.nullspace import align_bases, chain_align, null_space_rows
from repik.robots.base import Kinematics

__all__ = ["Augmentation", "criterion", "fit_augmentation"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Augmentation:
    """Fitted augmenting functions ``k_add(q) = coefficients @ phi(q)``.

    Calling it evaluates ``k_add`` at configurations ``(..., n)``; ``describe(m=...)`` writes the functions out
    (``k3(q) = 0.44 q1 - ...``).

    Attributes
    ----------
    family : Family
        The family of the features ``phi``.
    coefficients : ndarray
        Coefficients ``(..., r, P)``: ``r`` functions of ``P`` features, any leading batch shape.
    """

    family: Family
    coefficients: FloatArray

    @property
    def r(self) -> int:
        return int(self.coefficients.shape[-2])

    @property
    def batch_shape(self) -> tuple[int, ...]:
        return tuple(self.coefficients.shape[:-2])

    def __call__(self, q: ArrayLike) -> FloatArray:
        """``k_add(q)`` ``(..., r)``."""
        return self.family.value(self.coefficients, np.asarray(q, dtype=np.float64))

    def gradient(self, q: ArrayLike) -> FloatArray:
        """``dk_add/dq`` ``(..., r, n)``: the rows appended to ``J`` in ``J_aug``."""
        return self.family.gradient(self.coefficients, np.asarray(q, dtype=np.float64))

    def __getitem__(self, index: int | tuple[int, ...] | slice) -> Augmentation:
        return Augmentation(self.family, self.coefficients[index])

    def rotated(self, rotation: ArrayLike) -> Augmentation:
        """``R k_add`` for a constant ``R`` in ``O(r)`` (Theorem 1: the criterion does not change)."""
        return Augmentation(self.family, np.asarray(rotation, dtype=np.float64) @ self.coefficients)

    def describe(self, *, m: int, digits: int = 2) -> list[str]:
        """Readable formulas as in eq. (42), e.g. ``k3(q) = 0.49 q1 - 0.76 q2 + ...``."""
        if self.coefficients.ndim != 2:
            raise ValueError("describe() needs a single augmentation; index the batch first")
        names = self.family.feature_names(_n_from(self))
        lines = []
        for i, row in enumerate(self.coefficients):
            terms = []
            for c, name in zip(row, names, strict=True):
                if round(abs(c), digits) == 0:
                    continue
                sign = "-" if c < 0 else "+"
                terms.append(f"{sign} {abs(c):.{digits}f} {name}")
            body = " ".join(terms).lstrip("+ ") if terms else "0"
            if body.startswith("- "):
                body = "-" + body[2:]
            lines.append(f"k{m + i + 1}(q) = {body}")
        return lines


def _n_from(aug: Augmentation) -> int:
    P = aug.coefficients.shape[-1]
    for n in range(1, 64):
        if aug.family.n_features(n) == P:
            return n
    raise ValueError("cannot infer n from the coefficients")


def criterion(robot: Kinematics, region: ArrayLike, augmentation: Augmentation) -> FloatArray:
    """Eq. (24) as a mean over the region, each configuration's null-space basis optimally aligned.

    ``region`` ``(..., N, n)`` -> ``(...)``: ``1/N sum_w sum_i ||dk_{m+i}/dq(q_w) - J_aug,m+i(q_w)||^2``.
    """
    region = np.asarray(region, dtype=np.float64)
    bases = null_space_rows(robot.jacobian(region))
    grad = augmentation.family.gradient(augmentation.coefficients[..., None, :, :], region)
    targets = align_bases(bases, grad)
    return np.mean(np.sum((grad - targets) ** 2, axis=(-1, -2)), axis=-1)


def fit_augmentation(
    robot: Kinematics,
    region: ArrayLike,
    family: str | Family = "linear",
    *,
    reference: Augmentation | None = None,
    max_alignments: int | None = None,
    tol: float = 1e-13,
) -> tuple[Augmentation, FloatArray]:
    """Fit ``family`` on ``region`` ``(..., N, n)`` by minimising eq. (24) (Step 4 of section 4).

    The null-space rows are first oriented: each configuration's basis aligned to ``reference``'s gradient
    there when given, otherwise each following its predecessor along the region. Then alignment and fit
    alternate until the criterion stops decreasing by more than ``tol`` or ``max_alignments`` passes
    (``None``: at most 100; ``0``: fit once to the first orientation).

    Parameters
    ----------
    robot : Kinematics
        The arm whose null-space rows are fitted.
    region : array_like
        The fitting region ``(..., N, n)`` radians, any leading batch shape.
    family : str or Family
        The augmenting functions (see :func:`~repik.get_family`).
    reference : Augmentation, optional
        A previous fit whose gradients orient the null-space rows.
    max_alignments : int, optional
        Alternations of alignment and fit at most (``None``: 100; ``0``: fit once).
    tol : float
        Stop when the criterion decreases by less than this.

    Returns
    -------
    augmentation : Augmentation
        The fitted functions, coefficients ``(..., r, P)``.
    criterion : ndarray
        The value of eq. (24) on the region ``(...)``.

    Examples
    --------
    >>> import numpy as np, repik
    >>> arm = repik.PlanarArm([1, 1, 1])
    >>> aug, criterion = repik.fit_augmentation(arm, np.deg2rad([[51.2, -34.1, -52.2]]))
    >>> aug.coefficients.shape, float(criterion) < 1e-12
    ((1, 3), True)
    """
    fam = get_family(family)
    region = np.asarray(region, dtype=np.float64)
    bases = null_space_rows(robot.jacobian(region), method="qr")  # (..., N, r, n)
    if reference is not None:
        coeffs = np.asarray(reference.coefficients, dtype=np.float64)
        targets = align_bases(bases, reference.family.gradient(coeffs[..., None, :, :], region))
    else:
        targets = chain_align(bases)
    value_prev = np.full(region.shape[:-2], np.inf)
    for _ in range(100 if max_alignments is None else max_alignments):
        coeffs = fam.fit(region, targets)
        grad = fam.gradient(coeffs[..., None, :, :], region)
        new_targets = align_bases(bases, grad)
        value = np.mean(np.sum((grad - new_targets) ** 2, axis=(-1, -2)), axis=-1)
        settled = np.all(value_prev - value <= tol * np.maximum(1.0, value))
        targets = new_targets
        value_prev = value
        if settled:
            break
    coeffs = fam.fit(region, targets)
    grad = fam.gradient(coeffs[..., None, :, :], region)
    value = np.mean(np.sum((grad - targets) ** 2, axis=(-1, -2)), axis=-1)
    return Augmentation(fam, coeffs), value
