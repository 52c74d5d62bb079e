"""Entries drawn inside the joint limits: the bounded projection (r >= 2) and the traced curve (r = 1)."""

from __future__ import annotations

import numpy as np
import pytest

from repik.entry import random_entries, search
from repik.entry.bounded import project_within_limits
from repik.entry.curve import trace_curves
from repik.entry.manifold import joint_limit_arrays, limited_entries, periodic_joints
from repik.loops import Circle
from repik.robots import PlanarArm
from repik.robots.urdf import UrdfArm, packaged_urdf

CIRCLE = Circle((1.5, 0.5), 0.9)
X0 = CIRCLE(0.0)
LIMITS = ((-2.0, -2.5, -2.5), (2.0, 2.5, 2.5))


def _panda() -> tuple[UrdfArm, np.ndarray]:
    arm = UrdfArm(packaged_urdf("panda"), "panda_link8")
    q0 = np.deg2rad([0.0, -45.0, 0.0, -135.0, 0.0, 90.0, 45.0])
    return arm, arm.fk(q0) + np.array([0.0, 0.05, 0.0])


def test_bounded_projection_reaches_x0_inside_the_limits() -> None:
    arm, x0 = _panda()
    lo, hi = joint_limit_arrays(arm, None)
    q = np.random.default_rng(0).uniform(lo, hi, size=(60, arm.n))
    qp, ok = project_within_limits(arm, q, x0, lo, hi)
    assert ok.sum() >= 40  # most draws; the plain projection leaves the limits for most (below)
    assert np.all((qp >= lo) & (qp <= hi))
    err = np.linalg.norm(arm.task_error(x0, arm.fk(qp[ok])), axis=-1)
    assert np.max(err) < 1e-10
    plain = random_entries(arm, x0, samples=60, seed=0).q
    assert np.mean(arm.within_limits(plain)) < 0.5


def test_limited_entries_keep_the_margin_and_say_how() -> None:
    arm, x0 = _panda()
    lo, hi = joint_limit_arrays(arm, None)
    found = limited_entries(arm, x0, samples=40, seed=1)
    assert found.method == "bounded projection" and found.info["draws"] == 40
    assert len(found) >= 20
    span = hi - lo
    assert np.all(found.q >= lo + 0.1 * span - 1e-12) and np.all(found.q <= hi - 0.1 * span + 1e-12)


def test_curve_of_a_three_link_arm_is_traced_with_every_branch() -> None:
    arm = PlanarArm((1.0, 1.0, 1.0), joint_limits=LIMITS)
    found = limited_entries(arm, X0, samples=120, seed=0)
    assert found.method == "continuation"
    assert found.info["branches"] >= 1 and found.info["arc_length_deg"] > 0
    lo, hi = joint_limit_arrays(arm, None)
    q = found.q
    np.testing.assert_allclose(arm.fk(q), np.broadcast_to(X0, q.shape[:-1] + (2,)), atol=1e-9)
    assert np.all((q >= lo) & (q <= hi))
    # every configuration of the manifold inside the limits (plain projected draws) lies near the entries
    plain = random_entries(arm, X0, samples=400, seed=7).q
    plain = plain[np.all((plain >= lo) & (plain <= hi), axis=-1)]
    gap = np.min(np.max(np.abs(plain[:, None, :] - q[None, :, :]), axis=-1), axis=-1)
    spacing = np.deg2rad(found.info["arc_length_deg"]) / len(q)
    assert np.max(gap) < 2.0 * spacing


def test_unlimited_curve_closes_on_itself() -> None:
    arm = PlanarArm((1.0, 1.0, 1.0))
    seed = random_entries(arm, X0, samples=5, seed=0).q[:1]
    box = (np.full(3, -np.inf), np.full(3, np.inf), periodic_joints(arm))
    arcs = trace_curves(arm, X0, seed, box, step=np.deg2rad(2.0))
    assert arcs.branches == 1
    piece = arcs.pieces[0]
    d = piece[0] - piece[-1]
    assert np.max(np.abs((d + np.pi) % (2 * np.pi) - np.pi)) < np.deg2rad(4.0)  # back where it started


@pytest.mark.slow
def test_search_on_the_panda_tracks_most_candidates() -> None:
    arm, x0 = _panda()
    from repik.loops import Circle3D

    loop = Circle3D(center=tuple(x0 - np.array([0.1, 0.0, 0.0])), normal=(0.0, 0.0, 1.0), radius=0.1)
    res = search(arm, loop, samples=40, refine=0)
    assert res.sampling["method"] == "bounded projection" and res.sampling["draws"] == 40
    assert res.accepted >= 20 and res.passed >= 1


@pytest.mark.parametrize("which", ["planar position", "panda pose", "panda tool-axis"])
def test_compiled_walk_gives_the_arcs_of_the_numpy_walk(which: str) -> None:
    """The compiled continuation (one kernel call per seed) against the numpy one (a few numpy calls per step):
    the same arcs, point for point, for open arcs (ends at the limits) and closed ones (the walks meet)."""
    from repik.entry.curve import _apart, _walk, walk_numpy

    if which == "planar position":
        arm, x0 = PlanarArm((1.0, 1.0, 1.0), joint_limits=LIMITS), X0
    else:
        task = which.split()[1]
        arm = UrdfArm(packaged_urdf("panda"), "panda_link8", task=task)
        x0 = arm.fk(np.deg2rad([0.0, -45.0, 0.0, -135.0, 0.0, 90.0, 45.0]))
    lo, hi = joint_limit_arrays(arm, None)
    per = periodic_joints(arm)
    found = limited_entries(arm, x0, samples=60, seed=2)
    step = np.deg2rad(4.0)
    seeds = _apart(found.q, 6, 10 * step, per)
    fast, slow = _walk(arm, x0, seeds, (lo, hi, per), step), walk_numpy(arm, x0, seeds, (lo, hi, per), step)
    assert len(fast) == len(slow) == len(seeds)
    assert sum(len(a) for a in fast) > 3 * len(seeds)  # arcs, not single points
    for a, b in zip(fast, slow, strict=True):
        assert a.shape == b.shape
        np.testing.assert_allclose(a, b, atol=1e-9)
    err = np.linalg.norm(arm.task_error(x0, arm.fk(np.concatenate(fast))), axis=-1)
    assert np.max(err) < 1e-10
