"""The collision check's broad phase: closed-form distances, bounding capsules, and the bounds built on them
(never above the exact distance), the motion bounds between samples, the separation bounds from coal's
directions, and how few exact queries remain."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from repik import track_pinv
from repik.constraints import Box, Capsule, Obstacles, SelfCollision, Sphere
from repik.loops import Circle3D
from repik.robots import UrdfArm
from repik.robots.capsules import (
    bounding_capsule,
    point_segment_distance,
    segment_box_distance,
    segment_distance,
    shape_capsule,
    shape_support,
)
from repik.robots.geometry import CollisionGeometry
from repik.robots.sweep import lower_bounds, obstacle_frames

coords = st.floats(-2.0, 2.0, allow_nan=False, allow_infinity=False)
points3 = arrays(np.float64, (3,), elements=coords)
GRID = np.linspace(0.0, 1.0, 401)


def _on(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a + GRID[:, None] * (b - a)


@settings(max_examples=200, deadline=None)
@example(  # nearly parallel, sharing an end point: once found 4.5e-9 instead of 0
    np.array([1.0, 0.0, 0.0]), np.zeros(3), np.zeros(3), np.array([1.0, 3.15475087e-09, 3.15475087e-09]), "free"
)
@given(
    points3, points3, points3, points3, st.sampled_from(["free", "point1", "point2", "parallel", "nearly parallel"])
)
def test_segment_distance_is_the_minimum_over_both_segments(p1, q1, p2, q2, case):
    if case == "point1":
        q1 = p1.copy()
    elif case == "point2":
        q2 = p2.copy()
    elif case == "parallel":
        q2 = p2 + 0.7 * (q1 - p1)
    elif case == "nearly parallel":
        q2 = p2 + 0.7 * (q1 - p1) + 1e-7 * (p2 - q1)
    d = float(segment_distance(p1, q1, p2, q2))
    grid = np.min(np.linalg.norm(_on(p1, q1)[:, None] - _on(p2, q2)[None], axis=-1))
    step = GRID[1] * (np.linalg.norm(q1 - p1) + np.linalg.norm(q2 - p2))
    assert d <= grid + 1e-9  # attained (never above a pair of points on the segments, but for rounding)
    assert d >= grid - step  # nothing closer between the grid points (the distance is Lipschitz)
    assert float(point_segment_distance(p1, p2, q2)) == pytest.approx(float(segment_distance(p1, p1, p2, q2)))


@settings(max_examples=200, deadline=None)
@given(points3, points3, arrays(np.float64, (3,), elements=st.floats(0.0, 1.0)))
def test_segment_box_distance_is_the_minimum_along_the_segment(a, b, half):
    d = float(segment_box_distance(a, b, half))
    x = _on(a, b)
    along = np.linalg.norm(np.maximum(np.abs(x) - half, 0.0), axis=-1)
    assert d <= along.min() + 1e-12
    assert d >= along.min() - GRID[1] * np.linalg.norm(b - a)


def test_distances_broadcast_over_batches():
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=(4, 5, 3)), rng.normal(size=(4, 5, 3))
    c = rng.normal(size=3)
    d = segment_distance(a, b, c, c + 1.0)
    assert d.shape == (4, 5)
    assert d[2, 3] == pytest.approx(float(segment_distance(a[2, 3], b[2, 3], c, c + 1.0)))
    assert segment_box_distance(a, b, [0.1, 0.2, 0.3]).shape == (4, 5)


@settings(max_examples=50, deadline=None)
@given(st.integers(1, 40).flatmap(lambda n: arrays(np.float64, (n, 3), elements=coords)), st.floats(0.0, 0.3))
def test_bounding_capsule_contains_its_points(points, margin):
    cap = bounding_capsule(points, margin)
    assert cap.contains(points, margin)
    # no larger than the bounding sphere about the points' box centre, as a capsule of zero length
    centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
    sphere = float(np.max(np.linalg.norm(points - centre, axis=1))) + margin
    assert cap.volume <= 4.0 / 3.0 * np.pi * sphere**3 * (1 + 1e-6)


def test_shape_capsules_contain_the_shapes():
    import coal

    rng = np.random.default_rng(1)
    u = rng.normal(size=(4000, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    box = coal.Box(0.2, 0.1, 0.4)
    corners = np.array([[x, y, z] for x in (-0.1, 0.1) for y in (-0.05, 0.05) for z in (-0.2, 0.2)])
    assert shape_capsule(box).contains(corners)
    assert shape_capsule(coal.Sphere(0.3)).contains(np.zeros((1, 3)), margin=0.3)
    cap = coal.Capsule(0.05, 0.4)  # radius, length
    assert shape_capsule(cap).contains(np.array([[0, 0, -0.2], [0, 0, 0.2]]), margin=0.05)
    cyl = coal.Cylinder(0.1, 0.3)
    ang = np.linspace(0, 2 * np.pi, 3601)
    rim = np.concatenate(
        [np.stack([0.1 * np.cos(ang), 0.1 * np.sin(ang), np.full_like(ang, z)], 1) for z in (-0.15, 0.15)]
    )
    assert shape_capsule(cyl).contains(rim)
    assert shape_capsule(cyl).radius < 0.1 * 1.01  # the rim's margin is small
    pts = rng.normal(size=(60, 3)) * [0.02, 0.03, 0.2]
    vertices = coal.StdVec_Vec3s()
    for p in pts:
        vertices.append(p)
    hull = coal.Convex.convexHull(vertices, False, None)
    assert shape_capsule(hull).contains(pts)


def test_support_sets_reach_as_far_as_the_shapes():
    """Along any direction a shape reaches no farther than its support set (points and radius) says, and a
    primitive's support set reaches exactly as far (sampled surfaces)."""
    import coal

    rng = np.random.default_rng(2)
    n = rng.normal(size=(500, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    ang = np.linspace(0, 2 * np.pi, 721)
    disc = np.stack([np.cos(ang), np.sin(ang), np.zeros_like(ang)], 1)
    sphere_pts = rng.normal(size=(4000, 3))
    sphere_pts /= np.linalg.norm(sphere_pts, axis=1, keepdims=True)
    surfaces = {
        "box": (coal.Box(0.2, 0.1, 0.4), np.array([[x, y, z] for x in (-0.1, 0.1) for y in (-0.05, 0.05)
                                                    for z in (-0.2, 0.2)])),
        "sphere": (coal.Sphere(0.3), 0.3 * sphere_pts),
        "capsule": (coal.Capsule(0.05, 0.4), np.concatenate([0.05 * sphere_pts + [0, 0, z] for z in (-0.2, 0.2)])),
        "cylinder": (coal.Cylinder(0.1, 0.3), np.concatenate([0.1 * disc + [0, 0, z] for z in (-0.15, 0.15)])),
    }  # fmt: skip
    for name, (shape, surface) in surfaces.items():
        pts, radius = shape_support(shape)
        reach = np.max(n @ pts.T, axis=1) + radius
        true = np.max(n @ surface.T, axis=1)
        assert np.all(true <= reach + 1e-12), name
        if name != "cylinder":  # (a cylinder's set is its capsule: it reaches farther past the rims)
            assert np.max(reach - true) < 2e-3, name


# -- the Panda of example-robot-data ---------------------------------------------------------------------
READY = np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])
OBSTACLES = [Box((0.4, 0.0, -0.011), (1.0, 1.2, 0.02), rpy_deg=(0.0, 0.0, 20.0), name="table"),
             Capsule((0.2, -0.4, 0.0), (0.2, -0.4, 0.8), 0.06, name="post"),
             Sphere((0.3, 0.0, 0.3), 0.05, name="ball")]  # fmt: skip


