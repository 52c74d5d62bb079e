"""The compiled engine agrees with the generic numpy engine (issue 5: the same numbers as before)."""

from __future__ import annotations

import numpy as np
import pytest

from repik import Circle, InvalidArgumentError, PlanarArm, solve_many, track_pinv
from repik.entry import random_entries
from repik.nullspace import null_space_rows, procrustes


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
