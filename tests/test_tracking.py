"""Newton trackers along a sampled X-loop: eq. (4) and eq. (5), statuses and argument checks."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, event, given, settings
from hypothesis import strategies as st

from repik import InvalidArgumentError, TrackResult, track_augmented, track_pinv
from repik.algorithm import resample_loop
from repik.augmentation import Augmentation, fit_augmentation
from repik.families import LinearFamily
from repik.loops import Circle, Polyline, sample_loop
from repik.nullspace import null_space_rows
from repik.robots import PlanarArm
from repik.task import project_to_task
from repik.tracking import loop_length

ENGINES = ["auto", "numpy"]
FAILURES = {"no_convergence", "singular_jacobian", "singular_augmented_jacobian", "joint_jump", "not_closed"}
LOOP = Circle((1.5, 0.5), 0.9)
ENTRY3 = np.deg2rad([51.3, -34.3, -52.0])
ENTRIES4 = np.deg2rad([[72.0, -23.0, -69.0, -40.0], [94.9, -151.8, 77.0, -20.0], [-60.4, 45.4, 55.0, 40.0]])


def fk_error(arm: PlanarArm, result: TrackResult, loop: Circle | Polyline, points: int) -> float:
    x = sample_loop(loop, points)
    return float(np.max(np.linalg.norm(arm.task_error(x, arm.fk(result.path)), axis=-1)))


@pytest.fixture(scope="module")
def linear_fit4() -> tuple[PlanarArm, Augmentation, np.ndarray]:
    """A linear augmentation fitted along the pseudo-inverse loop of a 4-link Table 1 entry."""
    arm = PlanarArm((1.0,) * 4)
    tr = track_pinv(arm, LOOP, ENTRIES4[0], points=90)
    aug, _ = fit_augmentation(arm, resample_loop(tr.path, 100), "linear")
    return arm, aug, tr.q_init


# -- pseudo-inverse tracker, eq. (4) -------------------------------------------------------------------------
@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("points", [60, 360])
def test_pinv_holds_fk_at_every_sample(engine: str, points: int) -> None:
    arm = PlanarArm((1.0, 1.0, 1.0))
    res = track_pinv(arm, LOOP, ENTRY3, points=points, engine=engine)
    assert res.status == "ok" and res.reason == ""
    assert res.path.shape == (points + 1, 3)
    np.testing.assert_allclose(res.s, np.linspace(0, 1, points + 1))
    assert fk_error(arm, res, LOOP, points) < 1e-10
    assert res.max_tracking_error < 1e-10
    assert res.length == pytest.approx(float(loop_length(res.path)), rel=1e-12)
    chords = sum(np.linalg.norm(res.path[k + 1] - res.path[k]) for k in range(points))
    assert res.length == pytest.approx(chords, rel=1e-12)  # eq. (38) as the sum of chords
    assert res.length_deg == pytest.approx(np.rad2deg(res.length), rel=1e-15)
    diff = res.path[-1] - res.path[0]
    assert res.closure == pytest.approx(float(np.linalg.norm(diff)), rel=1e-12)
    assert res.closure_deg == pytest.approx(float(np.rad2deg(np.abs(diff).max())), rel=1e-12)
    assert res.closure_deg > 1.0  # the pseudo-inverse loop does not close (paper §5, Table 2)
    np.testing.assert_array_equal(res.q_end, res.path[-1])
    J = arm.jacobian(res.path)
    manip = np.sqrt(np.linalg.det(J @ np.swapaxes(J, -1, -2)))
    assert res.min_manipulability == pytest.approx(float(manip.min()), rel=1e-9)
    assert res.min_singular_value == pytest.approx(float(np.linalg.svd(J, compute_uv=False)[:, -1].min()), rel=1e-9)


def test_pinv_steps_are_minimal_norm() -> None:
    """Each step of eq. (4) lies in the row space of J: no component along the null space (to first order)."""
    arm = PlanarArm((1.0, 1.0, 1.0))
    res = track_pinv(arm, LOOP, ENTRY3, points=720)
    steps = np.diff(res.path, axis=0)
    N = null_space_rows(arm.jacobian(0.5 * (res.path[1:] + res.path[:-1])))[:, 0]
    along = np.abs(np.einsum("kn,kn->k", N, steps))
    assert along.max() < 1e-2 * np.linalg.norm(steps, axis=1).min()  # second order in the step, not first


def test_loop_length_of_a_batch() -> None:
    path = np.zeros((2, 3, 5, 2))
    path[..., 1, 0] = 3.0
    path[..., 2, :] = [3.0, 4.0]
    np.testing.assert_allclose(loop_length(path), np.full((2, 3), 3.0 + 4.0 + 5.0))


# -- augmented tracker, eq. (5) ------------------------------------------------------------------------------
@pytest.mark.parametrize("engine", ENGINES)
def test_augmented_linear_loop_closes_and_holds_k_add(
    engine: str, linear_fit4: tuple[PlanarArm, Augmentation, np.ndarray]
) -> None:
    arm, aug, q0 = linear_fit4
    res = track_augmented(arm, LOOP, q0, aug, points=90, engine=engine)
    assert res.status == "ok", res.reason
    assert fk_error(arm, res, LOOP, 90) < 1e-10
    assert res.closure_deg < 1e-9  # closes to machine precision (eq. 3)
    assert res.closure < 1e-10
    np.testing.assert_allclose(aug(res.path), np.broadcast_to(aug(q0), (91, 2)), atol=1e-10)
    assert res.length == pytest.approx(float(loop_length(res.path)), rel=1e-12)


def test_augmented_engines_agree(linear_fit4: tuple[PlanarArm, Augmentation, np.ndarray]) -> None:
    arm, aug, q0 = linear_fit4
    a = track_augmented(arm, LOOP, q0, aug, points=90, engine="auto")
    b = track_augmented(arm, LOOP, q0, aug, points=90, engine="numpy")
    np.testing.assert_allclose(a.path, b.path, atol=1e-9)


@pytest.mark.parametrize("family", ["diagonal-quadratic", "quadratic", "harmonic"])
def test_augmented_nonlinear_families_hold_k_add(family: str) -> None:
    arm = PlanarArm((1.0,) * 4)
    tr = track_pinv(arm, LOOP, ENTRIES4[0], points=90)
    aug, _ = fit_augmentation(arm, resample_loop(tr.path, 100), family)
    res = track_augmented(arm, LOOP, tr.q_init, aug, points=90)
    assert res.status == "ok", res.reason
    assert fk_error(arm, res, LOOP, 90) < 1e-10
    np.testing.assert_allclose(aug(res.path), np.broadcast_to(aug(tr.q_init), (91, 2)), atol=1e-9)
    assert res.closure_deg < 1e-8


def test_literal_eq5_tracks_the_loop(linear_fit4: tuple[PlanarArm, Augmentation, np.ndarray]) -> None:
    """hold_augmented=False: only the first m columns of J_aug^-1 (eq. 5 as printed); the task is still tracked
    and, for the linear family, the loop is the same."""
    arm, aug, q0 = linear_fit4
    literal = track_augmented(arm, LOOP, q0, aug, points=90, hold_augmented=False)
    held = track_augmented(arm, LOOP, q0, aug, points=90)
    assert literal.status == "ok", literal.reason
    assert fk_error(arm, literal, LOOP, 90) < 1e-10
    np.testing.assert_allclose(literal.path, held.path, atol=1e-8)


@st.composite
def circle_and_entry(draw: st.DrawFn) -> tuple[PlanarArm, Circle, np.ndarray]:
    """A 3- to 5-link arm, a circle inside its reachable annulus and an entry configuration on x(0)."""
    n = draw(st.integers(3, 5))
    arm = PlanarArm(tuple(draw(st.lists(st.floats(0.5, 1.5), min_size=n, max_size=n))))
    rho = draw(st.floats(0.3, 0.8)) * arm.reach
    phi = draw(st.floats(-np.pi, np.pi))
    radius = draw(st.floats(0.05, 0.9)) * min(rho - arm.inner_reach, arm.reach - rho)
    assume(radius > 0.02)
    loop = Circle((rho * np.cos(phi), rho * np.sin(phi)), radius)
    guess = np.array(draw(st.lists(st.floats(-np.pi, np.pi), min_size=n, max_size=n)))
    q0, ok = project_to_task(arm, guess, loop(0.0))
    assume(bool(ok) and np.linalg.svd(arm.jacobian(q0), compute_uv=False)[-1] > 0.05)
    return arm, loop, q0


@settings(max_examples=15)
@given(circle_and_entry())
def test_trackers_hold_the_task_or_say_where_they_failed(case: tuple[PlanarArm, Circle, np.ndarray]) -> None:
    arm, loop, q0 = case
    res = track_pinv(arm, loop, q0, points=60)
    runs = [res]
    event(f"pinv: {res.status}")
    if res.status == "ok":
        aug, _ = fit_augmentation(arm, res.path[:-1], "linear")
        runs.append(track_augmented(arm, loop, q0, aug, points=60))
        event(f"augmented: {runs[1].status}")
    for run in runs:
        if run.status == "ok":
            assert fk_error(arm, run, loop, 60) < 1e-10
            assert run.length == pytest.approx(float(loop_length(run.path)), rel=1e-12)
        else:
            assert run.status in FAILURES
            assert "s = " in run.reason or run.status == "not_closed"
            assert np.isnan(run.length)
    if len(runs) == 2 and runs[1].status == "ok":
        assert runs[1].closure_deg < 1e-8
        np.testing.assert_allclose(aug(runs[1].path), np.broadcast_to(aug(q0), (61, arm.n - 2)), atol=1e-9)


# -- batches -------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("engine", ENGINES)
def test_pinv_batch_equals_one_by_one(engine: str) -> None:
    arm = PlanarArm((1.0,) * 4)
    batch = track_pinv(arm, LOOP, ENTRIES4, points=90, engine=engine)
    assert batch.batch_shape == (3,)
    assert batch.path.shape == (3, 91, 4)
    for i in range(3):
        one = track_pinv(arm, LOOP, ENTRIES4[i], points=90, engine=engine)
        assert batch[i].status == one.status
        np.testing.assert_allclose(batch[i].path, one.path, atol=1e-12)
        assert batch[i].length == pytest.approx(one.length, rel=1e-12)
        np.testing.assert_allclose(batch.path[i], one.path, atol=1e-12)
        assert np.asarray(batch.length)[i] == pytest.approx(one.length, rel=1e-12)


def test_pinv_batch_of_two_dimensions() -> None:
    arm = PlanarArm((1.0,) * 4)
    q = np.stack([ENTRIES4[:2], ENTRIES4[1:]])  # (2, 2, 4)
    res = track_pinv(arm, LOOP, q, points=60)
    assert res.batch_shape == (2, 2)
    assert np.shape(res.length) == (2, 2)
    one = track_pinv(arm, LOOP, ENTRIES4[1], points=60)
    np.testing.assert_allclose(res.path[0, 1], one.path, atol=1e-12)
    np.testing.assert_allclose(res.path[1, 0], one.path, atol=1e-12)
    assert res[1, 0].length == pytest.approx(one.length, rel=1e-12)


@pytest.mark.parametrize("engine", ENGINES)
def test_augmented_batch_equals_one_by_one(
    engine: str, linear_fit4: tuple[PlanarArm, Augmentation, np.ndarray]
) -> None:
    arm, aug, _ = linear_fit4
    q0 = track_pinv(arm, LOOP, ENTRIES4, points=3).q_init  # the projected entries
    coeffs = np.stack([aug.coefficients, aug.coefficients[::-1], aug.coefficients])
    batch = track_augmented(arm, LOOP, q0, Augmentation(LinearFamily(), coeffs), points=90, engine=engine)
    for i in range(3):
        one = track_augmented(arm, LOOP, q0[i], Augmentation(LinearFamily(), coeffs[i]), points=90, engine=engine)
        assert batch[i].status == one.status
        if one.status == "ok":
            np.testing.assert_allclose(batch[i].path, one.path, atol=1e-12)
        assert batch[i].failed_sample == one.failed_sample


# -- statuses: a failed run is a result, not an exception ------------------------------------------------------
def entry_for(arm: PlanarArm, loop: Circle, guess: list[float]) -> np.ndarray:
    q0, ok = project_to_task(arm, np.array(guess), loop(0.0))
    assert bool(ok)
    return q0


@pytest.mark.parametrize("engine", ENGINES)
def test_loop_through_full_stretch_is_a_status(engine: str) -> None:
    """The circle centred (0, 2) with R = 1 touches the outer boundary (0, 3) at s = 1/4: the arm is stretched."""
    arm = PlanarArm((1.0, 1.0, 1.0))
    loop = Circle((0.0, 2.0), 1.0)
    res = track_pinv(arm, loop, entry_for(arm, loop, [1.0, 0.3, -0.5]), points=360, engine=engine)
    assert res.status in {"no_convergence", "singular_jacobian", "joint_jump"}
    assert "s = " in res.reason
    assert 0.24 <= res.failed_sample / 360 <= 0.27
    assert f"s = {res.failed_sample / 360:.4f}" in res.reason
    assert np.isnan(res.length) and np.isnan(res.closure)
    assert np.all(np.isnan(res.path[res.failed_sample :]))
    assert np.all(np.isfinite(res.path[: res.failed_sample]))


@pytest.mark.parametrize("engine", ENGINES)
def test_tiny_jump_bound_gives_joint_jump(engine: str) -> None:
    res = track_pinv(PlanarArm((1.0, 1.0, 1.0)), LOOP, ENTRY3, points=360, jump_bound=1e-3, engine=engine)
    assert res.status == "joint_jump"
    assert res.failed_sample == 1
    assert "s = 0.0028" in res.reason and "bound 0.001" in res.reason


@pytest.mark.parametrize("engine", ENGINES)
def test_one_newton_step_gives_no_convergence(engine: str) -> None:
    res = track_pinv(PlanarArm((1.0, 1.0, 1.0)), LOOP, ENTRY3, points=360, max_newton=1, engine=engine)
    assert res.status == "no_convergence"
    assert "s = 0.0028" in res.reason and "residual" in res.reason


@pytest.mark.parametrize("engine", ENGINES)
def test_augmenting_row_in_the_row_space_of_J_is_singular(engine: str) -> None:
    arm = PlanarArm((1.0, 1.0, 1.0))
    q0 = track_pinv(arm, LOOP, ENTRY3, points=3).q_init
    row = arm.jacobian(q0)[:1]
    aug = Augmentation(LinearFamily(), row / np.linalg.norm(row))
    res = track_augmented(arm, LOOP, q0, aug, points=90, engine=engine)
    assert res.status == "singular_augmented_jacobian"
    assert res.failed_sample == 0 and "s = 0.0000" in res.reason
    assert "singular value" in res.reason


def test_a_failed_entry_does_not_stop_the_batch() -> None:
    arm = PlanarArm((1.0, 1.0, 1.0))
    q0 = track_pinv(arm, LOOP, ENTRY3, points=3).q_init
    row = arm.jacobian(q0)[:1]
    good, _ = fit_augmentation(arm, q0[None], "linear")
    coeffs = np.stack([good.coefficients, row / np.linalg.norm(row)])
    res = track_augmented(arm, LOOP, np.stack([q0, q0]), Augmentation(LinearFamily(), coeffs), points=90)
    np.testing.assert_array_equal(res.status, ["ok", "singular_augmented_jacobian"])
    assert res[0].closure_deg < 1e-8 and np.isnan(res[1].length)
    assert res[0].reason == "" and "s = " in res[1].reason


# -- q_init handling ------------------------------------------------------------------------------------------
def test_q_init_slightly_off_is_projected_and_reported() -> None:
    arm = PlanarArm((1.0, 1.0, 1.0))
    q_printed = np.deg2rad([51.0, -34.0, -52.0])  # Table 1, rounded: misses x(0) by about 0.004
    miss = np.linalg.norm(arm.fk(q_printed) - LOOP(0.0))
    assert 1e-4 < miss < 0.1
    res = track_pinv(arm, LOOP, q_printed, points=90)
    assert res.status == "ok"
    q_star = res.q_init
    assert np.linalg.norm(arm.fk(q_star) - LOOP(0.0)) < 1e-10
    d = q_star - q_printed
    assert 0 < np.linalg.norm(d) < 0.05
    # the nearest configuration on x(0): the displacement is orthogonal to the self-motion there (first order)
    assert abs(float(null_space_rows(arm.jacobian(q_star))[0] @ d)) < 0.01 * np.linalg.norm(d)
    # the augmented tracker projects in the same way
    aug, _ = fit_augmentation(arm, q_star[None], "linear")
    np.testing.assert_allclose(track_augmented(arm, LOOP, q_printed, aug, points=90).q_init, q_star, atol=1e-12)


def test_q_init_on_x0_is_kept() -> None:
    arm = PlanarArm((1.0, 1.0, 1.0))
    q0 = track_pinv(arm, LOOP, ENTRY3, points=3).q_init
    np.testing.assert_allclose(track_pinv(arm, LOOP, q0, points=90).q_init, q0, atol=1e-14)


@pytest.mark.parametrize("target_miss", [0.05, 0.09, 0.11, 0.2])
def test_q_init_projection_limit_is_0_1_in_task_space(target_miss: float) -> None:
    """§7: a q_init that misses x(0) is projected; one more than 0.1 away (in task space) is bad input."""
    arm = PlanarArm((1.0, 1.0, 1.0))
    q_star = track_pinv(arm, LOOP, ENTRY3, points=3).q_init
    direction = np.linalg.pinv(arm.jacobian(q_star)) @ np.array([0.6, -0.8])
    t = 0.0
    for _ in range(50):  # the step t along J^# v for which the miss is target_miss
        miss = np.linalg.norm(arm.fk(q_star + t * direction) - LOOP(0.0))
        t += target_miss - miss
    q = q_star + t * direction
    miss = float(np.linalg.norm(arm.fk(q) - LOOP(0.0)))
    assert miss == pytest.approx(target_miss, abs=1e-9)
    if target_miss < 0.1:
        res = track_pinv(arm, LOOP, q, points=30)
        assert np.linalg.norm(arm.fk(res.q_init) - LOOP(0.0)) < 1e-10
    else:
        with pytest.raises(InvalidArgumentError) as info:
            track_pinv(arm, LOOP, q, points=30)
        assert info.value.argument == "q_init"


@pytest.mark.parametrize("q", [[0.0, 0.0, 0.0], [51.3, -34.3, -40.0]])
def test_q_init_far_off_raises(q: list[float]) -> None:
    with pytest.raises(InvalidArgumentError) as info:
        track_pinv(PlanarArm((1.0, 1.0, 1.0)), LOOP, np.deg2rad(q), points=90)
    assert info.value.argument == "q_init"
    assert "x(0)" in str(info.value)


@pytest.mark.parametrize(
    "q", [[0.1, 0.2], [[0.1, 0.2, 0.3, 0.4]], [0.1, float("nan"), 0.3], "abc"], ids=["short", "wide", "nan", "text"]
)
def test_bad_q_init_shape_raises(q: object) -> None:
    with pytest.raises(InvalidArgumentError) as info:
        track_pinv(PlanarArm((1.0, 1.0, 1.0)), LOOP, q, points=90)  # type: ignore[arg-type]
    assert info.value.argument == "q_init"


# -- loop checks -------------------------------------------------------------------------------------------
def test_loop_out_of_the_workspace_raises() -> None:
    arm = PlanarArm((1.0, 1.0, 1.0))
    with pytest.raises(InvalidArgumentError) as info:
        track_pinv(arm, Circle((3.5, 0.5), 0.9), ENTRY3, points=90)
    assert info.value.argument == "loop"
    assert "s = 0.0000" in str(info.value)


def test_loop_leaving_the_workspace_partway_raises() -> None:
    arm = PlanarArm((1.0, 1.0, 1.0))
    loop = Circle((0.0, 2.4), 0.9)  # x(0) = (0.9, 2.4) is reachable, (0, 3.3) at s = 1/4 is not
    q0 = entry_for(arm, loop, [1.0, 0.3, -0.5])
    with pytest.raises(InvalidArgumentError) as info:
        track_pinv(arm, loop, q0, points=90)
    assert info.value.argument == "loop"
    first_outside = int(np.argmax(np.linalg.norm(sample_loop(loop, 90), axis=-1) > arm.reach))
    assert f"s = {first_outside / 90:.4f}" in str(info.value)
    assert 0 < first_outside < 90 / 4


def test_loop_with_the_wrong_task_dimension_raises() -> None:
    with pytest.raises(InvalidArgumentError) as info:
        track_pinv(PlanarArm((1.0, 1.0, 1.0)), Circle((1.5, 0.5), 0.9, orientation=0.0), ENTRY3, points=90)
    assert info.value.argument == "loop"


def test_loop_given_as_samples() -> None:
    arm = PlanarArm((1.0, 1.0, 1.0))
    x = sample_loop(LOOP, 90)
    a = track_pinv(arm, x, ENTRY3)
    b = track_pinv(arm, LOOP, ENTRY3, points=90)
    np.testing.assert_allclose(a.path, b.path, atol=1e-13)


@pytest.mark.parametrize(
    ("option", "value"),
    [
        ("points", 2),
        ("xi", 0.0),
        ("tol", -1.0),
        ("max_newton", 0),
        ("jump_bound", 0.0),
        ("singular_tol", -1.0),
        ("engine", "gpu"),
    ],
)
def test_bad_tracker_options_name_the_option(option: str, value: object) -> None:
    with pytest.raises(InvalidArgumentError) as info:
        track_pinv(PlanarArm((1.0, 1.0, 1.0)), LOOP, ENTRY3, **{option: value})  # type: ignore[arg-type]
    assert info.value.argument == option


def test_bad_augmentation_raises(linear_fit4: tuple[PlanarArm, Augmentation, np.ndarray]) -> None:
    arm, aug, q0 = linear_fit4
    with pytest.raises(InvalidArgumentError) as info:
        track_augmented(arm, LOOP, q0, aug.coefficients, points=90)  # type: ignore[arg-type]
    assert info.value.argument == "augmentation"
    with pytest.raises(InvalidArgumentError) as info:
        track_augmented(arm, LOOP, q0, Augmentation(LinearFamily(), aug.coefficients[:1]), points=90)
    assert info.value.argument == "augmentation"


def test_options_are_keyword_only() -> None:
    with pytest.raises(TypeError):
        track_pinv(PlanarArm((1.0, 1.0, 1.0)), LOOP, ENTRY3, 90)  # type: ignore[misc]


# -- pose task -----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("method", ["pinv", "augmented"])
def test_pose_task_tracks_a_circle_with_constant_orientation(method: str) -> None:
    arm = PlanarArm((1.0, 1.0, 1.0, 1.0), task="pose")
    loop = Circle((1.8, 0.6), 0.5, orientation=0.2)
    q0 = entry_for(arm, loop, [0.5, -0.3, -0.3, 0.3])
    if method == "pinv":
        res = track_pinv(arm, loop, q0, points=90)
    else:
        aug, _ = fit_augmentation(arm, track_pinv(arm, loop, q0, points=90).path[:-1], "linear")
        res = track_augmented(arm, loop, q0, aug, points=90)
    assert res.status == "ok", res.reason
    x = arm.fk(res.path)
    np.testing.assert_allclose(np.cos(x[:, 2] - 0.2), 1.0, atol=1e-12)
    np.testing.assert_allclose(x[:, :2], sample_loop(Circle((1.8, 0.6), 0.5), 90), atol=1e-10)
    if method == "augmented":
        assert res.closure_deg < 1e-8