@pytest.fixture(scope="module")
def panda(panda_files: tuple[Path, Path, Path]):
    urdf, srdf, _ = panda_files
    arm = UrdfArm(urdf, "panda_hand_tcp")
    return arm, CollisionGeometry(arm, srdf=srdf)


def _random_path(arm, seed: int, samples: int = 60) -> np.ndarray:
    rng = np.random.default_rng(seed)
    lo, hi = arm.joint_limits
    a, b = rng.uniform(lo, hi), rng.uniform(lo, hi)
    return np.linspace(a, b, samples)


def test_panda_capsules_contain_the_hulls(panda):
    _, geo = panda
    for obj in geo.geometry_model.geometryObjects:
        g = obj.geometry
        pts = np.asarray(g.points()) if hasattr(g, "points") else None
        if pts is not None:
            assert shape_capsule(g).contains(pts), obj.name


def _below(lb: np.ndarray, exact: np.ndarray) -> None:
    """Where the bodies are apart the bound is at most their distance; where they touch it is not positive
    (a penetration may be deeper than the bound says, and every such cell is queried exactly)."""
    assert np.all(np.where(exact > 0.0, lb <= exact, lb <= 0.0)), float(np.max(lb - np.maximum(exact, 0.0)))


def test_panda_bounds_never_exceed_the_exact_distance(panda):
    arm, geo = panda
    sc = SelfCollision(arm, geometry=geo)
    ob = Obstacles(arm, OBSTACLES, geometry=geo)
    for seed in range(4):
        q = _random_path(arm, seed, samples=25)
        sw = geo.sweep(q)
        exact = geo.distances(sc._gm, q)
        _below(lower_bounds(sw, sc._ia, sc._ib), exact)
        exact = geo.distances(ob._gm, q)
        _below(lower_bounds(sw, ob._ig, -1 - ob._io, obstacle_frames(OBSTACLES, geo.world_base)), exact)
        assert (exact < 0).any() and (exact > 0).any()  # both cases met


