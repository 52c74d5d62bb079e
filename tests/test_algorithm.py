"""The iterative algorithm of section 4 (Steps 1-7, stop rule eq. 39) ."""

from __future__ import annotations

import inspect

import numpy as np
import pytest

from repik import BatchSolveResult, InvalidArgumentError, SolveResult, solve, solve_many, track_augmented, track_pinv
from repik.algorithm import resample_loop
from repik.augmentation import fit_augmentation
from repik.families import FAMILIES
from repik.loops import Circle, sample_loop
from repik.options import AlgorithmOptions, TrackerOptions
from repik.robots import PlanarArm
from repik.task import project_to_task

LOOP = Circle((1.5, 0.5), 0.9)
ARM3 = PlanarArm((1.0, 1.0, 1.0))
ARM4 = PlanarArm((1.0,) * 4)
ENTRIES3 = np.deg2rad([[51.0, -34.0, -52.0], [-33.8, 86.7, -37.9], [51.3, -34.3, -52.0]])
ENTRY4 = np.deg2rad([72.0, -23.0, -69.0, -40.0])
FAILURES = {"no_convergence", "singular_jacobian", "singular_augmented_jacobian", "joint_jump", "not_closed"}
POINTS = 90


@pytest.fixture(scope="module")
def solved4() -> dict[str, SolveResult]:
    """solve() for the 4-link shortest entry of Table 1, every family, 90 steps."""
    out = {}
    for family in FAMILIES:
        res = solve(ARM4, LOOP, ENTRY4, family=family, points=POINTS)
        assert isinstance(res, SolveResult)
        out[family] = res
    return out


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_history_records_every_iteration(family: str, solved4: dict[str, SolveResult]) -> None:
    res = solved4[family]
    assert res.family == family
    assert len(res.history) == res.iterations >= 2
    assert [h.iteration for h in res.history] == list(range(1, res.iterations + 1))
    assert [h.region_size for h in res.history] == [1] + [100] * (res.iterations - 1)  # A_1 = {q_init}, then N
    for h in res.history:
        assert np.isfinite(h.criterion) and h.criterion >= 0.0
        if h.status == "ok":
            assert np.isfinite(h.length) and h.reason == ""
            assert h.length_deg == pytest.approx(np.rad2deg(h.length))
        else:
            assert h.status in FAILURES and h.reason
    # a single configuration is fitted exactly (eq. 26)
    assert res.history[0].criterion == pytest.approx(0.0, abs=1e-20)


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_stop_rule_eq39_and_the_shortest_loop(family: str, solved4: dict[str, SolveResult]) -> None:
    res = solved4[family]
    delta = np.deg2rad(1e-3)
    lengths = [h.length if h.status == "ok" else np.nan for h in res.history]
    previous = np.inf
    for c, length in enumerate(lengths[:-1]):
        assert previous - length > delta, f"should have stopped at iteration {c + 1}"
        previous = length
    if res.stop_reason == "delta":
        assert previous - lengths[-1] <= delta
    else:
        assert res.stop_reason in {"max_iterations", "tracking failed"}
    assert res.status == "ok"
    assert res.length == pytest.approx(np.nanmin(lengths), abs=0)
    assert res.length_deg == pytest.approx(np.rad2deg(np.nanmin(lengths)))
    assert res.criterion in [h.criterion for h in res.history]


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_result_is_a_closed_loop_of_the_returned_augmentation(family: str, solved4: dict[str, SolveResult]) -> None:
    res = solved4[family]
    assert res.ok and res.closure_deg < 1e-8
    assert res.path.shape == (POINTS + 1, 4)
    x = sample_loop(LOOP, POINTS)
    assert np.max(np.linalg.norm(ARM4.fk(res.path) - x, axis=-1)) < 1e-10
    np.testing.assert_allclose(res.q_init, res.path[0])
    assert res.augmentation.coefficients.shape == (2, FAMILIES[family]().n_features(4))
    # the returned k_add reproduces the returned loop (Step 5 with the returned p*)
    again = track_augmented(ARM4, LOOP, res.q_init, res.augmentation, points=POINTS)
    assert again.status == "ok"
    np.testing.assert_allclose(again.path, res.path, atol=1e-9)
    assert again.length == pytest.approx(res.length, rel=1e-10)


def test_first_iteration_is_the_fit_on_q_init() -> None:
    """Steps 1-5 by hand: fit on A_1 = {q_init}, track with eq. (5); the history's first length is that loop's."""
    res = solve(ARM4, LOOP, ENTRY4, points=POINTS, max_iterations=1)
    assert isinstance(res, SolveResult)
    aug, crit = fit_augmentation(ARM4, res.q_init[None], "linear")
    assert float(crit) == pytest.approx(res.history[0].criterion, abs=1e-20)
    tr = track_augmented(ARM4, LOOP, res.q_init, aug, points=POINTS)
    assert res.history[0].length == pytest.approx(tr.length, rel=1e-12)
    assert res.length == pytest.approx(tr.length, rel=1e-12)
    assert res.iterations == 1 and res.stop_reason == "max_iterations"


