"""Orthonormal augmentation and what the paper proves about it (paper §2.2, §2.3, §3).

|det J_aug| = manipulability (eq. 8, 9); the first m columns of J_aug^-1 are J^# (eq. 14, 15); SVD and symbolic
Gram-Schmidt completions agree up to O(r) (Observation 2); Theorem 1 (a constant rotation of k_add changes
nothing); Example 1 (the ideal augmenting row of the 2-link pendulum is not a gradient field).
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time
from dataclasses import dataclass

import numpy as np
import pytest
import sympy as sp
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import expm
from scipy.stats import ortho_group

from repik import solve, track_augmented, track_pinv
from repik.algorithm import resample_loop
from repik.augmentation import criterion, fit_augmentation
from repik.families import FAMILIES
from repik.loops import Circle
from repik.nullspace import (
    align_bases,
    augmented_jacobian,
    chain_align,
    gram_schmidt_completion,
    manipulability,
    null_space_rows,
    procrustes,
    pseudo_inverse,
)
from repik.robots import Kinematics, PlanarArm
from repik.task import project_to_task

ANGLE = st.floats(-math.pi, math.pi, allow_nan=False)
LINK = st.floats(0.2, 2.0, allow_nan=False)


@st.composite
def regular_configurations(draw: st.DrawFn) -> tuple[PlanarArm, np.ndarray]:
    """A planar arm (position task, n = 3..7, or pose task, n = 4..7) and a configuration away from
    singularities (manipulability filtered, relative to the arm's size)."""
    task = draw(st.sampled_from(["position", "pose"]))
    n = draw(st.integers(3 if task == "position" else 4, 7))
    links = draw(st.lists(LINK, min_size=n, max_size=n))
    q = np.array(draw(st.lists(ANGLE, min_size=n, max_size=n)))
    arm = PlanarArm(tuple(links), task=task)  # type: ignore[arg-type]
    scale = max(links) ** (arm.m - (task == "pose"))
    assume(manipulability(arm.jacobian(q)) > 1e-2 * scale)
    return arm, q


@st.composite
def rotations(draw: st.DrawFn, r: int) -> np.ndarray:
    """A rotation in SO(r): the exponential of a drawn skew-symmetric matrix (every rotation is one)."""
    k = r * (r - 1) // 2
    angles = draw(st.lists(st.floats(-math.pi, math.pi), min_size=k, max_size=k))
    A = np.zeros((r, r))
    A[np.triu_indices(r, 1)] = angles
    R = expm(A - A.T)
    assert np.linalg.det(R) == pytest.approx(1.0)
    return R


# -- eq. (6), (8), (9), (14), (15) -------------------------------------------------------------------------
@settings(max_examples=80)
@given(regular_configurations())
def test_det_of_orthonormal_augmentation_is_manipulability(case: tuple[PlanarArm, np.ndarray]) -> None:
    arm, q = case
    J = arm.jacobian(q)
    m_index = manipulability(J)
    sv = np.linalg.svd(J, compute_uv=False)
    assert m_index == pytest.approx(float(np.prod(sv)), rel=1e-9)  # eq. (8)
    assert m_index == pytest.approx(math.sqrt(np.linalg.det(J @ J.T)), rel=1e-9)
    J_aug = augmented_jacobian(J)
    assert J_aug.shape == (arm.n, arm.n)
    np.testing.assert_array_equal(J_aug[: arm.m], J)
    assert abs(np.linalg.det(J_aug)) == pytest.approx(m_index, rel=1e-8)  # eq. (9)


@settings(max_examples=80)
@given(regular_configurations())
def test_first_m_columns_of_inverse_are_the_pseudo_inverse(case: tuple[PlanarArm, np.ndarray]) -> None:
    arm, q = case
    J = arm.jacobian(q)
    J_pinv = pseudo_inverse(J)
    np.testing.assert_allclose(J_pinv, np.linalg.pinv(J), atol=1e-10)
    np.testing.assert_allclose(J_pinv, J.T @ np.linalg.inv(J @ J.T), atol=1e-10)  # eq. (4)
    inv = np.linalg.inv(augmented_jacobian(J))
    np.testing.assert_allclose(inv[:, : arm.m], J_pinv, atol=1e-9)  # eq. (14), (15)
    # the last r columns are the null-space rows themselves (J_aug is orthonormal below J)
    np.testing.assert_allclose(inv[:, arm.m :], null_space_rows(J).T, atol=1e-9)


@settings(max_examples=60)
@given(regular_configurations(), st.data())
def test_any_rotation_of_the_null_rows_keeps_eq9_and_eq15(
    case: tuple[PlanarArm, np.ndarray], data: st.DataObject
) -> None:
    """Eq. (9) holds for every R in SO(r): det and the first m columns of the inverse do not change."""
    arm, q = case
    r = arm.n - arm.m
    R = data.draw(rotations(r)) if r > 1 else np.array([[data.draw(st.sampled_from([-1.0, 1.0]))]])
    J = arm.jacobian(q)
    J_aug = augmented_jacobian(J, R @ null_space_rows(J))
    assert abs(np.linalg.det(J_aug)) == pytest.approx(manipulability(J), rel=1e-8)
    np.testing.assert_allclose(np.linalg.inv(J_aug)[:, : arm.m], pseudo_inverse(J), atol=1e-9)


@settings(max_examples=80)
@given(regular_configurations())
def test_null_rows_are_orthonormal_and_orthogonal_to_J(case: tuple[PlanarArm, np.ndarray]) -> None:
    arm, q = case
    J = arm.jacobian(q)
    for method in ("svd", "qr"):
        N = null_space_rows(J, method=method) if method == "qr" else null_space_rows(J)
        assert N.shape == (arm.n - arm.m, arm.n)
        np.testing.assert_allclose(N @ N.T, np.eye(arm.n - arm.m), atol=1e-12)  # Properties 1, 2
        np.testing.assert_allclose(J @ N.T, 0.0, atol=1e-12 * max(1.0, arm.reach))  # Property 3


def test_nullspace_functions_take_a_batch(rng: np.random.Generator) -> None:
    arm = PlanarArm((1.0, 0.7, 1.2, 0.9, 1.1))
    q = rng.uniform(-np.pi, np.pi, (4, 3, arm.n))
    J = arm.jacobian(q)
    N, Ja, Jp, mi = null_space_rows(J), augmented_jacobian(J), pseudo_inverse(J), manipulability(J)
    assert (N.shape, Ja.shape, Jp.shape, mi.shape) == ((4, 3, 3, 5), (4, 3, 5, 5), (4, 3, 5, 2), (4, 3))
    for idx in np.ndindex(4, 3):
        np.testing.assert_allclose(Ja[idx], augmented_jacobian(J[idx]), atol=1e-14)
        np.testing.assert_allclose(Jp[idx], pseudo_inverse(J[idx]), atol=1e-12)
        assert mi[idx] == pytest.approx(manipulability(J[idx]), rel=1e-12)


# -- Procrustes and alignment (averaging null-space bases needs a common orientation) -----------------------------
@settings(max_examples=40)
@given(st.integers(2, 4), st.data())
def test_procrustes_recovers_a_rotation(r: int, data: st.DataObject) -> None:
    rng = np.random.default_rng(data.draw(st.integers(0, 2**31)))
    basis = np.linalg.qr(rng.normal(size=(6, r)))[0].T  # (r, 6), orthonormal rows
    R = data.draw(rotations(r))
    R_hat = procrustes(basis, R @ basis)
    np.testing.assert_allclose(R_hat, R, atol=1e-10)
    np.testing.assert_allclose(align_bases(basis, R @ basis), R @ basis, atol=1e-10)
    # it is the best orthogonal fit: no other rotation or reflection does better on a noisy target
    target = R @ basis + 0.1 * rng.normal(size=basis.shape)
    best = np.linalg.norm(procrustes(basis, target) @ basis - target)
    for other in ortho_group.rvs(r, size=20, random_state=rng):
        assert best <= np.linalg.norm(other @ basis - target) + 1e-12


def test_procrustes_r1_is_a_sign() -> None:
    b = np.array([[0.6, 0.8, 0.0]])
    np.testing.assert_array_equal(procrustes(b, -b), [[-1.0]])
    np.testing.assert_array_equal(procrustes(b, b), [[1.0]])


def test_chain_align_makes_consecutive_bases_continuous(rng: np.random.Generator) -> None:
    arm = PlanarArm((1.0,) * 5)
    q = np.deg2rad([-106.0, 92.0, 14.0, 45.0, 45.0]) + np.linspace(0, 0.3, 40)[:, None] * rng.normal(size=5)
    bases = null_space_rows(arm.jacobian(q))
    flips = np.where(rng.random((40, 1, 1)) < 0.5, -1.0, 1.0)
    aligned = chain_align(flips * bases)
    steps = np.linalg.norm(np.diff(aligned, axis=0), axis=(-1, -2))
    assert steps.max() < 0.1
    # the same spaces
    np.testing.assert_allclose(np.swapaxes(aligned, -1, -2) @ aligned, np.swapaxes(bases, -1, -2) @ bases, atol=1e-12)


# -- Gram-Schmidt completion in symbolic form (Observation 2) ----------------------------------------------
GS_LINKS = (0.9, 1.1, 0.8, 1.2, 1.0)
GS_CASES = [(3, "position"), (4, "position"), (5, "position"), (4, "pose"), (5, "pose")]

_GS_SCRIPT = """
import json, sys
import numpy as np
from repik.robots import PlanarArm
from repik.nullspace import gram_schmidt_completion
n, task, links, q = int(sys.argv[1]), sys.argv[2], json.loads(sys.argv[3]), np.array(json.loads(sys.argv[4]))
print(json.dumps(gram_schmidt_completion(PlanarArm(tuple(links[:n]), task=task))(q).tolist()))
"""

#: the symbolic construction is a one-off per arm (n = 3 takes about 2 s); the larger arms are built in child
#: processes, side by side, and one that has not appeared after this many seconds is reported as a failure
#: instead of holding up the suite (a guard against hangs, not a benchmark)
GS_GUARD_S = 60


def gs_configurations(n: int, task: str) -> np.ndarray:
    arm = PlanarArm(GS_LINKS[:n], task=task)  # type: ignore[arg-type]
    q = np.random.default_rng(100 * n + len(task)).uniform(-np.pi, np.pi, (25, n))
    return q[manipulability(arm.jacobian(q)) > 0.05]


@pytest.fixture(scope="module")
def gram_schmidt_rows() -> dict[tuple[int, str], np.ndarray | str]:
    """``gram_schmidt_completion(arm)(q)`` for every case of GS_CASES, or the reason it is missing."""
    procs = {}
    for n, task in GS_CASES:
        if n == 3:
            continue
        q = gs_configurations(n, task)
        args = [sys.executable, "-c", _GS_SCRIPT, str(n), task, json.dumps(list(GS_LINKS)), json.dumps(q.tolist())]
        procs[(n, task)] = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    out: dict[tuple[int, str], np.ndarray | str] = {}
    q3 = gs_configurations(3, "position")
    out[(3, "position")] = gram_schmidt_completion(PlanarArm(GS_LINKS[:3]))(q3)
    deadline = time.monotonic() + GS_GUARD_S
    for key, proc in procs.items():
        try:
            stdout, stderr = proc.communicate(timeout=max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.communicate()
            out[key] = f"gram_schmidt_completion(n={key[0]}, task={key[1]!r}) did not finish within {GS_GUARD_S} s"
            continue
        out[key] = np.array(json.loads(stdout)) if proc.returncode == 0 else f"failed: {stderr.strip()[-2000:]}"
    return out


@pytest.mark.slow
@pytest.mark.parametrize(("n", "task"), GS_CASES)
def test_gram_schmidt_spans_the_svd_null_space(
    n: int, task: str, gram_schmidt_rows: dict[tuple[int, str], np.ndarray | str]
) -> None:
    arm = PlanarArm(GS_LINKS[:n], task=task)  # type: ignore[arg-type]
    q = gs_configurations(n, task)
    G = gram_schmidt_rows[(n, task)]
    if isinstance(G, str):
        pytest.fail(G)
    S = null_space_rows(arm.jacobian(q))
    r = n - arm.m
    assert G.shape == (len(q), r, n)
    np.testing.assert_allclose(G @ np.swapaxes(G, -1, -2), np.broadcast_to(np.eye(r), (len(q), r, r)), atol=1e-10)
    np.testing.assert_allclose(arm.jacobian(q) @ np.swapaxes(G, -1, -2), 0.0, atol=1e-10)
    R = procrustes(G, S)  # the orthogonal R with R G = S
    np.testing.assert_allclose(R @ np.swapaxes(R, -1, -2), np.broadcast_to(np.eye(r), (len(q), r, r)), atol=1e-12)
    np.testing.assert_allclose(R @ G, S, atol=1e-10)


def test_gram_schmidt_is_smooth_where_svd_is_not(rng: np.random.Generator) -> None:
    """The symbolic completion is a function of q: along a short path it never jumps (the SVD may flip)."""
    arm = PlanarArm(GS_LINKS[:3])
    f = gram_schmidt_completion(arm)
    q = np.deg2rad([51.0, -34.0, -52.0]) + np.linspace(0, 1, 200)[:, None] * np.array([0.3, -0.2, 0.4])
    G = f(q)
    assert G.shape == (200, 1, 3)
    assert np.linalg.norm(np.diff(G, axis=0), axis=(-1, -2)).max() < 0.01
    np.testing.assert_allclose(f(q[7]), G[7], atol=1e-15)


# -- Theorem 1 ---------------------------------------------------------------------------------------------
@pytest.fixture(scope="module", params=[4, 5], ids=["r2", "r3"])
def fitted_region(request: pytest.FixtureRequest) -> tuple[PlanarArm, np.ndarray, Circle, np.ndarray]:
    """An arm with r = 2 or 3, a region of 100 configurations along its pseudo-inverse loop, the loop and q_init."""
    n = request.param
    arm = PlanarArm((1.0,) * n)
    loop = Circle((1.5, 0.5), 0.9)
    q0 = np.deg2rad([72.0, -23.0, -69.0, -40.0] if n == 4 else [-106.0, 92.0, 14.0, 45.0, 45.0])
    tr = track_pinv(arm, loop, q0, points=90)
    assert tr.status == "ok"
    return arm, resample_loop(tr.path, 100), loop, tr.q_init


_FITS: dict[tuple[int, str], tuple[object, float]] = {}


def fitted(arm: PlanarArm, region: np.ndarray, family: str) -> tuple[object, float]:
    """fit_augmentation on the module's region, once per (n, family)."""
    key = (arm.n, family)
    if key not in _FITS:
        aug, value = fit_augmentation(arm, region, family)
        _FITS[key] = (aug, float(value))
    return _FITS[key]


@settings(max_examples=25)
@given(data=st.data(), family=st.sampled_from(sorted(FAMILIES)))
def test_theorem1_rotation_leaves_the_criterion_unchanged(
    fitted_region: tuple[PlanarArm, np.ndarray, Circle, np.ndarray], data: st.DataObject, family: str
) -> None:
    arm, region, _, _ = fitted_region
    aug, value = fitted(arm, region, family)
    R = data.draw(rotations(arm.n - arm.m))
    base = float(criterion(arm, region, aug))  # type: ignore[arg-type]
    assert base <= value + 1e-12
    rotated = aug.rotated(R)  # type: ignore[attr-defined]
    assert float(criterion(arm, region, rotated)) == pytest.approx(base, rel=1e-9, abs=1e-13)
    np.testing.assert_allclose(rotated.gradient(region), R @ aug.gradient(region), atol=1e-12)  # type: ignore[attr-defined]


@settings(max_examples=6)
@given(data=st.data())
def test_theorem1_rotation_leaves_the_tracked_linear_loop_unchanged(
    fitted_region: tuple[PlanarArm, np.ndarray, Circle, np.ndarray], data: st.DataObject
) -> None:
    arm, region, loop, q0 = fitted_region
    aug, _ = fit_augmentation(arm, region, "linear")
    R = data.draw(rotations(arm.n - arm.m))
    a = track_augmented(arm, loop, q0, aug, points=90)
    b = track_augmented(arm, loop, q0, aug.rotated(R), points=90)
    assert a.status == b.status == "ok"
    np.testing.assert_allclose(b.path, a.path, atol=1e-9)
    assert b.length == pytest.approx(a.length, rel=1e-10)


# -- Example 1: the 2-link pendulum with the one-dimensional task k1 = x -------------------------------------
@dataclass(frozen=True)
class PendulumX:
    """Eq. (10): a user-defined robot (not a PlanarArm), n = 2 joints, the task is the tip's x only (m = 1)."""

    a1: float = 1.0
    a2: float = 0.7

    @property
    def n(self) -> int:
        return 2

    @property
    def m(self) -> int:
        return 1

    def fk(self, q: ArrayLike) -> NDArray[np.float64]:
        q = np.asarray(q, dtype=np.float64)
        return (self.a1 * np.cos(q[..., 0]) + self.a2 * np.cos(q[..., 0] + q[..., 1]))[..., None]

    def jacobian(self, q: ArrayLike) -> NDArray[np.float64]:
        q = np.asarray(q, dtype=np.float64)
        s1, s12 = np.sin(q[..., 0]), np.sin(q[..., 0] + q[..., 1])
        return np.stack([-self.a1 * s1 - self.a2 * s12, -self.a2 * s12], axis=-1)[..., None, :]

    def task_error(self, x_target: ArrayLike, x: ArrayLike) -> NDArray[np.float64]:
        return np.asarray(x_target, dtype=np.float64) - np.asarray(x, dtype=np.float64)


@dataclass(frozen=True)
class SegmentLoop:
    """A closed 'loop' on the x axis: x(s) = c + w cos(2 pi s)."""

    c: float = 1.1
    w: float = 0.35

    @property
    def dim(self) -> int:
        return 1

    def __call__(self, s: ArrayLike) -> NDArray[np.float64]:
        return (self.c + self.w * np.cos(2 * np.pi * np.asarray(s, dtype=np.float64)))[..., None]


def ideal_row_symbolic() -> tuple[sp.Matrix, tuple[sp.Symbol, sp.Symbol], tuple[sp.Symbol, sp.Symbol]]:
    q1, q2 = sp.symbols("q1 q2", real=True)
    a1, a2 = sp.symbols("a1 a2", positive=True)
    row = sp.Matrix([[-a2 * sp.sin(q1 + q2), a1 * sp.sin(q1) + a2 * sp.sin(q1 + q2)]])  # eq. (11)
    return row / sp.sqrt((row * row.T)[0, 0]), (q1, q2), (a1, a2)


def test_example1_ideal_row_is_the_svd_completion_and_orthogonal_to_J(rng: np.random.Generator) -> None:
    robot = PendulumX()
    assert isinstance(robot, Kinematics)
    unit, (q1, q2), (a1, a2) = ideal_row_symbolic()
    f = sp.lambdify([q1, q2, a1, a2], unit, "numpy")
    q = rng.uniform(-np.pi, np.pi, (50, 2))
    J = robot.jacobian(q)
    q = q[np.linalg.norm(J, axis=(-1, -2)) > 0.2]
    rows = np.array([np.asarray(f(*qq, robot.a1, robot.a2), dtype=float)[0] for qq in q])
    np.testing.assert_allclose(np.einsum("kn,kn->k", robot.jacobian(q)[:, 0], rows), 0.0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(rows, axis=-1), 1.0, atol=1e-12)  # the second condition of (11)
    svd = null_space_rows(robot.jacobian(q))[:, 0]
    np.testing.assert_allclose(np.abs(np.einsum("kn,kn->k", svd, rows)), 1.0, atol=1e-12)  # the same row, up to sign


@pytest.mark.slow
def test_example1_ideal_row_is_not_a_gradient_symbolically() -> None:
    unit, (q1, q2), (a1, a2) = ideal_row_symbolic()
    curl = sp.diff(unit[0, 1], q1) - sp.diff(unit[0, 0], q2)
    assert sp.simplify(curl) != 0
    value = curl.subs({q1: sp.Rational(1, 2), q2: sp.Rational(-3, 4), a1: 1, a2: sp.Rational(7, 10)})
    assert abs(float(value)) > 1e-2
    # the un-normalised row of eq. (11) already fails: d/dq2 of the first entry != d/dq1 of the second (12, 13)
    raw = sp.Matrix([[-a2 * sp.sin(q1 + q2), a1 * sp.sin(q1) + a2 * sp.sin(q1 + q2)]])
    assert (
        sp.simplify(sp.diff(raw[0, 1], q1) - sp.diff(raw[0, 0], q2) - a1 * sp.cos(q1) - 2 * a2 * sp.cos(q1 + q2)) == 0
    )


def test_example1_mixed_partials_differ_numerically(rng: np.random.Generator) -> None:
    """Central differences of the unit null-space row (aligned to eq. 11's sign) at random configurations."""
    robot = PendulumX()
    unit, (q1, q2), (a1, a2) = ideal_row_symbolic()
    curl_fn = sp.lambdify([q1, q2, a1, a2], sp.diff(unit[0, 1], q1) - sp.diff(unit[0, 0], q2), "numpy")

    def row(q: np.ndarray) -> np.ndarray:
        v = null_space_rows(robot.jacobian(q))[..., 0, :]
        ref = np.stack(
            [
                -robot.a2 * np.sin(q[..., 0] + q[..., 1]),
                robot.a1 * np.sin(q[..., 0]) + robot.a2 * np.sin(q[..., 0] + q[..., 1]),
            ],
            -1,
        )
        return v * np.sign(np.sum(v * ref, axis=-1, keepdims=True))

    q = rng.uniform(-np.pi, np.pi, (200, 2))
    q = q[np.linalg.norm(robot.jacobian(q), axis=(-1, -2)) > 0.3]
    h = 1e-5
    e1, e2 = np.array([h, 0.0]), np.array([0.0, h])
    d2_of_v1 = (row(q + e2)[:, 0] - row(q - e2)[:, 0]) / (2 * h)
    d1_of_v2 = (row(q + e1)[:, 1] - row(q - e1)[:, 1]) / (2 * h)
    curl = d1_of_v2 - d2_of_v1
    np.testing.assert_allclose(curl, curl_fn(q[:, 0], q[:, 1], robot.a1, robot.a2), atol=1e-6)
    assert np.mean(np.abs(curl) > 1e-3) > 0.9
    assert np.abs(curl).max() > 0.3


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_example1_every_family_leaves_a_positive_criterion(family: str, rng: np.random.Generator) -> None:
    """No exact augmenting function exists, so no family fits a region of many configurations exactly."""
    robot = PendulumX()
    q = rng.uniform(-np.pi, np.pi, (400, 2))
    region = q[np.linalg.norm(robot.jacobian(q), axis=(-1, -2)) > 0.3][:200]
    aug, value = fit_augmentation(robot, region, family)
    assert aug.coefficients.shape[-2] == 1
    assert float(value) > 1e-2
    assert float(criterion(robot, region, aug)) > 1e-2
    # a small neighbourhood is fitted much better (the criterion measures a curvature, not noise)
    local = np.array([0.6, -0.9]) + 0.02 * rng.normal(size=(50, 2))
    _, local_value = fit_augmentation(robot, local, family)
    assert float(local_value) < 0.1 * float(value)
    assert float(local_value) > 0.0


def test_example1_user_robot_runs_through_the_algorithm() -> None:
    """The Kinematics protocol is all the algorithm needs: a user robot and a user loop run through solve."""
    robot, loop = PendulumX(), SegmentLoop()
    q_guess = np.array([0.9, -1.0])
    x0 = loop(0.0)
    q0, ok = project_to_task(robot, q_guess, x0)  # an entry on x(0)
    assert bool(ok)
    res = solve(robot, loop, q0, points=90)
    assert res.status == "ok", res.reason
    assert res.closure_deg < 1e-8
    x = loop(res.track.s)
    np.testing.assert_allclose(robot.fk(res.path), x, atol=1e-9)