def test_panda_separation_bounds_never_exceed_the_exact_distance(panda):
    """A direction coal found at one sample, held in the frame of one body of the pair, bounds the pair's
    signed distance at every other sample (apart or penetrating), and at its own sample it is the distance."""
    from repik.constraints.bounded import ExactDistances, _separation
    from repik.constraints.collision import _support_bodies

    arm, geo = panda
    sc = SelfCollision(arm, geometry=geo)
    ob = Obstacles(arm, OBSTACLES, geometry=geo)
    checks = [
        (sc._gm, _support_bodies(geo, np.stack([sc._ia, sc._ib], axis=1))),
        (ob._gm, _support_bodies(geo, np.stack([ob._ig, geo.robot_objects + ob._io], axis=1), OBSTACLES)),
    ]
    rng = np.random.default_rng(7)
    penetrating = 0
    for seed in range(4):
        q = _random_path(arm, seed, samples=25)
        sw = geo.sweep(q)
        for gm, bodies in checks:
            exact = ExactDistances(arm.model, gm, sw.pinocchio_q, normals=True)
            S, P = exact.values.shape
            kn = rng.integers(0, S, size=P)
            exact.query(kn[np.argsort(kn)], np.argsort(kn))
            every = geo.distances(gm, q)
            fixed, every_pair = np.full((S, P), np.nan), np.arange(P)
            for j in range(P):
                sep = np.array([_separation(k, j, kn[j], exact.normals, fixed, every_pair, sw.R, sw.p, *bodies)
                                for k in range(S)])  # fmt: skip
                assert np.all(sep <= every[:, j] + 1e-9), (j, float(np.max(sep - every[:, j])))
                if every[kn[j], j] > 1e-3:  # apart: the direction of the witness points is the distance's own
                    assert sep[kn[j]] == pytest.approx(every[kn[j], j], abs=1e-5)  # (GJK stops within its tolerance)
                penetrating += int(np.any(every[:, j] < 0))
    assert penetrating  # pairs that penetrate were met too


def test_panda_motion_bounds_hold_between_samples(panda):
    arm, geo = panda
    sc = SelfCollision(arm, geometry=geo)
    ob = Obstacles(arm, OBSTACLES, geometry=geo)
    for seed in range(3):
        q = _random_path(arm, 10 + seed, samples=40)
        sw = geo.sweep(q)
        change = np.abs(np.diff(geo.distances(sc._gm, q), axis=0))
        assert np.all(change <= sw.pair_motion(sc._ia, sc._ib) + 1e-9)
        change = np.abs(np.diff(geo.distances(ob._gm, q), axis=0))
        assert np.all(change <= sw.motion(ob._ig) + 1e-9)


def test_panda_bounded_check_queries_few_cells(panda):
    """On the docs' example loop the bounds leave few exact queries: a deterministic count, not a timing."""
    import repik.constraints.bounded as bounded

    arm, geo = panda
    loop = Circle3D((0.307, -0.15, 0.437), (1.0, 0.0, 0.0), 0.15)
    path = track_pinv(arm, loop, READY).path
    made = []
    original = bounded.ExactDistances.__init__

    def init(self, *args, **kwargs):
        original(self, *args, **kwargs)
        made.append(self)

    sc = SelfCollision(arm, geometry=geo)
    try:
        bounded.ExactDistances.__init__ = init
        v = sc.check(path)
    finally:
        bounded.ExactDistances.__init__ = original
    counted = [e.queries for e in made]
    cells = path.shape[0] * len(sc.pairs)
    assert v.status == "ok" and v.min_clearance == pytest.approx(np.min(geo.distances(sc._gm, path)), abs=1e-12)
    assert sum(counted) < 0.005 * cells, (sum(counted), cells)


