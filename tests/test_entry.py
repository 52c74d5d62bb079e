"""Entry configurations, acceptability and entry search."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from repik import InvalidArgumentError, SearchOptions, solve, solve_many
from repik.entry import (
    EntrySet,
    check_configurations,
    check_paths,
    dedupe,
    given_entries,
    grid_entries,
    random_entries,
    search,
    segment_distances,
)
from repik.loops import Circle
from repik.robots import PlanarArm

CIRCLE = Circle((1.5, 0.5), 0.9)
X0 = CIRCLE(0.0)


@pytest.mark.parametrize(("n", "step", "generated"), [(3, 2.5, 288), (4, 20.0, 648), (5, 36.0, 2000)])
def test_grid_counts_match_table3_and_reach_x0(n: int, step: float, generated: int) -> None:
    arm = PlanarArm((1.0,) * n)
    entries = grid_entries(arm, X0, step_deg=step)
    assert entries.generated == generated
    assert 0 < len(entries) <= generated
    np.testing.assert_allclose(arm.fk(entries.q), np.broadcast_to(X0, (len(entries), 2)), atol=1e-12)


def test_grid_has_both_elbow_branches() -> None:
    arm = PlanarArm((1.0, 1.0, 1.0))
    q = grid_entries(arm, X0, step_deg=10.0).q
    q1 = np.round(np.rad2deg(q[:, 0]), 6)
    # for a reachable q1 the two branches share q1 and have opposite last angles
    shared = [v for v in np.unique(q1) if np.sum(q1 == v) == 2]
    assert shared
    pair = q[q1 == shared[0]]
    np.testing.assert_allclose(pair[0, 2], -pair[1, 2], atol=1e-12)


def test_grid_pose_task_reaches_orientation() -> None:
    arm = PlanarArm((1.0,) * 5, task="pose")
    x0 = np.array([2.0, 0.5, 0.3])
    entries = grid_entries(arm, x0, step_deg=45.0)
    assert len(entries) > 0
    err = arm.task_error(x0, arm.fk(entries.q))
    assert np.max(np.abs(err)) < 1e-12


def test_grid_rejects_non_planar_robot() -> None:
    with pytest.raises(InvalidArgumentError, match="arm"):
        grid_entries(object(), X0)  # type: ignore[arg-type]


def test_random_entries_reach_x0_and_are_deterministic() -> None:
    arm = PlanarArm((1.0,) * 4)
    a = random_entries(arm, X0, samples=50, seed=3)
    b = random_entries(arm, X0, samples=50, seed=3)
    assert a.generated == 50
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_allclose(arm.fk(a.q), np.broadcast_to(X0, (len(a), 2)), atol=1e-9)
    assert np.all(np.abs(a.q) <= np.pi)


def test_random_entries_zero_samples_is_bad_input() -> None:
    with pytest.raises(InvalidArgumentError, match="samples"):
        random_entries(PlanarArm((1.0,) * 3), X0, samples=0)


@given(st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3), st.integers(-2, 2))
@settings(max_examples=40, deadline=None)
def test_dedupe_modulo_two_pi(q: list[float], turns: int) -> None:
    base = np.array(q)
    other = base + np.array([2 * np.pi * turns, 0.0, 0.0])
    out = dedupe(np.stack([base, other, base + 0.5]))
    assert len(out) == 2


def test_dedupe_direct_and_k_d_tree_agree(monkeypatch: pytest.MonkeyPatch) -> None:
    """The direct comparison of every pair (small sets) and the periodic k-d tree (large ones) keep the same
    configurations: duplicates within the tolerance, a full turn apart on periodic joints, chains of them."""
    import repik.entry.manifold as manifold

    rng = np.random.default_rng(5)
    q = rng.uniform(-np.pi, np.pi, size=(200, 4))
    near = q[rng.integers(0, 200, 80)] + rng.uniform(-2e-7, 2e-7, size=(80, 4))
    near[:20, 1] += 2 * np.pi  # a full turn away on a joint
    q = np.concatenate([q, near])[rng.permutation(280)]
    for per in (None, np.array([True, True, False, True])):
        direct = dedupe(q, periodic=per)
        monkeypatch.setattr(manifold, "DIRECT_DEDUPE", 0)
        tree = dedupe(q, periodic=per)
        monkeypatch.undo()
        np.testing.assert_array_equal(direct, tree)
        assert len(direct) < len(q)
    assert len(dedupe(q)) == 200


def test_given_entries_are_projected_and_far_ones_rejected() -> None:
    arm = PlanarArm((1.0, 1.0, 1.0))
    e = given_entries(arm, X0, np.deg2rad([[51, -34, -52]]))
    assert isinstance(e, EntrySet)
    assert np.linalg.norm(arm.fk(e.q[0]) - X0) < 1e-10
    with pytest.raises(InvalidArgumentError, match="q_init"):
        given_entries(arm, X0, np.zeros((1, 3)))


def test_segment_distances_crossing_and_apart() -> None:
    # a zig-zag whose first and third links cross
    p = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, -1.0]])
    d, pairs = segment_distances(p)
    assert pairs.tolist() == [[0, 2]]
    assert d[0] == 0.0
    straight = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0]])
    d2, _ = segment_distances(straight)
    np.testing.assert_allclose(d2, [1.0])


def test_self_collision_of_a_folded_arm() -> None:
    arm = PlanarArm((1.0, 1.0, 1.0, 1.0))
    folded = np.deg2rad([0.0, 170.0, 170.0, 0.0])  # link 3 folds back across link 1
    straight = np.zeros(4)
    ok, why = check_configurations(arm, np.stack([folded, straight]))
    assert ok.tolist() == [False, True]
    assert "links 1 and 3 intersect" in why[0]


def test_joint_limits_name_the_joint() -> None:
    arm = PlanarArm((1.0, 1.0, 1.0), joint_limits=(-np.deg2rad(90), np.deg2rad(90)))
    ok, why = check_configurations(arm, np.deg2rad([[10, 100, 0], [10, 10, 0]]))
    assert ok.tolist() == [False, True]
    assert why[0].startswith("joint 2")


def test_check_paths_reports_where() -> None:
    arm = PlanarArm((1.0, 1.0, 1.0))
    path = np.zeros((1, 11, 3))
    path[0, 6] = np.deg2rad([0, 100, 0])
    ok, why = check_paths(arm, path, joint_limits=(-1.0, 1.0))
    assert not ok[0]
    assert "s = 0.6000" in why[0]


def test_solve_many_equals_solve_one_by_one() -> None:
    arm = PlanarArm((1.0,) * 4)
    entries = random_entries(arm, X0, samples=12, seed=1).q
    batch = solve_many(arm, CIRCLE, entries, points=120)
    for i, q in enumerate(entries):
        single = solve(arm, CIRCLE, q, points=120)
        assert single.status == batch[i].status
        assert single.iterations == batch[i].iterations
        if single.ok:
            assert abs(single.length - batch[i].length) < 1e-9
            np.testing.assert_allclose(single.path, batch[i].path, atol=1e-9)


@pytest.mark.slow
def test_search_counts_and_refinement_on_three_links() -> None:
    arm = PlanarArm((1.0, 1.0, 1.0))
    res = search(arm, CIRCLE, samples=60, seed=0, refine=2, refine_rounds=10, points=180)
    assert res.passed <= res.accepted <= res.generated == 60
    assert res.best is not None and res.worst is not None
    assert res.best.length_deg <= res.worst.length_deg
    finite = res.lengths[np.isfinite(res.lengths)]
    assert res.best.length_deg <= np.rad2deg(finite.min()) + 1e-9
    assert res.best.closure_deg < 1e-8
    assert np.linalg.norm(arm.fk(res.best.q_init) - X0) < 1e-9


def test_search_rejects_unreachable_loop_and_empty_set() -> None:
    arm = PlanarArm((1.0, 1.0, 1.0))
    with pytest.raises(InvalidArgumentError, match="loop"):
        search(arm, Circle((3.0, 0.0), 0.5), samples=5)
    with pytest.raises(InvalidArgumentError, match="entries"):
        search(arm, CIRCLE, entries=EntrySet(np.zeros((0, 3)), 0, "given"))
    with pytest.raises(InvalidArgumentError, match="samples"):
        search(arm, CIRCLE, samples=0)


@pytest.mark.slow
def test_search_five_links_beats_the_paper() -> None:
    """Default settings reach <= 139 deg (the paper's best), aim 134."""
    res = search(PlanarArm((1.0,) * 5), CIRCLE)
    assert res.best is not None
    assert res.best.length_deg <= 139.0
    assert res.best.closure_deg <= 1e-8


@pytest.mark.slow
def test_search_on_cycle_time() -> None:
    """The objective "cycle-time" ranks entries by their time-optimal periodic cycle (unit rate limits for the
    planar arm); the shortest loop (refined on length) is reported too, and it is not the fastest here."""
    from repik.trajectory import cycle_times

    arm = PlanarArm((1.0, 1.0, 1.0))
    unit = {"vmax": 1.0, "amax": 1.0}
    res = search(arm, CIRCLE, samples=60, seed=0, refine=2, refine_rounds=10, points=180, objective="cycle-time",
                 timing=unit)  # fmt: skip
    assert res.objective == "cycle-time" and res.best is not None and res.shortest is not None
    ok = np.isfinite(res.values)
    assert ok.sum() == res.passed > 0
    np.testing.assert_array_equal(np.isfinite(res.lengths), ok)
    k = int(np.flatnonzero(ok)[0])
    assert res.values[k] == pytest.approx(float(cycle_times(arm, res.batch.track.path[k], **unit)), rel=1e-12)
    best_t, shortest_t = cycle_times(arm, np.stack([res.best.path, res.shortest.path]), **unit)
    assert best_t <= np.nanmin(res.values) + 1e-12
    assert best_t < shortest_t and res.shortest.length < res.best.length
    assert "best_cycle_time_s" in res.refinement[-1]
    length_only = search(arm, CIRCLE, samples=60, seed=0, refine=2, refine_rounds=10, points=180)
    assert length_only.shortest is length_only.best
    assert length_only.best.length == pytest.approx(res.shortest.length, rel=1e-9)


def test_search_objective_and_limits_are_checked_first() -> None:
    arm = PlanarArm((1.0, 1.0, 1.0))
    with pytest.raises(InvalidArgumentError) as err:
        search(arm, CIRCLE, samples=5, objective="speed")
    assert err.value.argument == "objective"
    with pytest.raises(InvalidArgumentError) as err:
        search(arm, CIRCLE, samples=5, objective="cycle-time", timing={"vmax": [1.0, 2.0]})
    assert err.value.argument == "vmax"
    with pytest.raises(InvalidArgumentError) as err:
        search(arm, CIRCLE, samples=5, objective="cycle-time", timing={"speed": 1.0})
    assert err.value.argument == "timing"


def test_search_options_object_and_keywords_give_the_same_search() -> None:
    arm = PlanarArm((1.0, 1.0, 1.0))
    opts = SearchOptions(samples=12, seed=3, refine=0)
    by_object = search(arm, CIRCLE, options=opts, points=90)
    by_keywords = search(arm, CIRCLE, samples=12, seed=3, refine=0, points=90)
    np.testing.assert_array_equal(by_object.entries, by_keywords.entries)
    np.testing.assert_array_equal(by_object.lengths, by_keywords.lengths)
    # a keyword overrides the object's field; the object itself is frozen
    assert search(arm, CIRCLE, options=opts, samples=6, points=90).generated <= 6
    with pytest.raises(dataclasses.FrozenInstanceError):
        opts.samples = 5  # type: ignore[misc]  # assigning to a frozen field is what is tested


def test_search_options_are_checked_and_named() -> None:
    arm = PlanarArm((1.0, 1.0, 1.0))
    for kwargs, name in [
        ({"samples": 0}, "samples"),
        ({"refine_step_deg": -1.0}, "refine_step_deg"),
        ({"method": "sobol"}, "method"),
        ({"polish": True, "objective": "cycle-time"}, "polish"),
        ({"timing": 3.0}, "timing"),
    ]:
        with pytest.raises(InvalidArgumentError) as err:
            SearchOptions(**kwargs)
        assert err.value.argument == name
    with pytest.raises(InvalidArgumentError) as err:
        search(arm, CIRCLE, sampels=5)
    assert err.value.argument == "sampels" and "samples" in err.value.message
    with pytest.raises(InvalidArgumentError) as err:
        search(arm, CIRCLE, options={"samples": 5})  # type: ignore[arg-type]  # a dict in place of the object
    assert err.value.argument == "options"


def test_search_checks_the_motion_between_samples_on_the_loops_it_returns() -> None:
    """The candidates are ranked with their samples checked; the loops returned are checked between samples
    too, best first: a candidate that fails there is dropped with its status and reason (the 3-link arm on
    this circle has such candidates), and every loop returned passes the full self-collision check."""
    from repik.constraints import SelfCollision, check_all

    arm = PlanarArm((1.0, 1.0, 1.0))
    res = search(arm, CIRCLE, samples=60, seed=0, refine=0, points=180)
    info = res.between_samples
    assert info["deferred"] and info["checked"] >= 2 and res.best is not None and res.worst is not None
    full = SelfCollision(arm)
    for loop in (res.best, res.worst):
        assert str(check_all([full], loop.path).arrays()["status"][()]) == "ok"
    # the candidates that failed between their samples: not counted as passed, their reason says where
    dropped = [r for s, r in zip(res.status, res.reason, strict=True) if s == "self_collision" and "between" in str(r)]
    assert len(dropped) == info["failed"] > 0
    assert res.passed == int(np.sum(np.isfinite(res.values)))
    # the best loop is the shortest of the candidates that pass the full check
    ok = np.isfinite(res.lengths)
    assert res.best.length == pytest.approx(float(np.min(res.lengths[ok])), rel=1e-12)