def test_second_iteration_fits_the_first_loop() -> None:
    """Step 7: A_2 is the first loop at N equal steps of s; iteration 2 fits it (Step 4) and tracks (Step 5)."""
    one = solve(ARM4, LOOP, ENTRY4, points=POINTS, max_iterations=1)
    two = solve(ARM4, LOOP, ENTRY4, points=POINTS, max_iterations=2, delta=0.0)
    assert isinstance(one, SolveResult) and isinstance(two, SolveResult)
    region = resample_loop(one.path, 100)
    aug, crit = fit_augmentation(ARM4, region, "linear", reference=one.augmentation, max_alignments=0)
    tr = track_augmented(ARM4, LOOP, one.q_init, aug, points=POINTS)
    assert two.history[1].criterion == pytest.approx(float(crit), rel=1e-9)
    assert two.history[1].length == pytest.approx(tr.length, rel=1e-9)


def test_large_delta_stops_after_two_iterations() -> None:
    res = solve(ARM4, LOOP, ENTRY4, points=POINTS, delta=1.0)
    assert isinstance(res, SolveResult)
    assert res.iterations == 2 and res.stop_reason == "delta"
    assert res.length == pytest.approx(min(h.length for h in res.history))


@pytest.mark.parametrize("cap", [1, 2, 3])
def test_max_iterations_is_respected(cap: int) -> None:
    res = solve(ARM4, LOOP, ENTRY4, points=POINTS, delta=0.0, max_iterations=cap)
    assert isinstance(res, SolveResult)
    assert 1 <= res.iterations <= cap
    assert len(res.history) == res.iterations
    if res.iterations == cap:
        assert res.stop_reason in {"max_iterations", "delta"}


def test_defaults_are_documented_in_the_options() -> None:
    tracker, algorithm = TrackerOptions(), AlgorithmOptions()
    assert tracker.points == 360 and tracker.tol == 1e-10
    assert algorithm.region_size == 100
    assert algorithm.delta == pytest.approx(np.deg2rad(1e-3), rel=1e-15)
    assert algorithm.max_iterations >= 1
    for fn in (solve, solve_many):
        params = inspect.signature(fn).parameters
        assert params["family"].default == "linear"
        for name in ("family", "tracker", "algorithm"):
            assert params[name].kind is inspect.Parameter.KEYWORD_ONLY
    doc = inspect.getdoc(solve) or ""
    assert "360" in doc and "100" in doc and "1e-3" in doc


@pytest.mark.parametrize("family", ["linear", "diagonal-quadratic", "harmonic"])
def test_solve_many_equals_solve_entry_by_entry(family: str) -> None:
    batch = solve_many(ARM3, LOOP, ENTRIES3, family=family, points=POINTS)
    assert isinstance(batch, BatchSolveResult)
    assert len(batch) == 3
    assert batch.length.shape == (3,)
    for i in range(3):
        one = solve(ARM3, LOOP, ENTRIES3[i], family=family, points=POINTS)
        assert isinstance(one, SolveResult)
        got = batch[i]
        assert got.status == one.status
        assert got.iterations == one.iterations
        assert got.stop_reason == one.stop_reason
        assert got.length == pytest.approx(one.length, abs=1e-12)
        assert batch.length[i] == pytest.approx(one.length, abs=1e-12)
        np.testing.assert_allclose(got.q_init, one.q_init, atol=1e-14)
        np.testing.assert_allclose(got.path, one.path, atol=1e-9)
        np.testing.assert_allclose(got.augmentation.coefficients, one.augmentation.coefficients, atol=1e-9)
        np.testing.assert_allclose([h.length for h in got.history], [h.length for h in one.history], atol=1e-12)
        np.testing.assert_allclose(
            [h.criterion for h in got.history], [h.criterion for h in one.history], rtol=1e-9, atol=1e-15
        )


def test_keywords_and_options_objects_build_the_same_run() -> None:
    by_keyword = solve(ARM3, LOOP, ENTRIES3[0], points=POINTS, region_size=50, tol=1e-9)
    by_object = solve(
        ARM3,
        LOOP,
        ENTRIES3[0],
        tracker=TrackerOptions(points=POINTS, tol=1e-9),
        algorithm=AlgorithmOptions(region_size=50),
    )
    assert by_keyword.length == by_object.length
    with pytest.raises(InvalidArgumentError) as info:
        solve(ARM3, LOOP, ENTRIES3[0], point=POINTS)
    assert info.value.argument == "point"


def test_solve_takes_one_entry_and_solve_many_a_batch() -> None:
    with pytest.raises(InvalidArgumentError, match="solve_many") as info:
        solve(ARM3, LOOP, ENTRIES3[:2], points=POINTS)
    assert info.value.argument == "q_init"
    res = solve_many(ARM3, LOOP, ENTRIES3[:2], points=POINTS)
    assert isinstance(res, BatchSolveResult)
    assert isinstance(res[1], SolveResult)
    np.testing.assert_array_equal(res.ok, [True, True])
    assert res.closure_deg.shape == (2,)


