"""The compiled engine agrees with the generic numpy engine (the same numbers)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from repik import InvalidArgumentError, solve_many, track_pinv
from repik.entry import random_entries
from repik.loops import Circle
from repik.nullspace import null_space_rows, procrustes
from repik.robots import PlanarArm


@pytest.mark.parametrize("n", [3, 5])
def test_pinv_engines_agree(n: int) -> None:
    arm = PlanarArm((1.0,) * n)
    loop = Circle((1.5, 0.5), 0.9)
    q = random_entries(arm, loop(0.0), samples=30, seed=2).q
    a = track_pinv(arm, loop, q, engine="numba", points=180)
    b = track_pinv(arm, loop, q, engine="numpy", points=180)
    np.testing.assert_array_equal(a.status, b.status)
    ok = np.asarray(a.ok)
    np.testing.assert_allclose(a.length[ok], b.length[ok], atol=1e-9)
    np.testing.assert_allclose(a.path[ok], b.path[ok], atol=1e-9)
    np.testing.assert_allclose(a.min_manipulability[ok], b.min_manipulability[ok], rtol=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("task", ["position", "pose"])
def test_augmented_engines_agree(task: str) -> None:
    arm = PlanarArm((1.0,) * 5, task=task)  # type: ignore[arg-type]
    loop = Circle((1.5, 0.5), 0.7, orientation=None if task == "position" else 0.3)
    q = random_entries(arm, loop(0.0), samples=24, seed=4).q
    a = solve_many(arm, loop, q, engine="numba", points=180)
    b = solve_many(arm, loop, q, engine="numpy", points=180)
    both = a.ok & b.ok
    assert both.sum() >= 3
    np.testing.assert_allclose(a.length[both], b.length[both], atol=1e-8)
    # a failure happens at the same sample in both engines (the failure code may differ: a diverging Newton
    # iteration ends as a jump in one and as no convergence in the other)
    np.testing.assert_array_equal(a.ok, b.ok)
    np.testing.assert_array_equal(np.asarray(a.track.failed_sample)[~a.ok], np.asarray(b.track.failed_sample)[~b.ok])


def test_numba_engine_refuses_what_it_cannot_do() -> None:
    arm = PlanarArm((1.0,) * 3)
    with pytest.raises(InvalidArgumentError, match="engine"):
        solve_many(arm, Circle((1.5, 0.5), 0.9), np.deg2rad([[51.0, -34.0, -52.0]]), family="harmonic", engine="numba")
    with pytest.raises(InvalidArgumentError, match="engine"):
        track_pinv(arm, Circle((1.5, 0.5), 0.9), np.deg2rad([51.0, -34.0, -52.0]), engine="gpu")


def test_qr_null_space_spans_the_svd_null_space() -> None:
    rng = np.random.default_rng(0)
    J = rng.normal(size=(500, 2, 6))
    a = null_space_rows(J, method="qr")
    b = null_space_rows(J)
    np.testing.assert_allclose(np.einsum("kmn,krn->kmr", J, a), 0.0, atol=1e-12)
    np.testing.assert_allclose(a @ np.swapaxes(a, -1, -2), np.broadcast_to(np.eye(4), (500, 4, 4)), atol=1e-12)
    np.testing.assert_allclose(np.swapaxes(a, -1, -2) @ a, np.swapaxes(b, -1, -2) @ b, atol=1e-12)


@pytest.mark.parametrize("r", [2, 3, 4])
def test_compiled_polar_factors_match_svd(r: int) -> None:
    rng = np.random.default_rng(r)
    src = rng.normal(size=(400, r, 5))
    dst = rng.normal(size=(400, r, 5))
    R = procrustes(src, dst)  # large stacks go through the compiled kernel
    u, _, vh = np.linalg.svd(dst @ np.swapaxes(src, -1, -2))
    np.testing.assert_allclose(R, u @ vh, atol=1e-10)


@settings(max_examples=300, deadline=None)
@given(m=st.integers(1, 6), cols=st.integers(0, 9), seed=st.integers(0, 2**32 - 1), frac=st.floats(0.0, 2.0))
def test_cholesky_shift_test_agrees_with_the_smallest_eigenvalue(m: int, cols: int, seed: int, frac: float) -> None:
    """The tracker's singularity test: ``det(G - shift I)`` from the Cholesky pivots is positive exactly when the
    smallest eigenvalue of G exceeds the shift (symmetric positive semi-definite G, of lower rank when A has
    fewer columns than rows; shifts on both sides of that eigenvalue, near-ties left out); the determinant and
    the smallest eigenvalue are numpy's."""
    from repik.tracking.compiled import symmetric_measures

    A = np.random.default_rng(seed).normal(size=(m, cols))
    G = A @ A.T
    lam = np.linalg.eigvalsh(G)[0]
    scale = max(np.linalg.norm(G), 1.0)
    shift = frac * lam if lam > 1e-9 * scale else (frac - 1.0) * 1e-3 * scale
    det, got_lam = symmetric_measures(G, shift)
    # Jacobi rotations (m > 3) to rounding; the closed forms of m <= 3 lose half the digits where the smallest
    # eigenvalue is a repeated one (the arccos of the cubic's solution near -1)
    np.testing.assert_allclose(got_lam, lam, rtol=0.0, atol=(1e-12 if m > 3 else 1e-8) * scale)
    if abs(lam - shift) > 1e-9 * scale:
        assert (det > 0.0) == (lam > shift)
    if lam - shift > 1e-6 * scale:
        np.testing.assert_allclose(det, np.linalg.det(G - shift * np.eye(m)), rtol=1e-8)
    assert symmetric_measures(G, np.inf)[0] == 0.0  # the first sample: no minimum yet