# -- the capsules as the collision geometry (shapes="capsules") ------------------------------------------
def test_panda_capsule_shapes_are_conservative(panda):
    """Capsules contain the hulls: every contact the hulls have, the capsules have, no later, and their
    clearance is never larger."""
    arm, geo = panda
    caps = CollisionGeometry(arm, srdf=geo.srdf, shapes="capsules")
    paths = np.stack([_random_path(arm, 20 + seed, samples=30) for seed in range(6)])
    for make in (lambda g: SelfCollision(arm, geometry=g), lambda g: Obstacles(arm, OBSTACLES, geometry=g)):
        hull, capsule = make(geo).check(paths), make(caps).check(paths)
        assert make(caps).mode == "capsules"
        for b in range(len(paths)):
            if hull.status[b] != "ok":
                assert capsule.status[b] == hull.status[b] and capsule.sample[b] <= hull.sample[b]
            assert capsule.min_clearance[b] <= hull.min_clearance[b] + 1e-12
        assert (capsule.status != "ok").sum() >= (hull.status != "ok").sum()


def test_panda_bounded_check_equals_the_exhaustive_one_on_random_paths(panda):
    """Random paths through the joint limits (some with the NaN tail of a failed run): the status, sample,
    bodies, depth and clearance of the bounded check are those of every pair at every sample."""
    from repik.constraints.bounded import first_contact

    arm, geo = panda
    rng = np.random.default_rng(11)
    folded = np.array([-0.288, 1.045, -1.561, -2.916, -0.553, 0.731, -2.371])  # the hand inside link 1
    paths = np.stack([*(_random_path(arm, 40 + seed, samples=90) for seed in range(6)), np.linspace(READY, folded, 90)])
    for b in (1, 4):
        paths[b, rng.integers(20, 80) :] = np.nan
    for c in (SelfCollision(arm, geometry=geo), Obstacles(arm, OBSTACLES, geometry=geo)):
        v = c.check(paths)
        ref = first_contact(np.stack([geo.distances(c._gm, p) for p in paths]), c.pairs, c.status, "x")
        assert list(v.status) == list(ref[0]) and list(v.sample) == list(ref[2])
        assert [tuple(x) if x is not None else None for x in v.bodies] == list(ref[4])
        np.testing.assert_allclose(v.amount, ref[5], atol=1e-9)
        np.testing.assert_allclose(v.min_clearance, ref[6], atol=1e-9)
        assert len(set(v.status)) == 2  # both outcomes met


def test_fitted_capsules_are_kept_on_disk_and_read_back(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A capsule fitted once is stored (the kernel cache folder) and a later lookup returns it exactly, without
    fitting again; a cache file that cannot be read is ignored (the fit runs, the file is rewritten)."""
    from repik import _fit_cache
    from repik.robots import capsules

    monkeypatch.setattr(_fit_cache, "_file", lambda kind: tmp_path / f"repik-fits-{kind}.json")
    monkeypatch.setattr(_fit_cache, "_LOADED", {})
    pts = np.random.default_rng(4).normal(size=(40, 3)) * (0.3, 0.05, 0.05)
    first = capsules.bounding_capsule(pts, margin=0.01)
    assert (tmp_path / "repik-fits-capsules.json").exists()
    monkeypatch.setattr(_fit_cache, "_LOADED", {})  # a new process: read from the file
    calls: list[int] = []
    fit = capsules._fitted
    monkeypatch.setattr(capsules, "_fitted", lambda p, m: calls.append(1))
    again = capsules.bounding_capsule(pts, margin=0.01)
    assert not calls
    np.testing.assert_array_equal(again.a, first.a)
    np.testing.assert_array_equal(again.b, first.b)
    assert again.radius == first.radius and again.contains(pts, 0.01)
    (tmp_path / "repik-fits-capsules.json").write_text("{not json")
    monkeypatch.setattr(_fit_cache, "_LOADED", {})
    monkeypatch.setattr(capsules, "_fitted", fit)
    refit = capsules.bounding_capsule(pts, margin=0.01)
    np.testing.assert_array_equal(refit.a, first.a)
    assert _fit_cache.lookup("capsules", _fit_cache.key(np.ascontiguousarray(pts).tobytes(), repr(0.01))) is not None