def test_q_init_is_projected_and_reported() -> None:
    res = solve(ARM3, LOOP, ENTRIES3[0], points=POINTS)
    assert isinstance(res, SolveResult)
    assert np.linalg.norm(ARM3.fk(res.q_init) - LOOP(0.0)) < 1e-10
    assert 0 < np.linalg.norm(res.q_init - ENTRIES3[0]) < 0.05
    np.testing.assert_allclose(res.q_init, track_pinv(ARM3, LOOP, ENTRIES3[0], points=3).q_init, atol=1e-12)


def test_settled_alignment_fits_at_least_as_well() -> None:
    """alignment='settle' alternates alignment and fit to the end: on the same region (iteration 2 fits the
    same first loop either way) its criterion is not larger."""
    a = solve(ARM4, LOOP, ENTRY4, points=POINTS, max_iterations=2, delta=0.0)
    b = solve(ARM4, LOOP, ENTRY4, points=POINTS, max_iterations=2, delta=0.0, alignment="settle")
    assert isinstance(a, SolveResult) and isinstance(b, SolveResult)
    assert a.history[0].length == pytest.approx(b.history[0].length, rel=1e-12)
    assert b.history[1].criterion <= a.history[1].criterion + 1e-12
    assert b.ok and b.closure_deg < 1e-8


def test_resample_loop_is_step7() -> None:
    """A_{c+1} = {q(s_j)}, s_j = j / N, j = 0..N-1 (linear interpolation between samples)."""
    s = np.linspace(0.0, 1.0, 91)
    path = np.stack([0.3 + 2.0 * s, -1.0 + 0.5 * s, 4.0 * s], axis=-1)  # linear in s: interpolation is exact
    region = resample_loop(path, 100)
    sj = np.arange(100) / 100
    np.testing.assert_allclose(region, np.stack([0.3 + 2.0 * sj, -1.0 + 0.5 * sj, 4.0 * sj], axis=-1), atol=1e-14)
    batch = resample_loop(np.stack([path, 2 * path]), 7)
    assert batch.shape == (2, 7, 3)
    np.testing.assert_allclose(batch[1], 2 * resample_loop(path, 7), atol=1e-14)


@pytest.mark.parametrize(
    ("kwargs", "argument"),
    [
        ({"family": "cubic"}, "family"),
        ({"region_size": 0}, "region_size"),
        ({"max_iterations": 0}, "max_iterations"),
        ({"delta": -1.0}, "delta"),
        ({"alignment": "sideways"}, "alignment"),
        ({"points": 1}, "points"),
        ({"engine": "gpu"}, "engine"),
    ],
)
def test_bad_solve_arguments_name_the_argument(kwargs: dict[str, object], argument: str) -> None:
    with pytest.raises(InvalidArgumentError) as info:
        solve(ARM3, LOOP, ENTRIES3[0], **kwargs)  # type: ignore[arg-type]
    assert info.value.argument == argument


def test_solve_many_needs_a_batch_and_a_redundant_robot() -> None:
    with pytest.raises(InvalidArgumentError) as info:
        solve_many(ARM3, LOOP, ENTRIES3[0], points=POINTS)
    assert info.value.argument == "q_inits"
    with pytest.raises(InvalidArgumentError) as info:
        solve_many(ARM3, LOOP, np.zeros((0, 3)), points=POINTS)
    assert info.value.argument == "q_inits"
    with pytest.raises(InvalidArgumentError) as info:
        solve(PlanarArm((1.0, 1.0)), Circle((1.0, 0.5), 0.3), [0.3, 0.4])
    assert info.value.argument == "robot"
    with pytest.raises(InvalidArgumentError) as info:
        solve(ARM3, LOOP, np.zeros(3), points=POINTS)
    assert info.value.argument == "q_init"


@pytest.mark.parametrize("family", ["linear", "quadratic"])
def test_a_failing_entry_is_a_status(family: str) -> None:
    """A loop that runs near the stretched arm: the augmented Newton fails at an algorithmic singularity; solve
    returns an honest status, it does not raise."""
    loop = Circle((0.0, 2.0), 1.0)
    q0, converged = project_to_task(ARM3, np.array([1.0, 0.3, -0.5]), loop(0.0))
    assert bool(converged)
    res = solve(ARM3, loop, q0, points=360, family=family)
    assert isinstance(res, SolveResult)
    assert not res.ok
    assert res.status in FAILURES
    assert "s = " in res.reason
    assert res.stop_reason.startswith("tracking failed")
    assert res.iterations == len(res.history) == 1
    assert res.history[0].status == res.status
    assert np.isnan(res.length)
    np.testing.assert_allclose(res.q_init, q0, atol=1e-12)  # the entry is still reported