# -- serial chains from URDF -----------------------------------------------------------------------------
def _panda(task: str, axes: str | None = None):  # type: ignore[no-untyped-def]
    from repik.robots import UrdfArm, packaged_urdf

    return UrdfArm(packaged_urdf("panda"), "panda_link8", task=task, axes=axes)  # type: ignore[arg-type]


def _panda_circle(arm, radius: float = 0.1, normal=(0.0, 0.0, 1.0)):  # type: ignore[no-untyped-def]
    """A circle of ``radius`` through the tip at the ready pose, normal z unless said (constant orientation for a
    pose)."""
    from repik.loops import Circle3D

    q0 = np.deg2rad([0.0, -45.0, 0.0, -135.0, 0.0, 90.0, 45.0])
    T = arm.frame_pose(q0)
    tip = T[:3, 3]
    return q0, Circle3D(
        center=tuple(tip - np.array([radius, 0.0, 0.0])),
        normal=normal,
        radius=radius,
        orientation=T[:3, :3] if arm.task.name == "pose" else None,
    )


@pytest.mark.slow
@pytest.mark.parametrize(("task", "axes"), [("position", None), ("pose", None), ("position", "xz")])
def test_urdf_engines_agree(task: str, axes: str | None) -> None:
    """Panda: position (m = 3), pose (m = 6, SO(3) log error) and an axes subset (m = 2): the compiled and the
    numpy trackers give the same loops, pseudo-inverse and augmented (the full algorithm)."""
    arm = _panda(task, axes)
    # in the x-z plane a horizontal circle would be a line out and back (a degenerate loop, refused): take it
    # about y there
    q0, loop = _panda_circle(arm, normal=(0.0, 1.0, 0.0) if axes == "xz" else (0.0, 0.0, 1.0))
    if axes == "xz":
        loop = np.asarray(loop(np.linspace(0.0, 1.0, 121)))[:, [0, 2]]
    rng = np.random.default_rng(7)
    q = q0 + rng.normal(scale=0.02, size=(4, 7))  # projected onto x(0) by the trackers
    a = track_pinv(arm, loop, q, engine="numba", points=120)
    b = track_pinv(arm, loop, q, engine="numpy", points=120)
    np.testing.assert_array_equal(a.status, b.status)
    ok = np.asarray(a.ok)
    assert ok.sum() >= 3
    np.testing.assert_allclose(a.length[ok], b.length[ok], atol=1e-9)
    np.testing.assert_allclose(a.path[ok], b.path[ok], atol=1e-9)
    np.testing.assert_allclose(a.min_manipulability[ok], b.min_manipulability[ok], rtol=1e-9)
    np.testing.assert_allclose(a.min_singular_value[ok], b.min_singular_value[ok], rtol=1e-8)
    sa = solve_many(arm, loop, q[:2], engine="numba", points=120)
    sb = solve_many(arm, loop, q[:2], engine="numpy", points=120)
    np.testing.assert_array_equal(sa.status, sb.status)
    assert np.all(sa.ok)
    np.testing.assert_allclose(sa.length, sb.length, atol=1e-9)
    np.testing.assert_allclose(sa.closure_deg, 0.0, atol=1e-9)
    np.testing.assert_array_equal(sa.iterations, sb.iterations)


