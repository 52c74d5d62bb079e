"""Fitting k_add on a region: alternating alignment and fit (eq. 21-24; the bases aligned to a common orientation
first), and the Augmentation object."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import ortho_group

import repik.augmentation as augmentation_module
from repik import track_pinv
from repik.algorithm import resample_loop
from repik.augmentation import Augmentation, criterion, fit_augmentation
from repik.families import FAMILIES, DiagonalQuadraticFamily, LinearFamily, QuadraticFamily
from repik.loops import Circle
from repik.nullspace import null_space_rows
from repik.robots import PlanarArm

ENTRIES = {
    3: [51.0, -34.0, -52.0],
    4: [72.0, -23.0, -69.0, -40.0],
    5: [-106.0, 92.0, 14.0, 45.0, 45.0],
}


@pytest.fixture(scope="module", params=[3, 4, 5], ids=["r1", "r2", "r3"])
def loop_region(request: pytest.FixtureRequest) -> tuple[PlanarArm, np.ndarray]:
    """100 configurations along the pseudo-inverse loop of a Table 1 entry (the region of Step 7)."""
    n = request.param
    arm = PlanarArm((1.0,) * n)
    tr = track_pinv(arm, Circle((1.5, 0.5), 0.9), np.deg2rad(ENTRIES[n]), points=90)
    assert tr.status == "ok"
    return arm, resample_loop(tr.path, 100)


def cloud(arm: PlanarArm, seed: int, size: int = 80) -> np.ndarray:
    """A wide region of random configurations, where the orientation of the null-space bases matters."""
    q = np.random.default_rng(seed).uniform(-np.pi, np.pi, (3 * size, arm.n))
    J = arm.jacobian(q)
    return q[np.linalg.det(J @ np.swapaxes(J, -1, -2)) > 0.05][:size]


@pytest.mark.slow
@pytest.mark.parametrize("family", sorted(FAMILIES))
@pytest.mark.parametrize("where", ["loop", "cloud"])
def test_alternating_alignment_never_increases_the_criterion(
    loop_region: tuple[PlanarArm, np.ndarray], family: str, where: str
) -> None:
    arm, region = loop_region
    if where == "cloud":
        region = cloud(arm, seed=arm.n)
    values = []
    for passes in range(0, 7):
        aug, value = fit_augmentation(arm, region, family, max_alignments=passes)
        values.append(float(value))
        # the criterion with every basis optimally aligned is at most the fit's own value
        assert float(criterion(arm, region, aug)) <= float(value) + 1e-12
    assert np.all(np.diff(values) <= 1e-12), values
    _, settled = fit_augmentation(arm, region, family)
    assert float(settled) <= values[-1] + 1e-12
    assert float(settled) >= 0.0


def random_orientations(r: int, count: int, seed: int) -> np.ndarray:
    """``count`` random elements of O(r) (rotations and reflections; signs for r = 1)."""
    rng = np.random.default_rng(seed)
    if r == 1:
        return np.where(rng.random((count, 1, 1)) < 0.5, -1.0, 1.0)
    return ortho_group.rvs(r, size=count, random_state=rng).reshape(count, r, r)


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_fit_does_not_depend_on_the_orientation_of_the_bases(
    loop_region: tuple[PlanarArm, np.ndarray], family: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Observation 1: the bases are defined up to O(r) at each configuration. Re-orienting every basis at random
    changes nothing but a global orientation, fixed by the first configuration's basis (Theorem 1); with a
    reference fit it changes nothing at all."""
    arm, region = loop_region
    r = arm.n - arm.m
    passes = 10  # equivariance holds after any number of alternations; ten keep the quadratic fit quick
    ref, ref_value = fit_augmentation(arm, region, family, max_alignments=passes)
    ref_prev, ref_prev_value = fit_augmentation(arm, region, family, reference=ref, max_alignments=passes)
    original = augmentation_module.null_space_rows
    O = random_orientations(r, len(region), seed=7 * arm.n)

    def reoriented(J: np.ndarray, **kwargs: object) -> np.ndarray:
        return O @ original(J, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(augmentation_module, "null_space_rows", reoriented)
    aug, value = fit_augmentation(arm, region, family, max_alignments=passes)
    assert float(value) == pytest.approx(float(ref_value), rel=1e-9, abs=1e-14)
    np.testing.assert_allclose(aug.coefficients, O[0] @ ref.coefficients, atol=1e-9)
    aug_prev, prev_value = fit_augmentation(arm, region, family, reference=ref, max_alignments=passes)
    assert float(prev_value) == pytest.approx(float(ref_prev_value), rel=1e-9, abs=1e-14)
    np.testing.assert_allclose(aug_prev.coefficients, ref_prev.coefficients, atol=1e-9)
    monkeypatch.undo()
    assert float(criterion(arm, region, aug)) == pytest.approx(float(criterion(arm, region, ref)), rel=1e-9, abs=1e-14)


def test_fit_on_the_null_rows_themselves_is_eq27_after_alignment(loop_region: tuple[PlanarArm, np.ndarray]) -> None:
    """The linear fit is the mean of the aligned unit rows: every row of the result has norm <= 1, and the
    criterion equals 1/N sum ||p - J_aug,add(q_w)||^2 computed by hand with the fit's alignment."""
    arm, region = loop_region
    aug, value = fit_augmentation(arm, region, "linear")
    P = aug.coefficients
    assert np.all(np.linalg.norm(P, axis=-1) <= 1.0 + 1e-12)
    bases = null_space_rows(arm.jacobian(region))
    if P.shape[0] == 1:
        aligned = bases * np.sign(np.sum(bases * P, axis=-1, keepdims=True))
    else:
        u, _, vh = np.linalg.svd(P[None] @ np.swapaxes(bases, -1, -2))
        aligned = (u @ vh) @ bases
    np.testing.assert_allclose(P, aligned.mean(axis=0), atol=1e-9)
    assert float(value) == pytest.approx(float(np.mean(np.sum((P - aligned) ** 2, axis=(-1, -2)))), rel=1e-9)


def test_fit_takes_a_batch_of_regions(loop_region: tuple[PlanarArm, np.ndarray]) -> None:
    arm, region = loop_region
    regions = np.stack([region, region[::-1], cloud(arm, seed=3, size=len(region))])
    aug, value = fit_augmentation(arm, regions, "linear", max_alignments=0)
    assert aug.coefficients.shape == (3, arm.n - arm.m, arm.n)
    assert value.shape == (3,)
    assert aug.batch_shape == (3,)
    for i in range(3):
        single, v = fit_augmentation(arm, regions[i], "linear", max_alignments=0)
        np.testing.assert_allclose(aug[i].coefficients, single.coefficients, atol=1e-12)
        assert float(value[i]) == pytest.approx(float(v), rel=1e-12)


# -- the Augmentation object -------------------------------------------------------------------------------
EQ42 = np.array([[0.49, -0.76, 0.16, 0.39], [0.046, 0.26, -0.65, 0.71]])


def test_augmentation_evaluates_k_add_and_its_gradient(rng: np.random.Generator) -> None:
    aug = Augmentation(LinearFamily(), EQ42)
    q = rng.normal(size=(7, 4))
    assert aug.r == 2 and aug.batch_shape == ()
    np.testing.assert_allclose(aug(q), q @ EQ42.T, atol=1e-15)
    np.testing.assert_allclose(aug.gradient(q), np.broadcast_to(EQ42, (7, 2, 4)))
    R = np.array([[0.0, -1.0], [1.0, 0.0]])
    np.testing.assert_allclose(aug.rotated(R).coefficients, R @ EQ42)
    np.testing.assert_allclose(aug.rotated(R)(q), q @ (R @ EQ42).T, atol=1e-15)


def test_describe_formats_like_eq42() -> None:
    aug = Augmentation(LinearFamily(), EQ42)
    assert aug.describe(m=2) == [
        "k3(q) = 0.49 q1 - 0.76 q2 + 0.16 q3 + 0.39 q4",
        "k4(q) = 0.05 q1 + 0.26 q2 - 0.65 q3 + 0.71 q4",
    ]
    assert aug.describe(m=2, digits=3)[1] == "k4(q) = 0.046 q1 + 0.260 q2 - 0.650 q3 + 0.710 q4"


def test_describe_signs_zeros_and_families() -> None:
    lines = Augmentation(LinearFamily(), np.array([[-0.5, 0.001, 0.25], [0.0, 0.0, 0.0]])).describe(m=2)
    assert lines == ["k3(q) = -0.50 q1 + 0.25 q3", "k4(q) = 0"]
    quad = Augmentation(DiagonalQuadraticFamily(), np.array([[1.0, 0.0, -2.0, 0.5]])).describe(m=1)
    assert quad == ["k2(q) = 1.00 q1 - 2.00 q1^2/2 + 0.50 q2^2/2"]
    full = Augmentation(QuadraticFamily(), np.array([[0.0, 0.0, 0.3, -0.2, 0.0]])).describe(m=1)
    assert full == ["k2(q) = 0.30 q1^2/2 - 0.20 q1*q2"]


def test_describe_needs_a_single_augmentation() -> None:
    batch = Augmentation(LinearFamily(), np.stack([EQ42, EQ42]))
    with pytest.raises(ValueError, match="single"):
        batch.describe(m=2)
    assert batch[1].describe(m=2) == Augmentation(LinearFamily(), EQ42).describe(m=2)
