"""Approximating families k_add(p, q) (paper eq. 23-31).

Gradients against finite differences and against the paper's formulas, closed forms (eq. 27, 31) against the
generic least squares of the base class, eq. (26) on one configuration, exact recovery of representable
fields, batch shapes.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from repik import InvalidArgumentError
from repik.families import (
    FAMILIES,
    DiagonalQuadraticFamily,
    Family,
    HarmonicFamily,
    LinearFamily,
    QuadraticFamily,
    get_family,
)

ALL = [LinearFamily(), DiagonalQuadraticFamily(), QuadraticFamily(), HarmonicFamily()]
IDS = [f.name for f in ALL]


@st.composite
def family_case(draw: st.DrawFn, family: Family | None = None) -> tuple[Family, np.ndarray, np.ndarray]:
    """A family, coefficients ``(r, P)`` and a configuration ``(n,)``."""
    fam = draw(st.sampled_from(ALL)) if family is None else family
    n = draw(st.integers(2, 6))
    r = draw(st.integers(1, 3))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    return fam, rng.normal(size=(r, fam.n_features(n))), rng.uniform(-math.pi, math.pi, n)


def test_registry_and_names() -> None:
    assert set(FAMILIES) == {"linear", "diagonal-quadratic", "quadratic", "harmonic"}
    for name, cls in FAMILIES.items():
        fam = get_family(name)
        assert isinstance(fam, cls) and fam.name == name
        assert get_family(fam) is fam
        for n in (2, 3, 5):
            assert len(fam.feature_names(n)) == fam.n_features(n)
    assert [LinearFamily().n_features(4), DiagonalQuadraticFamily().n_features(4)] == [4, 8]
    assert [QuadraticFamily().n_features(4), HarmonicFamily().n_features(4)] == [14, 12]
    with pytest.raises(InvalidArgumentError) as info:
        get_family("cubic")
    assert info.value.argument == "family"
    assert "linear" in str(info.value)


@settings(max_examples=80)
@given(family_case())
def test_gradient_is_the_derivative_of_the_value(case: tuple[Family, np.ndarray, np.ndarray]) -> None:
    fam, coeffs, q = case
    n = q.size
    G = fam.gradient(coeffs, q)
    assert G.shape == (coeffs.shape[0], n)
    assert fam.value(coeffs, q).shape == (coeffs.shape[0],)
    h = 1e-6
    fd = np.stack([(fam.value(coeffs, q + h * e) - fam.value(coeffs, q - h * e)) / (2 * h) for e in np.eye(n)], -1)
    np.testing.assert_allclose(G, fd, atol=1e-7 * max(1.0, np.abs(coeffs).max() * (1 + np.abs(q).max())))
    # the generic gradient (coefficients @ dphi/dq) equals the family's own
    np.testing.assert_allclose(Family.gradient(fam, coeffs, q), G, atol=1e-12)


@settings(max_examples=40)
@given(family_case())
def test_feature_jacobian_is_the_derivative_of_the_features(case: tuple[Family, np.ndarray, np.ndarray]) -> None:
    fam, _, q = case
    n = q.size
    D = fam.feature_jacobian(q)
    assert D.shape == (fam.n_features(n), n)
    h = 1e-6
    fd = np.stack([(fam.features(q + h * e) - fam.features(q - h * e)) / (2 * h) for e in np.eye(n)], -1)
    np.testing.assert_allclose(D, fd, atol=1e-7 * (1 + np.abs(q).max()))


@settings(max_examples=30)
@given(family_case(QuadraticFamily()))
def test_quadratic_is_eq28_and_eq29(case: tuple[Family, np.ndarray, np.ndarray]) -> None:
    """k = sum_s p_s q_s + 1/2 sum_st p_st q_s q_t with p_st = p_ts; dk/dq_j = p_j + sum_s p_sj q_s."""
    fam, coeffs, q = case
    n = q.size
    iu = np.triu_indices(n)
    for row, value, grad in zip(coeffs, fam.value(coeffs, q), fam.gradient(coeffs, q), strict=True):
        p = row[:n]
        H = np.zeros((n, n))
        H[iu] = row[n:]
        H = H + np.triu(H, 1).T  # symmetric p_st
        assert value == pytest.approx(p @ q + 0.5 * q @ H @ q, rel=1e-12, abs=1e-12)
        np.testing.assert_allclose(grad, p + H @ q, atol=1e-12)


@settings(max_examples=30)
@given(family_case(DiagonalQuadraticFamily()))
def test_diagonal_quadratic_is_eq28_without_cross_terms(case: tuple[Family, np.ndarray, np.ndarray]) -> None:
    fam, coeffs, q = case
    n = q.size
    lin, quad = coeffs[:, :n], coeffs[:, n:]
    np.testing.assert_allclose(fam.value(coeffs, q), lin @ q + 0.5 * quad @ q**2, atol=1e-12)
    np.testing.assert_allclose(fam.gradient(coeffs, q), lin + quad * q, atol=1e-12)


@settings(max_examples=30)
@given(family_case(HarmonicFamily()))
def test_harmonic_value_and_gradient(case: tuple[Family, np.ndarray, np.ndarray]) -> None:
    fam, coeffs, q = case
    n = q.size
    p, a, b = coeffs[:, :n], coeffs[:, n : 2 * n], coeffs[:, 2 * n :]
    np.testing.assert_allclose(fam.value(coeffs, q), p @ q + a @ np.sin(q) + b @ np.cos(q), atol=1e-12)
    np.testing.assert_allclose(fam.gradient(coeffs, q), p + a * np.cos(q) - b * np.sin(q), atol=1e-12)


@settings(max_examples=30)
@given(family_case(LinearFamily()))
def test_linear_is_eq25(case: tuple[Family, np.ndarray, np.ndarray]) -> None:
    fam, coeffs, q = case
    np.testing.assert_allclose(fam.value(coeffs, q), coeffs @ q, atol=1e-12)
    np.testing.assert_array_equal(fam.gradient(coeffs, q), coeffs)


# -- fitting -----------------------------------------------------------------------------------------------
@st.composite
def fit_data(draw: st.DrawFn, min_points: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """A region ``(N, n)`` and targets ``(N, r, n)`` (any rows, not only unit ones: the fit is least squares)."""
    n = draw(st.integers(2, 6))
    r = draw(st.integers(1, 3))
    N = draw(st.integers(min_points, 40))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    spread = draw(st.floats(0.05, 3.0))
    center = rng.uniform(-2, 2, n)
    return center + spread * rng.uniform(-1, 1, (N, n)), rng.normal(size=(N, r, n))


@settings(max_examples=40)
@given(fit_data())
def test_linear_closed_form_eq27_is_the_least_squares_fit(data: tuple[np.ndarray, np.ndarray]) -> None:
    region, targets = data
    fam = LinearFamily()
    closed = fam.fit(region, targets)
    np.testing.assert_allclose(closed, targets.mean(axis=0), atol=1e-14)  # eq. (27)
    np.testing.assert_allclose(closed, Family.fit(fam, region, targets), atol=1e-10)


@settings(max_examples=40)
@given(fit_data(min_points=2))
def test_diagonal_quadratic_closed_form_eq31_is_the_least_squares_fit(data: tuple[np.ndarray, np.ndarray]) -> None:
    region, targets = data
    fam = DiagonalQuadraticFamily()
    closed = fam.fit(region, targets)
    generic = Family.fit(fam, region, targets)
    np.testing.assert_allclose(closed, generic, atol=1e-8 * (1 + np.abs(generic).max()))
    # and it solves the 2 x 2 normal equations of eq. (31), joint by joint
    N, n = region.shape
    for i in range(targets.shape[1]):
        for j in range(n):
            A = np.array([[N, region[:, j].sum()], [region[:, j].sum(), (region[:, j] ** 2).sum()]])
            rhs = np.array([targets[:, i, j].sum(), (targets[:, i, j] * region[:, j]).sum()])
            np.testing.assert_allclose(A @ closed[i, [j, n + j]], rhs, atol=1e-9 * (1 + np.abs(rhs).max()) * N)


@pytest.mark.parametrize("fam", ALL, ids=IDS)
@settings(max_examples=20)
@given(data=st.data())
def test_fit_on_one_configuration_is_eq26(fam: Family, data: st.DataObject) -> None:
    """A region of one configuration: the fitted rows at that configuration are the targets exactly."""
    n = data.draw(st.integers(2, 6))
    r = data.draw(st.integers(1, 3))
    rng = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1)))
    q = rng.uniform(-math.pi, math.pi, (1, n))
    targets = rng.normal(size=(1, r, n))
    coeffs = fam.fit(q, targets)
    assert coeffs.shape == (r, fam.n_features(n))
    np.testing.assert_allclose(fam.gradient(coeffs, q[0]), targets[0], atol=1e-10)
    if isinstance(fam, (LinearFamily, DiagonalQuadraticFamily)):  # closed forms: p_i = J_aug,m+i(q^w), no curvature
        np.testing.assert_allclose(coeffs[:, :n], targets[0], atol=1e-14)
        np.testing.assert_array_equal(coeffs[:, n:], 0.0)


@pytest.mark.parametrize("fam", ALL, ids=IDS)
@settings(max_examples=15)
@given(data=st.data())
def test_fit_recovers_a_representable_field(fam: Family, data: st.DataObject) -> None:
    """Targets that are the gradient of a member of the family: the fit finds that member (criterion ~ 0)."""
    n = data.draw(st.integers(2, 5))
    r = data.draw(st.integers(1, 3))
    rng = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1)))
    truth = rng.normal(size=(r, fam.n_features(n)))
    region = rng.uniform(-2.0, 2.0, (60, n))
    targets = fam.gradient(truth[None], region)
    coeffs = fam.fit(region, targets)
    residual = np.mean(np.sum((fam.gradient(coeffs[None], region) - targets) ** 2, axis=(-1, -2)))
    assert residual < 1e-16
    np.testing.assert_allclose(coeffs, truth, atol=1e-7)


@pytest.mark.parametrize("fam", ALL, ids=IDS)
def test_fit_takes_a_batch(fam: Family, rng: np.random.Generator) -> None:
    n, r, N = 4, 2, 30
    region = rng.uniform(-2, 2, (2, 3, N, n))
    targets = rng.normal(size=(2, 3, N, r, n))
    coeffs = fam.fit(region, targets)
    assert coeffs.shape == (2, 3, r, fam.n_features(n))
    for idx in np.ndindex(2, 3):
        np.testing.assert_allclose(coeffs[idx], fam.fit(region[idx], targets[idx]), atol=1e-10)
    q = rng.uniform(-2, 2, (2, 3, n))
    assert fam.value(coeffs, q).shape == (2, 3, r)
    assert fam.gradient(coeffs, q).shape == (2, 3, r, n)
    # a stack of configurations against one set of coefficients
    assert fam.gradient(coeffs[0, 0][None], region[0, 0]).shape == (N, r, n)


@pytest.mark.parametrize("fam", ALL, ids=IDS)
def test_fit_minimises_eq24(fam: Family, rng: np.random.Generator) -> None:
    """No perturbation of the fitted coefficients lowers the sum of squared row errors of eq. (24)."""
    region = rng.uniform(-1.5, 1.5, (40, 4))
    targets = rng.normal(size=(40, 2, 4))

    def cost(c: np.ndarray) -> float:
        return float(np.sum((fam.gradient(c[None], region) - targets) ** 2))

    best = fam.fit(region, targets)
    base = cost(best)
    for _ in range(30):
        assert cost(best + 1e-3 * rng.normal(size=best.shape)) >= base - 1e-12