@pytest.mark.parametrize("tracker", ["pinv", "augmented"])
def test_pose_min_singular_value_is_the_minimum_along_the_path(tracker: str) -> None:
    """Panda pose task (m = 6, where the compiled tracker proves most samples above the running minimum by a
    Cholesky factorisation instead of computing the eigenvalue): the reported smallest singular value is the
    minimum over the returned path of the measure, ``J`` (pseudo-inverse) or ``J`` restricted to null(P). On this
    circle (normal y) the measure falls over part of the loop, so both the proof and the eigenvalue are taken."""
    from repik import track_augmented
    from repik.augmentation import fit_augmentation
    from repik.tracking.numpy_engine import restricted_null

    arm = _panda("pose")
    q0, loop = _panda_circle(arm, normal=(0.0, 1.0, 0.0))
    q = q0 + np.random.default_rng(7).normal(scale=0.02, size=(6, 7))
    if tracker == "pinv":
        res = track_pinv(arm, loop, q, engine="numba", points=120)
    else:
        aug, _ = fit_augmentation(arm, q, "linear")
        res = track_augmented(arm, loop, q, aug, engine="numba", points=120)
    assert np.all(res.ok)
    M = arm.jacobian(res.path)  # (6, 121, 6, 7)
    if tracker == "augmented":
        M = M @ restricted_null(np.asarray(aug.coefficients).reshape(1, 1, 7))[0]
    sv = np.linalg.svd(M, compute_uv=False)[..., -1]  # (6, 121)
    new_minima = np.sum(sv[:, 1:] < np.minimum.accumulate(sv, axis=1)[:, :-1], axis=1)
    assert new_minima.min() >= 5 and np.all(new_minima < 100)  # both branches of the test are taken
    # the measure is taken before the polishing step (a change of q below tol = 1e-10)
    np.testing.assert_allclose(res.min_singular_value, sv.min(axis=1), rtol=1e-9)


@pytest.mark.parametrize(("robot", "task"), [("panda", "pose"), ("panda", "position"), ("planar", "pose")])
def test_measured_tracking_error_is_the_robots_own(robot: str, task: str) -> None:
    """The tracking error reported with a batch of loops is measured on the returned paths: the robot's own
    ``task_error`` of its ``fk`` along each path, the largest norm; NaN for the entries that failed."""
    from repik.tracking.result import TrackResult
    from repik.tracking.trackers import with_measured_error

    arm = _panda(task) if robot == "panda" else PlanarArm((1.0,) * 5, task=task)  # type: ignore[arg-type]
    rng = np.random.default_rng(3)
    paths = rng.uniform(-2.0, 2.0, (5, 40, arm.n))
    x = arm.fk(rng.uniform(-2.0, 2.0, (40, arm.n)))
    ok = np.array([True, True, False, True, True])
    result = TrackResult.from_arrays(
        paths, (5,), status=np.where(ok, "ok", "no_convergence").astype(object), reason=np.full(5, "", object),
        failed=np.full(5, -1), length=np.ones(5), max_err=np.zeros(5), min_manip=np.ones(5), min_sv=np.ones(5),
        iters=np.zeros(5, dtype=np.int64),
    )  # fmt: skip
    got = np.asarray(with_measured_error(arm, x, result).max_tracking_error)
    ref = np.linalg.norm(arm.task_error(x, arm.fk(paths)), axis=-1).max(axis=-1)
    np.testing.assert_allclose(got[ok], ref[ok], rtol=1e-12)
    assert np.isnan(got[2])


def test_urdf_pose_rotation_error_near_a_half_turn() -> None:
    """The compiled SO(3) log agrees with the numpy one on rotations close to a half turn (its other branch)."""
    from repik.tracking import task_kernels

    arm = _panda("pose")
    rng = np.random.default_rng(8)
    q = rng.uniform(-2.0, 2.0, (200, 7))
    xt = arm.fk(q)
    xc = arm.fk(q + rng.uniform(-3.0, 3.0, (200, 7)))
    ref = arm.task_error(xt, xc)
    model = task_kernels.kernel_model(arm)
    assert model is not None
    got = np.array([task_kernels.task_error_one(model[1], xt[i], xc[i]) for i in range(200)])
    assert np.max(np.linalg.norm(ref[:, 3:], axis=-1)) > 3.0  # some errors are near a half turn
    np.testing.assert_allclose(got, ref, atol=1e-9)


@pytest.mark.parametrize(("task", "axes"), [("position", "xy"), ("pose", "xy,rz")])
def test_planar_urdf_runs_compiled_like_the_planar_arm(task: str, axes: str) -> None:
    """A packaged planar pendulum as a URDF (position, and the single-angle task of a planar chain): the compiled
    tracker gives the loops of the numpy engine and of the PlanarArm it describes."""
    from repik.robots import UrdfArm, packaged_urdf

    urdf = UrdfArm(packaged_urdf("pendulum4"), "tip", task=task, axes=axes)  # type: ignore[arg-type]
    arm = PlanarArm((1.0,) * 4, task=task)  # type: ignore[arg-type]
    loop = Circle((1.5, 0.5), 0.7, orientation=None if task == "position" else 0.3)
    q = random_entries(arm, loop(0.0), samples=12, seed=5).q
    a = solve_many(urdf, loop, q, engine="numba", points=120)
    b = solve_many(urdf, loop, q, engine="numpy", points=120)
    c = solve_many(arm, loop, q, engine="numba", points=120)
    np.testing.assert_array_equal(a.ok, b.ok)
    np.testing.assert_array_equal(a.ok, c.ok)
    assert a.ok.sum() >= 2
    np.testing.assert_allclose(a.length[a.ok], b.length[b.ok], atol=1e-9)
    np.testing.assert_allclose(a.length[a.ok], c.length[c.ok], atol=1e-9)
